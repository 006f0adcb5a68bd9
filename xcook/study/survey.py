"""The survey: its items, the attention and manipulation checks, the default questionnaire, and the
Likert items ``study analyze`` compares. The study file (:mod:`xcook.server.studyfile`) configures
it for ``xcook serve``; the analysis of a study (:mod:`xcook.study.results`, :mod:`xcook.study.logs`)
reads its answers. Strict pydantic models: an unknown key, a wrong type or a bad value is refused.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from xcook.runtime.explain import CONDITIONS

Ident = Annotated[str, Field(pattern=r"^[a-z][a-z0-9_]{0,39}$")]
Text = Annotated[str, Field(min_length=1, max_length=4000)]
Short = Annotated[str, Field(min_length=1, max_length=200)]
RESERVED = ("attention", "manipulation")  # the checks' answers in a survey body

# the 7-point items ``study analyze`` compares (when the survey asks them), in words
LIKERT = {"helpful": "the robot's explanations were helpful", "efficient": "we worked together efficiently",
          "understood": "I understood what the robot was doing", "trust": "I would work with this robot again"}


class Strict(BaseModel):
    """A part of a study file: no unknown key, no coercion, frozen."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)


class Item(Strict):
    """A survey item, asked under ``conditions`` (default: every condition)."""

    id: Ident
    text: Text
    kind: Literal["likert", "choice", "number", "text"] = "likert"  # likert: 1-7
    options: list[Short] = Field(default_factory=list, max_length=12)  # kind choice
    low: int = 0  # kind number
    high: int = 1000
    required: bool = True
    conditions: list[str] | None = None

    @model_validator(mode="after")
    def _consistent(self) -> Item:
        bad = [c for c in self.conditions or () if c not in CONDITIONS]
        if bad:
            raise ValueError(f"conditions: {bad[0]!r} is not a condition (one of {', '.join(CONDITIONS)})")
        if self.id in RESERVED:
            raise ValueError(f"the id {self.id!r} is the {self.id} check's (give it under '{self.id}:')")
        if (self.kind == "choice") != bool(self.options):
            raise ValueError("options go with kind 'choice', and a choice needs them")
        if self.low > self.high:
            raise ValueError(f"low ({self.low}) is above high ({self.high})")
        return self

    def asked(self, condition: str) -> bool:
        return self.conditions is None or condition in self.conditions


class Attention(Strict):
    """An instructed-response item among the Likert items: ``text`` tells which answer to give."""

    text: Text = "To show that you read this, please choose 2."
    answer: int = Field(default=2, ge=1, le=7)


class Manipulation(Strict):
    """A manipulation check: the answer each condition should give (a condition not listed is not asked)."""

    text: Text = "During the task, did the robot explain to you what it expected you to do?"
    options: list[Short] = Field(default_factory=lambda: ["yes", "no", "I don't remember"], min_length=2)
    expected: dict[str, Short] = Field(default_factory=lambda: {"mind": "yes", "heuristic": "yes", "control": "no"})

    @model_validator(mode="after")
    def _expected_are_options(self) -> Manipulation:
        bad = [v for v in self.expected.values() if v not in self.options]
        if bad:
            raise ValueError(f"expected answer {bad[0]!r} is not one of the options")
        unknown = [c for c in self.expected if c not in CONDITIONS]
        if unknown:
            raise ValueError(f"expected: {unknown[0]!r} is not a condition (one of {', '.join(CONDITIONS)})")
        return self


DEFAULT_ITEMS = (
    Item(id="helpful", text="The robot's explanations were helpful.", conditions=["mind", "heuristic"]),
    Item(id="efficient", text="The robot and I worked together efficiently."),
    Item(id="understood", text="I understood what the robot was doing."),
    Item(id="trust", text="I would work with this robot again."),
    Item(id="age", text="Age", kind="number", low=18, high=120, required=False),
    Item(id="gender", text="Gender", kind="choice", options=["female", "male", "other", "prefer not to say"],
         required=False),
    Item(id="games", text="How often do you play video games?", kind="choice",
         options=["never", "sometimes", "often"], required=False),
    Item(id="robots", text="How often do you work with robots?", kind="choice",
         options=["never", "sometimes", "often"], required=False),
    Item(id="comments", text="Comments", kind="text", required=False),
)
