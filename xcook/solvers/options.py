"""The options every solver takes (one signature for the registry)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class SolveOptions:
    time_limit: float = 10.0  # seconds; a solver that stops early reports optimal=False and its bound
    seed: int = 0  # CP-SAT random seed (reproducible results)
    workers: int = 2  # CP-SAT search workers (fixed, for reproducibility)
