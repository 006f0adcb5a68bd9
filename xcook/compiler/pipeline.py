"""The compiler, top to bottom: a front end (chosen by the file's suffix) -> resolve -> validate -> ground ->
lower -> causal checks. See docs/compiler.md for the layout."""

from __future__ import annotations

from importlib import import_module
from pathlib import Path
from typing import Any

from xcook.compiler import spec as S
from xcook.compiler.causal import check_causal
from xcook.compiler.compiled import Compiled, read_text
from xcook.compiler.ground import ground
from xcook.compiler.lower import check_goal, lower
from xcook.compiler.resolve import key, resolve
from xcook.compiler.validate import validate
from xcook.diagnostics import Diagnostics, Kind, XcookError

__all__ = ["Compiled", "compile_file", "compile_paths", "compile_spec", "load_spec", "read_text"]

# The front ends: file suffix -> "module:function". A spec reader takes (text, path) and returns the
# spec's syntax tree; the HDDL front end takes a domain and a problem path and compiles them. Each module
# is imported when a file of its kind is read (start-up: `xcook check x.xcook` does not import PyYAML).
SPEC_READERS = {
    ".xcook": "xcook.compiler.parse:parse_spec",
    ".yaml": "xcook.compiler.yaml_front:parse_yaml",
    ".yml": "xcook.compiler.yaml_front:parse_yaml",
}
PDDL_COMPILERS = {
    ".pddl": "xcook.compiler.pddl.pipeline:compile_hddl",
    ".hddl": "xcook.compiler.pddl.pipeline:compile_hddl",
}
SPEC_SUFFIXES = tuple(SPEC_READERS)
PDDL_SUFFIXES = tuple(PDDL_COMPILERS)


def front_end(registry: dict[str, str], path: str | Path) -> Any | None:
    """The function the registry names for ``path``'s suffix (case-insensitive), or None."""
    entry = registry.get(Path(path).suffix.lower())
    if entry is None:
        return None
    module, _, name = entry.partition(":")
    return getattr(import_module(module), name)


def load_spec(path: str | Path) -> S.Spec:
    """Read a spec in either front end, chosen by the file's suffix."""
    text = read_text(path)
    reader = front_end(SPEC_READERS, path)
    if reader is None:
        raise XcookError(f"{path}: not a spec (expected one of {', '.join(SPEC_SUFFIXES)})", Kind.IO)
    spec: S.Spec = reader(text, str(path))
    return spec


def compile_spec(spec: S.Spec) -> Compiled:
    diags = Diagnostics()
    symbols = resolve(spec, diags)
    validate(spec, symbols, diags)
    diags.check()
    grounding = ground(spec, symbols, diags)
    diags.check()
    aog = lower(spec, symbols, grounding, diags)
    diags.check()
    aog = check_causal(aog, diags, {key(a.name): a.span for a in spec.problem.agents})
    diags.check()  # (an action nobody can perform leaves goals unreachable: its error says why, once)
    check_goal(aog, spec, diags)
    diags.check()
    return Compiled(aog=aog, spec=spec, warnings=diags.warnings)


def compile_file(path: str | Path) -> Compiled:
    return compile_spec(load_spec(path))


def compile_paths(paths: list[str]) -> Compiled:
    """Compile what a command line names: one xcook spec, or an HDDL domain and problem."""
    if len(paths) == 1 and Path(paths[0]).suffix.lower() in SPEC_SUFFIXES:
        return compile_file(paths[0])
    compilers = [front_end(PDDL_COMPILERS, p) for p in paths]
    if len(paths) == 2 and compilers[0] is not None and compilers[1] is not None:
        compiled: Compiled = compilers[0](paths[0], paths[1])
        return compiled
    raise XcookError(
        f"{' '.join(paths)}: expected one spec ({', '.join(SPEC_SUFFIXES)}) or an HDDL domain and problem",
        Kind.IO,
    )
