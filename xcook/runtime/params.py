"""The runtime's parameters: inference, explanation timing, replanning. Documented defaults,
loadable from a JSON file (``xcook fit`` writes one)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from xcook.diagnostics import Diagnostic, Kind, Span, XcookError


class Params(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")

    # -- human mind inference (Sec. IV-B) --
    temperature: float = Field(
        default=0.3, gt=0,
        description="T: DTW distance (cells, averaged over the window) is the energy of exp(-diff / T)",
    )
    idle_temperature: float = Field(
        default=0.1, gt=0, description="T of the idle candidate (standing still): smaller, an idle person hardly moves",
    )
    explanation_weight: float = Field(
        default=1.5, ge=1.0,
        description="lambda > 1: a candidate the robot has explained n times gets the factor lambda^n",
    )
    switch_probability: float = Field(
        default=0.02, ge=0, lt=1,
        description="per-tick probability that the human changes goal (mixes the prior toward uniform)",
    )
    redecide_probability: float = Field(
        default=0.5, ge=0, le=1,
        description="switching probability on a tick when new candidates became available",
    )
    window: float = Field(
        default=1.5, gt=0,
        description="seconds of observed trajectory compared by DTW (since the last action, at most this long)",
    )
    samples: int = Field(
        default=16, ge=1,
        description="sampled trajectories per candidate (identical ones are merged, so a grid costs "
        "only its distinct routes)",
    )
    action_likelihood: float = Field(
        default=0.05, gt=0, le=1,
        description="likelihood of an observed action under a candidate that does not contain it "
        "(1 for a candidate that does)",
    )
    dwell_likelihood: float = Field(
        default=0.7, gt=0, le=1,
        description="per-tick likelihood of standing idle at a candidate's station although its next "
        "action could start (a person pursuing it would act)",
    )
    evidence: Literal["dtw", "progress", "window"] = Field(
        default="window",
        description="trajectory evidence (each observation counted once unless 'window'): 'dtw' = the "
        "paper's DTW of the recent window against sampled trajectories, applied to the current "
        "prediction only; 'progress' = the log-likelihood of the newest step, -progress_beta (d(now) - "
        "d(previous)) with d the shortest-path distance to the candidate's target, fed back (summed over "
        "a segment it is the Masters & Sardina cost difference); 'window' = the paper's update as "
        "written, the window's DTW likelihood multiplied into the belief every tick (overlapping "
        "windows: each step counted about window/tick times), the default until the explanation policy "
        "is retuned for the counted-once evidence (params/dtw.json: evidence dtw, window 2, T 0.2)",
    )
    progress_beta: float = Field(
        default=1.0, ge=0, description="evidence 'progress': rationality of each step toward the target",
    )
    facing_likelihood: float = Field(
        default=4.0, ge=1.0,
        description="likelihood factor of the candidate whose target station the agent faces, applied to "
        "the current tick's prediction only (not accumulated while standing); not with evidence 'window'",
    )
    off_task: float = Field(
        default=0.0, ge=0, lt=1,
        description="evidence 'progress': prior mass of 'off-task' candidates, one per station kind, for an "
        "interaction outside the AoG's sub-tasks (e.g. a soup put down on a counter), shared by "
        "P(kind | held, last); 0 = none",
    )
    blocked_floor: float = Field(
        default=0.0, ge=0, le=1,
        description="replay of imported logs: the factor of a candidate whose step cannot happen yet is at "
        "least this (the per-action factors are fitted on train logs; 0 = as fitted)",
    )
    by_layout: dict[str, dict[str, float]] = Field(
        default_factory=dict,
        description="per-layout overrides of numeric inference fields (layout name -> {field: value}); "
        "xcook fit writes them",
    )
    other_candidate: bool = Field(default=True, description="include 'other' (none of the sub-tasks)")
    other_energy: float = Field(
        default=0.8, gt=0, description="'other': the DTW energy (cells) its likelihood corresponds to",
    )
    idle_candidate: bool = Field(default=True, description="include 'idle' (no sub-task) as a candidate")
    sampler: Literal["grid", "rrtstar"] = Field(
        default="grid", description="trajectory sampler: noisy shortest paths on the grid, or RRT* (OMPL)"
    )
    sample_noise: float = Field(
        default=2.0, gt=0, description="grid sampler: Boltzmann rationality of sampled paths (higher = straighter)"
    )
    rrt_iterations: int = Field(default=300, ge=10, description="RRT* iterations per sampled tree")
    rrt_range: float = Field(default=0.7, gt=0, description="RRT* maximum edge length (cells)")

    # -- explanations (Sec. V) --
    tau: float = Field(default=0.35, ge=0, le=1, description="mind: explain when P(pg^h = pg^r) < tau")
    heuristic_idle: float = Field(default=9.3, gt=0, description="heuristic: seconds without a human action")
    cooldown: float = Field(default=8.0, ge=0, description="seconds between two explanations")
    mind_patience: float = Field(
        default=1.0, ge=0, description="mind: P(match) must stay below tau this long before explaining"
    )
    level: Literal[1, 2, 3] = Field(default=1, description="content level whose text is shown")

    # -- robot mind (Algorithm 1) --
    replan_patience: float = Field(
        default=1.0, ge=0,
        description="replan when the human is inferred on another sub-task than planned for this long",
    )
    replan_confidence: float = Field(
        default=0.6, gt=0, le=1, description="posterior mass needed to commit the human to a sub-task"
    )
    max_time: float = Field(default=600.0, gt=0, description="an episode stops after this many seconds")


    def for_layout(self, layout: str | None) -> Params:
        """These parameters with the overrides of ``layout`` (``by_layout``) applied."""
        over = self.by_layout.get(layout or "")
        return self.model_copy(update=over) if over else self


DEFAULT = Params()


def load_params(path: str | Path) -> Params:
    """Read parameters from a JSON object; unknown keys and bad values are errors with positions."""
    name = str(path)
    try:
        text = Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        raise XcookError(f"{path}: cannot read: {err}", Kind.IO) from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as err:
        diag = Diagnostic(Kind.BAD_VALUE, f"not valid JSON: {err.msg}", Span(name, err.lineno, err.colno))
        raise XcookError(diag) from None
    if not isinstance(data, dict):
        raise XcookError(Diagnostic(Kind.BAD_VALUE, "parameters must be a JSON object", Span(name, 1, 1)))
    try:
        return Params.model_validate(data)
    except ValidationError as err:
        diags = []
        for e in err.errors():
            key = ".".join(str(x) for x in e["loc"])
            line, col = _locate(text, str(e["loc"][0]) if e["loc"] else "")
            diags.append(Diagnostic(Kind.BAD_VALUE, f"{key}: {e['msg']}", Span(name, line, col)))
        raise XcookError(diags) from None


def _locate(text: str, key: str) -> tuple[int, int]:
    needle = f'"{key}"'
    for no, line in enumerate(text.splitlines(), start=1):
        col = line.find(needle)
        if col >= 0:
            return no, col + 1
    return 1, 1
