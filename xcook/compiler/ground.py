"""Pass 4: ground the task network against the problem's objects.

Starting from the root network, every task call is expanded by each method whose ``:task`` unifies
with it; a method's other parameters range over the objects of their types, filtered by its static
preconditions (fluents no action changes). A parameter of type agent that nothing binds is left to
the planner: it becomes the placeholder ``?agent``, and the sub-task's performer is chosen when
scheduling. A task instance met again on its own expansion path is a back-edge (recursion stays finite).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

from xcook.compiler import spec as S
from xcook.compiler.extensions import PHRASE_VARIABLE, acting_param
from xcook.compiler.ir import AGENT, atom
from xcook.compiler.probability import spec_shares
from xcook.compiler.resolve import Symbols, key
from xcook.diagnostics import Diagnostics, Kind, Span

MAX_NODES = 200_000


@dataclass
class GTerminal:
    action: str
    args: list[str]
    agents: list[str]
    duration: dict[str, float]
    station: str | None
    pre: list[str]
    pre_not: list[str]
    add: list[str]
    delete: list[str]
    span: Span | None
    passive: bool = False
    phrase: str | None = None


@dataclass
class GAnd:
    label: str
    task: str | None
    method: str | None
    children: list[GNode]
    order: list[tuple[int, int]]
    pre: list[str] = field(default_factory=list)
    pre_not: list[str] = field(default_factory=list)
    subtask: bool = False
    span: Span | None = None
    phrase: str | None = None


@dataclass
class GOr:
    label: str
    task: str
    children: list[GNode]
    probabilities: list[float]
    span: Span | None = None
    instance: tuple[str, tuple[str, ...]] = ("", ())
    phrase: str | None = None


@dataclass
class GRef:
    """A back-edge to the Or/And node of an ancestor task instance (recursion)."""

    instance: tuple[str, tuple[str, ...]]


GNode = GTerminal | GAnd | GOr | GRef


@dataclass
class Grounding:
    root: GAnd
    init: list[str]
    goal: list[str]
    goal_not: list[str]


class _Grounder:
    def __init__(self, spec: S.Spec, sym: Symbols, diags: Diagnostics) -> None:
        self.spec, self.sym, self.diags = spec, sym, diags
        self.init = {atom(key(lit.predicate), [key(a.name) for a in lit.args]) for lit in spec.problem.init}
        changed = {key(e.predicate) for a in spec.domain.actions for e in a.effect}
        self.static = {k for k in sym.predicates if k not in changed}
        self.count = 0
        self.reported: set[tuple[str, tuple[str, ...]]] = set()

    # -- literals -----------------------------------------------------------------------------------
    def _bind(self, term: S.Term, env: dict[str, str]) -> str:
        k = key(term.name)
        return env.get(k, k) if term.is_variable else k

    def literals(self, lits: list[S.Literal], env: dict[str, str]) -> tuple[list[str], list[str], bool | None]:
        """Ground literals: positive atoms, negative atoms, and False when an equality fails."""
        pos: list[str] = []
        neg: list[str] = []
        for lit in lits:
            args = [self._bind(a, env) for a in lit.args]
            if lit.predicate == "=":
                if AGENT in args:
                    continue  # equality on the free agent is applied to the agent set
                if (args[0] == args[1]) == lit.negated:
                    return pos, neg, False
                continue
            (neg if lit.negated else pos).append(atom(key(lit.predicate), args))
        return pos, neg, None

    def static_ok(self, lits: list[S.Literal], env: dict[str, str]) -> bool:
        pos, neg, failed = self.literals([lit for lit in lits if key(lit.predicate) in self.static or
                                          lit.predicate == "="], env)
        if failed is False:
            return False
        return all(a in self.init for a in pos if AGENT not in a) and not any(a in self.init for a in neg)

    # -- expansion ----------------------------------------------------------------------------------
    def call(self, call: S.Call, env: dict[str, str], path: tuple[tuple[str, tuple[str, ...]], ...]) -> GNode | None:
        self.count += 1
        if self.count > MAX_NODES:
            if ("", ()) not in self.reported:
                self.reported.add(("", ()))
                self.diags.error(Kind.ENDLESS_RECURSION,
                                 f"grounding exceeds {MAX_NODES} nodes; the task network is too large", call.span)
            return None
        name = key(call.name)
        args = tuple(self._bind(a, env) for a in call.args)
        if name in self.sym.actions:
            return self.terminal(self.sym.actions[name], list(args), call.span)
        instance = (name, args)
        if instance in path:
            return GRef(instance)
        branches: list[tuple[GAnd, float | None, S.Method]] = []
        for m in self.sym.methods.get(name, []):
            for menv in self.method_bindings(m, args):
                node = self.method(m, menv, (*path, instance), call.span)
                if node is not None:
                    branches.append((node, m.probability, m))
        label = " ".join([call.name, *args])
        if not branches:
            if instance not in self.reported:
                self.reported.add(instance)
                self.diags.error(Kind.NO_METHOD, f"no method of task '{call.name}' applies to ({label})", call.span)
            return None
        task = self.sym.tasks.get(name)
        phrase = None
        if task is not None and task.phrase is not None:
            phrase = ground_phrase(task.phrase, {key(p.name): a for p, a in zip(task.parameters, args, strict=False)})
        if len(branches) == 1:
            only = branches[0][0]
            only.task = name
            only.phrase = only.phrase or phrase
            return only
        for b in branches:
            b[0].phrase = b[0].phrase or phrase
        return GOr(label=label, task=name, children=[b[0] for b in branches],
                   probabilities=spec_shares([(m.name, p) for _, p, m in branches]), span=call.span,
                   instance=instance, phrase=phrase)

    def method_bindings(self, m: S.Method, args: tuple[str, ...]) -> list[dict[str, str]]:
        env: dict[str, str] = {}
        for term, value in zip(m.task.args, args, strict=False):
            k = key(term.name)
            if term.is_variable:
                if env.get(k, value) != value:
                    return []
                env[k] = value
            elif k != value:
                return []
        free = [p for p in m.parameters if key(p.name) not in env]
        domains: list[list[str]] = []
        for p in free:
            if key(p.type) == "agent":  # left to the planner (a subtype of agent is enumerated)
                domains.append([AGENT])
            else:
                domains.append(self.sym.objects_of(key(p.type)))
        out = []
        for values in itertools.product(*domains):
            menv = {**env, **{key(p.name): v for p, v in zip(free, values, strict=True)}}
            if self.static_ok(m.precondition, menv):
                out.append(menv)
        return out

    def method(self, m: S.Method, env: dict[str, str], path: tuple[tuple[str, tuple[str, ...]], ...],
               span: Span | None) -> GAnd | None:
        children: list[GNode] = []
        index: dict[str, int] = {}
        for st in m.subtasks:
            child = self.call(st.task, env, path)
            if child is None:
                return None
            if st.id is not None:
                index[key(st.id)] = len(children)
            children.append(child)
        order = _order(m.ordered, len(children), [(key(o.before), key(o.after)) for o in m.ordering], index)
        pos, neg, _ = self.literals([lit for lit in m.precondition if key(lit.predicate) not in self.static], env)
        shown = [env.get(key(p.name), key(p.name)) for p in m.parameters if env.get(key(p.name)) != AGENT]
        subtask = m.subtask or (bool(children) and all(isinstance(c, GTerminal) for c in children))
        return GAnd(label=" ".join([m.name, *shown]), task=None, method=key(m.name), children=children, order=order,
                    pre=pos, pre_not=neg, subtask=subtask, span=m.span,
                    phrase=ground_phrase(m.phrase, env) if m.phrase is not None else None)

    def terminal(self, action: S.Action, args: list[str], span: Span | None) -> GTerminal | None:
        env = {key(p.name): a for p, a in zip(action.parameters, args, strict=True)}
        actor = acting_param(action, self.sym)
        actor_value = env.get(key(actor.name), AGENT) if actor else AGENT
        agents = [a.name for a in self.spec.problem.agents]
        if action.agents is not None:
            agents = [a for a in agents if key(a) in {key(x) for x in action.agents}]
        if actor_value != AGENT:
            agents = [a for a in agents if key(a) == actor_value]
        for lit in action.precondition:
            if lit.predicate == "=" and any(self._bind(t, env) == AGENT for t in lit.args):
                other = next((self._bind(t, env) for t in lit.args if self._bind(t, env) != AGENT), AGENT)
                agents = [a for a in agents if (key(a) == other) != lit.negated]
        pre, pre_not, failed = self.literals(action.precondition, env)
        add, delete, _ = self.literals(action.effect, env)
        if failed is False:
            return None
        station = self._bind(action.location, env) if action.location is not None else None
        given = {key(name): seconds for name, seconds in action.duration.items()}
        duration = {key(a): given.get(key(a), given.get("*", 0.0)) for a in agents}
        return GTerminal(action=key(action.name), args=args, agents=[key(a) for a in agents], duration=duration,
                         station=station, pre=pre, pre_not=pre_not, add=add, delete=delete, span=span,
                         passive=action.passive,
                         phrase=ground_phrase(action.phrase, env) if action.phrase is not None else None)


def ground_phrase(template: str, env: dict[str, str]) -> str:
    """``"cut ?l on the board"`` with ``?l = lettuce1`` -> ``"cut {lettuce1} on the board"``: objects in
    braces, for the explanations to name (``{?agent}``: the agent the planner picks)."""
    return PHRASE_VARIABLE.sub(lambda m: "{" + env.get(key(m.group()), key(m.group())) + "}", template)


def _order(ordered: bool, n: int, pairs: list[tuple[str, str]], index: dict[str, int]) -> list[tuple[int, int]]:
    if ordered:
        return [(i, i + 1) for i in range(n - 1)]
    return [(index[a], index[b]) for a, b in pairs if a in index and b in index]


def ground(spec: S.Spec, sym: Symbols, diags: Diagnostics) -> Grounding:
    g = _Grounder(spec, sym, diags)
    net = spec.problem.htn or S.TaskNetwork()
    env = {key(p.name): AGENT for p in net.parameters if sym.is_subtype(key(p.type), "agent")}
    children: list[GNode] = []
    index: dict[str, int] = {}
    for st in net.subtasks:
        child = g.call(st.task, env, ())
        if child is not None:
            if st.id is not None:
                index[key(st.id)] = len(children)
            children.append(child)
    order = _order(net.ordered, len(children), [(key(o.before), key(o.after)) for o in net.ordering], index)
    root = GAnd(label=spec.problem.name, task=None, method=None, children=children, order=order,
                subtask=bool(children) and all(isinstance(c, GTerminal) for c in children), span=net.span)
    goal_pos, goal_neg, _ = g.literals(spec.problem.goal, {})
    return Grounding(root=root, init=sorted(g.init), goal=goal_pos, goal_not=goal_neg)
