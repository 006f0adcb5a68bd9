"""Where the shared corpora live: $XCOOK_SHARED_DATA, else ../shared/data beside the checkout.

Tests that need them skip with the path in the reason when the folder is absent.
"""

from __future__ import annotations

import os
from pathlib import Path

SHARED_DATA = Path(os.environ.get("XCOOK_SHARED_DATA") or Path(__file__).resolve().parents[2] / "shared" / "data")
