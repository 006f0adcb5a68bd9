"""The meaning of formulas over a state: evaluation, explanation of what fails, effects, grounding.

A state is a set of ground atoms in the IR's canonical form ``(pred a b)`` (lower case). ``env`` maps
variable keys (``?x``) to object keys.
"""

from __future__ import annotations

from xcook.compiler.ir import atom
from xcook.compiler.pddl import model as M
from xcook.compiler.pddl.check import Symbols

Env = dict[str, str]


def ground_atom(a: M.Atom, env: Env) -> str:
    return atom(a.pred.key, [env.get(x.key, x.key) if x.is_variable else x.key for x in a.args])


def _values(a: M.Atom, env: Env) -> list[str]:
    return [env.get(x.key, x.key) if x.is_variable else x.key for x in a.args]


def bindings_of(variables: tuple[M.Typed, ...], sym: Symbols, env: Env) -> list[Env]:
    out = [env]
    for v in variables:
        out = [{**e, v.name.key: o} for e in out for o in sorted(sym.objects_of(v.type_keys))]
    return out


def holds(f: M.Formula | None, state: set[str] | frozenset[str], env: Env, sym: Symbols) -> bool:
    return not failures(f, state, env, sym, first=True)


def failures(f: M.Formula | None, state: set[str] | frozenset[str], env: Env, sym: Symbols,
             first: bool = False, negated: bool = False) -> list[str]:
    """The literals that make ``f`` false in ``state`` ("(at a b)" missing, "(not (at a b))" violated)."""
    if f is None:
        return []
    if isinstance(f, M.Atom):
        if f.pred.text == "=":
            a, b = _values(f, env)
            ok = (a == b) != negated
            return [] if ok else [f"(not (= {a} {b}))" if negated else f"(= {a} {b})"]
        g = ground_atom(f, env)
        ok = (g in state) != negated
        return [] if ok else [f"(not {g})" if negated else g]
    if isinstance(f, M.Compound):
        if f.op == "not":
            return failures(f.parts[0], state, env, sym, first, not negated)
        if f.op == "imply":
            f = M.Compound("or", (M.Compound("not", (f.parts[0],), f.span), f.parts[1]), f.span)
        conj = (f.op == "and") != negated
        out: list[str] = []
        if conj:
            for p in f.parts:
                out.extend(failures(p, state, env, sym, first, negated))
                if out and first:
                    return out
            return out
        for p in f.parts:
            got = failures(p, state, env, sym, first, negated)
            if not got:
                return []
            out.extend(got)
        return out if f.parts else (["(or)"] if not negated else [])
    if isinstance(f, M.Quantified):
        conj = (f.op == "forall") != negated
        out = []
        for e in bindings_of(f.variables, sym, env):
            got = failures(f.body, state, e, sym, first, negated)
            if conj and got:
                out.extend(got)
                if first:
                    return out
            elif not conj and not got:
                return []
            elif not conj:
                out.extend(got)
        return out
    if isinstance(f, M.Sortof):
        value = env.get(f.variable.key, f.variable.key)
        ok = sym.is_subtype(sym.objects.get(value, "object"), (f.type.key,)) != negated
        return [] if ok else [f"(sortof {value} - {f.type.key})"]
    return []  # numeric (action costs) does not constrain


def effects(f: M.Formula | None, state: set[str] | frozenset[str], env: Env, sym: Symbols,
            adds: set[str], dels: set[str]) -> None:
    """Collect the add and delete lists of an effect, conditions evaluated in ``state``."""
    if f is None:
        return
    if isinstance(f, M.Atom):
        adds.add(ground_atom(f, env))
    elif isinstance(f, M.Compound):
        if f.op == "and":
            for p in f.parts:
                effects(p, state, env, sym, adds, dels)
        elif f.op == "not" and isinstance(f.parts[0], M.Atom):
            dels.add(ground_atom(f.parts[0], env))
        elif f.op == "when" and holds(f.parts[0], state, env, sym):
            effects(f.parts[1], state, env, sym, adds, dels)
    elif isinstance(f, M.Quantified) and f.op == "forall":
        for e in bindings_of(f.variables, sym, env):
            effects(f.body, state, e, sym, adds, dels)


def literals(f: M.Formula | None, env: Env, sym: Symbols) -> tuple[list[str], list[str], bool] | None:
    """A ground conjunction of literals (quantifiers over objects expanded; equalities decided):
    ``(positive, negative, satisfiable)``, or None when ``f`` is not a conjunction (or/exists/...)."""
    pos: list[str] = []
    neg: list[str] = []
    ok = _literals(f, env, sym, pos, neg, False)
    if ok is None:
        return None
    return pos, neg, ok


def _literals(f: M.Formula | None, env: Env, sym: Symbols, pos: list[str], neg: list[str],
              negated: bool) -> bool | None:
    if f is None:
        return True
    if isinstance(f, M.Atom):
        if f.pred.text == "=":
            a, b = _values(f, env)
            return (a == b) != negated
        (neg if negated else pos).append(ground_atom(f, env))
        return True
    if isinstance(f, M.Compound):
        if f.op == "not":
            return _literals(f.parts[0], env, sym, pos, neg, not negated)
        if f.op == "and" and not negated:
            ok = True
            for p in f.parts:
                got = _literals(p, env, sym, pos, neg, False)
                if got is None:
                    return None
                ok = ok and got
            return ok
        if f.op in ("or", "and") and len(f.parts) == 1:
            return _literals(f.parts[0], env, sym, pos, neg, negated)
        return None
    if isinstance(f, M.Quantified) and f.op == "forall" and not negated:
        ok = True
        for e in bindings_of(f.variables, sym, env):
            got = _literals(f.body, e, sym, pos, neg, False)
            if got is None:
                return None
            ok = ok and got
        return ok
    if isinstance(f, M.Sortof):
        value = env.get(f.variable.key, f.variable.key)
        return sym.is_subtype(sym.objects.get(value, "object"), (f.type.key,)) != negated
    if isinstance(f, M.Numeric):
        return True
    return None


def effect_literals(f: M.Formula | None, env: Env, sym: Symbols) -> tuple[list[str], list[str]] | None:
    """Unconditional add and delete lists, or None when the effect has a ``when``."""
    if f is None:
        return [], []
    adds: list[str] = []
    dels: list[str] = []

    def walk(g: M.Formula, e: Env) -> bool:
        if isinstance(g, M.Atom):
            adds.append(ground_atom(g, e))
        elif isinstance(g, M.Compound):
            if g.op == "and":
                return all(walk(p, e) for p in g.parts)
            if g.op == "not" and isinstance(g.parts[0], M.Atom):
                dels.append(ground_atom(g.parts[0], e))
            else:
                return False
        elif isinstance(g, M.Quantified) and g.op == "forall":
            return all(walk(g.body, b) for b in bindings_of(g.variables, sym, e))
        elif not isinstance(g, M.Numeric):
            return False
        return True

    return (adds, dels) if walk(f, env) else None
