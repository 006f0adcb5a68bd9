"""The options every solver takes (one signature for the registry), checked at entry."""

from __future__ import annotations

import math
from dataclasses import dataclass

from xcook.diagnostics import Kind, XcookError

MAX_SEED = 2**31 - 1  # CP-SAT's random_seed is a 32-bit integer


@dataclass(frozen=True)
class SolveOptions:
    time_limit: float = 10.0  # seconds; a solver that stops early reports optimal=False and its bound
    seed: int = 0  # CP-SAT random seed (reproducible results)
    workers: int = 2  # CP-SAT search workers (fixed, for reproducibility)

    def __post_init__(self) -> None:
        if not (math.isfinite(self.time_limit) and self.time_limit > 0):
            raise XcookError(f"time limit {self.time_limit} s must be a positive, finite number", Kind.BAD_VALUE)
        if not 0 <= self.seed <= MAX_SEED:
            raise XcookError(f"seed {self.seed} is outside [0, {MAX_SEED}]", Kind.BAD_VALUE)
        if self.workers < 1:
            raise XcookError(f"workers {self.workers} must be at least 1", Kind.BAD_VALUE)
