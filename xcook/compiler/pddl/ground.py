"""Pass 3 for HDDL: ground the task decomposition graph against the problem's objects.

Starting from the problem's ``:htn``, every task instance is expanded by the methods whose ``:task``
unifies with it. A method's other parameters range over the objects that fit every slot they fill
(type-correct bindings only), and a binding is dropped as soon as a *static* literal fails: one that no
action can change for objects of those types (decided per ground atom, so ``(at hoist0 depot0)`` is
static in Depots although ``at`` is not) - from the method's preconditions and constraints and from the
preconditions of its primitive subtasks. A positive literal must be *reachable* (``reach.py``: true
initially or added by an action the hierarchy reaches, deletes ignored). Phase 1 (``relax``) computes
those atoms as a least fixpoint, checking only what holds before a binding's first action; phase 2
(``_pass``) grounds against them with every literal, again while a kept instance needs an atom the kept
actions cannot reach. Task instances are shared (one per name and arguments) and a least fixpoint keeps
only the *productive* ones (some method whose subtasks are all productive), so recursion such as
Transport's ``get-to`` stays finite.

Free variables are bound by joins: a variable that fills the last open slot of a positive literal
takes its values from the reachable atoms (``(on ?c ?s)`` with ``?c`` bound gives the surfaces ``?c``
can be on), otherwise from its type. A compound subtask contributes the literals every one of its
methods requires over the task's own arguments (``do_load_truck ?c ?s ?p ?t`` needs ``(on ?c ?s)``).
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field

from xcook.compiler.pddl import model as M
from xcook.compiler.pddl.check import Symbols
from xcook.compiler.pddl.reach import Reachable, closure
from xcook.compiler.pddl.semantics import Env, bindings_of, effect_literals, ground_atom, literals
from xcook.diagnostics import Diagnostics, Kind

MAX_METHOD_INSTANCES = 1_000_000
LOOKAHEAD = 2  # levels of compound subtasks checked for a possible decomposition while binding a method
REACHABILITY = True  # prune by relaxed reachability (False: static literals only, as before; for comparisons)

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
    passes: int = 0


_Template = tuple[str, tuple[str, ...], bool]  # (pred or "=" / "sortof", term keys, negated)
# a variable's values from the reachable atoms: (pred, bound positions, their term keys, free position)
_Generator = tuple[str, tuple[int, ...], tuple[str, ...], int]


@dataclass(frozen=True)
class _MethodPlan:
    method: M.Method
    head: tuple[tuple[str, bool, frozenset[str] | None], ...]  # task args: (key, is variable, allowed objects)
    order: tuple[str, ...]  # free variables, in binding order
    choices: tuple[tuple[str, ...], ...]  # their type-correct values
    allowed: tuple[frozenset[str], ...]
    generators: tuple[_Generator | None, ...]  # where a variable's values come from (None: its type)
    at_level: tuple[tuple[_Template, ...], ...]  # templates checkable once order[:i] is bound
    children: tuple[tuple[str, tuple[str, ...], bool], ...]  # subtasks: (name, term keys, is an action)
    primitive_first: tuple[int, ...]
    lookahead: tuple[tuple[tuple[str, tuple[str, ...]], ...], ...]  # compound subtasks checkable at level i


class _Grounder:
    def __init__(self, sym: Symbols, init: set[str], diags: Diagnostics) -> None:
        self.sym, self.init, self.diags = sym, init, diags
        self.init_keys = {(a[1:-1].split(" ")[0], tuple(a[1:-1].split(" ")[1:])) for a in init}
        self.reach = Reachable(self.init_keys)
        self.first: dict[int, int | None] = {}
        self.starts: dict[int, list[_Template]] = {}
        self.start_needs: dict[str, tuple[_Template, ...] | None] = {}
        self.signatures = self._signatures()
        self.static_cache: dict[tuple[str, tuple[str, ...]], bool] = {}
        self.action_cache: dict[Key, bool] = {}  # these two depend on the reachable atoms
        self.feasible_cache: dict[Key, bool] = {}
        self.action_templates = {k: self._action_templates(a) for k, a in sym.actions.items()}
        self.action_types = {k: tuple(sym.objects_of(p.type_keys) for p in a.params) for k, a in sym.actions.items()}
        # actions whose precondition is a conjunction of literals: their templates say everything
        self.plain = {k for k, a in sym.actions.items() if _conjunction_of_literals(a.precondition)}
        self.adds: dict[Key, list[tuple[str, tuple[str, ...]]]] = {}
        self.too_big = False
        self.own: dict[int, list[_Template]] = {}
        self.needs: dict[str, tuple[_Template, ...]] = {}
        self.plans: dict[tuple[int, bool], _MethodPlan | None] = {}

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

    def possible(self, pred: str, args: tuple[str, ...], negated: bool) -> bool:
        """Can the literal hold at some point? A positive literal must be reachable (a static atom is
        reachable when it holds initially: no action adds it); a negative one can unless it is static
        and its atom holds initially."""
        if negated:
            return not self.is_static(pred, args) or (pred, args) not in self.init_keys
        if REACHABILITY:
            return self.reach.has(pred, args)
        return not self.is_static(pred, args) or (pred, args) in self.init_keys

    def template_ok(self, t: _Template, env: Env) -> bool:
        pred, terms, negated = t
        args = tuple([env.get(x, x) for x in terms])
        if pred in _SPECIAL:
            if pred == "static":  # see _where_static
                pred, args = args[0], args[1:]
                return not self.is_static(pred, args) or ((pred, args) in self.init_keys) != negated
            if pred == "=":
                return (args[0] == args[1]) != negated
            return self.sym.is_subtype(self.sym.objects.get(args[0], "object"), (terms[1],)) != negated
        return self.possible(pred, args, negated)

    def _where_static(self, t: _Template) -> _Template:
        """A literal checked only for atoms no action changes (they hold at any time, so this is sound
        while the reachable atoms are still growing): ``("static", (pred, *terms), negated)``."""
        pred, terms, negated = t
        if pred in ("=", "sortof", "static") or pred not in self.signatures:
            return t
        return ("static", (pred, *terms), negated)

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
            got = all(o in allowed for o, allowed in zip(key[1], self.action_types[key[0]], strict=True)) and \
                all(self.template_ok(t, env) for t in templates)
            lits = literals(a.precondition, env, self.sym) if got and key[0] not in self.plain else None
            if lits is not None:  # quantifiers expanded: their literals decide too
                pos, neg, ok = lits
                got = ok and all(self.possible(*_split(x), False) for x in pos) and \
                    all(self.possible(*_split(x), True) for x in neg)
            self.action_cache[key] = got
        return got

    def preconditions(self, key: Key) -> list[tuple[str, tuple[str, ...]]]:
        """The positive ground literals of an action's precondition (none when it is not a conjunction)."""
        params, templates = self.action_templates[key[0]]
        env = dict(zip(params, key[1], strict=True))
        if key[0] in self.plain:
            return [(pred, tuple([env.get(x, x) for x in terms])) for pred, terms, negated in templates
                    if not negated and pred not in _SPECIAL]
        lits = literals(self.sym.actions[key[0]].precondition, env, self.sym)
        return [_split(x) for x in lits[0]] if lits is not None else []

    def additions(self, key: Key) -> list[tuple[str, tuple[str, ...]]]:
        """The atoms an action adds (under any condition)."""
        adds = self.adds.get(key)
        if adds is None:
            a = self.sym.actions[key[0]]
            env = dict(zip(self.action_templates[key[0]][0], key[1], strict=True))
            lits = effect_literals(a.effect, env, self.sym)
            if lits is not None:
                atoms = lits[0]
            else:  # conditional effects: everything it may add (lowering rejects them anyway)
                atoms = sorted(_may_add(a.effect, env, self.sym))
            adds = self.adds[key] = [_split(x) for x in atoms]
        return adds

    # -- methods ------------------------------------------------------------------------------------
    def own_templates(self, m: M.Method) -> list[_Template]:
        """The literals every binding of a method must make possible: its precondition and constraints
        and the preconditions of its primitive subtasks (in the method's variables)."""
        got = self.own.get(id(m))
        if got is None:
            got = []
            self._templates(m.precondition, got)
            self._templates(m.network.constraints, got)
            for st in m.network.subtasks:
                if st.call.name.key in self.sym.actions:
                    got.extend(self._call_templates(st.call))
            self.own[id(m)] = got
        return got

    def _call_templates(self, call: M.Call) -> list[_Template]:
        names, acts = self.action_templates[call.name.key]
        rename = {n: t.key for n, t in zip(names, call.args, strict=True)}
        return [(pred, tuple(rename.get(x, x) for x in terms), neg) for pred, terms, neg in acts]

    def start_templates(self, m: M.Method) -> list[_Template]:
        """The literals that must hold before the first action below a method binding: its precondition
        and constraints and, when one subtask comes first, that subtask's own start literals."""
        got = self.starts.get(id(m))
        if got is None:
            got = []
            self._templates(m.precondition, got)
            self._templates(m.network.constraints, got)
            first = _first_subtask(m.network)
            if first is not None:
                call = m.network.subtasks[first].call
                if call.name.key in self.sym.actions:
                    got.extend(self._call_templates(call))
                else:
                    got.extend(_substitute(self.task_start_needs(call.name.key), tuple(a.key for a in call.args)))
            self.starts[id(m)] = got
        return got

    def task_needs(self, task: str) -> tuple[_Template, ...]:
        """The literals every method of a compound task requires over the task's own arguments, with
        terms ``#i`` for argument i - a necessary condition for any instance to decompose."""
        got = self.needs.get(task)
        if got is None:
            got = self.needs[task] = _common(self.sym.methods.get(task, []), self.own_templates)
        return got

    def task_start_needs(self, task: str) -> tuple[_Template, ...]:
        """Like :meth:`task_needs`, for the literals that hold before the task's first action."""
        got = self.start_needs.get(task, False)
        if got is None:  # asked again while computing it (a task that starts with itself): no literals
            return ()
        if got is False:
            self.start_needs[task] = None
            got = self.start_needs[task] = _common(self.sym.methods.get(task, []), self.start_templates)
        return got  # type: ignore[return-value]

    def plan(self, m: M.Method, full: bool = True) -> _MethodPlan | None:
        """What a method's bindings need, computed once per method: the head's terms, the domains of the
        free variables (objects fitting every slot they fill), the literal templates checked as soon as
        their variables are bound, where each free variable's values come from, and the subtasks as
        (name, term keys). ``full``: every literal any subtask needs (for a fixed set of reachable atoms);
        otherwise only the start literals (while the reachable atoms grow). None: no binding."""
        got = self.plans.get((id(m), full), False)
        if got is not False:
            return got  # type: ignore[return-value]
        sym = self.sym
        assert m.task is not None
        types = {p.name.key: p.type_keys for p in m.params}
        head = tuple((t.key, t.is_variable, sym.objects_of(types.get(t.key, ("object",))) if t.is_variable else None)
                     for t in m.task.args)
        bound = {t.key for t in m.task.args if t.is_variable}
        domains: dict[str, set[str]] = {k: set(sym.objects_of(t)) for k, t in types.items() if k not in bound}
        later = list(self.own_templates(m))  # with ``full``, all of them; else only where they cannot change
        children: list[tuple[str, tuple[str, ...], bool]] = []
        for st in m.network.subtasks:
            target = sym.actions.get(st.call.name.key)
            params = target.params if target is not None else sym.tasks[st.call.name.key].params
            for term, p in zip(st.call.args, params, strict=True):
                if term.key in domains:
                    domains[term.key] &= sym.objects_of(p.type_keys)
            terms = tuple(a.key for a in st.call.args)
            if target is None:
                later.extend(_substitute(self.task_needs(st.call.name.key), terms))
            children.append((st.call.name.key, terms, target is not None))
        templates = later if full else self.start_templates(m) + [self._where_static(t) for t in later]
        plan: _MethodPlan | None = None
        if all(domains.values()) or not domains:
            order, generators = _binding_order(domains, bound, templates if REACHABILITY else [], self.reach.fanout)
            position = {k: i for i, k in enumerate(order)}
            at_level: list[list[_Template]] = [[] for _ in range(len(order) + 1)]
            for t in dict.fromkeys(templates):
                vars_ = [x for x in t[1] if x in position]
                at_level[max((position[x] + 1 for x in vars_), default=0)].append(t)
            # primitive subtasks first: a binding whose action cannot apply is dropped before any compound
            # subtask is queued for expansion
            ordered_children = sorted(range(len(children)), key=lambda i: not children[i][2])
            # compound subtasks are looked ahead (is any decomposition possible at all?) as soon as their
            # variables are bound
            lookahead: list[list[tuple[str, tuple[str, ...]]]] = [[] for _ in range(len(order) + 1)]
            for name, terms, is_action in children:
                if not is_action and full:
                    lookahead[max((position[x] + 1 for x in terms if x in position), default=0)].append((name, terms))
            plan = _MethodPlan(m, head, order, tuple(tuple(sorted(domains[k])) for k in order),
                               tuple(frozenset(domains[k]) for k in order), generators,
                               tuple(tuple(x) for x in at_level), tuple(children), tuple(ordered_children),
                               tuple(tuple(x) for x in lookahead))
        self.plans[(id(m), full)] = plan
        return plan

    def feasible(self, key: Key, depth: int) -> bool:
        """False only when no method of the task instance has a binding that passes the checks and
        whose actions can apply (looked ahead ``LOOKAHEAD`` levels; deeper, or on a recursive cycle,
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

    def bindings(self, m: M.Method, args: tuple[str, ...], depth: int = 0, full: bool = True) -> list[Env]:
        plan = self.plan(m, full)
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
        values = self.reach.values
        look = plan.lookahead

        def ahead(i: int) -> bool:
            get = env.get
            return all(feasible((name, tuple([get(a, a) for a in terms])), depth) for name, terms in look[i])

        if not all(ok(t, env) for t in plan.at_level[0]) or (look[0] and not ahead(0)):
            return []
        out: list[Env] = []
        order, choices, allowed_, generators, at_level = plan.order, plan.choices, plan.allowed, plan.generators, \
            plan.at_level
        n = len(order)

        def extend(i: int) -> None:
            if i == n:
                out.append(dict(env))
                return
            k = order[i]
            level = at_level[i + 1]
            check = bool(look[i + 1])
            gen = generators[i]
            if gen is None:
                candidates: Iterable[str] = choices[i]
            else:
                pred, positions, terms, free = gen
                allowed = allowed_[i]
                candidates = sorted(v for v in values(pred, positions, tuple([env.get(x, x) for x in terms]), free)
                                    if v in allowed)
            for v in candidates:
                env[k] = v
                if all(ok(t, env) for t in level) and (not check or ahead(i + 1)):
                    extend(i + 1)
            env.pop(k, None)

        extend(0)
        return out

    def ground(self, net: M.Network) -> Grounding:
        """Grow the reachable atoms (:meth:`relax`), ground against them (:meth:`_pass`), and ground again
        while the atoms the kept actions can reach are fewer than those it was ground against."""
        if REACHABILITY:
            self.relax(net)
        passes = 0
        while True:
            passes += 1
            got = self._pass(net)
            if self.too_big or not REACHABILITY:
                return got
            kept = sorted(got.actions & ({c for insts in got.methods.values() for mi in insts for c in mi.children}
                                         | set(got.root)))
            atoms = closure(self.init_keys, [(self.preconditions(k), self.additions(k)) for k in kept])
            if not self._uses(got, kept, self.reach.atoms - atoms):  # grounding again would give the same
                got.passes = passes
                return got
            self.reach = Reachable(atoms)
            self.action_cache.clear()
            self.feasible_cache.clear()

    def _uses(self, got: Grounding, actions: list[Key], atoms: set[tuple[str, tuple[str, ...]]]) -> bool:
        """Does a kept action or method instance need one of these atoms? If not, grounding against the
        reachable atoms without them keeps exactly the same instances."""
        if not atoms:
            return False
        if any(a in atoms for k in actions for a in self.preconditions(k)):
            return True
        for insts in got.methods.values():
            for mi in insts:
                plan = self.plan(mi.method)
                assert plan is not None
                get = mi.env.get
                for level in plan.at_level:
                    for pred, terms, negated in level:
                        if not negated and (pred, tuple([get(x, x) for x in terms])) in atoms:
                            return True
        return False

    def relax(self, net: M.Network) -> None:
        """The first over-approximation of the reachable atoms: explore top-down, keeping a binding when
        its start literals are reachable (what holds before the first action below it), and add what
        every reachable action adds. A "no" waits for the atom that would change it (``Reachable.woken``),
        so this is the least fixpoint: every atom some execution of a decomposition reaches is in it."""
        sym, reach = self.sym, self.reach
        seen: set[Key] = set()
        accepted: set[Key] = set()
        queue: deque[Key] = deque()

        rejected: set[Key] = set()  # actions asked again only when woken

        def visit(k: Key) -> None:
            if k[0] in sym.actions:
                if k not in accepted and k not in rejected:
                    reach.asker, asker = k, reach.asker
                    self.action_cache.pop(k, None)
                    if self.action_ok(k):
                        accepted.add(k)
                        for pred, args in self.additions(k):
                            reach.add(pred, args)
                    else:
                        rejected.add(k)
                    reach.asker = asker
            elif k not in seen:
                seen.add(k)
                queue.append(k)

        for st in net.subtasks:
            visit((st.call.name.key, tuple(a.key for a in st.call.args)))
        while queue:
            while queue:
                k = queue.popleft()
                reach.asker = k
                for m in sym.methods.get(k[0], []):
                    plan = self.plan(m, full=False)
                    if plan is None:
                        continue
                    for env in self.bindings(m, k[1], full=False):
                        get = env.get
                        for name, terms, _ in plan.children:
                            visit((name, tuple([get(a, a) for a in terms])))
            reach.asker = None
            # woken actions first, until they wake no more actions: the tasks then ask again only once,
            # with everything those actions add
            tasks: set[Key] = set()
            woken = reach.take_woken()
            while woken:
                for w in sorted(woken, key=repr):
                    if w in seen:
                        tasks.add(w)
                    else:
                        rejected.discard(w)
                        visit(w)  # type: ignore[arg-type]
                woken = reach.take_woken()
            queue.extend(sorted(tasks))
        self.action_cache.clear()

    def _pass(self, net: M.Network) -> Grounding:
        sym = self.sym
        root: list[Key] = [(st.call.name.key, tuple(a.key for a in st.call.args)) for st in net.subtasks]
        explored: dict[Key, list[MethodInstance]] = {}
        actions: set[Key] = set()
        queue: deque[Key] = deque()
        n_methods = 0

        def visit(k: Key) -> bool:
            if k[0] in sym.actions:
                if k in actions:
                    return True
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


_SPECIAL = frozenset(("=", "sortof", "static"))


def _conjunction_of_literals(f: M.Formula | None) -> bool:
    if f is None or isinstance(f, M.Atom):
        return True
    if isinstance(f, M.Compound):
        if f.op == "not":
            return isinstance(f.parts[0], M.Atom)
        return f.op == "and" and all(_conjunction_of_literals(p) for p in f.parts)
    return False


def _split(ground: str) -> tuple[str, tuple[str, ...]]:
    pred, *args = ground[1:-1].split(" ")
    return pred, tuple(args)


def _may_add(f: M.Formula | None, env: Env, sym: Symbols) -> set[str]:
    """Every atom an effect adds under some condition."""
    if isinstance(f, M.Atom):
        return {ground_atom(f, env)}
    if isinstance(f, M.Compound) and f.op in ("and", "when"):
        return set().union(*(_may_add(p, env, sym) for p in (f.parts[1:] if f.op == "when" else f.parts)))
    if isinstance(f, M.Quantified) and f.op == "forall":
        return set().union(*(_may_add(f.body, e, sym) for e in bindings_of(f.variables, sym, env)))
    return set()


def _first_subtask(net: M.Network) -> int | None:
    """The subtask every other one comes after, if any."""
    n = len(net.subtasks)
    if n == 1 or (n and net.ordered):
        return 0
    index = {st.id.key: i for i, st in enumerate(net.subtasks) if st.id is not None}
    after: dict[int, set[int]] = {}
    for o in net.ordering:
        if o.before.key in index and o.after.key in index:
            after.setdefault(index[o.before.key], set()).add(index[o.after.key])
    for i in range(n):
        seen, todo = {i}, [i]
        while todo:
            for j in after.get(todo.pop(), ()):
                if j not in seen:
                    seen.add(j)
                    todo.append(j)
        if len(seen) == n:
            return i
    return None


def _common(methods: list[M.Method], templates: Callable[[M.Method], list[_Template]]) -> tuple[_Template, ...]:
    """The templates over a task's arguments (``#i``) that every one of its methods has."""
    common: set[_Template] | None = None
    for m in methods:
        assert m.task is not None
        position: dict[str, str] = {}
        for i, t in enumerate(m.task.args):
            if t.is_variable:
                position.setdefault(t.key, f"#{i}")
        mine = {(pred, tuple(position.get(x, x) for x in terms), neg) for pred, terms, neg in templates(m)
                if pred != "sortof" and all(x in position or not x.startswith("?") for x in terms)}
        common = mine if common is None else common & mine
    return tuple(sorted(common or ()))


