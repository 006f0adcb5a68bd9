"""Extract the scheduling :class:`Problem` from a compiled AoG, optionally from an intermediate state.

Sub-tasks are the And nodes with ``subtask=True``; a terminal under none of them is a sub-task of
its own. For agent v a sub-task lasts the sum of its actions' durations for v plus the travel
between the stations of consecutive actions (layout distances / v's speed), each part rounded to
ticks (travel up, as the world walks). Its agents are those that may do all of its actions. Causal
pre-conditions are the fluents its actions need that it does not produce itself; fluents naming an
agent (``(hand-empty robot)``, ``(holding ?agent x)``) are that agent's own and are not ordered
across sub-tasks - instead every sub-task must leave its agent's hand empty (so one agent at a time
holding one object follows from one sub-task at a time per agent). A needed fluent that does not
hold yet orders the sub-task after every sub-task producing it (and requires one of them); a
sub-task that would undo a fluent another one needs is ordered after that one (conservative). The
goal is a constraint: one of its literal's makers is present (or it holds now and no breaker is),
breakers before makers. Temporal ``order`` edges between two nodes order every sub-task below the
first before every sub-task below the second. Exclusive resources are the *tools* of a sub-task:
objects its actions mention but never change (``knife1``). A committed sub-task's need that does not
hold now becomes a :class:`Wait`: its end waits for the producers.
"""

from __future__ import annotations

from collections.abc import Sequence

from xcook.compiler import ir
from xcook.compiler.causal import hand_left_full, subtask_actions
from xcook.compiler.layout import Grid, bfs
from xcook.diagnostics import Diagnostic, Kind, Span, XcookError
from xcook.solvers.problem import TICKS_PER_SECOND, Goal, Option, Problem, Task, Wait, ticks, walk_ticks
from xcook.solvers.state import Commitment, WorldState

Literal = tuple[str, bool]


def _span(node: ir.Terminal | ir.AndNode | ir.OrNode) -> Span | None:
    return Span(node.source.path, node.source.line, node.source.col) if node.source else None


def _error(kind: Kind, message: str, node: ir.Terminal | ir.AndNode | ir.OrNode) -> XcookError:
    return XcookError(Diagnostic(kind, message, _span(node)))


