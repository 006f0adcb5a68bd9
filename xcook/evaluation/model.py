"""The fitted mind model, ``xcook-model/2`` (version 1 files are read too): one JSON file with
everything inference needs.

``xcook fit`` writes it; ``xcook run``, ``replay`` and ``evaluate`` take it with ``--model``. It
holds the inference parameters (:class:`~xcook.runtime.params.Params`, with their per-layout
overrides), per layout (or spec) every table fitted on recorded people (:class:`LayoutTables`: the
AoG templates' Or-branch weights, the factors of blocked candidates, the transition counts of the
next interaction's station kind given the context), the training logs' names and sha256, and the
scores measured when it was made (cross-validated unless marked otherwise). Strictly validated, as
``--params`` is: unknown keys, duplicate keys, wrong types (``"0.4"`` or ``true`` for a number),
other versions, NaN and infinities are errors with the JSON position; every count and weight is
finite and non-negative, a factor is in [0, 1], a counts table is not all zero, a context names the
variables replay knows (held, last, pot, partner, demand) and each transition's context is one of its
prefixes; the tables' sizes are bounded (:data:`MAX_KINDS` station kinds, :data:`MAX_TRANSITIONS`
contexts per layout, ...), far above what a fitted kitchen needs (5 kinds, ~200 contexts).
"""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from xcook.diagnostics import Diagnostic, Kind, Span, XcookError
from xcook.evaluation.baselines import CONTEXT
from xcook.fileio import write_atomic
from xcook.inputs import locate_key, read_json_object, validation_error
from xcook.logs.schema import Log
from xcook.runtime.params import DEFAULT, Params, load_params

FORMAT = "xcook-model"
VERSION: Literal[1, 2] = 2  # written; 2 added the tables' habit_strength, sharpness and the context variable demand
READS = (1, 2)  # a version 1 file is a version 2 one without the player's habits (habit_strength 0)


MAX_KINDS = 256  # station kinds of one layout
MAX_TRANSITIONS = 100_000  # contexts of one layout's transition table
MAX_TEMPLATES = 10_000  # template weights (and blocked factors) of one layout
MAX_LAYOUTS = 1_000
MAX_TRAINING = 100_000  # training logs
MAX_COUNT = 1e12  # a count or weight
MAX_TICKS = 10**12
Name = Annotated[str, Field(min_length=1, max_length=200)]
Count = Annotated[float, Field(ge=0, le=MAX_COUNT)]
Factor = Annotated[float, Field(ge=0, le=1)]
Number = int | float | None
Metric = Number | Annotated[dict[Annotated[str, Field(max_length=100)], Number], Field(max_length=100)]
_STRICT = ConfigDict(frozen=True, extra="forbid", strict=True, allow_inf_nan=False)


def _not_all_zero(counts: dict[str, float], what: str) -> None:
    if counts and not any(counts.values()):
        raise ValueError(f"{what}: every count is 0 (a table that counted nothing is no table)")


def _known_kinds(counts: dict[str, float], kinds: list[str], what: str) -> None:
    unknown = sorted(set(counts) - set(kinds))
    if unknown and kinds:
        raise ValueError(f"{what}: {', '.join(repr(k[:40]) for k in unknown[:3])} is not one of the kinds "
                         f"({', '.join(kinds[:10])})")


class Transition(BaseModel):
    """How often each station kind was the next interaction in one context (counts on train logs)."""

    model_config = _STRICT

    context: list[Annotated[str, Field(max_length=200)] | None] = Field(
        min_length=1, max_length=len(CONTEXT), description="the context's values, in the order of LayoutTables.context")
    counts: dict[Name, Count] = Field(max_length=MAX_KINDS)


class LayoutTables(BaseModel):
    """What was fitted on one layout's (or spec's) train logs."""

    model_config = _STRICT

    kinds: list[Name] = Field(default_factory=list, max_length=MAX_KINDS, description="station kinds seen as targets")
    target_counts: dict[Name, Count] = Field(default_factory=dict, max_length=MAX_KINDS,
                                             description="next-interaction kind counts")
    context: list[str] = Field(
        default_factory=lambda: ["held", "last"], min_length=1, max_length=len(CONTEXT),
        description=f"the variables of the finest transition context, coarsest first (back-off order): "
        f"{', '.join(CONTEXT)}",
    )
    transitions: list[Transition] = Field(
        default_factory=list, max_length=MAX_TRANSITIONS,
        description="counts per context prefix: P(next kind | held, last, ...) with back-off",
    )
    template_weights: dict[Name, Count] = Field(
        default_factory=dict, max_length=MAX_TEMPLATES,
        description="the AoG templates' Or-branch weights (mean 1), fitted by counting",
    )
    blocked: Factor = Field(default=0.3, description="factor of a blocked candidate (default)")
    blocked_by: dict[Name, Factor] = Field(default_factory=dict, max_length=MAX_TEMPLATES,
                                           description="factor per blocked action, in [0, 1]")
    ticks: int = Field(default=0, ge=0, le=MAX_TICKS, description="ticks the tables were counted on")
    habit_strength: Annotated[float, Field(ge=0, le=MAX_COUNT)] = Field(
        default=0.0, description="k: the player's own earlier choices get the weight n / (n + k) after n of them "
        "in a context (xcook.evaluation.habits); 0: none")
    sharpness: Annotated[float, Field(gt=0, le=100)] = Field(
        default=1.0, description="a: the calibration step, next_target ∝ P ** a (xcook.evaluation.calibration); "
        "1: none")

    @model_validator(mode="after")
    def _consistent(self) -> LayoutTables:
        unknown = [c for c in self.context if c not in CONTEXT]
        if unknown:
            raise ValueError(f"context: unknown variable {unknown[0][:40]!r} (known: {', '.join(CONTEXT)})")
        if len(set(self.context)) != len(self.context):
            raise ValueError("context: a variable is named twice")
        if len(set(self.kinds)) != len(self.kinds):
            raise ValueError("kinds: a kind is named twice")
        _known_kinds(self.target_counts, self.kinds, "target_counts")
        _not_all_zero(self.target_counts, "target_counts")
        seen: set[tuple[str | None, ...]] = set()
        for i, t in enumerate(self.transitions):
            what = f"transitions.{i}"
            if len(t.context) > len(self.context):
                raise ValueError(f"{what}.context: {len(t.context)} values, the context has {len(self.context)} "
                                 f"variables ({', '.join(self.context)})")
            key = tuple(t.context)
            if key in seen:
                raise ValueError(f"{what}.context: {list(key)} is given twice")
            seen.add(key)
            _known_kinds(t.counts, self.kinds, f"{what}.counts")
            _not_all_zero(t.counts, f"{what}.counts")
        return self


