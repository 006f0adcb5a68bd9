"""``xcook fmt``: comments are kept where they were, long lines are wrapped, and the output parses to the
same IR (and formats to itself)."""

from __future__ import annotations

import random
import re
from collections import Counter
from pathlib import Path

import pytest

from xcook.cli import main
from xcook.compiler import compile_spec
from xcook.compiler.emit import aog_json
from xcook.compiler.fmt import WIDTH, fmt_spec, read_comments
from xcook.compiler.parse import parse_spec

# A comment at every place the grammar allows one: before and after sections, inside lists and
# conjunctions, between layout rows, after the last parenthesis.
COMMENTED = """\
; header: what this spec is
;
; second paragraph of the header

(define (domain mini) ; after the domain name
  ; before the requirements
  (:requirements :typing :hierarchy) ; requirements
  (:types food - object) ; types
  (:predicates (at ?o - object ?s - station) ; at
               ; between predicates
               (hand-empty ?a - agent) (holding ?a - agent ?o - object)
               (done ?f - food)) ; after the predicates

  ; about pick
  (:action pick ; the pick action
    :parameters (?a - agent ; the agent
                 ?f - food ?s - station)
    :location ?s ; where
    :duration ((human 1.0) ; human
               (robot 2.0)) ; robot
    :precondition (and (at ?f ?s) ; the food is there
                       ; and the hand is free
                       (hand-empty ?a))
    :effect (and (holding ?a ?f) (not (at ?f ?s)) (not (hand-empty ?a)))) ; end of pick
  (:action finish
    :parameters (?a - agent ?f - food)
    :location counter
    :duration 1.0
    :precondition (holding ?a ?f)
    :effect (and (done ?f) (hand-empty ?a) (not (holding ?a ?f))))
  (:task cook :parameters (?f - food)) ; the task
  (:method cook-it
    :parameters (?f - food ?a - agent)
    :task (cook ?f) ; decomposes cook
    :probability 0.5
    :ordered-subtasks (and (pick ?a ?f shelf) ; first
                           (finish ?a ?f))) ; then
  ; the other way
  (:method cook-by-human
    :parameters (?f - food)
    :task (cook ?f)
    :probability 0.5
    :subtasks (and (s1 (pick human ?f shelf)) (s2 (finish human ?f)))
    :ordering (and (< s1 s2)))) ; end of the domain

; the problem
(define (problem mini-1)
  (:domain mini)
  (:objects egg1 ; first egg
            egg2 - food)
  (:agents (human :start h) ; the person
           (robot :start r :speed 0.5))
  (:layout "XXSXX" ; top row; a ';' inside a row would be part of the row
           ; between rows
           "Xh rC"
           "XXXXX")
  (:stations (S shelf) (C counter)) ; stations
  (:init (at egg1 shelf) (at egg2 shelf) ; the eggs
         (hand-empty human) (hand-empty robot))
  (:htn :subtasks (and (o1 (cook egg1)) (o2 (cook egg2))) :ordering (< o1 o2))
  (:goal (and (done egg1) (done egg2)))) ; the goal
; after everything
"""


def formatted(source: str) -> str:
    return fmt_spec(parse_spec(source, "commented.xcook"), source)


def ir(text: str) -> str:
    return aog_json(compile_spec(parse_spec(text, "x.xcook")).aog)


def line_with(text: str, comment: str) -> str:
    """The one output line that ends with ``comment``."""
    (line,) = [ln for ln in text.splitlines() if ln.endswith("  " + comment)]
    return line


def test_every_comment_is_kept_once_and_the_ir_is_the_same() -> None:
    out = formatted(COMMENTED)
    assert Counter(c.text for c in read_comments(out)) == Counter(c.text for c in read_comments(COMMENTED))
    assert ir(out) == ir(COMMENTED)
    assert formatted(out) == out  # a fixpoint, comments included


def test_comments_stay_beside_what_they_annotate() -> None:
    out = formatted(COMMENTED)
    lines = out.splitlines()
    assert lines[:4] == ["; header: what this spec is", ";", "; second paragraph of the header", ""]
    assert lines[4] == "(define (domain mini)  ; after the domain name"
    # a comment on its own line precedes the element after it, at that element's indentation
    assert lines[lines.index("  (:action pick  ; the pick action") - 1] == "  ; about pick"
    assert lines[lines.index("  (:method cook-by-human") - 1] == "  ; the other way"
    assert lines[lines.index("(define (problem mini-1)") - 1] == "; the problem"
    # a comment after code stays on the line of the element it followed
    assert line_with(out, "; the food is there").endswith(":precondition (and (at ?f ?s)  ; the food is there")
    assert line_with(out, "; first").endswith("(and (pick ?a ?f shelf)  ; first")
    assert line_with(out, "; then").strip().startswith("(finish ?a ?f)")
    assert line_with(out, "; human").lstrip().startswith(":duration ((human 1.0)")
    assert line_with(out, "; the agent").lstrip().startswith(":parameters (?a - agent")
    assert line_with(out, "; first egg").lstrip().startswith("(:objects egg1")
    assert line_with(out, "; the eggs").lstrip().startswith("(at egg2 shelf)")
    top = "; top row; a ';' inside a row would be part of the row"
    assert line_with(out, top).lstrip().startswith('(:layout "XXSXX"')
    assert line_with(out, "; where") == "    :location ?s  ; where"
    own = lines.index("                       ; and the hand is free")
    assert lines[own + 1].strip() == "(hand-empty ?a))"
    assert lines[lines.index('           "Xh rC"') - 1] == "           ; between rows"
    assert lines[-1] == "; after everything"


