"""Where replanning starts: the world state and the sub-tasks agents are committed to right now."""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict, Field


class _Frozen(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")


class WorldState(_Frozen):
    """An intermediate state of the task (``WorldState()`` is the AoG's initial state at time 0)."""

    time: float = Field(default=0.0, ge=0, description="now, seconds; every new sub-task starts at or after it")
    done: list[str] = Field(default=[], description="finished sub-task ids")
    positions: dict[str, str | tuple[int, int]] = Field(
        default={}, description="agent -> station name, '@start' or a (row, col) floor cell; missing = '@start'")
    holding: dict[str, str | None] = Field(default={}, description="agent -> object in hand (informational)")
    fluents: list[str] | None = Field(default=None, description="current fluents; None = init + effects of done")
    choices: dict[str, str] = Field(default={}, description="Or node id -> child id already decided")


class Commitment(_Frozen):
    """``agent`` is doing sub-task ``subtask`` now; it started at ``start`` (seconds, absolute)."""

    agent: str
    subtask: str
    start: float = Field(ge=0)
