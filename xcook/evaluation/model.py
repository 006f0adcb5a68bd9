"""The fitted mind model, ``xcook-model/1``: one JSON file with everything inference needs.

``xcook fit`` writes it; ``xcook run``, ``replay`` and ``evaluate`` take it with ``--model``. It
holds the inference parameters (:class:`~xcook.runtime.params.Params`, with their per-layout
overrides), per layout (or spec) every table fitted on recorded people (:class:`LayoutTables`: the
AoG templates' Or-branch weights, the factors of blocked candidates, the transition counts of the
next interaction's station kind given the context), the training logs' names and sha256, and the
scores measured when it was made (cross-validated unless marked otherwise). Strictly validated:
unknown keys, wrong types and other versions are errors with the JSON position.
"""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from xcook.diagnostics import Diagnostic, Kind, Span, XcookError
from xcook.fileio import write_atomic
from xcook.inputs import locate_key, read_json_object, validation_error
from xcook.logs.schema import Log
from xcook.runtime.params import DEFAULT, Params, load_params

FORMAT = "xcook-model"
VERSION = 1


class Transition(BaseModel):
    """How often each station kind was the next interaction in one context (counts on train logs)."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    context: list[str | None] = Field(description="the context's values, in the order of LayoutTables.context")
    counts: dict[str, float]


class LayoutTables(BaseModel):
    """What was fitted on one layout's (or spec's) train logs."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    kinds: list[str] = Field(default_factory=list, description="station kinds seen as targets")
    target_counts: dict[str, float] = Field(default_factory=dict, description="next-interaction kind counts")
    context: list[str] = Field(
        default_factory=lambda: ["held", "last"],
        description="the variables of the finest transition context, coarsest first (back-off order)",
    )
    transitions: list[Transition] = Field(
        default_factory=list, description="counts per context prefix: P(next kind | held, last, ...) with back-off",
    )
    template_weights: dict[str, float] = Field(
        default_factory=dict, description="the AoG templates' Or-branch weights (mean 1), fitted by counting",
    )
    blocked: float = Field(default=0.3, ge=0, le=1, description="factor of a blocked candidate (default)")
    blocked_by: dict[str, float] = Field(default_factory=dict, description="factor per blocked action")
    ticks: int = Field(default=0, ge=0, description="ticks the tables were counted on")


class TrainingLog(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")

    name: str
    sha256: str = Field(pattern=r"^[0-9a-f]{64}$")
    layout: str
    ticks: int = Field(ge=0)
    trial: str | None = Field(default=None, description="the recorded trial's identity, kind/layout/trial of "
                              "the header's source (the same people, whichever file they were imported from)")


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

    model_config = ConfigDict(frozen=True, extra="forbid")

    kind: Literal["cross-validated", "in-sample", "held-out"]
    folds: int | None = Field(default=None, ge=2)
    refit: bool = Field(default=False, description="parameters refitted in every fold (else tables only)")
    results: dict[str, dict[str, dict[str, object]]] = Field(description="predictor -> layout -> metrics")


class Model(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")

    format: Literal["xcook-model"] = "xcook-model"
    version: Literal[1] = 1
    created_by: str = "xcook fit"
    params: Params = Field(default_factory=Params)
    layouts: dict[str, LayoutTables] = Field(default_factory=dict)
    training: list[TrainingLog] = Field(default_factory=list)
    scores: Scores | None = None
    notes: list[str] = Field(default_factory=list)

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
    if data.get("version") != VERSION:
        raise XcookError(Diagnostic(Kind.BAD_VALUE, f"{FORMAT} version {data.get('version')!r} is not supported "
                                    f"(this xcook reads version {VERSION})", Span(name, *locate_key(text, "version"))))
    try:
        return Model.model_validate(data)
    except ValidationError as err:
        raise validation_error(err.errors(), text, name, lambda e: (
            f"{'.'.join(str(x) for x in e['loc'])}: {e['msg']}",
            next((str(x) for x in reversed(e["loc"]) if isinstance(x, str)), ""))) from None

