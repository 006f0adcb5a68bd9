"""Pass 3 for HDDL: ground the task decomposition graph against the problem's objects.

Starting from the problem's ``:htn``, every task instance is expanded by the methods whose ``:task``
unifies with it. A method's other parameters range over the objects that fit every slot they fill
(type-correct bindings only), and a binding is dropped as soon as a *static* literal fails: one that no
action can change for objects of those types (decided per ground atom, so ``(at hoist0 depot0)`` is
static in Depots although ``at`` is not) - from the method's preconditions and constraints and from the
preconditions of its primitive subtasks. Task instances are shared (one per name and arguments) and a
least fixpoint keeps only the *productive* ones (some method whose subtasks are all productive), so
recursion such as Transport's ``get-to`` stays finite.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field

from xcook.compiler.pddl import model as M
from xcook.compiler.pddl.check import Symbols
from xcook.compiler.pddl.semantics import Env, literals
from xcook.diagnostics import Diagnostics, Kind

MAX_METHOD_INSTANCES = 1_000_000
LOOKAHEAD = 2  # levels of compound subtasks checked for a possible decomposition while binding a method

Key = tuple[str, tuple[str, ...]]  # (task or action key, argument keys)


@dataclass
class MethodInstance:
    method: M.Method
    env: Env
    children: list[Key]
    task: Key


@dataclass
class Grounding:
    root: list[Key]
    root_network: M.Network
    methods: dict[Key, list[MethodInstance]] = field(default_factory=dict)  # productive task -> methods
    actions: set[Key] = field(default_factory=set)
    explored_tasks: int = 0
    explored_methods: int = 0


_Template = tuple[str, tuple[str, ...], bool]  # (pred or "=" / "sortof", term keys, negated)


@dataclass(frozen=True)
class _MethodPlan:
    method: M.Method
    head: tuple[tuple[str, bool, frozenset[str] | None], ...]  # task args: (key, is variable, allowed objects)
    order: tuple[str, ...]  # free variables, smallest domain first
    choices: tuple[tuple[str, ...], ...]
    at_level: tuple[tuple[_Template, ...], ...]  # templates checkable once order[:i] is bound
    children: tuple[tuple[str, tuple[str, ...], bool], ...]  # subtasks: (name, term keys, is an action)
    primitive_first: tuple[int, ...]
    lookahead: tuple[tuple[tuple[str, tuple[str, ...]], ...], ...]  # compound subtasks checkable at level i


class _Grounder:
    def __init__(self, sym: Symbols, init: set[str], diags: Diagnostics) -> None:
        self.sym, self.init, self.diags = sym, init, diags
        self.init_keys = {(a[1:-1].split(" ")[0], tuple(a[1:-1].split(" ")[1:])) for a in init}
        self.signatures = self._signatures()
        self.static_cache: dict[tuple[str, tuple[str, ...]], bool] = {}
        self.action_cache: dict[Key, bool] = {}
        self.action_templates = {k: self._action_templates(a) for k, a in sym.actions.items()}
        self.too_big = False
        self.plans: dict[int, _MethodPlan | None] = {}
        self.feasible_cache: dict[Key, bool] = {}

    # -- which ground atoms can change --------------------------------------------------------------
    def _signatures(self) -> dict[str, list[tuple[tuple[str, ...] | str, ...]]]:
        sigs: dict[str, list[tuple[tuple[str, ...] | str, ...]]] = {}

        def walk(f: M.Formula | None, scope: dict[str, tuple[str, ...]]) -> None:
            if isinstance(f, M.Atom) and f.pred.text != "=":
                sigs.setdefault(f.pred.key, []).append(
                    tuple(scope.get(a.key, ("object",)) if a.is_variable else a.key for a in f.args))
            elif isinstance(f, M.Compound):
                for p in f.parts[1:] if f.op == "when" else f.parts:
                    walk(p, scope)
            elif isinstance(f, M.Quantified):
                walk(f.body, {**scope, **{v.name.key: v.type_keys for v in f.variables}})

        for a in self.sym.actions.values():
            walk(a.effect, {p.name.key: p.type_keys for p in a.params})
        return sigs

    def is_static(self, pred: str, args: tuple[str, ...]) -> bool:
        k = (pred, args)
        got = self.static_cache.get(k)
        if got is None:
            got = True
            objects, sub = self.sym.objects, self.sym.is_subtype
            for sig in self.signatures.get(pred, ()):
                if all(s == a if isinstance(s, str) else sub(objects.get(a, "object"), s) for s, a in zip(sig, args,
                                                                                                         strict=False)):
                    got = False
                    break
            self.static_cache[k] = got
        return got

    def template_ok(self, t: _Template, env: Env) -> bool:
        pred, terms, negated = t
        args = tuple(env.get(x, x) for x in terms)
        if pred == "=":
            return (args[0] == args[1]) != negated
        if pred == "sortof":
            return self.sym.is_subtype(self.sym.objects.get(args[0], "object"), (terms[1],)) != negated
        if not self.is_static(pred, args):
            return True
        return ((pred, args) in self.init_keys) != negated

    def _true(self, ground: str) -> bool | None:
        """The truth of a ground atom when it is static, None when actions may change it."""
        pred, *args = ground[1:-1].split(" ")
        if not self.is_static(pred, tuple(args)):
            return None
        return ground in self.init

    # -- templates: the literals a binding must not violate -----------------------------------------
    def _templates(self, f: M.Formula | None, out: list[_Template], negated: bool = False) -> None:
        if isinstance(f, M.Atom):
            out.append((f.pred.key if f.pred.text != "=" else "=", tuple(a.key for a in f.args), negated))
        elif isinstance(f, M.Sortof):
            out.append(("sortof", (f.variable.key, f.type.key), negated))
        elif isinstance(f, M.Compound):
            if f.op == "not":
                self._templates(f.parts[0], out, not negated)
            elif (f.op == "and" and not negated) or (f.op in ("and", "or") and len(f.parts) == 1):
                for p in f.parts:
                    self._templates(p, out, negated)
        # or / imply / quantifiers: no pruning (sound: they constrain nothing here)

    def _action_templates(self, a: M.Action) -> tuple[list[str], list[_Template]]:
        out: list[_Template] = []
        self._templates(a.precondition, out)
        return [p.name.key for p in a.params], out

    def action_ok(self, key: Key) -> bool:
        got = self.action_cache.get(key)
        if got is None:
            a = self.sym.actions[key[0]]
            params, templates = self.action_templates[key[0]]
            env = dict(zip(params, key[1], strict=True))
            got = all(o in self.sym.objects_of(p.type_keys) for o, p in zip(key[1], a.params, strict=True)) and \
                all(self.template_ok(t, env) for t in templates)
            lits = literals(a.precondition, env, self.sym) if got else None
            if lits is not None:  # quantifiers expanded: their static literals decide too
                pos, neg, ok = lits
                got = ok and all(self._true(x) is not False for x in pos) and \
                    all(self._true(x) is not True for x in neg)
            self.action_cache[key] = got
        return got

    # -- methods ------------------------------------------------------------------------------------
    def plan(self, m: M.Method) -> _MethodPlan | None:
        """What a method's bindings need, computed once per method: the head's terms, the domains of the
        free variables (objects fitting every slot they fill), the static-literal templates checked as
        soon as their variables are bound, and the subtasks as (name, term keys). None: no binding."""
        got = self.plans.get(id(m), False)
        if got is not False:
            return got  # type: ignore[return-value]
        sym = self.sym
        assert m.task is not None
        types = {p.name.key: p.type_keys for p in m.params}
        head = tuple((t.key, t.is_variable, sym.objects_of(types.get(t.key, ("object",))) if t.is_variable else None)
                     for t in m.task.args)
        bound = {t.key for t in m.task.args if t.is_variable}
        domains: dict[str, set[str]] = {k: set(sym.objects_of(t)) for k, t in types.items() if k not in bound}
        templates: list[_Template] = []
        self._templates(m.precondition, templates)
        self._templates(m.network.constraints, templates)
        children: list[tuple[str, tuple[str, ...], bool]] = []
        for st in m.network.subtasks:
            target = sym.actions.get(st.call.name.key)
            params = target.params if target is not None else sym.tasks[st.call.name.key].params
            for term, p in zip(st.call.args, params, strict=True):
                if term.key in domains:
                    domains[term.key] &= sym.objects_of(p.type_keys)
            if target is not None:
                names, acts = self.action_templates[st.call.name.key]
                rename = {n: t.key for n, t in zip(names, st.call.args, strict=True)}
                templates.extend((pred, tuple(rename.get(x, x) for x in terms), neg) for pred, terms, neg in acts)
            children.append((st.call.name.key, tuple(a.key for a in st.call.args), target is not None))
        plan: _MethodPlan | None = None
        if all(domains.values()) or not domains:
            order = sorted(domains, key=lambda k: len(domains[k]))
            position = {k: i for i, k in enumerate(order)}
            at_level: list[list[_Template]] = [[] for _ in range(len(order) + 1)]
            for t in templates:
                vars_ = [x for x in t[1] if x in position]
                at_level[max((position[x] + 1 for x in vars_), default=0)].append(t)
            # primitive subtasks first: a binding whose action cannot apply is dropped before any compound
            # subtask is queued for expansion
            ordered_children = sorted(range(len(children)), key=lambda i: not children[i][2])
            # compound subtasks are looked ahead (is any decomposition possible at all?) as soon as their
            # variables are bound
            lookahead: list[list[tuple[str, tuple[str, ...]]]] = [[] for _ in range(len(order) + 1)]
            for name, terms, is_action in children:
                if not is_action:
                    lookahead[max((position[x] + 1 for x in terms if x in position), default=0)].append((name, terms))
            plan = _MethodPlan(m, head, tuple(order), tuple(tuple(sorted(domains[k])) for k in order),
                               tuple(tuple(x) for x in at_level), tuple(children), tuple(ordered_children),
                               tuple(tuple(x) for x in lookahead))
        self.plans[id(m)] = plan
        return plan

    def feasible(self, key: Key, depth: int) -> bool:
        """False only when no method of the task instance has a binding that passes the static checks
        and whose actions can apply (looked ahead ``LOOKAHEAD`` levels; deeper, or on a recursive cycle,
        it answers True). Sound: a task found infeasible is never productive, so pruning a binding for
        it changes nothing in the result - it only avoids enumerating and storing dead instances."""
        if depth >= LOOKAHEAD:
            return True
        got = self.feasible_cache.get(key)
        if got is None:
            self.feasible_cache[key] = True  # on a cycle: optimistic
            got = False
            for m in self.sym.methods.get(key[0], []):
                plan = self.plan(m)
                if plan is None:
                    continue
                for env in self.bindings(m, key[1], depth + 1):
                    get = env.get
                    if all(self.action_ok((name, tuple([get(a, a) for a in terms])))
                           for name, terms, is_action in plan.children if is_action):
                        got = True
                        break
                if got:
                    break
            self.feasible_cache[key] = got
        return got

    def bindings(self, m: M.Method, args: tuple[str, ...], depth: int = 0) -> list[Env]:
        plan = self.plan(m)
        if plan is None:
            return []
        env: Env = {}
        for (term, is_var, allowed), value in zip(plan.head, args, strict=True):
            if is_var:
                if env.get(term, value) != value or value not in allowed:  # type: ignore[operator]
                    return []
                env[term] = value
            elif term != value:
                return []
        ok = self.template_ok
        feasible = self.feasible
        look = plan.lookahead

        def ahead(i: int) -> bool:
            get = env.get
            return all(feasible((name, tuple([get(a, a) for a in terms])), depth) for name, terms in look[i])

        if not all(ok(t, env) for t in plan.at_level[0]) or (look[0] and not ahead(0)):
            return []
        out: list[Env] = []
        order, choices, at_level = plan.order, plan.choices, plan.at_level
        n = len(order)

        def extend(i: int) -> None:
            if i == n:
                out.append(dict(env))
                return
            k = order[i]
            level = at_level[i + 1]
            check = bool(look[i + 1])
            for v in choices[i]:
                env[k] = v
                if all(ok(t, env) for t in level) and (not check or ahead(i + 1)):
                    extend(i + 1)
            env.pop(k, None)

        extend(0)
        return out

    def ground(self, net: M.Network) -> Grounding:
        sym = self.sym
        root: list[Key] = [(st.call.name.key, tuple(a.key for a in st.call.args)) for st in net.subtasks]
        explored: dict[Key, list[MethodInstance]] = {}
        actions: set[Key] = set()
        queue: deque[Key] = deque()
        n_methods = 0

        def visit(k: Key) -> bool:
            if k[0] in sym.actions:
                if self.action_ok(k):
                    actions.add(k)
                    return True
                return False
            if k not in explored:
                explored[k] = []
                queue.append(k)
            return True

        for k in root:
            visit(k)
        while queue:
            k = queue.popleft()
            for m in sym.methods.get(k[0], []):
                plan = self.plan(m)
                if plan is None:
                    continue
                for env in self.bindings(m, k[1]):
                    get = env.get
                    children = [(name, tuple([get(a, a) for a in terms])) for name, terms, _ in plan.children]
                    if all(visit(children[i]) for i in plan.primitive_first):
                        explored[k].append(MethodInstance(m, env, children, k))
                        n_methods += 1
                if n_methods > MAX_METHOD_INSTANCES:
                    self.diags.error(Kind.UNSUPPORTED, f"grounding exceeds {MAX_METHOD_INSTANCES} method instances "
                                     f"({len(explored)} task instances so far); this HTN problem is too large to "
                                     "compile to an AoG", net.span)
                    self.too_big = True
                    return Grounding(root, net)
        productive = _productive(explored, actions)
        methods = {k: [mi for mi in insts if all(c in actions or c in productive for c in mi.children)]
                   for k, insts in explored.items() if k in productive}
        return Grounding(root=root, root_network=net, methods=methods, actions=actions,
                         explored_tasks=len(explored), explored_methods=n_methods)


def _productive(explored: dict[Key, list[MethodInstance]], actions: set[Key]) -> set[Key]:
    """Least fixpoint: a task is productive when one of its methods has only productive subtasks."""
    waiting: dict[int, int] = {}
    parents: dict[Key, list[MethodInstance]] = {}
    productive: set[Key] = set()
    todo: list[Key] = []
    for k, insts in explored.items():
        for mi in insts:
            pending = {c for c in mi.children if c not in actions}
            waiting[id(mi)] = len(pending)
            for c in pending:
                parents.setdefault(c, []).append(mi)
            if not pending and k not in productive:
                productive.add(k)
                todo.append(k)
    while todo:
        c = todo.pop()
        for mi in parents.get(c, ()):
            waiting[id(mi)] -= 1
            if waiting[id(mi)] == 0 and mi.task not in productive:
                productive.add(mi.task)
                todo.append(mi.task)
    return productive


def ground(sym: Symbols, problem: M.Problem, init: set[str], diags: Diagnostics) -> Grounding:
    net = problem.htn or M.Network()
    if net.params:
        diags.error(Kind.UNSUPPORTED, "an :htn with :parameters cannot be compiled to an AoG yet",
                    net.params[0].name.span)
        return Grounding([], net)
    return _Grounder(sym, init, diags).ground(net)