class _Walk:
    """One pass over the AoG tree collecting sub-tasks, order edges and Or options."""

    def __init__(self, aog: ir.AoG, scale: int) -> None:
        self.aog, self.scale = aog, scale
        self.agent_names = {a.name for a in aog.agents}
        self.speed = {a.name: a.speed for a in aog.agents}
        self.tasks: list[Task] = []
        self.needs: dict[str, dict[str, bool]] = {}
        self.effects: dict[str, dict[str, bool]] = {}
        self.options: list[Option] = []
        self.order: list[tuple[str, str]] = []
        self.below: dict[str, list[str]] = {}
        self.terms: dict[str, list[ir.Terminal]] = {}
        self.inherited: dict[str, tuple[str, ...]] = {}
        self.units: dict[str, list[str]] = {}  # sub-task id -> its steps' task ids
        self.capacity = {st.name: st.capacity for st in aog.layout.stations if st.capacity is not None}

    def visit(self, node_id: str, option: str | None, inherited: tuple[str, ...]) -> list[str]:
        node = self.aog.node(node_id)
        if isinstance(node, ir.Terminal):
            found = self.task(node, [node], option, inherited)
        elif isinstance(node, ir.OrNode):
            found = []
            for child in node.children:
                opt = Option(id=f"{node.id}/{child}", or_node=node.id, child=child, parent=option)
                self.options.append(opt)
                found += self.visit(child, opt.id, inherited)
        elif node.subtask:
            found = self.task(node, subtask_actions(self.aog, node), option, inherited + tuple(node.pre))
        else:
            found = []
            for child in node.children:
                found += self.visit(child, option, inherited + tuple(node.pre))
            for a, b in node.order:
                self.order += [(x, y) for x in self.below[a] for y in self.below[b]]
        self.below[node_id] = found
        return found

    def private(self, atom: str) -> bool:
        return any(arg in self.agent_names or arg == ir.AGENT for arg in ir.atom_parts(atom)[1:])

    def task(self, node: ir.Terminal | ir.AndNode, terms: list[ir.Terminal], option: str | None,
             inherited: tuple[str, ...]) -> list[str]:
        """The sub-task's steps as tasks (one task when it has a single step); returns their ids."""
        agents = [a.name for a in self.aog.agents if all(a.name in t.agents for t in terms)]
        if not agents:
            raise _error(Kind.STATION_UNREACHABLE,
                         f"no single agent can perform every action of sub-task '{node.label}'", node)
        able = [v for v in agents if self.simulate(node, terms, v, [], whole=True)[0] is not None]
        if not able:
            raise _error(Kind.STATION_UNREACHABLE,
                         f"no agent can walk between the stations of sub-task '{node.label}'", node)
        changed = {arg for t in terms for a in [*t.add, *t.delete] for arg in ir.atom_parts(a)[1:]}
        parts = self.split(node, terms, able[0], changed)
        ids: list[str] = []
        key_all = tuple(tok for t in terms for tok in (t.action, *t.args, "|"))
        for k, (lo, hi) in enumerate(parts):
            tid = node.id if len(parts) == 1 else f"{node.id}.{k + 1}"
            chunk = terms[lo:hi]
            duration: dict[str, int] = {}
            needs: dict[str, bool] = {a: True for a in inherited} if k == 0 else {}
            effects: dict[str, bool] = {}
            for v in able:
                d, v_needs, v_effects = self.simulate(node, chunk, v, terms[:lo])
                assert d is not None
                if not duration:  # the public (agent-free) fluents are the same for every performer
                    needs.update({a: val for a, val in v_needs.items() if not self.private(a)})
                    effects = {a: val for a, val in v_effects.items() if not self.private(a)}
                duration[v] = d
            stations = [t.station for t in chunk if t.station is not None]
            passive = chunk[0].passive
            process = max(ticks(chunk[0].duration[v], self.scale) for v in able) if passive else 0
            if passive:
                duration = dict.fromkeys(duration, 0)
            tools = self.tools(chunk, needs, changed)
            key = key_all if k == 0 else (*key_all, f"#{k}")
            nodes = ((node.id,) if k == 0 and node.id not in [t.id for t in chunk] else ()) + tuple(t.id for t in chunk)
            cap = self.capacity.get(chunk[0].station or "") if passive else None
            self.tasks.append(Task(id=tid, label=node.label, duration=duration,
                                   start_station=stations[0] if stations else None,
                                   end_station=stations[-1] if stations else None, resources=tools,
                                   option=option, key=key, nodes=nodes, group=node.id if len(parts) > 1 else "",
                                   step=k, process=process, station_use=chunk[0].station if cap else None))
            self.needs[tid], self.effects[tid] = needs, effects
            self.terms[tid], self.inherited[tid] = chunk, inherited if k == 0 else ()
            ids.append(tid)
        self.order += list(zip(ids, ids[1:], strict=False))
        self.units[node.id] = ids
        return ids

    def tools(self, chunk: list[ir.Terminal], needs: dict[str, bool], changed: set[str]) -> frozenset[str]:
        """Objects the actions mention but the sub-task never changes (``knife1``): held while they run."""
        mentioned = {arg for t in chunk for arg in t.args} | {arg for a in needs for arg in ir.atom_parts(a)[1:]}
        return frozenset(o for o in mentioned - changed
                         if o in self.aog.objects and o not in self.agent_names and self.aog.objects[o] != "station")

    def split(self, node: ir.Terminal | ir.AndNode, terms: list[ir.Terminal], v: str,
              changed: set[str]) -> list[tuple[int, int]]:
        """Where the sub-task splits into steps: at a point where the agent's hand is empty, when the
        next actions need a fluent from outside the sub-task or hold other tools, and around every
        passive process. Returns (first, end) index ranges."""
        cuts = [0]
        state: set[str] = set()
        for i, t in enumerate(terms[:-1]):
            state = (state - {ir.bind_agent(a, v) for a in t.delete}) | {ir.bind_agent(a, v) for a in t.add}
            if not any(ir.atom_parts(f)[0] == "holding" and v in ir.atom_parts(f) for f in state):
                cuts.append(i + 1)
        chunks = [(a, b) for a, b in zip(cuts, [*cuts[1:], len(terms)], strict=True)]
        merged: list[tuple[int, int]] = []
        for lo, hi in chunks:
            if merged:
                plo, phi = merged[-1]
                a, b = terms[plo:phi], terms[lo:hi]
                _, needs_a, _ = self.simulate(node, a, v, terms[:plo])
                _, needs_b, _ = self.simulate(node, b, v, terms[:lo])
                outside = any(not self.private(f) for f in needs_b)
                passive = any(t.passive for t in a + b)
                if not outside and not passive and self.tools(a, needs_a, changed) == self.tools(b, needs_b, changed):
                    merged[-1] = (plo, hi)
                    continue
            merged.append((lo, hi))
        out: list[tuple[int, int]] = []  # a passive action is a step of its own
        for lo, hi in merged:
            for i in range(lo, hi):
                if terms[i].passive:
                    out += [(x, y) for x, y in ((lo, i), (i, i + 1)) if y > x]
                    lo = i + 1
            if hi > lo:
                out.append((lo, hi))
        return out

    def tail(self, task_id: str, v: str, atom: str, value: bool) -> int:
        """Ticks from the start of the first action of ``task_id`` that needs ``atom`` = ``value`` (for
        agent v, not made earlier by the sub-task itself) to the sub-task's end, travel between those
        actions' stations included; the whole duration for a need inherited from above."""
        terms = self.terms[task_id]
        dist = self.aog.layout.distances.get(v, {})
        first = 0
        if atom not in self.inherited[task_id]:
            made: set[str] = set()
            for i, t in enumerate(terms):
                wanted = t.pre if value else t.pre_not
                if any(ir.bind_agent(a, v) == atom for a in wanted) and atom not in made:
                    first = i
                    break
                made |= {ir.bind_agent(a, v) for a in [*t.add, *t.delete]}
        total, here = 0, None
        for t in terms[first:]:
            if t.station is not None:
                if here is not None and here != t.station:
                    total += walk_ticks(dist[here][t.station], self.speed[v], self.scale)
                here = t.station
            total += ticks(t.duration[v], self.scale)
        return total

    def offset(self, task_id: str, v: str, terminal: str) -> int:
        """Ticks from the start of step ``task_id`` for agent v to the start of its action ``terminal``."""
        dist = self.aog.layout.distances.get(v, {})
        total, here = 0, None
        for t in self.terms[task_id]:
            if t.station is not None:
                if here is not None and here != t.station:
                    total += walk_ticks(dist[here][t.station], self.speed[v], self.scale)
                here = t.station
            if t.id == terminal:
                return total
            total += ticks(t.duration[v], self.scale)
        return 0

    def undoes(self, task_id: str, v: str, atom: str, value: bool) -> bool:
        """Whether the sub-task's own actions set ``atom`` away from ``value`` (pick removes the lettuce
        from the basket): then a need that no longer holds was used by the part already done."""
        for t in self.terms[task_id]:
            gone = t.delete if value else t.add
            if any(ir.bind_agent(a, v) == atom for a in gone):
                return True
        return False

    def simulate(self, node: ir.Terminal | ir.AndNode, terms: list[ir.Terminal], v: str,
                 before: list[ir.Terminal], whole: bool = False) -> tuple[int | None, dict[str, bool], dict[str, bool]]:
        """Duration for agent v of ``terms`` (after the sub-task's actions ``before``), the fluents they
        need from outside the sub-task and their net effects. A ``whole`` sub-task must end with the
        agent's hand empty."""
        dist = self.aog.layout.distances.get(v, {})
        total, here = 0, None
        needs: dict[str, bool] = {}
        made: dict[str, bool] = {}
        early: set[str] = {ir.bind_agent(a, v) for t in before for a in [*t.add, *t.delete]}
        for t in terms:
            if t.station is not None:
                if here is not None and here != t.station:
                    steps = dist.get(here, {}).get(t.station)
                    if steps is None:
                        return None, {}, {}
                    total += walk_ticks(steps, self.speed[v], self.scale)
                here = t.station
            total += ticks(t.duration[v], self.scale)
            for atoms, value in ((t.pre, True), (t.pre_not, False)):
                for a in atoms:
                    b = ir.bind_agent(a, v)
                    if b not in made and b not in early:
                        needs.setdefault(b, value)
            for a in t.delete:
                made[ir.bind_agent(a, v)] = False
            for a in t.add:
                made[ir.bind_agent(a, v)] = True
        if whole and hand_left_full(made, v):
            raise _error(Kind.UNSUPPORTED, f"sub-task '{node.label}' leaves {v}'s hand full; every sub-task "
                         "must end with the agent's hand empty", node)
        return total, needs, made


