"""The fast recursive-descent reader builds exactly what the reference LALR grammar builds, gives up
(to the reference grammar, which reports the diagnostics) on anything else, and the per-process domain
cache never serves a stale or broken domain."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from xcook.compiler.pddl import load, parse_pddl, pipeline
from xcook.compiler.pddl import model as M
from xcook.compiler.pddl.fastparse import Bail, read_fast
from xcook.compiler.pddl.parse import _ToModel
from xcook.diagnostics import Diagnostics, Kind, XcookError

FIXTURES = Path(__file__).parent / "data" / "pddl"
DATA = Path(__file__).parent / "corpus"

DOMAIN = """(define (domain D) (:requirements :typing :hierarchy :negative-preconditions :equality
  :universal-preconditions :conditional-effects :action-costs :method-preconditions)
 (:types a b - object c - (either a b)) ; a comment
 (:constants k - a)
 (:predicates (p ?x - a) (q ?x - a ?y - b) (r))
 (:functions (total-cost) - number)
 (:task T :parameters (?x - a))
 (:action act :parameters (?x - a ?y - b)
   :precondition (and (p ?x) (not (q ?x ?y)) (= ?x k) (not (= ?x k)) (forall (?z - a) (p ?z)))
   :effect (and (q ?x ?y) (not (p ?x)) (when (r) (p k)) (increase (total-cost) 2)))
 (:method m :parameters (?x - a ?y - b) :task (T ?x) :precondition (and (p ?x))
   :subtasks (and (s1 (act ?x ?y)) (s2 (act k ?y))) :ordering (and (< s1 s2)) :constraints (and (sortof ?y - b)))
 (:method m2 :parameters (?x - a ?y - b) :task (T ?x) :ordered-subtasks (act ?x ?y))
 (:method m3 :parameters (?x - a) :task (T ?x) :tasks ( ) :ordering ( ) :constraints ( ))
)"""

PROBLEM = """(define (problem P) (:domain D) (:requirements :typing)
 (:objects a1 a2 - a b1 - b)
 (:htn :parameters () :ordered-tasks (and (t1 (T a1)) (t2 (T a2))) :ordering () :constraints ())
 (:init (p a1) (q a1 b1) ; c
   (= (total-cost) 0))
 (:goal (and (p a1) (not (q a2 b1))))
 (:metric minimize (total-cost)))"""


def reference(text: str, path: str) -> M.Domain | M.Problem:
    return parse_pddl(text, path, fast=False)


def fast(text: str, path: str) -> M.Domain | M.Problem:
    quiet = Diagnostics()
    got = read_fast(text, path, _ToModel(path, text, quiet))
    assert not quiet.items
    return got


def same(a: M.Domain | M.Problem, b: M.Domain | M.Problem) -> bool:
    if isinstance(a, M.Problem) and isinstance(b, M.Problem):  # line_starts is a lazily filled cache
        a, b = dataclasses.replace(a, line_starts=[]), dataclasses.replace(b, line_starts=[])
    return a == b


@pytest.mark.parametrize("text", [DOMAIN, PROBLEM, DOMAIN.upper(), PROBLEM.replace("(:init", "( :INIT")])
def test_fast_reader_equals_reference(text: str) -> None:
    assert same(fast(text, "f.hddl"), reference(text, "f.hddl"))


@pytest.mark.parametrize("path", sorted(FIXTURES.glob("*.*ddl")), ids=lambda p: p.name)
def test_fixtures_take_the_fast_path_and_equal_reference(path: Path) -> None:
    text = path.read_text()
    assert same(fast(text, str(path)), reference(text, str(path)))


@pytest.mark.parametrize("text", [
    "(define (domain d) (:derived (p) (q)))",               # unknown section
    "(define (domain d) (:action a :foo (x)))",             # unknown property
    "(define (domain d) (:predicates (p ?x - )))",          # syntax error
    "(define (domain d) (:predicates (p ?x.y)))",           # not a VARIABLE token
    "(define (problem p) (:domain d) (:init (not (p a))))",  # a non-flat :init
    "(define (domain d) (:action a :parameters () :parameters ()))",  # the transformer reports a duplicate
    "(define (domain d))  )",                                # trailing input
])
def test_fast_reader_gives_up_on_the_rest(text: str) -> None:
    quiet = Diagnostics()
    try:
        read_fast(text, "x.pddl", _ToModel("x.pddl", text, quiet))
    except Bail:
        return
    assert quiet.items  # or it found what the transformer reports: parse_pddl then uses the reference path


def test_errors_come_from_the_reference_grammar() -> None:
    text = "(define (domain d)\n (:predicates (p ?x - )))"
    with pytest.raises(XcookError) as err:
        parse_pddl(text, "d.pddl")
    (d,) = err.value.diagnostics
    assert d.kind == Kind.SYNTAX and d.span is not None and (d.span.line, d.span.col) == (2, 23)
    dup = "(define (domain d) (:action a :parameters () :parameters ()))"
    with pytest.raises(XcookError) as err:
        parse_pddl(dup, "d.pddl")
    assert [x.kind for x in err.value.diagnostics] == [Kind.DUPLICATE]


@pytest.mark.corpus
def test_corpus_files_equal_reference() -> None:
    files = sorted((DATA / "hddl" / "ipc2020").glob("**/*.hddl"))
    files = [f for f in files if f.parent.name != "plans"]
    files += sorted((DATA / "pddl" / "classical").glob("*/domain.pddl"))
    files += [f for f in sorted((DATA / "pddl" / "classical").glob("*/*.pddl")) if f.stat().st_size < 20_000][::7]
    assert len(files) > 140
    for f in files:
        text = f.read_text()
        assert same(fast(text, str(f)), reference(text, str(f))), f


def test_domain_cache_is_keyed_on_the_text(tmp_path: Path) -> None:
    pipeline.clear_domain_cache()
    domain, problem = tmp_path / "d.hddl", tmp_path / "p.hddl"
    domain.write_text(DOMAIN)
    problem.write_text(PROBLEM)
    first = load(str(domain), str(problem))
    again = load(str(domain), str(problem))
    assert again.domain is first.domain  # served from the cache
    assert [w.kind for w in again.warnings] == [w.kind for w in first.warnings]
    assert again.symbols.objects == first.symbols.objects and "a1" in again.symbols.objects
    assert "a1" not in again.symbols.domain.constants  # the problem's objects do not leak into the domain
    domain.write_text(DOMAIN.replace("(r))", "(r) (extra))"))  # same path, new text: parsed again
    third = load(str(domain), str(problem))
    assert third.domain is not first.domain and "extra" in third.symbols.predicates
    domain.write_text(DOMAIN.replace("(p ?x) (not", "(undeclared ?x) (not"))  # a broken domain is an error
    with pytest.raises(XcookError) as err:
        load(str(domain), str(problem))
    assert Kind.UNKNOWN_FLUENT in [d.kind for d in err.value.diagnostics]
    with pytest.raises(XcookError):  # ... every time: broken domains are not cached
        load(str(domain), str(problem))


def test_cached_domain_still_checks_each_problem(tmp_path: Path) -> None:
    pipeline.clear_domain_cache()
    domain, good, bad = tmp_path / "d.hddl", tmp_path / "good.hddl", tmp_path / "bad.hddl"
    domain.write_text(DOMAIN)
    good.write_text(PROBLEM)
    bad.write_text(PROBLEM.replace("(p a1) (q a1 b1)", "(p a1) (q a1 b9)"))
    load(str(domain), str(good))
    with pytest.raises(XcookError) as err:
        load(str(domain), str(bad))
    (d,) = [x for x in err.value.diagnostics if x.severity == "error"]
    assert d.kind == Kind.UNKNOWN_OBJECT and d.span is not None and d.span.line == 4
