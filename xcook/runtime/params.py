"""The runtime's parameters: inference, explanation timing, replanning. Documented defaults,
loadable from a JSON file (``xcook fit`` writes one)."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from xcook.inputs import read_json_object, validation_error


class Params(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid", strict=True, allow_inf_nan=False)

    # -- human mind inference (Sec. IV-B) --
    temperature: float = Field(
        default=0.2, gt=0, le=100,
        description="T: DTW distance (cells, averaged over the window) is the energy of exp(-diff / T)",
    )
    idle_temperature: float = Field(
        default=0.1, gt=0, le=100,
        description="T of the idle candidate (standing still): smaller, an idle person hardly moves",
    )
    explanation_weight: float = Field(
        default=1.5, ge=1.0, le=100,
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
        default=2.0, gt=0, le=60,
        description="seconds of observed trajectory compared by DTW (since the last action, at most this long)",
    )
    samples: int = Field(
        default=16, ge=1, le=1000,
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
    stand_likelihood: float = Field(
        default=0.7, gt=0, le=1,
        description="evidence 'dtw': per tick, standing still (not acting) away from a candidate's station "
        "(a person pursuing it walks on; the DTW window, time-warped and as long as the sampled walk, "
        "hardly sees a stop); 1 = no evidence (as 'progress', where a stop is no step)",
    )
    evidence: Literal["dtw", "progress", "window"] = Field(
        default="dtw",
        description="trajectory evidence (each observation counted once unless 'window'): 'dtw' = the "
        "paper's DTW of the recent window against sampled trajectories, applied to the current "
        "prediction only (the default, with window 2 s and T 0.2); 'progress' = the log-likelihood of the "
        "newest step, -progress_beta (d(now) - d(previous)) with d the shortest-path distance to the "
        "candidate's target, fed back (summed over a segment it is the Masters & Sardina cost "
        "difference); 'window' = the paper's update as written, the window's DTW likelihood multiplied "
        "into the belief every tick (overlapping windows: each step counted about window/tick times), "
        "kept for comparison (params/window.json)",
    )
    progress_beta: float = Field(
        default=1.0, ge=0, le=100,
        description="rationality of each step toward the target, its cost difference fed back: with "
        "'progress' the newest step, with 'dtw' the steps leaving the DTW window (each step counted once: "
        "in the DTW term while in the window, then in the belief)",
    )
    facing_likelihood: float = Field(
        default=4.0, ge=1.0, le=1000,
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
        default=0.8, gt=0, le=1000, description="'other': the DTW energy (cells) its likelihood corresponds to",
    )
    idle_candidate: bool = Field(default=True, description="include 'idle' (no sub-task) as a candidate")
    unready_weight: float = Field(
        default=0.3, ge=0, le=1,
        description="the runtime's candidates: a sub-task of the agent that must wait for others (not "
        "ready yet) stays a candidate, its prior weight times this (people walk to it too early; 0 = "
        "not a candidate; 0.3 is the replay's unfitted blocked factor)",
    )
    sampler: Literal["grid", "rrtstar"] = Field(
        default="grid", description="trajectory sampler: noisy shortest paths on the grid, or RRT* (OMPL)"
    )
    sample_noise: float = Field(
        default=2.0, gt=0, le=100,
        description="grid sampler: Boltzmann rationality of sampled paths (higher = straighter)",
    )
    rrt_iterations: int = Field(default=300, ge=10, le=100_000, description="RRT* iterations per sampled tree")
    rrt_range: float = Field(default=0.7, gt=0, le=100, description="RRT* maximum edge length (cells)")

    # -- explanations (Sec. V) --
    tau: float = Field(default=0.35, ge=0, le=1, description="mind: explain when P(pg^h = pg^r) < tau")
    disparity_factor: float = Field(
        default=3.0, ge=1, le=1000,
        description="mind: a disparity also needs the evidence against the plan's expectation to be at least "
        "this Bayes factor (prior odds of the expectation / posterior odds; 3 = Jeffreys' 'substantial'): "
        "a prior below tau, or evidence that cannot tell the expectation from its neighbours, is none",
    )
    heuristic_idle: float = Field(default=9.3, gt=0, le=3600, description="heuristic: seconds without a human action")
    cooldown: float = Field(default=8.0, ge=0, le=3600, description="seconds between two explanations")
    mind_patience: float = Field(
        default=1.0, ge=0, le=3600,
        description="mind: the disparity must be evident (the Bayes factor against the plan on every tick) "
        "this long before explaining",
    )
    level: Literal[1, 2, 3] = Field(default=1, description="content level whose text is shown")

    # -- the cause of a disparity: the robot's model of how a belief moves a person (explain.diagnose) --
    cause_prior: dict[str, float] = Field(
        default_factory=lambda: {"order": 1 / 3, "assignment": 1 / 3, "fluent": 1 / 3},
        description="prior weight of each cause (order, assignment, fluent; relative, need not sum to 1; "
        "a cause left out is never diagnosed)",
    )
    step_beta: float = Field(
        default=1.5, gt=0, le=100,
        description="Boltzmann inverse temperature of each step over the next cell's distance to where the "
        "hypothesis sends the human",
    )
    idle_step: float = Field(
        default=0.05, gt=0, le=1,
        description="probability of a step for a human who believes it has nothing to do",
    )
    still_rate: float = Field(
        default=2.0, ge=0, le=100,
        description="nats per second of standing still where the hypothesis has the human walk on or act",
    )
    look: float = Field(
        default=3.0, ge=0, le=600,
        description="seconds a human stands at an action it believed possible, looking, before it accepts "
        "that it is not (the simulated participants' search: one assumption about people on both sides)",
    )
    cause_name: float = Field(
        default=0.6, gt=0, le=1,
        description="an explanation names a cause only at this posterior; below it, it answers each cause at "
        "least half as likely",
    )
    fluent_claim: float = Field(
        default=0.7, gt=0, le=1,
        description="'you may think ...': a fluent belief is claimed of the human only when the fluent cause "
        "and its atom both have at least this posterior",
    )

    # -- robot mind (Algorithm 1) --
    replan_patience: float = Field(
        default=1.0, ge=0, le=3600,
        description="patience: replan when the human persists this long after an explanation of a disparity "
        "(pursuing another sub-task than planned); without one, after it has been evident mind_patience + this",
    )
    read_wpm: float = Field(
        default=175.0, gt=0, le=2000,
        description="the robot's allowance for reading an explanation before it takes the human to persist: a "
        "slow adult reader, words per minute (Brysbaert 2019: most adults read 175-300 wpm); replan_patience "
        "counts from when such a reader has read it and reacted",
    )
    react_time: float = Field(
        default=0.7, ge=0, le=60,
        description="the robot's allowance (s) for a person to act on an explanation it has read: a slow choice "
        "reaction (the simulated participants' mean 0.5 s + 2 SD)",
    )
    replan_confidence: float = Field(
        default=0.6, gt=0, le=1, description="posterior mass needed to commit the human to a sub-task"
    )
    takeover_patience: float = Field(
        default=15.0, ge=0, le=3600,
        description="a robot takes over the human's next planned sub-task when the human stands idle this "
        "long into a disparity",
    )
    max_time: float = Field(default=600.0, gt=0, le=86_400, description="an episode stops after this many seconds")
    stuck_time: float = Field(
        default=180.0, gt=0, le=86_400,
        description="an episode stops as stuck when no agent moved or acted for this long",
    )

    @model_validator(mode="after")
    def _check_cause_prior(self) -> Params:
        bad = [k for k in self.cause_prior if k not in ("order", "assignment", "fluent")]
        if bad:
            raise ValueError(f"cause_prior: {bad[0]!r} is not a cause (order, assignment, fluent)")
        if any(not 0 <= v <= 1e6 for v in self.cause_prior.values()) or not any(self.cause_prior.values()):
            raise ValueError("cause_prior: weights from 0 to 1e6, at least one above 0")
        return self

    @model_validator(mode="after")
    def _check_by_layout(self) -> Params:
        """Each per-layout override names a numeric field and passes that field's own bounds."""
        numeric = {n for n, f in type(self).model_fields.items() if f.annotation is float}
        for layout, over in self.by_layout.items():
            for name in over:
                if name not in numeric:
                    raise ValueError(f"by_layout.{layout}: '{name}' is not a real-valued parameter")
            try:
                type(self).model_validate({**self.model_dump(exclude={"by_layout"}), **over})
            except ValidationError as err:
                first = err.errors()[0]
                where = ".".join(str(x) for x in first["loc"])
                raise ValueError(f"by_layout.{layout}.{where}: {first['msg']}") from None
        return self

    def for_layout(self, layout: str | None) -> Params:
        """These parameters with the overrides of ``layout`` (``by_layout``) applied."""
        over = self.by_layout.get(layout or "")
        return self.model_copy(update=over) if over else self


DEFAULT = Params()


def load_params(path: str | Path) -> Params:
    """Read parameters from a JSON object; unknown keys and bad values are errors with positions."""
    name = str(path)
    text, data = read_json_object(path, "params", "parameters")
    try:
        return Params.model_validate(data)
    except ValidationError as err:
        raise validation_error(err.errors(), text, name, _describe) from None


def _describe(e: Mapping[str, Any]) -> tuple[str, str]:
    """A parameter error's message and the top-level key it is about."""
    key = ".".join(str(x) for x in e["loc"])
    if e["type"] == "extra_forbidden":
        return f"unknown parameter '{key}'", key.split(".")[0]
    if e["type"] == "value_error":  # by_layout, whose message names the field
        return str(e["msg"]).removeprefix("Value error, "), "by_layout"
    return f"{key}: {e['msg']}", key.split(".")[0]