def _origin_travel(aog: ir.AoG, agent: ir.Agent, cell: tuple[int, int], scale: int) -> dict[str, int]:
    grid = Grid(rows=list(aog.layout.rows),
                station_cells={s.symbol: list(s.cells) for s in aog.layout.stations},
                start_cells={aog.layout.rows[a.start[0]][a.start[1]]: a.start for a in aog.agents})
    if not grid.is_floor(cell):
        raise XcookError(f"position {cell} of {agent.name} is not a floor cell of the layout", Kind.BAD_VALUE)
    dist = bfs(grid, [cell])
    out: dict[str, int] = {}
    work = aog.layout.work_cells.get(agent.name, {})
    for s in aog.layout.stations:
        cells = [work[s.name]] if s.name in work else s.access  # the cell the agent works from
        steps = [dist[c] for c in cells if c in dist]
        if steps:
            out[s.name] = walk_ticks(min(steps), agent.speed, scale)
    return out


def _require_tree(aog: ir.AoG) -> None:
    """The planner reads the AoG as a tree. HDDL input may share task instances between parents and
    close recursion with back-edges; unrolling those for planning is not implemented."""
    parents: set[str] = set()
    for n in aog.nodes:
        for child in getattr(n, "children", []):
            if child in parents:
                raise XcookError(f"{aog.name}: dp and cpsat need a tree-shaped AoG, but node {child} has several "
                                 "parents (HDDL task instances are shared; for an HDDL problem, "
                                 "`xcook plan --solver htn` searches its grounding instead)",
                                 Kind.UNSUPPORTED)
            parents.add(child)
    if aog.back_edges:
        a, b = aog.back_edges[0]
        raise XcookError(f"{aog.name}: dp and cpsat cannot plan over a recursive AoG (back-edge {a} -> {b}): they "
                         "need a finite tree of sub-tasks (for an HDDL problem, `xcook plan --solver htn` searches its "
                         "grounding instead)", Kind.UNSUPPORTED, a)


