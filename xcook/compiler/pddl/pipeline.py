"""PDDL/HDDL front end, top to bottom: read -> parse -> check -> (HDDL) ground -> lower to the AoG IR."""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field

from xcook.compiler.pddl import model as M
from xcook.compiler.pddl.check import Symbols, check_domain, check_pair
from xcook.compiler.pddl.ground import ground
from xcook.compiler.pddl.lower import lower
from xcook.compiler.pddl.parse import parse_pddl
from xcook.compiler.pipeline import Compiled, read_text
from xcook.diagnostics import Diagnostic, Diagnostics, Kind, Span, XcookError


@dataclass
class Checked:
    domain: M.Domain
    problem: M.Problem | None
    symbols: Symbols
    warnings: list[Diagnostic] = field(default_factory=list)


def read(path: str, diags: Diagnostics) -> M.Domain | M.Problem | None:
    """Parse one file; syntax errors are added to ``diags`` (None is returned)."""
    text = read_text(path)
    try:
        return parse_pddl(text, path, diags)
    except XcookError:
        return None


def load(domain_path: str, problem_path: str | None = None) -> Checked:
    """Parse and check a domain (and a problem); raise :class:`XcookError` with every error found."""
    diags = Diagnostics()
    domain = read(domain_path, diags)
    problem = read(problem_path, diags) if problem_path is not None else None
    if isinstance(domain, M.Problem):
        diags.error(Kind.SYNTAX, f"{domain_path} is a problem, expected a domain first", Span(domain_path, 1, 1))
        domain = None
    if isinstance(problem, M.Domain):
        diags.error(Kind.SYNTAX, f"{problem_path} is a domain, expected a problem", Span(problem.path, 1, 1))
        problem = None
    diags.check()
    assert isinstance(domain, M.Domain)
    if problem is not None:
        assert isinstance(problem, M.Problem)
        sym = check_pair(domain, problem, diags)
    else:
        sym = check_domain(domain, diags)
    diags.check()
    return Checked(domain, problem, sym, diags.warnings)


def initial_state(problem: M.Problem) -> set[str]:
    return {"(" + " ".join([f.pred.lower(), *(a.lower() for a in f.args)]) + ")" for f in problem.init
            if f.value is None}


def compile_hddl(domain_path: str, problem_path: str) -> Compiled:
    """Compile an HDDL domain and problem to the STC-AoG IR (``spec`` is None)."""
    t0 = time.perf_counter()
    checked = load(domain_path, problem_path)
    problem = checked.problem
    assert problem is not None
    diags = Diagnostics()
    diags.extend(checked.warnings)
    if problem.htn is None:
        diags.error(Kind.MISSING_SECTION, f"problem '{problem.name.text}' has no :htn; only HDDL problems compile "
                    "to an AoG (use `xcook check` for classical PDDL)", problem.name.span)
        diags.check()
    init = initial_state(problem)
    grounding = ground(checked.symbols, problem, init, diags)
    diags.check()
    aog = lower(checked.symbols, problem, grounding, sorted(init), diags)
    diags.check()
    elapsed = time.perf_counter() - t0
    if elapsed > 2.0:
        print(f"{problem_path}: grounded {grounding.explored_tasks} task and {grounding.explored_methods} method "
              f"instances into {len(aog.nodes)} nodes in {elapsed:.1f} s", file=sys.stderr)
    return Compiled(aog=aog, spec=None, warnings=diags.warnings)
