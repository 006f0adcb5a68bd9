"""The error table: one malformed snippet per diagnostic, each asserting its kind, line and column.

Each case edits tests/data/mini.xcook (a valid spec); ``@@`` in the replacement marks where the
diagnostic must point (it is removed before compiling).
"""

from __future__ import annotations

from pathlib import Path

import pytest

from xcook.compiler import compile_spec
from xcook.compiler.parse import parse_spec
from xcook.compiler.pipeline import Compiled
from xcook.diagnostics import Kind, XcookError

MINI = (Path(__file__).parent / "data" / "mini.xcook").read_text()

CASES: list[tuple[str, str, str, Kind]] = [
    ("missing paren", "(:types food - object)\n  (:predicates", "(:types food - object\n  @@(:predicates",
     Kind.SYNTAX),
    ("bad character", "(done ?f - food))", "(done ?f - food@@$))", Kind.SYNTAX),
    ("end of file", "(done egg2))))", "(done egg2)))@@", Kind.SYNTAX),
    ("unknown parent type", "(:types food - object)", "(:types food - @@thing)", Kind.UNKNOWN_TYPE),
    ("unknown parameter type", "?f - food ?s - station)\n    :location ?s",
     "?f - @@fod ?s - station)\n    :location ?s", Kind.UNKNOWN_TYPE),
    ("unknown object type", "(:objects egg1 egg2 - food)", "(:objects egg1 egg2 - @@meal)", Kind.UNKNOWN_TYPE),
    ("unknown fluent", "(and (at ?f ?s) (hand-empty ?a))", "(and (at ?f ?s) (@@hand-full ?a))",
     Kind.UNKNOWN_FLUENT),
    ("unknown action in a method", "(finish ?a ?f)))", "(@@finnish ?a ?f)))", Kind.UNKNOWN_TASK),
    ("unknown task in the htn", "(o2 (cook egg2))", "(o2 (@@bake egg2))", Kind.UNKNOWN_TASK),
    ("unknown object", "(at egg2 shelf)", "(at @@egg3 shelf)", Kind.UNKNOWN_OBJECT),
    ("unknown agent in a duration", "((human 1.0) (robot 2.0))", "((human 1.0) (robot 2.0) @@(dog 1.0))",
     Kind.UNKNOWN_AGENT),
    ("unknown agent in :agents", ":location counter\n", ":location counter\n    :agents (human @@cat)\n",
     Kind.UNKNOWN_AGENT),
    ("unknown station", ":location counter", ":location @@kitchen", Kind.UNKNOWN_STATION),
    ("unknown variable", ":precondition (holding ?a ?f)", ":precondition (holding ?a @@?g)",
     Kind.UNKNOWN_VARIABLE),
    ("wrong arity", "(and (at ?f ?s) (hand-empty ?a))", "(and (at ?f ?s) @@(hand-empty ?a ?f))", Kind.ARITY),
    ("wrong arity of a subtask", "(finish ?a ?f)))", "@@(finish ?a)))", Kind.ARITY),
    ("argument of the wrong type", "(at egg1 shelf)", "(at egg1 @@egg2)", Kind.ARG_TYPE),
    ("duplicate action", "  (:action finish", "  (:action @@pick\n    :parameters (?a - agent)\n"
     "    :duration 1.0 :precondition () :effect ())\n  (:action finish", Kind.DUPLICATE),
    ("duplicate object", "(:objects egg1 egg2 - food)", "(:objects egg1 egg2 @@egg1 - food)", Kind.DUPLICATE),
    ("duplicate property", ":duration 1.0\n", ":duration 1.0 @@:duration 2.0\n", Kind.DUPLICATE),
    ("method for an undeclared task", ":task (cook ?f)\n    :probability 0.5\n    :ordered",
     ":task (@@fry ?f)\n    :probability 0.5\n    :ordered", Kind.METHOD_FOR_UNKNOWN_TASK),
    ("ordering names an unknown id", "(< s1 s2)", "(< s1 @@s3)", Kind.UNKNOWN_SUBTASK_ID),
    ("cyclic ordering", ":ordering (< o1 o2)", ":ordering (and @@(< o1 o2) (< o2 o1))", Kind.CYCLIC_ORDERING),
    ("probability outside [0, 1]", ":probability 0.5\n    :ordered", "@@:probability 1.5\n    :ordered",
     Kind.PROBABILITY_RANGE),
    ("probabilities not summing to 1", ":probability 0.5\n    :ordered", "@@:probability 0.3\n    :ordered",
     Kind.PROBABILITY_SUM),
    ("non-positive duration", ":duration 1.0\n", "@@:duration -1.0\n", Kind.BAD_DURATION),
    ("zero duration for one agent", "((human 1.0) (robot 2.0))", "((human 1.0) @@(robot 0))", Kind.BAD_DURATION),
    ("an agent with no duration", ":duration ((human 1.0) (robot 2.0))", "@@:duration ((human 1.0))",
     Kind.MISSING_DURATION),
    ("station not on the layout", "(:stations (S shelf) (C counter))",
     "(:stations (S shelf) (C counter) @@(Q pantry))", Kind.STATION_NOT_ON_LAYOUT),
    ("station unreachable", '"Xh rC"', '"XhXrC"', Kind.STATION_UNREACHABLE),
    ("layout not rectangular", '"XXXXX")', '@@"XXXX")', Kind.LAYOUT_NOT_RECTANGULAR),
    ("unknown layout symbol", '"Xh rC"', '"Xh @@?C"', Kind.LAYOUT_UNKNOWN_SYMBOL),
    ("agent start not on the layout", "(robot :start r", "(robot @@:start q", Kind.AGENT_START),
    ("endless recursion", "  (:task cook", "  (:task @@loop)\n  (:method loop-forever :task (loop) "
     ":subtasks (loop))\n  (:task cook", Kind.ENDLESS_RECURSION),
    ("a task with no method", "  (:task cook", "  (:task @@idle)\n  (:task cook", Kind.NO_METHOD),
    ("a passive process with no duration", ":duration 1.0\n", "@@:passive\n", Kind.MISSING_DURATION),
    ("a station of capacity 0", "(:stations (S shelf) (C counter))", "(:stations (S shelf) (C counter :capacity @@0))",
     Kind.BAD_VALUE),
    ("a fractional capacity", "(:stations (S shelf) (C counter))",
     "(:stations (S shelf) (C counter :capacity @@1.5))", Kind.BAD_VALUE),
    ("equality in an effect", "(and (done ?f) (hand-empty ?a)", "(and (done ?f) @@(= ?a ?a) (hand-empty ?a)",
     Kind.BAD_VALUE),
]