def _goals(aog: ir.AoG, walk: _Walk, producers: dict[Literal, list[str]], fluents: set[str]) -> tuple[Goal, ...]:
    """The goal literals with their makers and breakers among the open sub-tasks (an agent's own
    fluents, such as its hands, are left to the every-sub-task-ends-with-an-empty-hand rule)."""
    out = [Goal(fluent=a, value=val, makers=tuple(producers.get((a, val), [])),
                breakers=tuple(producers.get((a, not val), [])), holds=(a in fluents) == val)
           for atoms, val in ((aog.goal, True), (aog.goal_not, False)) for a in atoms if not walk.private(a)]
    never = [g.literal for g in out if not g.holds and not g.makers]
    if never:
        raise XcookError(f"{aog.name}: the goal cannot be reached: no branch of the AoG makes {', '.join(never)}",
                         Kind.PLAN)
    return tuple(out)


def problem_from_aog(aog: ir.AoG, state: WorldState | None = None, commitments: Sequence[Commitment] = (),
                     scale: int = TICKS_PER_SECOND) -> Problem:
    """The scheduling problem of ``aog`` from ``state`` (default: the initial state) with commitments."""
    _require_tree(aog)
    state = state or WorldState()
    walk = _Walk(aog, scale)
    walk.visit(aog.root, None, ())
    index = {t.id: t for t in walk.tasks}
    option_of = {o.id: o for o in walk.options}

    done: set[str] = set()
    for d in state.done:
        if d in walk.units:
            done.update(walk.units[d])
        elif d in index:
            done.add(d)
        else:
            raise XcookError(f"done sub-task '{d}' is not a sub-task of {aog.name}", Kind.BAD_VALUE)
    step_of = {t.id: u for u, terms in walk.terms.items() for t in terms}  # action -> its step
    running_action: dict[str, int] = {}  # step -> ticks from its start to the committed action's start
    resolved = []
    for com in commitments:  # a running action: its step runs, started that much earlier
        if com.subtask not in index and com.subtask not in walk.units and com.subtask in step_of:
            u = step_of[com.subtask]
            if com.agent in index[u].duration:
                running_action[u] = walk.offset(u, com.agent, com.subtask)
                com = com.model_copy(update={"subtask": u})
        resolved.append(com)
    commitments = resolved
    for com in commitments:  # a commitment to a later step: the steps before it are done
        if com.subtask in index and index[com.subtask].group:
            steps = walk.units[index[com.subtask].group]
            done.update(steps[:steps.index(com.subtask)])
    fluents = set(aog.init)
    if state.fluents is not None:
        fluents = set(state.fluents)
    else:
        for d in sorted(done, key=[t.id for t in walk.tasks].index):
            for a, val in walk.effects[d].items():
                (fluents.add if val else fluents.discard)(a)

    forced: set[str] = set()

    def force(opt: str | None) -> None:
        while opt is not None:
            forced.add(opt)
            opt = option_of[opt].parent

    for d in done:
        force(index[d].option)
    for or_node, child in state.choices.items():
        opt = f"{or_node}/{child}"
        if opt not in option_of:
            raise XcookError(f"choice {or_node} -> {child} is not an Or branch of {aog.name}", Kind.BAD_VALUE)
        force(opt)

    fixed: dict[str, tuple[str, int]] = {}
    for com in commitments:
        if com.subtask in walk.units:  # a whole sub-task: its first open step runs now
            com = com.model_copy(update={"subtask": next(
                (u for u in walk.units[com.subtask] if u not in done), com.subtask)})
        if com.subtask not in index or com.subtask in done:
            raise XcookError(f"commitment to '{com.subtask}', which is not an open sub-task", Kind.BAD_VALUE)
        if com.agent not in index[com.subtask].duration:
            raise XcookError(f"{com.agent} cannot do sub-task '{com.subtask}'", Kind.BAD_VALUE)
        if any(a == com.agent for a, _ in fixed.values()):
            raise XcookError(f"{com.agent} has more than one commitment", Kind.BAD_VALUE)
        fixed[com.subtask] = (com.agent, ticks(com.start, scale) - running_action.get(com.subtask, 0))
        force(index[com.subtask].option)

    def compatible(opt: str | None) -> bool:
        """No option of the same Or node as ``opt`` or of its ancestors' is decided otherwise."""
        while opt is not None:
            o = option_of[opt]
            if opt not in forced and any(f != opt and option_of[f].or_node == o.or_node for f in forced):
                return False
            opt = o.parent
        return True

    def lineage(opt: str | None) -> dict[str, str]:
        """Or node -> the option taken there on the way from the root to ``opt``."""
        out: dict[str, str] = {}
        while opt is not None:
            out[option_of[opt].or_node] = opt
            opt = option_of[opt].parent
        return out

    def exclusive(a: str, b: str) -> bool:
        """Tasks a and b lie under different options of one Or node: never both present."""
        one, two = lineage(index[a].option), lineage(index[b].option)
        return any(two.get(node, opt) != opt for node, opt in one.items())

    open_ids = [t.id for t in walk.tasks if t.id not in done]
    producers: dict[Literal, list[str]] = {}
    for tid in open_ids:
        for a, val in walk.effects[tid].items():
            producers.setdefault((a, val), []).append(tid)
    precedences: set[tuple[str, str]] = {(a, b) for a, b in walk.order if a not in done and b not in done}
    requires: list[tuple[str, tuple[str, ...]]] = []
    waits: list[Wait] = []
    inside: list[Wait] = []
    committed_subs = {index[f].sub: fixed[f][0] for f in fixed}
    for c in open_ids:
        for a, val in walk.needs[c].items():
            for d in producers.get((a, not val), []):
                if d != c:
                    precedences.add((c, d))
            if (a in fluents) == val:
                continue
            ps = tuple(p for p in producers.get((a, val), []) if p != c and index[p].sub != index[c].sub)
            if index[c].option is None or compatible(index[c].option):
                ps = tuple(p for p in ps if compatible(index[p].option))
            if c in fixed:
                agent = fixed[c][0]
                if walk.undoes(c, agent, a, val):
                    continue  # used by the part of the committed sub-task that is already done
                ps = tuple(p for p in ps if compatible(index[p].option))
                if not ps:
                    raise XcookError(f"committed sub-task '{index[c].label}' ({c}) needs "
                                     f"{'' if val else 'not '}{a}, which does not hold and no open sub-task "
                                     "makes true", Kind.PLAN, index[c].sub)  # (an AoG node: its position)
                waits.append(Wait(task=c, fluent=a, value=val, producers=ps, lag=walk.tail(c, agent, a, val)))
            elif not ps and index[c].option is None:
                raise XcookError(f"sub-task '{index[c].label}' ({index[c].sub}) needs {'' if val else 'not '}{a}, "
                                 "which does not hold and no open sub-task makes true", Kind.PLAN, index[c].sub)
            elif index[c].sub in committed_subs:  # a later step of a running sub-task
                inside.append(Wait(task=c, fluent=a, value=val, producers=ps, lag=0))
            if c not in fixed:
                precedences.update((p, c) for p in ps)
            if (c, ps) not in requires:
                requires.append((c, ps))
    goals = _goals(aog, walk, producers, fluents)
    for g in goals:
        precedences.update((b, m) for b in g.breakers for m in g.makers if b != m)
    # a precedence binds only tasks that are both present: between exclusive branches it is void (and
    # would make the order of all branches together cyclic: two methods of fetching the same plate)
    precedences = {(a, b) for a, b in precedences if b not in fixed and not exclusive(a, b)}

    travel: dict[str, dict[str, dict[str, int]]] = {}
    origin: dict[str, str] = {}
    for ag in aog.agents:
        rows = aog.layout.distances.get(ag.name, {})
        travel[ag.name] = {src: {dst: walk_ticks(steps, ag.speed, scale) for dst, steps in row.items()}
                           for src, row in rows.items()}
        if not aog.layout.rows:  # no kitchen (HDDL input): nothing to walk, every action is station-less
            travel[ag.name].setdefault("@start", {})
        pos = state.positions.get(ag.name, "@start")
        if isinstance(pos, str):
            if pos not in travel[ag.name]:
                raise XcookError(f"{ag.name} cannot be at '{pos}' (not a station it reaches)", Kind.BAD_VALUE)
            origin[ag.name] = pos
        else:
            key = f"@{pos[0]},{pos[1]}"
            travel[ag.name][key] = _origin_travel(aog, ag, (pos[0], pos[1]), scale)
            origin[ag.name] = key

    tree = {n.id: tuple(n.children) for n in aog.nodes if not isinstance(n, ir.Terminal)}
    return Problem(name=aog.name, agents=tuple(a.name for a in aog.agents),
                   tasks=tuple(index[t] for t in open_ids), travel=travel, origin=origin,
                   precedences=tuple(sorted(precedences)), requires=tuple(requires), waits=tuple(waits),
                   goals=goals, inside=tuple(inside),
                   options=tuple(walk.options), forced=frozenset(forced), fixed=fixed,
                   t0=ticks(state.time, scale), ticks_per_second=scale,
                   objects=frozenset(o for o, ty in aog.objects.items() if ty not in ("agent", "station")),
                   tree=tree, or_nodes=frozenset(n.id for n in aog.nodes if isinstance(n, ir.OrNode)),
                   root=aog.root, fluents=frozenset(fluents), done=frozenset(done), capacity=dict(walk.capacity))
