"""PDDL/HDDL front end, top to bottom: read -> parse -> check -> (HDDL) ground -> lower to the AoG IR."""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field

from xcook.compiler.compiled import Compiled, read_text
from xcook.compiler.pddl import model as M
from xcook.compiler.pddl.check import DomainCheck, Symbols, check_domain, check_domain_part, check_problem
from xcook.compiler.pddl.ground import Grounding, ground
from xcook.compiler.pddl.lower import lower
from xcook.compiler.pddl.parse import parse_pddl
from xcook.diagnostics import Diagnostic, Diagnostics, Kind, Span, XcookError


@dataclass
class Checked:
    domain: M.Domain
    problem: M.Problem | None
    symbols: Symbols
    warnings: list[Diagnostic] = field(default_factory=list)


def read(path: str, diags: Diagnostics, text: str | None = None) -> M.Domain | M.Problem | None:
    """Parse one file; syntax errors are added to ``diags`` (None is returned)."""
    text = read_text(path, "pddl") if text is None else text
    try:
        return parse_pddl(text, path, diags)
    except XcookError:
        return None


# Parsed and checked domains, keyed by (path, full text): a process that reads many problems of one domain
# (the benchmark, `xcook check DOMAIN P1 P2 ...`, tests) parses and checks the domain once. Keying on the
# text, not on mtime, cannot serve a stale entry. Only error-free domains are kept; bounded FIFO.
_DOMAIN_CACHE: dict[tuple[str, str], tuple[M.Domain, DomainCheck]] = {}
_DOMAIN_CACHE_SIZE = 16
use_domain_cache = True  # benchmarks switch it off to measure cold loads


def clear_domain_cache() -> None:
    _DOMAIN_CACHE.clear()


def _cached_domain(path: str, text: str) -> tuple[M.Domain, DomainCheck] | None:
    return _DOMAIN_CACHE.get((path, text)) if use_domain_cache else None


def _remember(path: str, text: str, domain: M.Domain, dc: DomainCheck) -> None:
    if not use_domain_cache or not dc.ok:
        return
    while len(_DOMAIN_CACHE) >= _DOMAIN_CACHE_SIZE:
        del _DOMAIN_CACHE[next(iter(_DOMAIN_CACHE))]
    _DOMAIN_CACHE[(path, text)] = (domain, dc)


def load(domain_path: str, problem_path: str | None = None) -> Checked:
    """Parse and check a domain (and a problem); raise :class:`XcookError` with every error found."""
    diags = Diagnostics()
    domain_text = read_text(domain_path, "pddl")
    hit = _cached_domain(domain_path, domain_text) if problem_path is not None else None
    if hit is not None:
        problem = read(problem_path, diags) if problem_path is not None else None
        if isinstance(problem, M.Domain):
            diags.error(Kind.SYNTAX, f"{problem_path} is a domain, expected a problem", Span(problem.path, 1, 1))
        diags.check()
        assert isinstance(problem, M.Problem)
        sym = check_problem(hit[1], problem, diags)
        diags.check()
        return Checked(hit[0], problem, sym, diags.warnings)
    domain = read(domain_path, diags, domain_text)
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
        dc = check_domain_part(domain)
        sym = check_problem(dc, problem, diags)
        _remember(domain_path, domain_text, domain, dc)
    else:
        sym = check_domain(domain, diags)
    diags.check()
    return Checked(domain, problem, sym, diags.warnings)


def initial_state(problem: M.Problem) -> set[str]:
    return {"(" + " ".join([f.pred.lower(), *(a.lower() for a in f.args)]) + ")" for f in problem.init
            if f.value is None}


@dataclass
class Grounded:
    checked: Checked
    init: set[str]
    grounding: Grounding
    diags: Diagnostics  # the warnings so far


def ground_hddl(domain_path: str, problem_path: str) -> Grounded:
    """Parse, check and ground an HDDL domain and problem (raises :class:`XcookError` on errors)."""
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
    return Grounded(checked, init, grounding, diags)


def compile_hddl(domain_path: str, problem_path: str) -> Compiled:
    """Compile an HDDL domain and problem to the STC-AoG IR (``spec`` is None)."""
    t0 = time.perf_counter()
    g = ground_hddl(domain_path, problem_path)
    checked, init, grounding, diags = g.checked, g.init, g.grounding, g.diags
    problem = checked.problem
    assert problem is not None
    aog = lower(checked.symbols, problem, grounding, sorted(init), diags)
    diags.check()
    elapsed = time.perf_counter() - t0
    if elapsed > 2.0:
        print(f"{problem_path}: grounded {grounding.explored_tasks} task and {grounding.explored_methods} method "
              f"instances ({grounding.passes} pass{'es' if grounding.passes > 1 else ''}) into {len(aog.nodes)} nodes "
              f"in {elapsed:.1f} s", file=sys.stderr)
    return Compiled(aog=aog, spec=None, warnings=diags.warnings)
