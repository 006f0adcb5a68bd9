"""Pass 4 for HDDL: lower the grounded decomposition graph to the STC-AoG IR.

Compound task -> Or node over its method instances (the And node itself when only one applies);
method -> And node (``order`` from its ordering); primitive action -> Terminal; ``:htn`` -> the root
And node. Ids are pre-order ``n0, n1, ...``; labels are ``name arg1 arg2``. Instances are shared: a task
or action instance is one node, listed as a child of every parent that uses it, and a use of an instance
that is still being expanded (recursion) is a ``back_edges`` entry ``(using And node, ancestor)``.
HDDL has no agents, durations or places: one agent ``agent``, 1.0 s per action, no station, no layout.
"""

from __future__ import annotations

import sys
from copy import copy
from typing import Any, TypeVar

from pydantic import BaseModel

from xcook.compiler import ir
from xcook.compiler.pddl import model as M
from xcook.compiler.pddl.check import Symbols
from xcook.compiler.pddl.ground import Grounding, Key, MethodInstance
from xcook.compiler.pddl.semantics import effect_literals, literals
from xcook.compiler.probability import hddl_shares
from xcook.diagnostics import Diagnostics, Kind

_M = TypeVar("_M", bound=BaseModel)
AGENT_NAME = "agent"
DURATION = 1.0


_SOURCES: dict[tuple[str, int, int], ir.Source] = {}


def _source(span: object) -> ir.Source | None:
    """One shared (immutable) Source per position: every instance of a method points at the same one."""
    line = getattr(span, "line", 0)
    if not line:
        return None
    k = (span.path, line, span.col)  # type: ignore[attr-defined]
    got = _SOURCES.get(k)
    if got is None:
        if len(_SOURCES) > 10_000:
            _SOURCES.clear()
        got = _SOURCES[k] = _construct(ir.Source, path=k[0], line=line, col=k[2])
    return got


# IR nodes are built without validation: the lowering builds them from checked, typed values, and large
# groundings have hundreds of thousands of nodes (pydantic validation, or even model_construct, is then
# the largest cost). _construct does what model_construct does for these plain models - every field set,
# defaults filled - without its per-call overhead. tests/test_pddl_compile.py validates the emitted JSON
# against the models and compares with validated construction.
_DEFAULTS: dict[type, dict[str, Any]] = {}


def _fresh(value: Any) -> Any:
    return copy(value) if isinstance(value, list | dict | set) else value


def _construct(cls: type[_M], **values: Any) -> _M:
    defaults = _DEFAULTS.get(cls)
    if defaults is None:
        defaults = _DEFAULTS[cls] = {k: f.get_default(call_default_factory=True)
                                     for k, f in cls.model_fields.items() if not f.is_required()}
    obj = cls.__new__(cls)
    data = {k: values[k] if k in values else _fresh(defaults[k]) for k in cls.model_fields}
    object.__setattr__(obj, "__dict__", data)
    object.__setattr__(obj, "__pydantic_fields_set__", set(values))
    object.__setattr__(obj, "__pydantic_extra__", None)
    object.__setattr__(obj, "__pydantic_private__", None)
    return obj


_Templ = tuple[tuple[str, tuple[tuple[str, bool], ...]], ...]  # atoms: (pred, ((term, is variable), ...))
_Lits = tuple[_Templ, _Templ]


def _compile_conjunction(f: M.Formula | None, effect: bool) -> _Lits | None:
    """A formula made only of and / not / atoms (equalities, sortof and numeric parts dropped, as
    :func:`literals` does for the lists) as atom templates ``(pred, ((term, is_variable), ...))`` split in
    positive and negative; None for anything else (then the general evaluator is used)."""
    pos: list[tuple[str, tuple[tuple[str, bool], ...]]] = []
    neg: list[tuple[str, tuple[tuple[str, bool], ...]]] = []

    def walk(g: M.Formula, negated: bool) -> bool:
        if isinstance(g, M.Atom):
            if g.pred.text != "=":
                (neg if negated else pos).append((g.pred.key, tuple((a.key, a.is_variable) for a in g.args)))
            elif effect:
                return False
            return True
        if isinstance(g, M.Compound):
            if g.op == "not" and (not effect or isinstance(g.parts[0], M.Atom)):
                return walk(g.parts[0], not negated)
            if g.op == "and" and not negated:
                return all(walk(p, False) for p in g.parts)
            if g.op in ("or", "and") and len(g.parts) == 1 and not effect:
                return walk(g.parts[0], negated)
            return False
        if isinstance(g, M.Sortof):
            return not effect
        return isinstance(g, M.Numeric)

    if f is None:
        return (), ()
    return (tuple(pos), tuple(neg)) if walk(f, False) else None


def _ground(templates: tuple[tuple[str, tuple[tuple[str, bool], ...]], ...], env: dict[str, str]) -> list[str]:
    get = env.get
    return ["(" + " ".join([pred, *[get(t, t) if v else t for t, v in terms]]) + ")" for pred, terms in templates]


