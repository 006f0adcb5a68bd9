import sys

from xcook.cli import main

sys.exit(main())
