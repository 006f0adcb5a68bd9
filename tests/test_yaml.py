"""The YAML front end: same model, errors with line and column, schema."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from xcook.commands.schema import spec_schema
from xcook.compiler import compile_spec
from xcook.compiler.yaml_front import parse_yaml
from xcook.diagnostics import Kind, XcookError

SALAD = (Path(__file__).resolve().parent.parent / "specs" / "salad.yaml").read_text()


def _error(text: str) -> XcookError:
    with pytest.raises(XcookError) as info:
        compile_spec(parse_yaml(text, "s.yaml"))
    return info.value


def _pos(text: str, needle: str, offset: int = 0) -> tuple[int, int]:
    i = text.index(needle) + offset
    return text.count("\n", 0, i) + 1, i - (text.rfind("\n", 0, i) + 1) + 1


def test_yaml_syntax_error_has_line_and_column() -> None:
    text = SALAD.replace("  name: kitchen\n", "  name: [kitchen\n")
    err = _error(text)
    assert err.kinds == [Kind.YAML]
    assert err.diagnostics[0].span is not None and err.diagnostics[0].span.line > 1


def test_schema_error_points_at_the_field() -> None:
    text = SALAD.replace("      duration: 1.5\n", "      duration: fast\n")
    err = _error(text)
    assert Kind.SCHEMA in err.kinds
    span = next(d.span for d in err.diagnostics if d.kind == Kind.SCHEMA)
    assert span is not None and (span.line, span.col) == _pos(text, "fast")


def test_unknown_field_is_reported() -> None:
    text = SALAD.replace("      duration: 1.5\n", "      duration: 1.5\n      colour: red\n")
    err = _error(text)
    assert any(d.kind == Kind.SCHEMA and "colour" in d.message for d in err.diagnostics)


def test_literal_syntax_error_points_inside_the_string() -> None:
    text = SALAD.replace('precondition: ["(at ?p serve)", "(hand-empty ?a)"]',
                         'precondition: ["(at ?p serve)", "(hand-empty ?a"]')
    err = _error(text)
    assert err.kinds == [Kind.SYNTAX]
    span = err.diagnostics[0].span
    assert span is not None and span.line == _pos(text, '"(hand-empty ?a"]')[0]


def test_semantic_errors_point_into_the_yaml() -> None:
    text = SALAD.replace('"(at lettuce3 basket)"', '"(at lettuce4 basket)"')
    err = _error(text)
    assert err.kinds == [Kind.UNKNOWN_OBJECT]
    span = err.diagnostics[0].span
    assert span is not None and (span.line, span.col) == _pos(text, "lettuce4")


def test_duplicate_yaml_key_is_an_error() -> None:
    text = SALAD.replace("  name: kitchen\n", "  name: kitchen\n  name: other\n")
    assert _error(text).kinds == [Kind.YAML]


def test_schema_describes_the_yaml_format() -> None:
    schema = spec_schema()
    text = json.dumps(schema)
    assert set(schema["properties"]) == {"domain", "problem"}
    assert "span" not in text  # positions are internal
    assert {"Action", "Method", "Problem", "TypedName"} <= set(schema["$defs"])


def test_passive_processes_and_capacity_in_yaml() -> None:
    text = SALAD.replace("""      duration: {human: 3.0, robot: 4.5}""", """      duration: 3.0
      passive: true""").replace("{symbol: C, name: board}", "{symbol: C, name: board, capacity: 1}")
    aog = compile_spec(parse_yaml(text, "salad.yaml")).aog
    cut = [t for t in aog.terminals() if t.action == "cut"]
    assert cut and all(t.passive for t in cut)
    assert {s.name: s.capacity for s in aog.layout.stations}["board"] == 1
    bad = text.replace("{symbol: C, name: board, capacity: 1}", "{symbol: C, name: board, capacity: 0}")
    err = _error(bad)
    assert Kind.BAD_VALUE in err.kinds and "capacity 0 of station 'board'" in str(err)