class _Lowerer:
    def __init__(self, sym: Symbols, g: Grounding, diags: Diagnostics) -> None:
        self.sym, self.g, self.diags = sym, g, diags
        self.nodes: list[ir.Terminal | ir.AndNode | ir.OrNode | None] = []
        self.back_edges: list[tuple[str, str]] = []
        self.done: dict[Key, str] = {}
        self.active: dict[Key, str] = {}
        self.reported: set[str] = set()
        self.conj: dict[tuple[int, bool], _Lits | None] = {}
        self.method_info: dict[int, tuple[str, tuple[str, ...], ir.Source | None]] = {}
        self.terminal_ids: set[str] = set()
        self.order_cache: dict[tuple[int, tuple[bool, ...]], list[tuple[int, int]]] = {}

    def conjunction(self, f: M.Formula | None, effect: bool = False) -> _Lits | None:
        k = (id(f), effect)
        if k not in self.conj:
            self.conj[k] = _compile_conjunction(f, effect)
        return self.conj[k]

    def literals(self, f: M.Formula | None, env: dict[str, str]) -> tuple[list[str], list[str]] | None:
        c = self.conjunction(f)
        if c is not None:
            return _ground(c[0], env), _ground(c[1], env)
        lits = literals(f, env, self.sym)
        return (lits[0], lits[1]) if lits is not None else None

    def effects(self, f: M.Formula | None, env: dict[str, str]) -> tuple[list[str], list[str]] | None:
        c = self.conjunction(f, effect=True)
        if c is not None:
            return _ground(c[0], env), _ground(c[1], env)
        return effect_literals(f, env, self.sym)

    def order(self, m: M.Method | M.Network, children: list[str | None]) -> list[tuple[str, str]]:
        """The method's ordering over its children that are nodes (cached per method and None pattern)."""
        net = m.network if isinstance(m, M.Method) else m
        present = tuple(c is not None for c in children)
        k = (id(m), present)
        pairs = self.order_cache.get(k)
        if pairs is None:
            if net.ordered and all(present):
                pairs = [(i, i + 1) for i in range(len(children) - 1)]
            else:
                index = {st.id.key: i for i, st in enumerate(net.subtasks) if st.id is not None}
                given = [(index[o.before.key], index[o.after.key]) for o in net.ordering
                         if o.before.key in index and o.after.key in index]
                pairs = _order_indices(net.ordered, present, given)
            self.order_cache[k] = pairs
        return list(dict.fromkeys((children[a], children[b]) for a, b in pairs))  # type: ignore[misc]

    def new(self) -> tuple[str, int]:
        self.nodes.append(None)
        return f"n{len(self.nodes) - 1}", len(self.nodes) - 1

    def use(self, key: Key, parent: str) -> str | None:
        if key in self.done:
            return self.done[key]
        if key in self.active:
            self.back_edges.append((parent, self.active[key]))
            return None
        if key in self.g.actions:
            node_id, slot = self.new()
            self.nodes[slot] = self.terminal(node_id, key)
            self.terminal_ids.add(node_id)
            self.done[key] = node_id
            return node_id
        insts = self.g.methods[key]
        node_id, slot = self.new()
        self.active[key] = node_id
        if len(insts) == 1:
            self.nodes[slot] = self.method(node_id, insts[0], task=key[0])
        else:
            kids = []
            for mi in insts:
                kid, kslot = self.new()
                self.nodes[kslot] = self.method(kid, mi)
                kids.append(kid)
            self.nodes[slot] = _construct(ir.OrNode, id=node_id, label=_label(key), task=key[0], children=kids,
                                          probabilities=hddl_shares(
                                              [(mi.method.name.key, mi.method.probability) for mi in insts],
                                              [m.probability for m in self.sym.methods[key[0]]]))
        del self.active[key]
        self.done[key] = node_id
        return node_id

    def method(self, node_id: str, mi: MethodInstance, task: str | None = None) -> ir.AndNode:
        m = mi.method
        info = self.method_info.get(id(m))
        if info is None:
            info = self.method_info[id(m)] = (m.name.key, tuple(p.name.key for p in m.params), _source(m.span))
        name, params, source = info
        children = [self.use(c, node_id) for c in mi.children]
        order = self.order(m, children)
        pre: list[str] = []
        pre_not: list[str] = []
        if m.precondition is not None:
            lits = self.literals(m.precondition, mi.env)
            if lits is None:
                self.unsupported(m.name.key, f"the precondition of method '{m.name.text}' is not a conjunction of "
                                 "literals; the AoG cannot represent it", m.precondition.span)
            else:
                pre, pre_not = lits[0], lits[1]
        kids = [c for c in children if c is not None]
        get = mi.env.get
        shown = [get(p, p) for p in params]
        subtask = bool(kids) and all(c in self.terminal_ids for c in kids)
        return _construct(ir.AndNode, id=node_id, label=" ".join([name, *shown]), task=task, method=name,
                          children=kids, order=order, pre=pre, pre_not=pre_not, subtask=subtask, source=source)

    def terminal(self, node_id: str, key: Key) -> ir.Terminal:
        a = self.sym.actions[key[0]]
        env = {p.name.key: v for p, v in zip(a.params, key[1], strict=True)}
        lits = self.literals(a.precondition, env)
        eff = self.effects(a.effect, env)
        pre, pre_not = lits if lits is not None else ([], [])
        if lits is None:
            self.unsupported(a.name.key, f"the precondition of action '{a.name.text}' is not a conjunction of "
                             "literals; the AoG cannot represent it", a.precondition.span if a.precondition else a.span)
        if eff is None:
            self.unsupported(a.name.key + "/effect", f"the effect of action '{a.name.text}' is conditional; the AoG "
                             "cannot represent it", a.effect.span if a.effect else a.span)
        add, delete = eff if eff is not None else ([], [])
        return _construct(ir.Terminal, id=node_id, label=_label(key), action=key[0], args=list(key[1]),
                          agents=[AGENT_NAME], duration={AGENT_NAME: DURATION}, station=None, pre=_unique(pre),
                          pre_not=_unique(pre_not), add=_unique(add), delete=_unique(delete), source=_source(a.span))

    def unsupported(self, key: str, message: str, span: object) -> None:
        if key not in self.reported:
            self.reported.add(key)
            self.diags.error(Kind.UNSUPPORTED, message, span)  # type: ignore[arg-type]


