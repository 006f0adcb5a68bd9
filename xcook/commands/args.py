"""Argument types for numeric options: a bad value is a command-line error (exit 2) naming the bound."""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable

from xcook.solvers.options import MAX_SEED

MAX_TIME_LIMIT = 1e6  # seconds


def integer(low: int, high: int | None = None) -> Callable[[str], int]:
    """An ``int`` option in [low, high]."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer, not {text[:40]!r}") from None
        if value < low or (high is not None and value > high):
            bound = f"in [{low}, {high}]" if high is not None else f">= {low}"
            raise argparse.ArgumentTypeError(f"must be an integer {bound}, not {text[:40]}")
        return value

    parse.__name__ = "integer"
    return parse


def seconds(text: str) -> float:
    """A positive, finite number of seconds (at most MAX_TIME_LIMIT)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of seconds, not {text[:40]!r}") from None
    if not math.isfinite(value) or value <= 0 or value > MAX_TIME_LIMIT:
        raise argparse.ArgumentTypeError(f"must be a number of seconds in (0, {MAX_TIME_LIMIT:g}], not {text[:40]}")
    return value


seed = integer(0, MAX_SEED)