def test_fmt_in_place_keeps_the_comments(tmp_path: Path) -> None:
    spec = tmp_path / "mini.xcook"
    spec.write_text(COMMENTED)
    assert main(["fmt", "--in-place", str(spec)]) == 0
    text = spec.read_text()
    assert text == formatted(COMMENTED)
    assert "; the food is there" in text and "; after everything" in text
    assert main(["fmt", "-i", str(spec)]) == 0 and spec.read_text() == text


def test_a_semicolon_inside_a_layout_row_is_not_a_comment() -> None:
    (c,) = read_comments('(:layout "X;X" "XX") ; real\n')
    assert c.text == "; real" and c.line == 1 and not c.own_line


LONG = """\
(define (domain wide)
  (:requirements :typing :hierarchy)
  (:types ingredient-with-a-long-name container-with-a-long-name - object long-lettuce-kind - ingredient-with-a-long-name)
  (:predicates (at ?o - object ?s - station) (hand-empty ?a - agent) (holding ?a - agent ?o - object))
  (:action pick
    :parameters (?a - agent ?first-object - object ?second-object - object ?source-station - station ?o - object)
    :location ?source-station
    :duration 1.0
    :precondition (and (at ?first-object ?source-station) (at ?second-object ?source-station) (hand-empty ?a) (at ?o ?source-station))
    :effect (and (at ?second-object ?source-station) (not (at ?first-object ?source-station)) (hand-empty ?a)))
  (:task go)
  (:method go-1
    :task (go)
    :ordered-subtasks (pick ?a lettuce-number-one lettuce-number-two shelf lettuce-number-three)))
(define (problem wide-1)
  (:domain wide)
  (:objects lettuce-number-one lettuce-number-two lettuce-number-three lettuce-number-four - long-lettuce-kind)
  (:agents (human :start h))
  (:layout "XXSX" "Xh X" "XXXX")
  (:stations (S shelf))
  (:init (at lettuce-number-one shelf) (at lettuce-number-two shelf) (at lettuce-number-three shelf) (hand-empty human))
  (:htn :subtasks (go))
  (:goal (and (not (at lettuce-number-one shelf)) (at lettuce-number-two shelf) (at lettuce-number-three shelf))))
"""  # noqa: E501 - the long lines are the point


def test_long_lines_are_wrapped_and_parse_to_the_same_ir() -> None:
    source = LONG.replace("(pick ?a lettuce", "(pick human lettuce")
    assert max(len(ln) for ln in source.splitlines()) > WIDTH + 20
    out = formatted(source)
    assert max(len(ln) for ln in out.splitlines()) <= WIDTH, out
    assert ir(out) == ir(source) and formatted(out) == out
    lines = out.splitlines()
    pre = lines.index("    :precondition (and (at ?first-object ?source-station)")
    assert lines[pre + 1] == "                       (at ?second-object ?source-station)"
    objects = [ln for ln in lines if ln.startswith("  (:objects") or ln.startswith("            lettuce")]
    assert len(objects) == 2 and objects[-1].endswith("- long-lettuce-kind)")


@pytest.mark.parametrize("name", ["salad.xcook", "apple_juice.xcook"])
def test_the_shipped_specs_keep_their_comments(name: str) -> None:
    source = (Path(__file__).resolve().parent.parent / "specs" / name).read_text()
    out = formatted(source)
    assert [c.text for c in read_comments(out)] == [c.text for c in read_comments(source)]
    assert ir(out) == ir(source) and formatted(out) == out


def _with_random_comments(text: str, rng: random.Random) -> str:
    """``text`` with 1-12 comments inserted at random blanks: after code, on lines of their own, between
    blank lines."""
    blanks = [m.start() for m in re.finditer(r'"[^"\n]*"|;[^\n]*|\s', text) if m.group()[0].isspace()]
    for k, pos in enumerate(sorted(rng.sample(blanks, rng.randint(1, 12)), reverse=True)):
        insert = rng.choice([f" ; c{k}\n", f"\n; c{k}\n", f"\n\n  ; c{k}\n\n"])
        text = text[:pos] + insert + text[pos:]
    return text


@pytest.mark.parametrize("seed", range(30))
def test_comments_anywhere_are_kept_and_the_output_is_a_fixpoint(seed: int) -> None:
    rng = random.Random(seed)
    root = Path(__file__).resolve().parent
    path = rng.choice([root.parent / "specs" / "salad.xcook", root.parent / "specs" / "apple_juice.xcook",
                       root / "data" / "mini.xcook"])
    source = _with_random_comments(path.read_text(), rng)
    out = formatted(source)
    assert Counter(c.text for c in read_comments(out)) == Counter(c.text for c in read_comments(source))
    assert ir(out) == ir(source)
    assert formatted(out) == out and "\n\n\n" not in out
