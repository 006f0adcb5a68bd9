"""PDDL/HDDL parsing and checking: an error table of malformed snippets (kind, line, col)."""

from __future__ import annotations

from pathlib import Path

import pytest

from xcook.compiler.pddl import load, parse_pddl
from xcook.diagnostics import Kind, XcookError

DATA = Path(__file__).parent / "data" / "pddl"

DOMAIN = """(define (domain d)
  (:requirements :strips :typing)
  (:types box place)
  (:predicates (at ?b - box ?p - place) (clear ?p - place))
  (:action push :parameters (?b - box ?from ?to - place)
    :precondition (and (at ?b ?from) (clear ?to))
    :effect (and (at ?b ?to) (not (at ?b ?from)))))
"""


def diagnostics_of(tmp_path: Path, domain: str, problem: str | None = None) -> list[tuple[Kind, int, int, str]]:
    dom = tmp_path / "domain.pddl"
    dom.write_text(domain)
    prob = None
    if problem is not None:
        prob = tmp_path / "problem.pddl"
        prob.write_text(problem)
    try:
        checked = load(str(dom), str(prob) if prob else None)
    except XcookError as err:
        return [(d.kind, d.span.line if d.span else 0, d.span.col if d.span else 0, d.severity)
                for d in err.diagnostics]
    return [(d.kind, d.span.line if d.span else 0, d.span.col if d.span else 0, d.severity) for d in checked.warnings]


def problem(init: str = "(at b1 p1)", objects: str = "b1 - box p1 p2 - place", goal: str = "(at b1 p2)") -> str:
    return f"(define (problem q) (:domain d)\n (:objects {objects})\n (:init {init})\n (:goal {goal}))\n"


ERRORS = [
    # (what, domain, problem, kind, where: the text the diagnostic must point at - its first occurrence)
    ("undeclared predicate in a precondition", DOMAIN.replace("(clear ?to))", "(clean ?to))"), None,
     Kind.UNKNOWN_FLUENT, "clean ?to"),
    ("wrong arity in an effect", DOMAIN.replace("(at ?b ?to)", "(at ?b)"), None, Kind.ARITY, "(at ?b)"),
    ("unknown variable", DOMAIN.replace("(clear ?to))", "(clear ?there))"), None, Kind.UNKNOWN_VARIABLE, "?there"),
    ("ill-typed argument", DOMAIN.replace("(clear ?to))", "(clear ?b))"), None, Kind.ARG_TYPE, "?b))"),
    ("undeclared parameter type", DOMAIN.replace("?b - box ?from", "?b - crate ?from"), None, Kind.UNKNOWN_TYPE,
     "crate"),
    ("unsupported requirement", DOMAIN.replace(":strips :typing", ":strips :durative-actions"), None,
     Kind.UNSUPPORTED, ":durative-actions"),
    ("unknown requirement", DOMAIN.replace(":strips :typing", ":strips :typing :teleport"), None,
     Kind.UNKNOWN_REQUIREMENT, ":teleport"),
    ("unsupported section",
     DOMAIN.replace("(:action push", "(:derived (clear ?p - place) (clear ?p))\n  (:action push"),
     None, Kind.UNSUPPORTED, ":derived"),
    ("missing parenthesis", DOMAIN.replace("(clear ?p - place))", "(clear ?p - place)"), None, Kind.SYNTAX, ":action"),
    ("numeric precondition", DOMAIN.replace("(clear ?to))", "(clear ?to) (> (fuel) 1))"), None,
     Kind.UNSUPPORTED, "(> (fuel) 1)"),
    ("init: undeclared predicate", DOMAIN, problem("(at b1 p1) (hot p1)"), Kind.UNKNOWN_FLUENT, "hot p1"),
    ("init: wrong arity", DOMAIN, problem("(at b1 p1) (clear p1 p2)"), Kind.ARITY, "(clear p1 p2)"),
    ("init: undeclared object", DOMAIN, problem("(at b1 p3)"), Kind.UNKNOWN_OBJECT, "p3"),
    ("init: ill-typed object", DOMAIN, problem("(at p1 p1)"), Kind.ARG_TYPE, "p1 p1"),
    ("object of an undeclared type", DOMAIN, problem(objects="b1 - box p1 p2 - plaec"), Kind.UNKNOWN_TYPE, "plaec"),
    ("goal: undeclared object", DOMAIN, problem(goal="(at b1 p9)"), Kind.UNKNOWN_OBJECT, "p9"),
    ("goal missing", DOMAIN, "(define (problem q) (:domain d) (:objects b1 - box) (:init))", Kind.MISSING_SECTION,
     "q)"),
]


def position(text: str, where: str) -> tuple[int, int]:
    i = text.index(where)
    line = text.count("\n", 0, i) + 1
    return line, i - (text.rfind("\n", 0, i) + 1) + 1


@pytest.mark.parametrize("what,domain,prob,kind,where", ERRORS, ids=[e[0] for e in ERRORS])
def test_error_table(tmp_path: Path, what: str, domain: str, prob: str | None, kind: Kind, where: str) -> None:
    found = diagnostics_of(tmp_path, domain, prob)
    line, col = position(prob if prob is not None and where in prob and what.split(":")[0] in
                         ("init", "goal", "object of an undeclared type", "goal missing") else domain, where)
    errors = [(k, ln, c) for k, ln, c, sev in found if sev == "error"]
    assert (kind, line, col) in errors, found


