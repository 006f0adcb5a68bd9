"""The study file of ``xcook serve SPEC --study study.yaml``: what a researcher configures about the
protocol (title, consent, conditions and their balance, training, time limits, the inactivity
timeout, the comprehension quiz, the survey's items per condition, the attention and manipulation
checks, the recruitment platform's codes). A strict pydantic model: an unknown key, a wrong type or
a bad value is a ``path:line:col: error:`` diagnostic pointing into the YAML file. Without a file,
:data:`DEFAULT_STUDY` is today's protocol. The shipped, commented example: ``studies/example.yaml``.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import BaseModel, Field, ValidationError, create_model, field_validator, model_validator

from xcook.compiler.yaml_front import _locate, _schema_message, load_yaml
from xcook.diagnostics import Diagnostic, Kind, Span, XcookError
from xcook.inputs import read_input
from xcook.runtime.explain import CONDITIONS
from xcook.study.survey import DEFAULT_ITEMS, RESERVED, Attention, Ident, Item, Manipulation, Short, Strict, Text

Code = Annotated[str, Field(pattern=r"^[A-Za-z0-9_-]{1,64}$")]


class ConsentText(Strict):
    """What the consent page says; each part is a paragraph of its own."""

    text: Text = ("In this study you cook in a small virtual kitchen together with a robot. It takes about "
                  "15 minutes: instructions, a short training alone, the task with the robot, and a questionnaire. "
                  "We record your key presses, the game's state and your answers, with no name or address.")
    researcher: str = Field(default="", max_length=400)  # who runs the study, and how to reach them
    ethics: str = Field(default="", max_length=400)  # the ethics board's reference
    withdrawal: str = Field(default="You can stop at any time by closing the page.", max_length=1000)
    retention: str = Field(default="", max_length=1000)  # how long the data is kept, and where


class Question(Strict):
    """A comprehension question: one right answer among the options."""

    id: Ident
    text: Text
    options: list[Short] = Field(min_length=2, max_length=8)
    answer: Short

    @model_validator(mode="after")
    def _answer_is_an_option(self) -> Question:
        if self.answer not in self.options:
            raise ValueError(f"the answer {self.answer!r} is not one of the options")
        return self


class Quiz(Strict):
    """Asked after the instructions, before the training; all answers right passes; failing it
    ``attempts`` times excludes the participant (as failing the training does)."""

    attempts: int = Field(default=2, ge=1, le=10)
    questions: list[Question] = Field(min_length=1, max_length=20)


class Platform(Strict):
    """The recruitment platform: its codes, and where the last page sends the participant
    (``redirect``: an https URL; ``{code}`` in it is replaced by the code)."""

    name: Literal["none", "prolific", "mturk"] = "none"
    completion_code: Code | None = None
    no_consent_code: Code | None = None
    excluded_code: Code | None = None  # a participant screened out by the quiz or the training
    redirect: str | None = Field(default=None, pattern=r"^https://[^\s\"'<>]{1,500}$")

    def url(self, code: str | None) -> str | None:
        if self.redirect is None or code is None:
            return None
        return self.redirect.replace("{code}", code)




class StudyFile(Strict):
    """``xcook serve --study FILE``; every key is optional (its default is today's protocol)."""

    title: Short = "Cooking together with a robot"
    consent: ConsentText = ConsentText()
    conditions: dict[str, int] = Field(default_factory=lambda: {str(c): 1 for c in CONDITIONS})  # name -> share
    tries: int = Field(default=3, ge=0, le=100)
    training_time: float = Field(default=60.0, gt=0, le=3600)
    time_limit: float | None = Field(default=None, gt=0, le=7200)  # the main task's seconds (default: the spec's)
    inactivity_timeout: float = Field(default=900.0, gt=0, le=86400)  # wall seconds without a sign of life
    keyboard_required: bool = False  # true: phones and tablets are told before the consent
    quiz: Quiz | None = None
    survey: list[Item] = Field(default_factory=lambda: list(DEFAULT_ITEMS), max_length=60)
    attention: Attention | None = None
    manipulation: Manipulation | None = None
    platform: Platform = Platform()

    @field_validator("conditions")
    @classmethod
    def _known_conditions(cls, v: dict[str, int]) -> dict[str, int]:
        unknown = [c for c in v if c not in CONDITIONS]
        if unknown or not v:
            raise ValueError(f"expected names among {', '.join(CONDITIONS)}, not {unknown[0] if unknown else 'none'!r}")
        if any(n < 1 or n > 100 for n in v.values()):
            raise ValueError("each share is a whole number from 1 to 100")
        return v

    @field_validator("survey")
    @classmethod
    def _distinct_ids(cls, v: list[Item]) -> list[Item]:
        ids = [i.id for i in v]
        twice = [i for i in ids if ids.count(i) > 1]
        if twice:
            raise ValueError(f"the id {twice[0]!r} is given twice")
        return v

    def items(self, condition: str) -> list[Item]:
        return [i for i in self.survey if i.asked(condition)]

    def survey_model(self, condition: str) -> type[BaseModel]:
        """The survey body a participant under ``condition`` sends: its items, the checks (strict)."""
        fields: dict[str, Any] = {}
        for i in self.items(condition):
            kind: Any = {"likert": Annotated[int, Field(ge=1, le=7)],
                         "number": Annotated[int, Field(ge=i.low, le=i.high)],
                         "choice": Literal[tuple(i.options)],
                         "text": Annotated[str, Field(max_length=2000)]}[i.kind]
            fields[i.id] = (kind, ...) if i.required else (kind | None, None)
        if self.attention:
            fields["attention"] = (Annotated[int, Field(ge=1, le=7)], ...)
        if self.manipulation and condition in self.manipulation.expected:
            fields["manipulation"] = (Literal[tuple(self.manipulation.options)], ...)
        model: type[BaseModel] = create_model("Survey", __config__=Strict.model_config, **fields)
        return model

    def checks(self, condition: str, answers: dict[str, object]) -> dict[str, bool | None]:
        """Whether the attention and the manipulation check were passed (None: not asked)."""
        expected = self.manipulation.expected.get(condition) if self.manipulation else None
        return {"attention_ok": None if self.attention is None else answers.get("attention") == self.attention.answer,
                "manipulation_ok": None if expected is None else answers.get("manipulation") == expected}

    def columns(self) -> list[str]:
        """The survey's columns in ``surveys.csv``: every item, then the checks' answers."""
        return [i.id for i in self.survey] + [k for k in RESERVED if getattr(self, k) is not None]


DEFAULT_STUDY = StudyFile()
# a database written before study files: every item of that version's survey was asked under every condition
LEGACY_STUDY = StudyFile(survey=[i.model_copy(update={"conditions": None}) for i in DEFAULT_ITEMS])


def _plain(data: Any) -> Any:
    """The YAML data without its spans (what the model validates)."""
    if isinstance(data, dict):
        return {str(k): _plain(v) for k, v in data.items() if k not in ("__span__", "__spans__")}
    if isinstance(data, list):
        return [_plain(v) for v in data]
    return str(data) if isinstance(data, str) else data


def parse_study(text: str, path: str) -> StudyFile:
    data = load_yaml(text, path)
    if data is None:
        return DEFAULT_STUDY
    if not isinstance(data, dict):
        raise XcookError([Diagnostic(Kind.SCHEMA, "a study file is a mapping (title:, consent:, survey:, ...)",
                                     Span(path, 1, 1))])
    try:
        return StudyFile.model_validate(_plain(data))
    except ValidationError as exc:
        diags = []
        for err in exc.errors():
            loc = tuple(p for p in err["loc"] if not re.match(r"function-|[a-z]+\[", str(p)))
            message = _schema_message({**err, "loc": loc}) if loc else str(err["msg"]).removeprefix("Value error, ")
            diags.append(Diagnostic(Kind.SCHEMA, message, _locate(data, loc, path)))
        raise XcookError(diags) from None


def read_study(path: str | Path) -> StudyFile:
    return parse_study(read_input(path, "params"), str(path))
