"""The LALR parsers of xcook's grammars (package data): built once per process, their tables cached on disk.

Building a grammar's LALR tables takes about 0.1 s, more than the rest of ``xcook check`` on a small spec.
lark keeps them in a cache file whose first line is a hash of the grammar text, the options and lark's
and Python's versions; a file whose hash does not match (or that cannot be read) is ignored and rebuilt,
so later processes load the tables in a few milliseconds. The cache lives in ``$XCOOK_CACHE``, else ``~/.cache/xcook``
(where ``xcook data fetch`` keeps its downloads); where it cannot be written the parser is built each time.
lark stores the tables with pickle, so the folder should be writable by you alone (as ``~/.cache`` is).
"""

from __future__ import annotations

import os
import sys
from importlib.resources import files
from pathlib import Path
from typing import Any

import lark
from lark import Lark


def cache_dir() -> Path:
    """Where xcook keeps files it can rebuild at any time (parser tables)."""
    return Path(os.environ.get("XCOOK_CACHE") or Path.home() / ".cache" / "xcook")


def load_parser(package: str, name: str, **options: Any) -> Lark:
    """The LALR parser of the grammar file ``name`` in ``package``, from the cache when it is valid."""
    grammar = files(package).joinpath(name).read_text(encoding="utf-8")
    folder = cache_dir()
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError:
        return Lark(grammar, parser="lalr", **options)
    py = f"{sys.version_info[0]}.{sys.version_info[1]}"
    cache = folder / f"{Path(name).stem}-lark{lark.__version__}-py{py}.cache"
    return Lark(grammar, parser="lalr", cache=str(cache), **options)