HDDL = """(define (domain h)
  (:requirements :typing :hierarchy)
  (:types place)
  (:predicates (at ?p - place))
  (:task go :parameters (?p - place))
  (:method m :parameters (?p ?q - place) :task (go ?p)
    :subtasks (and (t1 (step ?q ?p)) (t2 (step ?p ?q)))
    :ordering (and (< t1 t2)))
  (:action step :parameters (?a ?b - place) :precondition (at ?a) :effect (and (not (at ?a)) (at ?b))))
"""

HDDL_ERRORS = [
    ("method for an undeclared task", HDDL.replace(":task (go ?p)", ":task (goo ?p)"), Kind.METHOD_FOR_UNKNOWN_TASK,
     "goo ?p"),
    ("subtask neither task nor action", HDDL.replace("(t1 (step ?q ?p))", "(t1 (stp ?q ?p))"), Kind.UNKNOWN_TASK,
     "stp ?q"),
    ("subtask arity", HDDL.replace("(t2 (step ?p ?q))", "(t2 (step ?p))"), Kind.ARITY, "(step ?p))"),
    ("unknown subtask id in :ordering", HDDL.replace("(< t1 t2)", "(< t1 t3)"), Kind.UNKNOWN_SUBTASK_ID, "t3)"),
    ("cyclic ordering", HDDL.replace("(and (< t1 t2))", "(and (< t1 t2) (< t2 t1))"), Kind.CYCLIC_ORDERING,
     "(< t1 t2)"),
    ("duplicate subtask id", HDDL.replace("(t2 (step", "(t1 (step"), Kind.DUPLICATE, "t1 (step ?p"),
    ("task arity in :task", HDDL.replace(":task (go ?p)", ":task (go ?p ?q)"), Kind.ARITY, "(go ?p ?q)"),
]


@pytest.mark.parametrize("what,domain,kind,where", HDDL_ERRORS, ids=[e[0] for e in HDDL_ERRORS])
def test_hddl_error_table(tmp_path: Path, what: str, domain: str, kind: Kind, where: str) -> None:
    found = diagnostics_of(tmp_path, domain)
    line, col = position(domain, where)
    assert (kind, line, col, "error") in found, found


def test_all_errors_at_once(tmp_path: Path) -> None:
    bad = DOMAIN.replace("(clear ?to))", "(clean ?to))").replace("(at ?b ?to)", "(at ?b)")
    kinds = [k for k, *_ in diagnostics_of(tmp_path, bad, problem("(at b1 p3)"))]
    assert Kind.UNKNOWN_FLUENT in kinds and Kind.ARITY in kinds and Kind.UNKNOWN_OBJECT in kinds


def test_undeclared_requirement_is_a_warning_naming_it(tmp_path: Path) -> None:
    dom = DOMAIN.replace("(clear ?to))", "(not (clear ?to)))")
    found = diagnostics_of(tmp_path, dom, problem())
    assert (Kind.UNDECLARED_REQUIREMENT, *position(dom, "(not (clear"), "warning") in found
    checked = load(str(tmp_path / "domain.pddl"))
    assert any(":negative-preconditions" in w.message for w in checked.warnings)
    declared = dom.replace(":strips :typing", ":strips :typing :negative-preconditions")
    assert diagnostics_of(tmp_path, declared, problem()) == []


def test_keywords_and_names_are_case_insensitive_messages_keep_spelling(tmp_path: Path) -> None:
    upper = DOMAIN.replace("(:action push", "(:ACTION Push").replace(":precondition", ":PRECONDITION")
    prob = "(DEFINE (PROBLEM q) (:DOMAIN D) (:OBJECTS B1 - Box P1 P2 - PLACE) (:INIT (AT b1 P1)) (:GOAL (At B1 p2)))"
    assert diagnostics_of(tmp_path, upper, prob) == []
    bad = prob.replace("(AT b1 P1)", "(AT b1 Pnine)")
    (tmp_path / "problem.pddl").write_text(bad)
    with pytest.raises(XcookError) as err:
        load(str(tmp_path / "domain.pddl"), str(tmp_path / "problem.pddl"))
    assert "'Pnine'" in err.value.diagnostics[0].message


def test_fast_init_path_and_general_init_agree(tmp_path: Path) -> None:
    fast = parse_pddl(problem("(at b1 p1) (clear p2)"), "p.pddl")
    slow = parse_pddl(problem("(at b1 p1) (clear p2) (= (total-cost) (0))").replace("(= (total-cost) (0))", ""),
                      "p.pddl")
    assert [(f.pred, f.args) for f in fast.init] == [(f.pred, f.args) for f in slow.init]  # type: ignore[union-attr]
    mixed = parse_pddl(problem("(at b1 p1) ; a comment\n (= (total-cost) 0)"), "p.pddl")
    assert [(f.pred, f.value) for f in mixed.init] == [("at", None), ("total-cost", 0.0)]  # type: ignore[union-attr]


def test_fixtures_check_clean() -> None:
    assert load(str(DATA / "move-domain.pddl"), str(DATA / "move-problem.pddl")).warnings == []
    assert load(str(DATA / "route-domain.hddl"), str(DATA / "route-problem.hddl")).warnings == []
