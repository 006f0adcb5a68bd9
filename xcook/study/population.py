"""The population simulated participants are drawn from, and how it maps onto the runtime's
:class:`~xcook.runtime.humans.HumanTraits`. Each mechanism's source is in docs/runtime.md
(Simulated humans) and docs/studies.md (The population).

=====================================  =========================================================
population (what a study varies)       runtime trait (``HumanTraits``)
=====================================  =========================================================
prior knowledge of the recipe          ``error``: with probability ``knowledge`` the participant's
                                       belief of the plan is right (``none``); otherwise one belief
                                       error, drawn with the weights ``errors`` (``order``,
                                       ``assignment``, ``precondition``, ``fluent``), which
                                       recurs in the later orders (``recur``)
learning between the orders            ``transfer``: what it found out of its error carries over
what an explanation corrects           ``hint`` (precondition), ``step_hint`` (fluent)
what an explanation costs              reading (``reading_wpm``, ``reading_sd``, ``skim``),
                                       ``reaction`` / ``reaction_sd``, ``resumption``
movement noise                         ``rationality``: log-normal, median ``rationality``,
                                       log-sd ``rationality_spread`` (higher = straighter paths)
explanation retention                  ``retention``: Beta(``retention_a``, ``retention_b``)
tendency to idle when confused         ``patience``: uniform in [``patience_min``, ``patience_max``]
                                       mean seconds a confused participant stands before it works
                                       out what to do alone
walking speed                          ``speed``: normal(1, ``speed_sd``) clipped to [0.7, 1.3]
pauses after an action                 ``pause`` / ``pause_spread`` (log-normal)
=====================================  =========================================================

``speed_sd``, ``pause`` and ``pause_spread`` are fitted on the Overcooked-AI human trials
(:mod:`xcook.study.habits`). Not modelled: forgetting within an order, fatigue, practice making a
second order faster for everyone, and a participant asking for help.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from xcook.inputs import read_json_object, validation_error
from xcook.runtime.humans import ERRORS, HumanTraits, reaction_time, reading_rate


def _probability(default: float, what: str) -> Any:
    """A population field that is a probability in [0, 1]."""
    return Field(default=default, ge=0, le=1, description=f"probability {what}")


class Population(BaseModel):
    """A documented distribution of participants (see the module docstring for the mapping)."""

    model_config = ConfigDict(frozen=True, extra="forbid", strict=True, allow_inf_nan=False)

    knowledge: float = Field(default=0.4, ge=0, le=1,
                             description="probability that a participant's belief of the plan is right")
    errors: dict[str, Annotated[float, Field(ge=0, le=1e6)]] = Field(
        default={"order": 1.0, "assignment": 1.0, "precondition": 1.0, "fluent": 1.0},
        description="relative weights of the belief errors of the others (order, assignment, precondition, fluent)")
    rationality: float = Field(default=3.0, ge=1e-3, le=100, description="median inverse temperature of the path noise")
    rationality_spread: float = Field(default=0.3, ge=0, le=3, description="log-sd of the rationality")
    retention_a: float = Field(default=8.0, gt=0, le=1000, description="Beta(a, b) of the explanation retention")
    retention_b: float = Field(default=2.0, gt=0, le=1000, description="Beta(a, b) of the explanation retention")
    patience_min: float = Field(default=10.0, gt=0, le=3600, description="seconds; lower bound of the patience")
    patience_max: float = Field(default=30.0, gt=0, le=3600, description="seconds; upper bound of the patience")
    speed_sd: float = Field(default=0.30, ge=0, le=1, description="sd of the walking-speed factor (fitted: "
                            "xcook.study.habits, the Overcooked trials)")
    reading_wpm: float = Field(default=238.0, ge=20, le=2000, description="mean silent reading rate, words per "
                               "minute (Brysbaert 2019)")
    reading_sd: float = Field(default=32.0, ge=0, le=500,
                              description="sd of the reading rate (most adults 175-300 wpm)")
    reaction: float = Field(default=0.5, gt=0, le=30,
                            description="mean seconds from having read an explanation to acting")
    reaction_sd: float = Field(default=0.1, ge=0, le=10, description="sd of the reaction time")
    hint: float = _probability(1.0, "that being told another goal than a sub-task it pursues unaware that it "
                               "must wait teaches it that this one waits")
    step_hint: float = _probability(1.0, "that being told its next step teaches it that the step is not done yet "
                                    "(corrects a fluent error it contradicts)")
    recur: float = _probability(1.0, "that the error, knowledge of the recipe, recurs in each later order")
    transfer: float = _probability(0.8, "that what a participant learned of its error in one order carries into "
                                   "the later ones")
    resumption: float = Field(default=1.9, ge=0, le=60, description="seconds to resume its own goal after an "
                              "explanation that interrupted it without changing it")
    skim: float = _probability(1.0, "that it reads an explanation to do (Sticht et al. 1977): up to the sentence "
                               "that names its goal, and acts on it")
    pause: float = Field(default=0.30, ge=0, le=30, description="median seconds it stands after an action before "
                         "it moves on (fitted: xcook.study.habits)")
    pause_spread: float = Field(default=0.53, ge=0, le=3, description="log-sd of those pauses (fitted)")

    @model_validator(mode="after")
    def _check(self) -> Population:
        unknown = sorted(set(self.errors) - set(ERRORS[1:]))
        if unknown:
            raise ValueError(f"unknown belief error(s) {', '.join(unknown)} (known: {', '.join(ERRORS[1:])})")
        if self.knowledge < 1 and sum(self.errors.values()) <= 0:
            raise ValueError("errors: the weights must not all be 0")
        if self.patience_max < self.patience_min:
            raise ValueError("patience_max must be >= patience_min")
        return self

    def error_shares(self) -> dict[str, float]:
        """The probability of each belief error in the population (``none``: a right belief)."""
        shares = {"none": self.knowledge} if self.knowledge > 0 else {}
        total = sum(self.errors.values())
        for kind in sorted(self.errors):
            if self.errors[kind] > 0 and self.knowledge < 1:
                shares[kind] = (1 - self.knowledge) * self.errors[kind] / total
        return shares

    def sample(self, rng: np.random.Generator) -> HumanTraits:
        """One participant; the draws are made in a fixed order so a seed always gives the same one."""
        if rng.random() < self.knowledge:
            error = "none"
        else:
            kinds = sorted(self.errors)
            w = np.array([self.errors[k] for k in kinds], dtype=float)
            error = kinds[int(rng.choice(len(kinds), p=w / w.sum()))]
        rationality = float(np.exp(rng.normal(np.log(self.rationality), self.rationality_spread)))
        retention = float(rng.beta(self.retention_a, self.retention_b))
        patience = float(rng.uniform(self.patience_min, self.patience_max))
        speed = float(np.clip(rng.normal(1.0, self.speed_sd), 0.7, 1.3))
        reading = reading_rate(rng, self.reading_wpm, self.reading_sd)  # drawn last: the others are as before
        reaction = reaction_time(rng, self.reaction, self.reaction_sd)
        return HumanTraits(error=error, rationality=rationality, retention=retention,  # type: ignore[arg-type]
                           patience=patience, speed=speed, reading_wpm=reading, reaction=reaction, hint=self.hint,
                           step_hint=self.step_hint, recur=self.recur, transfer=self.transfer,
                           resumption=self.resumption, skim=self.skim, pause=self.pause, pause_spread=self.pause_spread)


DEFAULT_POPULATION = Population()


def blocked_errors(shares: dict[str, float], n: int, rng: np.random.Generator) -> list[str]:
    """A sequence of ``n`` belief errors in which every prefix holds each error in proportion to its
    share, to within one participant (|count - j x share| < 1 for every prefix length j: the
    chairman-assignment problem, which Tijdeman (1980) showed always has a solution; earliest deadline
    first finds one). The next occurrence of an error may come once its count is below its quota
    ``j x share`` and must come before its count falls a whole participant behind; among those that
    may come, the one due first goes (ties in an order drawn from ``rng``). The first ``k``
    participants of every condition take the first ``k`` errors, so conditions of one size draw the
    same errors and others differ only by what their size forces."""
    kinds = [k for k, v in shares.items() if v > 0]
    tie = {k: float(x) for k, x in zip(kinds, rng.permutation(len(kinds)), strict=True)}
    counts = dict.fromkeys(kinds, 0)
    out = []
    for j in range(1, n + 1):
        may = [k for k in kinds if counts[k] < j * shares[k] - 1e-9]
        kind = min(may, key=lambda k: ((counts[k] + 1) / shares[k], tie[k]))  # due by j >= (count + 1) / share
        counts[kind] += 1
        out.append(kind)
    return out


def load_population(path: str | Path) -> Population:
    """A population from a JSON object of :class:`Population` fields, validated like ``--params``:
    unknown or duplicate keys, a value of another type (``"0.4"`` or ``true`` for a number) and a
    value outside its bounds (the rationality's log-sd at most 3, ...) are errors at their key."""
    name = str(path)
    text, data = read_json_object(path, "params", "a population")
    try:
        return Population.model_validate(data)
    except ValidationError as err:
        raise validation_error(err.errors(), text, name,
                               lambda e: (_message(e), str(e["loc"][0]) if e["loc"] else "")) from None


def _message(e: object) -> str:
    err = e if isinstance(e, dict) else {}
    key = ".".join(str(x) for x in err.get("loc", ()))
    if err.get("type") == "extra_forbidden":
        return f"unknown field {key[:60]!r} (a population has {', '.join(Population.model_fields)})"
    msg = str(err.get("msg", "invalid")).removeprefix("Value error, ")
    return f"{key}: {msg}" if key else msg