def _substitute(templates: tuple[_Template, ...], terms: tuple[str, ...]) -> list[_Template]:
    return [(pred, tuple(terms[int(x[1:])] if x.startswith("#") else x for x in ts), neg)
            for pred, ts, neg in templates]


def _binding_order(domains: dict[str, set[str]], bound: set[str], templates: list[_Template],
                   fanout: Callable[[str, tuple[int, ...], int], float]) -> tuple[tuple[str, ...],
                                                                                  tuple[_Generator | None, ...]]:
    """Bind next the variable with the fewest expected values: one that fills the last open slot of a
    positive literal takes its values from the reachable atoms (``fanout``: how many per binding of the
    other slots, on average), any other one ranges over the objects of its type."""
    atoms = [(pred, terms) for pred, terms, neg in templates if not neg and pred not in _SPECIAL]
    known = set(bound)
    order: list[str] = []
    generators: list[_Generator | None] = []
    left = sorted(domains)
    while left:
        best: tuple[float, str, _Generator | None] | None = None
        for v in left:
            pick: tuple[float, str, _Generator | None] = (float(len(domains[v])), v, None)
            for pred, terms in atoms:
                if v in terms and all(x == v or x in known or not x.startswith("?") for x in terms):
                    free = terms.index(v)
                    positions = tuple(i for i, x in enumerate(terms) if x != v)
                    cost = fanout(pred, positions, free)
                    if cost < pick[0] or pick[2] is None:
                        pick = (cost, v, (pred, positions, tuple(terms[i] for i in positions), free))
            if best is None or pick[:2] < best[:2]:
                best = pick
        assert best is not None
        order.append(best[1])
        generators.append(best[2])
        known.add(best[1])
        left.remove(best[1])
    return tuple(order), tuple(generators)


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