# the first row of the station-unreachable case moves the marker: the station declaration is reported
MARKER_AT = {"station unreachable": "@@(S shelf)"}


def _mutate(old: str, new: str, name: str) -> tuple[str, int, int]:
    assert MINI.count(old) == 1, f"{name}: the snippet must occur once in mini.xcook"
    text = MINI.replace(old, new)
    if name in MARKER_AT:
        text = text.replace(MARKER_AT[name].replace("@@", ""), MARKER_AT[name])
    if "@@" not in text:  # no marker: the position is where the replacement starts
        text = MINI.replace(old, "@@" + new)
    index = text.index("@@")
    line = text.count("\n", 0, index) + 1
    col = index - (text.rfind("\n", 0, index) + 1) + 1
    return text.replace("@@", ""), line, col


def compile_text(text: str) -> Compiled:
    return compile_spec(parse_spec(text, "mini.xcook"))


def test_mini_is_valid() -> None:
    result = compile_text(MINI)
    assert result.warnings == []


def test_the_table_covers_every_required_diagnostic() -> None:
    assert len(CASES) >= 25
    assert len({c[0] for c in CASES}) == len(CASES)


@pytest.mark.parametrize(("name", "old", "new", "kind"), CASES, ids=[c[0] for c in CASES])
def test_diagnostic(name: str, old: str, new: str, kind: Kind) -> None:
    text, line, col = _mutate(old, new, name)
    with pytest.raises(XcookError) as info:
        compile_text(text)
    found = [(d.kind, d.span.line, d.span.col) for d in info.value.diagnostics if d.span]
    assert (kind, line, col) in found, f"expected {kind} at {line}:{col}, got {found}"
    rendered = info.value.render({"mini.xcook": text})
    assert f"mini.xcook:{line}:{col}: error:" in rendered
    assert "^" in rendered  # the source line and a caret


def test_unreachable_goal_is_a_warning() -> None:
    text = MINI.replace("(:goal (and (done egg1) (done egg2)))", "(:goal (and (done egg1) (at egg1 counter)))")
    result = compile_text(text)
    assert [w.kind for w in result.warnings] == [Kind.UNREACHABLE_GOAL]
    assert result.warnings[0].span is not None and result.warnings[0].span.line == MINI.count("\n", 0,
                                                                                           MINI.index("(:goal")) + 1


def test_all_errors_are_reported_at_once() -> None:
    text = MINI.replace("(at egg2 shelf)", "(at egg3 shelf)").replace(":location counter", ":location kitchen")
    text = text.replace("(< s1 s2)", "(< s1 s9)")
    with pytest.raises(XcookError) as info:
        compile_text(text)
    kinds = set(info.value.kinds)
    assert {Kind.UNKNOWN_OBJECT, Kind.UNKNOWN_STATION, Kind.UNKNOWN_SUBTASK_ID} <= kinds
    lines = [d.span.line for d in info.value.diagnostics if d.span]
    assert lines == sorted(lines)


def test_syntax_error_says_what_was_expected_in_words() -> None:
    text = MINI.replace("(:objects egg1 egg2 - food)", "(:objects egg1 egg2 - )")
    with pytest.raises(XcookError) as info:
        compile_text(text)
    message = info.value.diagnostics[0].message
    assert "expected a name" in message and "NAME" not in message


def test_keywords_are_case_insensitive() -> None:
    text = MINI.replace("(:init", "(:INIT").replace(":precondition (holding", ":PRECONDITION (holding")
    text = text.replace("(define (problem", "(DEFINE (PROBLEM")
    assert compile_text(text).aog.init == compile_text(MINI).aog.init


def test_unknown_requirement_is_a_warning() -> None:
    result = compile_text(MINI.replace(":typing :hierarchy", ":typing :fluents :hierarchy"))
    assert [w.kind for w in result.warnings] == [Kind.UNKNOWN_REQUIREMENT]
    assert "':fluents'" in result.warnings[0].message