class TrainingLog(BaseModel):
    model_config = _STRICT

    name: str = Field(max_length=1000)
    sha256: str = Field(pattern=r"^[0-9a-f]{64}$")
    layout: str = Field(max_length=1000)
    ticks: int = Field(ge=0, le=MAX_TICKS)
    trial: str | None = Field(default=None, max_length=1000,
                              description="the recorded trial's identity, kind/layout/trial of the header's source "
                              "(the same people, whichever file they were imported from)")


def trial_id(log: Log) -> str | None:
    """kind/layout/trial of a log's provenance, or None when the source does not name a trial."""
    src = log.header.source
    return f"{src.kind}/{src.layout or log.header.layout.name}/{src.trial}" if src.trial else None


def training_log(log: Log) -> TrainingLog:
    return TrainingLog(name=Path(log.path or "?").name, sha256=sha256_of(log.path or ""),
                       layout=log.header.layout_key(), ticks=len(log.ticks), trial=trial_id(log))


def seen_in_training(model: Model, log: Log) -> bool:
    """Whether ``log`` (or another file of the same recorded trial) was among the model's training logs."""
    tid = trial_id(log)
    digest = sha256_of(log.path) if log.path else None
    return any(t.sha256 == digest or (tid is not None and t.trial == tid) for t in model.training)


class Scores(BaseModel):
    """Next-interaction scores measured when the model was made."""

    model_config = _STRICT

    kind: Literal["cross-validated", "in-sample", "held-out"]
    folds: int | None = Field(default=None, ge=2, le=10_000)
    refit: bool = Field(default=False, description="parameters refitted in every fold (else tables only)")
    results: dict[Name, Annotated[dict[Name, Annotated[dict[Name, Metric], Field(max_length=100)]],
                                  Field(max_length=MAX_LAYOUTS + 1)]] = Field(
        max_length=100, description="predictor -> layout (or 'overall') -> metric: a number, or a number per bin")


class Model(BaseModel):
    model_config = _STRICT

    format: Literal["xcook-model"] = "xcook-model"
    version: Literal[1, 2] = VERSION
    created_by: str = Field(default="xcook fit", max_length=1000)
    params: Params = Field(default_factory=Params)
    layouts: dict[Name, LayoutTables] = Field(default_factory=dict, max_length=MAX_LAYOUTS)
    training: list[TrainingLog] = Field(default_factory=list, max_length=MAX_TRAINING)
    scores: Scores | None = None
    notes: list[Annotated[str, Field(max_length=10_000)]] = Field(default_factory=list, max_length=1000)

    def tables(self, layout: str | None) -> LayoutTables | None:
        return self.layouts.get(layout or "")


def sha256_of(path: str | Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def runtime_params(model_path: str | None, params_path: str | None, layout: str) -> Params:
    """The parameters a live run uses: a model's (with its ``layout`` overrides), else a parameter
    file's, else the defaults (``run`` and ``serve``)."""
    if model_path:
        return load_model(model_path).params.for_layout(layout)
    return load_params(params_path) if params_path else DEFAULT


def save_model(model: Model, path: str | Path) -> None:
    """Write the model atomically (the old file stays whole until the new one is complete)."""
    write_atomic(path, model.model_dump_json(indent=1, exclude_none=True) + "\n")


def load_model(path: str | Path) -> Model:
    """Read and validate a model file; every problem is reported with its position."""
    name = str(path)
    text, data = read_json_object(path, "model", "a model")
    if data.get("format") != FORMAT:
        raise XcookError(Diagnostic(Kind.BAD_VALUE, f"not an {FORMAT} file (format {data.get('format')!r})",
                                    Span(name, *locate_key(text, "format"))))
    version = data.get("version")
    if isinstance(version, bool) or version not in READS:
        raise XcookError(Diagnostic(Kind.BAD_VALUE, f"{FORMAT} version {data.get('version')!r} is not supported "
                                    f"(this xcook reads versions {', '.join(map(str, READS))})",
                                    Span(name, *locate_key(text, "version"))))
    try:
        model = Model.model_validate(data)
    except ValidationError as err:
        raise validation_error(err.errors(), text, name, lambda e: (
            f"{'.'.join(str(x) for x in e['loc'])}: {str(e['msg']).removeprefix('Value error, ')}",
            next((str(x) for x in reversed(e["loc"]) if isinstance(x, str)), ""))) from None
    newer = [lay for lay, t in model.layouts.items() if t.habit_strength or t.sharpness != 1.0 or "demand" in t.context]
    if model.version == 1 and newer:
        raise XcookError(Diagnostic(Kind.BAD_VALUE, f"version 1, but layout {newer[0][:40]!r} has habit_strength, "
                                    "sharpness or the context variable demand, which are version 2's",
                                    Span(name, *locate_key(text, "version"))))
    return model

