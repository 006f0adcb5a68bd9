"""Pass 2: resolve names. Builds the symbol tables of a spec and reports duplicates and unknown types.

Names are case-insensitive (keys are case-folded); declarations keep the user's spelling for messages.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from xcook.compiler import spec as S
from xcook.diagnostics import Diagnostics, Kind, Span

BUILTIN_TYPES = ("object", "agent", "station")


def key(name: str) -> str:
    return name.casefold()


@dataclass
class Symbols:
    parents: dict[str, str | None] = field(default_factory=dict)  # type -> parent type
    predicates: dict[str, S.Predicate] = field(default_factory=dict)
    objects: dict[str, str] = field(default_factory=dict)  # object -> its type
    actions: dict[str, S.Action] = field(default_factory=dict)
    tasks: dict[str, S.Task] = field(default_factory=dict)
    methods: dict[str, list[S.Method]] = field(default_factory=dict)  # task -> its methods
    agents: dict[str, S.AgentDecl] = field(default_factory=dict)
    stations: dict[str, S.StationDecl] = field(default_factory=dict)  # station name -> decl
    # causes whose consequences later checks suppress (one mistake, one diagnostic)
    unknown_types: set[str] = field(default_factory=set)  # reported once each; their uses are not checked
    duplicate_stations: list[tuple[S.StationDecl, S.StationDecl]] = field(default_factory=list)  # (first, again)
    unresolved_stations: dict[str, int] = field(default_factory=dict)  # undeclared station name -> uses
    clashing: set[str] = field(default_factory=set)  # names declared twice as different things: uses unchecked

    def is_unknown(self, typ: str) -> bool:
        """An undeclared type (already reported): nothing is checked against it."""
        return typ in self.unknown_types

    def is_subtype(self, typ: str, of: str) -> bool:
        seen: set[str] = set()
        current: str | None = typ
        while current is not None and current not in seen:
            if current == of:
                return True
            seen.add(current)
            current = self.parents.get(current)
        return of == "object"

    def objects_of(self, typ: str) -> list[str]:
        return sorted(o for o, t in self.objects.items() if self.is_subtype(t, typ))


class Scope:
    """Variables in scope (a parameter list) with their types."""

    def __init__(self, params: list[S.TypedName]) -> None:
        self.types = {key(p.name): key(p.type) for p in params}


def term_type(term: S.Term, scope: Scope, sym: Symbols, diags: Diagnostics, station: bool = False) -> str | None:
    """The type of a term; None (reported) when it is unknown. ``station``: a station is expected here."""
    k = key(term.name)
    if term.is_variable:
        if k not in scope.types:
            diags.error(Kind.UNKNOWN_VARIABLE, f"unknown variable '{term.name}'", term.span)
            return None
        return scope.types[k]
    if k not in sym.objects:
        if station and sym.duplicate_stations:  # a consequence: reported with the duplicate station
            sym.unresolved_stations[term.name] = sym.unresolved_stations.get(term.name, 0) + 1
        else:
            diags.error(Kind.UNKNOWN_OBJECT, f"unknown object '{term.name}'", term.span)
        return None
    return sym.objects[k]


def resolve(spec: S.Spec, diags: Diagnostics) -> Symbols:
    sym = Symbols()
    d, p = spec.domain, spec.problem
    for builtin in BUILTIN_TYPES:
        sym.parents[builtin] = None if builtin == "object" else "object"

    declared: set[str] = set()
    for t in d.types:
        k = key(t.name)
        if k in declared:
            diags.error(Kind.DUPLICATE, f"type '{t.name}' is declared twice", t.span)
        declared.add(k)
        if k in BUILTIN_TYPES and key(t.type) != "object":
            where = "is the root of every type" if k == "object" else "is a direct subtype of object"
            diags.error(Kind.UNKNOWN_TYPE, f"the built-in type '{t.name}' {where}; it cannot be declared a "
                        f"subtype of '{t.type}'", t.at("type"))
            continue
        sym.parents[k] = None if k == "object" else key(t.type)
    for t in d.types:
        if key(t.type) not in sym.parents:
            unknown_type(sym, t.type, t.at("type"), diags)
            sym.parents[key(t.name)] = "object"
    _check_type_cycles(d.types, sym, diags)

    for pred in d.predicates:
        _declare(sym.predicates, pred.name, pred, "predicate", diags, pred.span)
        check_params(pred.parameters, sym, diags)

    for obj in [*d.constants, *p.objects]:
        _declare_object(sym, obj.name, obj.type, diags, obj)
    for st in p.stations:
        if key(st.name) in sym.stations:
            sym.duplicate_stations.append((sym.stations[key(st.name)], st))  # reported by validate
            continue
        sym.stations[key(st.name)] = st
        _declare_object(sym, st.name, "station", diags, st)
    for ag in p.agents:
        if key(ag.name) in sym.agents:
            diags.error(Kind.DUPLICATE, f"agent '{ag.name}' is declared twice", ag.span)
            continue
        sym.agents[key(ag.name)] = ag
        _declare_object(sym, ag.name, "agent", diags, ag)

    for action in d.actions:
        _declare(sym.actions, action.name, action, "action", diags, action.span)
        check_params(action.parameters, sym, diags)
    for task in d.tasks:
        if key(task.name) in sym.actions:
            diags.error(Kind.DUPLICATE, f"task '{task.name}' has the name of an action", task.span)
        _declare(sym.tasks, task.name, task, "task", diags, task.span)
        check_params(task.parameters, sym, diags)
    method_names: set[str] = set()
    for m in d.methods:
        if key(m.name) in method_names:
            diags.error(Kind.DUPLICATE, f"method '{m.name}' is declared twice", m.span)
        method_names.add(key(m.name))
        check_params(m.parameters, sym, diags)
        if key(m.task.name) not in sym.tasks:
            if m.task.name != "?":
                diags.error(Kind.METHOD_FOR_UNKNOWN_TASK,
                            f"method '{m.name}' is for undeclared task '{m.task.name}'", m.task.at("name"))
            continue
        sym.methods.setdefault(key(m.task.name), []).append(m)
    return sym


def _declare(table: dict[str, Any], name: str, value: object, what: str, diags: Diagnostics,
             span: Span | None) -> None:
    if key(name) in table:
        diags.error(Kind.DUPLICATE, f"{what} '{name}' is declared twice", span)
        return
    table[key(name)] = value


def _declare_object(sym: Symbols, name: str, typ: str, diags: Diagnostics, decl: S.Node) -> None:
    k = key(name)
    if k in sym.objects:
        if sym.objects[k] == key(typ) and key(typ) in ("agent", "station"):
            return  # `human - agent` among the objects and again in (:agents ...) is fine
        first = sym.objects[k]
        if first == key(typ):
            diags.error(Kind.DUPLICATE, f"object '{name}' is declared twice", decl.span)
        else:  # its uses would each contradict one of the two: they are not checked
            sym.clashing.add(k)
            diags.error(Kind.DUPLICATE, f"'{name}' is declared twice, as {an(first)} and as {an(key(typ))}; "
                        "objects, stations and agents each need a name of their own", decl.span)
        return
    if key(typ) not in sym.parents:
        unknown_type(sym, typ, decl.at("type"), diags)
    sym.objects[k] = key(typ)


def an(word: str) -> str:
    """``an object``, ``a lettuce``: the indefinite article for a type name."""
    return f"{'an' if word[:1].lower() in 'aeiou' else 'a'} {word}"


def check_params(params: list[S.TypedName], sym: Symbols, diags: Diagnostics) -> None:
    seen: set[str] = set()
    for prm in params:
        if key(prm.name) in seen:
            diags.error(Kind.DUPLICATE, f"parameter '{prm.name}' is declared twice", prm.span)
        seen.add(key(prm.name))
        if key(prm.type) not in sym.parents:
            unknown_type(sym, prm.type, prm.at("type"), diags)


def unknown_type(sym: Symbols, name: str, span: Span | None, diags: Diagnostics) -> None:
    """Report an undeclared type at its first use only; later uses (and checks against it) stay quiet."""
    if key(name) not in sym.unknown_types:
        sym.unknown_types.add(key(name))
        diags.error(Kind.UNKNOWN_TYPE, f"unknown type '{name}'", span)


def _check_type_cycles(types: list[S.TypedName], sym: Symbols, diags: Diagnostics) -> None:
    for t in types:
        seen = {key(t.name)}
        current = sym.parents.get(key(t.name))
        while current is not None:
            if current in seen:
                diags.error(Kind.UNKNOWN_TYPE, f"type '{t.name}' is its own ancestor", t.span)
                sym.parents[key(t.name)] = "object"
                break
            seen.add(current)
            current = sym.parents.get(current)
