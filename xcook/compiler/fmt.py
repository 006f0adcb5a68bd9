"""The canonical text form of a spec (``xcook fmt``). Parsing the output gives the same IR."""

from __future__ import annotations

from xcook.compiler import spec as S

INDENT = "  "


def fmt_term(t: S.Term) -> str:
    return t.name


def fmt_literal(lit: S.Literal) -> str:
    inner = "(" + " ".join([lit.predicate, *[a.name for a in lit.args]]) + ")"
    return f"(not {inner})" if lit.negated else inner


def fmt_call(call: S.Call) -> str:
    return "(" + " ".join([call.name, *[a.name for a in call.args]]) + ")"


def fmt_conjunction(lits: list[S.Literal]) -> str:
    if not lits:
        return "()"
    if len(lits) == 1:
        return fmt_literal(lits[0])
    return "(and " + " ".join(fmt_literal(lit) for lit in lits) + ")"


def fmt_typed(items: list[S.TypedName]) -> str:
    """``a b - t c - u`` in declaration order; every group typed explicitly (also ``- object``)."""
    groups: list[tuple[str, list[str]]] = []
    for item in items:
        if groups and groups[-1][0] == item.type:
            groups[-1][1].append(item.name)
        else:
            groups.append((item.type, [item.name]))
    return " ".join(" ".join(names) + f" - {typ}" for typ, names in groups)


def fmt_network(subtasks: list[S.Subtask], ordered: bool, ordering: list[S.Ordering], pad: str) -> list[str]:
    key = ":ordered-subtasks" if ordered else ":subtasks"
    items = [f"({s.id} {fmt_call(s.task)})" if s.id else fmt_call(s.task) for s in subtasks]
    lines = []
    if not items:
        lines.append(f"{pad}{key} ()")
    elif len(items) == 1:
        lines.append(f"{pad}{key} {items[0]}")
    else:
        lines.append(f"{pad}{key} (and " + f"\n{pad}{' ' * (len(key) + 6)}".join(items) + ")")
    if ordering:
        pairs = [f"(< {o.before} {o.after})" for o in ordering]
        body = pairs[0] if len(pairs) == 1 else "(and " + " ".join(pairs) + ")"
        lines.append(f"{pad}:ordering {body}")
    return lines


def fmt_number(x: float) -> str:
    return repr(float(x))


def fmt_domain(d: S.Domain) -> str:
    out = [f"(define (domain {d.name})"]
    pad = INDENT
    if d.requirements:
        out.append(f"{pad}(:requirements {' '.join(d.requirements)})")
    if d.types:
        out.append(f"{pad}(:types {fmt_typed(d.types)})")
    if d.constants:
        out.append(f"{pad}(:constants {fmt_typed(d.constants)})")
    if d.predicates:
        preds = [f"({p.name}{' ' + fmt_typed(p.parameters) if p.parameters else ''})" for p in d.predicates]
        out.append(f"{pad}(:predicates " + f"\n{pad}{' ' * 13}".join(preds) + ")")
    for a in d.actions:
        out.append("")
        out.append(f"{pad}(:action {a.name}")
        p2 = pad * 2
        out.append(f"{p2}:parameters ({fmt_typed(a.parameters)})")
        if a.agent is not None:
            out.append(f"{p2}:agent {a.agent}")
        if a.agents is not None:
            out.append(f"{p2}:agents ({' '.join(a.agents)})")
        if a.location is not None:
            out.append(f"{p2}:location {a.location.name}")
        if list(a.duration) == ["*"]:
            out.append(f"{p2}:duration {fmt_number(a.duration['*'])}")
        elif a.duration:
            pairs = " ".join(f"({agent} {fmt_number(s)})" for agent, s in a.duration.items())
            out.append(f"{p2}:duration ({pairs})")
        if a.passive:
            out.append(f"{p2}:passive")
        out.append(f"{p2}:precondition {fmt_conjunction(a.precondition)}")
        out.append(f"{p2}:effect {fmt_conjunction(a.effect)})")
    if d.tasks:
        out.append("")
    for t in d.tasks:
        params = f" :parameters ({fmt_typed(t.parameters)})" if t.parameters else ""
        out.append(f"{pad}(:task {t.name}{params})")
    for m in d.methods:
        out.append("")
        p2 = pad * 2
        out.append(f"{pad}(:method {m.name}")
        out.append(f"{p2}:parameters ({fmt_typed(m.parameters)})")
        out.append(f"{p2}:task {fmt_call(m.task)}")
        if m.probability is not None:
            out.append(f"{p2}:probability {fmt_number(m.probability)}")
        if m.precondition:
            out.append(f"{p2}:precondition {fmt_conjunction(m.precondition)}")
        if m.subtask:
            out.append(f"{p2}:subtask")
        out.extend(fmt_network(m.subtasks, m.ordered, m.ordering, p2))
        out[-1] += ")"
    out[-1] += ")"
    return "\n".join(out)


def fmt_problem(p: S.Problem) -> str:
    pad = INDENT
    out = [f"(define (problem {p.name})", f"{pad}(:domain {p.domain})"]
    if p.objects:
        out.append(f"{pad}(:objects {fmt_typed(p.objects)})")
    if p.agents:
        agents = []
        for a in p.agents:
            start = f" :start {a.start}" if a.start is not None else ""
            agents.append(f"({a.name}{start} :speed {fmt_number(a.speed)})")
        out.append(f"{pad}(:agents " + f"\n{pad}{' ' * 9}".join(agents) + ")")
    if p.layout:
        rows = [f'"{row}"' for row in p.layout]
        out.append(f"{pad}(:layout " + f"\n{pad}{' ' * 9}".join(rows) + ")")
    if p.stations:
        out.append(f"{pad}(:stations " + " ".join(
            f"({s.symbol} {s.name}" + (f" :capacity {fmt_number(s.capacity)}" if s.capacity is not None else "") + ")"
            for s in p.stations) + ")")
    out.append(f"{pad}(:init " + f"\n{pad}{' ' * 7}".join(fmt_literal(lit) for lit in p.init) + ")")
    if p.htn is not None:
        lines = [f"{pad}(:htn"]
        if p.htn.parameters:
            lines.append(f"{pad * 2}:parameters ({fmt_typed(p.htn.parameters)})")
        lines.extend(fmt_network(p.htn.subtasks, p.htn.ordered, p.htn.ordering, pad * 2))
        lines[-1] += ")"
        out.extend(lines)
    out.append(f"{pad}(:goal {fmt_conjunction(p.goal)}))")
    return "\n".join(out)


def fmt_spec(spec: S.Spec) -> str:
    return f"{fmt_domain(spec.domain)}\n\n{fmt_problem(spec.problem)}\n"