def _unique(xs: list[str]) -> list[str]:
    return list(dict.fromkeys(xs))


def _label(key: Key) -> str:
    return " ".join([key[0], *key[1]])


def _order_indices(ordered: bool, present: tuple[bool, ...], pairs: list[tuple[int, int]]) -> list[tuple[int, int]]:
    """Ordering pairs (transitive reduction) among the children that are nodes (``present``); a back-edge
    child drops out and the order through it is bridged."""
    n = len(present)
    if ordered:
        pairs = [(i, i + 1) for i in range(n - 1)]
    after = {i: set() for i in range(n)}  # type: dict[int, set[int]]
    for a, b in pairs:
        after[a].add(b)
    closure = {i: _reach(after, i) for i in range(n)}
    keep = [i for i in range(n) if present[i]]
    out: list[tuple[int, int]] = []
    for a in keep:
        for b in keep:
            if b in closure[a] and not any(c in closure[a] and b in closure[c] for c in keep if c not in (a, b)):
                out.append((a, b))
    return out


def _reach(after: dict[int, set[int]], i: int) -> set[int]:
    seen: set[int] = set()
    todo = list(after[i])
    while todo:
        j = todo.pop()
        if j not in seen:
            seen.add(j)
            todo.extend(after[j])
    return seen


def lower(sym: Symbols, problem: M.Problem, g: Grounding, init: list[str], diags: Diagnostics) -> ir.AoG:
    lw = _Lowerer(sym, g, diags)
    old = sys.getrecursionlimit()
    sys.setrecursionlimit(max(old, 50_000))
    try:
        root_id, slot = lw.new()
        children = [lw.use(k, root_id) if (k in g.actions or k in g.methods) else None for k in g.root]
    finally:
        sys.setrecursionlimit(old)
    for k, c in zip(g.root, children, strict=True):
        if c is None and k not in g.actions and k not in g.methods:
            span = next((st.span for st in g.root_network.subtasks
                         if (st.call.name.key, tuple(a.key for a in st.call.args)) == k), problem.name.span)
            diags.error(Kind.NO_METHOD, f"no decomposition of ({_label(k)}) reaches primitive actions", span)
    net = g.root_network
    kids = [c for c in children if c is not None]
    lw.nodes[slot] = ir.AndNode(id=root_id, label=problem.name.key, children=kids, order=lw.order(net, children),
                                subtask=bool(kids) and all(isinstance(lw.nodes[int(c[1:])], ir.Terminal) for c in kids),
                                source=_source(net.span))
    goal_pos: list[str] = []
    goal_neg: list[str] = []
    if problem.goal is not None:
        lits = literals(problem.goal, {}, sym)
        if lits is None:
            diags.error(Kind.UNSUPPORTED, "the goal is not a conjunction of literals; the AoG cannot represent it",
                        problem.goal.span)
        else:
            goal_pos, goal_neg = lits[0], lits[1]
    nodes = [n for n in lw.nodes if n is not None]
    fluents = set(init) | set(goal_pos) | set(goal_neg)
    for n in nodes:
        if isinstance(n, ir.Terminal):
            fluents.update(n.pre, n.pre_not, n.add, n.delete)
        elif isinstance(n, ir.AndNode):
            fluents.update(n.pre, n.pre_not)
    types = {t: (sorted(p)[0] if p else None) for t, p in sorted(sym.parents.items())}
    return ir.AoG.model_construct(name=problem.name.key, domain=sym.domain.name.key, root=root_id, nodes=nodes,
                  back_edges=lw.back_edges, types=types, objects=dict(sorted(sym.objects.items())),
                  fluents=sorted(fluents), init=init, goal=goal_pos, goal_not=goal_neg,
                  agents=[ir.Agent(name=AGENT_NAME, speed=1.0, start=(0, 0))],  # (model_construct: see above)
                  layout=ir.Layout(rows=[], stations=[], distances={}))
