"""The layout: no import circle among xcook's modules (function-level imports and the front-end
registry's entries included), layers that only look down (no compiler or solver import of the
runtime, no runtime import of evaluation / study / server, no study or evaluation import of the
server); in the compiler, front ends chosen by suffix, spec models that need no parser, one
probability rule for specs and HDDL files."""

from __future__ import annotations

import ast
import shutil
from pathlib import Path

import pytest
from pydantic import ValidationError

from xcook.compiler import spec as S
from xcook.compiler.pipeline import PDDL_COMPILERS, SPEC_READERS, compile_paths, front_end, load_spec
from xcook.compiler.probability import hddl_shares, spec_shares, wrong_sum
from xcook.diagnostics import Kind, XcookError

ROOT = Path(__file__).resolve().parents[1]
COMPILER = ROOT / "xcook" / "compiler"


def _module(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imports(path: Path, modules: set[str]) -> set[str]:
    """The compiler modules ``path`` imports anywhere in it (functions included), and those a
    ``"module:function"`` string names (the front-end registry imports them when used)."""
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module:
            for a in node.names:
                sub = f"{node.module}.{a.name}"
                found.add(sub if sub in modules else node.module)
        elif isinstance(node, ast.Constant) and isinstance(node.value, str) and ":" in node.value:
            found.add(node.value.partition(":")[0])
    return found & modules


def _import_graph(root: Path = COMPILER) -> dict[str, set[str]]:
    files = {_module(p): p for p in root.rglob("*.py")}
    return {m: _imports(p, set(files)) - {m} for m, p in files.items()}


def _circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_the_scan_sees_function_level_imports_and_registry_entries() -> None:
    graph = _import_graph()
    assert "xcook.compiler.yaml_front" in graph["xcook.compiler.pipeline"]  # only named in SPEC_READERS
    assert "xcook.compiler.pddl.pipeline" in graph["xcook.compiler.pipeline"]
    assert _circles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert "xcook.study.survey" in _import_graph(ROOT / "xcook")["xcook.server.studyfile"]


def test_no_import_circle_in_the_compiler() -> None:
    assert _circles(_import_graph()) == []


def test_no_import_circle_anywhere() -> None:
    assert _circles(_import_graph(ROOT / "xcook")) == []


# stage -> the stages it must not import (the pipeline's later stages, the web front end)
FORBIDDEN = {
    "compiler": {"runtime", "solvers", "server", "study", "evaluation", "commands"},
    "solvers": {"runtime", "server", "study", "evaluation", "commands"},
    "runtime": {"evaluation", "study", "server", "commands"},
    "study": {"server", "commands"},
    "evaluation": {"server", "study", "commands"},
}


def test_layers_only_look_down() -> None:
    graph = _import_graph(ROOT / "xcook")
    stage = {m: m.split(".")[1] for m in graph if m.count(".") >= 1}
    up = {m: sorted(d for d in deps if stage.get(d) in FORBIDDEN.get(stage.get(m, ""), set()))
          for m, deps in graph.items()}
    assert {m: d for m, d in up.items() if d} == {}


def test_the_compiler_imports_no_later_stage() -> None:
    later = ("runtime", "solvers", "server", "study", "evaluation", "logs", "render", "commands")
    everything = {f"xcook.{stage}" for stage in later} | {
        _module(p) for stage in later for p in (ROOT / "xcook" / stage).rglob("*.py")}
    found = {m: sorted(_imports(p, everything)) for p in COMPILER.rglob("*.py") if (m := _module(p))}
    assert {m: got for m, got in found.items() if got} == {}


def test_the_spec_models_import_no_front_end() -> None:
    graph = _import_graph()
    assert graph["xcook.compiler.spec"] == set()
    assert "xcook.compiler.pipeline" not in graph["xcook.compiler.pddl.pipeline"]


@pytest.mark.parametrize("suffix", sorted(SPEC_READERS))
def test_a_spec_front_end_per_suffix(suffix: str, tmp_path: Path) -> None:
    source = ROOT / "specs" / ("salad.xcook" if suffix == ".xcook" else "salad.yaml")
    copy = tmp_path / f"salad{suffix.upper()}"  # suffixes are case-insensitive
    shutil.copy(source, copy)
    spec = load_spec(copy)
    assert isinstance(spec, S.Spec) and spec.problem.agents
    assert spec.domain.name == load_spec(source).domain.name


def test_an_unknown_suffix_is_an_io_error(tmp_path: Path) -> None:
    path = tmp_path / "salad.txt"
    shutil.copy(ROOT / "specs" / "salad.xcook", path)
    with pytest.raises(XcookError) as err:
        load_spec(path)
    assert err.value.kinds == [Kind.IO] and ".xcook, .yaml, .yml" in str(err.value)
    assert front_end(SPEC_READERS, path) is None
    with pytest.raises(XcookError) as err:
        compile_paths([str(path), str(path)])
    assert err.value.kinds == [Kind.IO]


def test_the_hddl_front_end_compiles_a_pair() -> None:
    assert set(PDDL_COMPILERS) == {".pddl", ".hddl"}
    data = ROOT / "tests" / "data" / "pddl"
    compiled = compile_paths([str(data / "route-domain.hddl"), str(data / "route-problem.hddl")])
    assert compiled.spec is None and compiled.aog.nodes


def test_a_literal_as_text_needs_a_front_ends_reader() -> None:
    data = {"name": "chop", "precondition": ["(at ?l board)"]}
    with pytest.raises(ValidationError, match="needs a front end"):
        S.Action.model_validate(data)

    def read(text: str, rule: str, span: object) -> S.Literal:
        assert rule == "literal"
        return S.Literal(predicate=text.strip("()").split()[0])

    action = S.Action.model_validate(data, context={"fragment": read})
    assert [lit.predicate for lit in action.precondition] == ["at"]


def test_one_probability_sum_rule() -> None:
    assert wrong_sum([0.5, 0.5], 2) is None
    assert wrong_sum([0.5, 0.4], 2) == pytest.approx(0.9)  # every method has one: they must sum to 1
    assert wrong_sum([0.4], 2) is None  # the other method gets the rest
    assert wrong_sum([0.7, 0.6], 3) == pytest.approx(1.3)


def test_the_two_share_rules_differ_only_for_methods_that_do_not_apply() -> None:
    # three methods: a 0.5, b and c unspecified; every one applies, a has two bindings
    branches = [("a", 0.5), ("a", 0.5), ("b", None), ("c", None)]
    assert spec_shares(branches) == pytest.approx([0.25, 0.25, 0.25, 0.25])
    assert hddl_shares(branches, [0.5, None, None]) == pytest.approx([0.25, 0.25, 0.25, 0.25])
    # c does not apply here: a spec gives b what a leaves, an HDDL file gives b half of it, renormalised
    assert spec_shares([("a", 0.5), ("b", None)]) == pytest.approx([0.5, 0.5])
    assert hddl_shares([("a", 0.5), ("b", None)], [0.5, None, None]) == pytest.approx([2 / 3, 1 / 3])
