"""Replaying a recorded log: the human mind inference over what a person actually did.

The recorded trajectory is taken as it happened (positions are placed, not simulated). Each tick,
the candidate sub-tasks of the inferred player come from the spec's AoG and the recorded state,
and the runtime's engine, :class:`~xcook.runtime.inference.Inference`, folds in an
:class:`~xcook.runtime.inference.Observation` of what was recorded (position, facing, held object,
running action, interactions, the explanations the log's messages gave). Two sources of candidates:

* **terminal events** (logs written by ``xcook run``): the run's :class:`~xcook.runtime.world.World`
  is rebuilt from the recorded action starts and ends and positions, and each record is replayed on
  the state the run inferred on, with what the run fed its engine, its robot mind (over the logged
  plans) and its timing policy: :func:`~xcook.runtime.inference.observe_agent`,
  :func:`~xcook.runtime.inference.candidates`, the header's parameters, seed and condition. So the
  replay's explanation decisions are the run's;
* **held objects and station kinds** (imported logs, e.g. Overcooked, whose events name stations, not
  terminals): each AoG sub-task is read as a *template*, the sequence of stations its actions
  happen at and what the agent holds before each; a template is a candidate when what the player
  holds matches one of its steps and the recorded objects allow the step (a pot that is not full
  for an ingredient; a cooking or ready soup for a dish, or where cooking starts by hand (2020
  rules) a pot with ingredients; an idle pot with ingredients to start; an object on a counter to
  pick up), and its target is that step's station. Templates keep their identity across steps, so the posterior
  carries the sub-task the player is in from one interaction to the next. Their prior weights come
  from a model's :class:`~xcook.evaluation.model.LayoutTables` (:func:`with_priors`), which
  :func:`fit_tables` counts on train logs.

Per tick the result has the posterior over candidates and ``next_target``: the probability of
each station kind being the target of the player's next interaction.
"""

from __future__ import annotations

import time
from collections import Counter
from collections.abc import Iterator
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from xcook.compiler import ir
from xcook.compiler.pipeline import compile_file
from xcook.diagnostics import Kind, XcookError
from xcook.evaluation.baselines import (
    Track,
    by_layout,
    count_transitions,
    floored,
    kind_distances,
    tracks_of,
    transition_table,
)
from xcook.evaluation.calibration import fit_sharpness, sharpen_row
from xcook.evaluation.evaluate import folds_by_trial
from xcook.evaluation.habits import fit_strength, with_habits
from xcook.evaluation.model import LayoutTables, Model, Transition
from xcook.logs.schema import Log, Tick
from xcook.runtime.explain import CONDITIONS, Signals, TimingPolicy, human_parse_graph, make_policy
from xcook.runtime.inference import (
    Candidate,
    Inference,
    Observation,
    Posterior,
    candidates,
    interacted,
    observe_agent,
)
from xcook.runtime.mind import RobotMind
from xcook.runtime.params import Params
from xcook.runtime.sampling import make_sampler
from xcook.runtime.tasks import build_task_model
from xcook.runtime.world import Event, Kitchen, World
from xcook.solvers.schedule import Schedule

HOLD_AFTER = {"place": None, "put-in-pot": None, "deliver": None, "scoop": "soup", "start-cook": None}
NOT_INTERACTIVE = frozenset({"cook"})  # 2019 rules: the pot starts cooking by itself
START_COOK = "start-cook"  # 2020 rules: a player starts it (an interaction with the pot, empty-handed)
OFF = "off:"  # off-task candidates (Params.off_task): an interaction with a station kind outside the sub-tasks


@dataclass(frozen=True)
class Step:
    station: str
    kind: str  # station kind
    action: str
    held: str | None  # what the agent holds before the step (object type)


@dataclass(frozen=True)
class Template:
    id: str
    label: str
    steps: tuple[Step, ...]
    terminals: frozenset[str] = frozenset()
    agents: frozenset[str] = frozenset()  # who can carry it out (the AoG's agents of its actions)


def templates(aog: ir.AoG, station_kinds: dict[str, str]) -> list[Template]:
    """The AoG's sub-tasks as station sequences, one per distinct (method, stations)."""
    tasks = build_task_model(aog)
    seen: dict[tuple[str, tuple[Step, ...]], Template] = {}
    for st in tasks.subtasks.values():
        held: str | None = None
        steps = []
        for tid in st.terminals:
            term = tasks.terminal(tid)
            if term.action in NOT_INTERACTIVE or term.station is None:
                continue
            steps.append(Step(term.station, station_kinds.get(term.station, term.station), term.action, held))
            if term.action == "pick":
                obj = next((a for a in term.args if a in aog.objects), None)
                held = aog.objects.get(obj, obj) if obj else None
            else:
                held = HOLD_AFTER.get(term.action, held)
        if not steps:
            continue
        method = st.label.split(" ")[0]
        key = (method, tuple(steps))
        if key not in seen:
            stations = ">".join(s.station for s in steps)
            seen[key] = Template(f"{method}[{stations}]", f"{method} ({stations})", tuple(steps),
                                 frozenset(st.terminals), frozenset(st.agents))
        else:
            old = seen[key]
            seen[key] = Template(old.id, old.label, old.steps, old.terminals, old.agents | st.agents)
    return list(seen.values())


@dataclass
class TemplateCandidates:
    """Candidates of a player from what it holds and the recorded objects (imported logs)."""

    templates: list[Template]
    station_cells: dict[str, list[tuple[int, int]]]
    explicit_cook: bool = field(init=False)  # 2020 rules: cooking starts by an interaction (a template's step)

    def __post_init__(self) -> None:
        self.explicit_cook = any(step.action == START_COOK for tpl in self.templates for step in tpl.steps)

    def __call__(self, held: str | None, objects: dict[str, str], agent: str | None = None,
                 coming: int = 0) -> tuple[list[Candidate], dict[str, str]]:
        """The candidates, and for those whose step's precondition does not hold yet, why (the
        blocked action: a person often walks to the pot before the soup is on, so they stay
        candidates, down-weighted)."""
        out: list[Candidate] = []
        blocked: dict[str, str] = {}
        for tpl in self.templates:
            if agent is not None and tpl.agents and agent not in tpl.agents:
                continue  # the layout keeps this player from it (forced coordination)
            for k, step in enumerate(tpl.steps):
                if step.held == held:
                    out.append(Candidate(tpl.id, tpl.label, step.station, tpl.terminals))
                    nxt = tpl.steps[k + 1] if k + 1 < len(tpl.steps) else None
                    # blocked: this step cannot happen yet, or the pot step after it cannot
                    if not self._allowed(step, nxt, objects, coming):
                        blocked[tpl.id] = step.action
                    elif nxt is not None and nxt.kind == "pot" and not self._allowed(nxt, None, objects, coming):
                        blocked[tpl.id] = nxt.action
                    break
        return out, blocked

    def _allowed(self, step: Step, nxt: Step | None, objects: dict[str, str], coming: int = 0) -> bool:
        """``coming``: ingredients the other players carry, counted as on their way into the pot (the
        partner's held object is part of the joint state a person plans with)."""
        cells = [f"{r},{c}" for r, c in self.station_cells.get(step.station, [])]
        if step.action == "pick" and step.kind == "counter":  # something of the right type lies there
            want = nxt.held if nxt is not None and nxt.action in ("put-in-pot", "scoop") else None
            return want is None or any(objects.get(c, "").split(":")[0] == want for c in cells)
        soups = [_soup(objects.get(c)) for c in cells]
        if step.action == "put-in-pot":  # a pot with room for an ingredient
            return any(s is None or (s[1] == "idle" and s[0] + coming < 3) for s in soups)
        if step.action == START_COOK:  # a pot with ingredients, not cooking yet
            return any(s is not None and s[1] == "idle" and s[0] > 0 for s in soups)
        if step.action == "scoop":  # a soup that cooks or is ready, or will: once the partner's onions are
            # in (2019 rules), once a player starts it (2020 rules: any pot with ingredients)
            return any(s is not None and (s[1] in ("cooking", "ready") or s[0] + coming >= 3
                                          or (self.explicit_cook and s[0] > 0)) for s in soups)
        return True


def _soup(thing: str | None) -> tuple[int, str] | None:
    if not thing or not thing.startswith("soup:"):
        return None
    _, count, status = (thing.split(":") + ["", ""])[:3]
    return (int(count) if count.isdigit() else 0, status)


def with_priors(cands: list[Candidate], blocked: dict[str, str], tables: LayoutTables,
                kind_prior: dict[str, float] | None, station_kinds: dict[str, str], off_task: float,
                floor: float = 0.0) -> list[Candidate]:
    """The candidates with their prior weights w(c) (the filter's transition prior): the template's
    Or-branch weight, times its blocked factor (at least ``floor``), times (with ``kind_prior``)
    P(kind | context) shared within a kind by template weight; off-task candidates (ids ``off:``)
    share ``off_task`` of the mass by P(kind | context)."""
    on = [c for c in cands if not c.id.startswith(OFF)]
    off = [c for c in cands if c.id.startswith(OFF)]
    kp = kind_prior or {}

    def kind(c: Candidate) -> str:
        return station_kinds.get(c.station or "", c.station or "")

    tw = {c.id: tables.template_weights.get(c.id, 1.0) for c in on}
    w = {}
    for c in on:
        why = blocked.get(c.id)
        f = 1.0 if why is None else max(tables.blocked_by.get(why, tables.blocked), floor)
        w[c.id] = tw[c.id] * f
    if kind_prior is not None:
        total: dict[str, float] = {}
        for c in on:
            total[kind(c)] = total.get(kind(c), 0.0) + tw[c.id]
        for c in on:
            w[c.id] *= kp.get(kind(c), 0.0) / total[kind(c)]
    z = sum(w.values())
    out = [replace(c, prior=(w[c.id] / z if z > 0 else 1.0 / len(on)) * (1 - off_task if off else 1.0)) for c in on]
    if off:
        r = [kp.get(kind(c), 1.0) for c in off]
        zr = sum(r)
        out += [replace(c, prior=off_task * (x / zr if zr > 0 else 1.0 / len(off)))
                for c, x in zip(off, r, strict=True)]
    return out


@dataclass
class TickResult:
    tick: int
    t: float
    source_step: int | None
    posterior: dict[str, float]  # candidate label -> probability
    next_target: dict[str, float]  # station kind -> probability
    event: str | None = None  # the player's actual interaction on this tick: "kind@station_kind"


@dataclass
class Decision:
    """An explanation the policy would give at this point of the recorded episode."""

    tick: int
    t: float
    trigger: str
    text: str
    expected: str | None  # the sub-task the plan expects of the player (None: no plan in the log)
    inferred: str | None  # the most probable candidate
    pg_robot: list[str] = field(default_factory=list)
    pg_human: list[str] = field(default_factory=list)


@dataclass
class ReplayResult:
    player: str
    kinds: list[str]
    ticks: list[TickResult] = field(default_factory=list)
    decisions: list[Decision] = field(default_factory=list)
    seconds: float = 0.0
    mode: str = "templates"
    policy: str = "mind"
    params: Params = field(default_factory=Params)  # those replayed with (the layout's overrides applied)


def load_aog(spec: str | Path) -> ir.AoG:
    return compile_file(spec).aog


def _uses_terminals(log: Log) -> bool:
    return any(st.event is not None and st.event.terminal for tk in log.ticks for st in tk.agents.values())


def replay(aog: ir.AoG, log: Log, player: str | None = None, params: Params | None = None, *,
           seed: int | None = None, track: Track | None = None,
           cache: dict[tuple[float, str], np.ndarray] | None = None,
           tables: LayoutTables | None = None, policy: str | None = None) -> ReplayResult:
    """Run the human mind inference over the recorded trajectory of ``player``. ``tables``: what was
    fitted on train logs for this layout (a model's; default: none, the AoG's own weights).
    ``params``, ``seed`` and ``policy`` default to those the log's header records (``xcook run``'s),
    else the defaults, seed 0 and ``mind``."""
    h = log.header
    if params is None:
        params = _logged_params(log) or Params().for_layout(h.layout_key())
    else:
        params = params.for_layout(h.layout_key())
    seed = seed if seed is not None else (h.seed if isinstance(h.seed, int) else 0)
    policy = policy or (h.condition if h.condition in CONDITIONS else "mind")
    tables = tables or LayoutTables()
    names = h.agent_names()
    player = player or h.default_player()
    if player not in names:
        raise XcookError(f"{log.path}: no agent {player!r} (agents: {', '.join(names)})", Kind.BAD_VALUE)
    if track is None:
        track = tracks_of(log, [player])[0]
    kinds = track.kinds
    station_kinds = dict(h.layout.station_kinds)
    for station in aog.layout.stations:
        station_kinds.setdefault(station.name, station.name)
    kitchen = Kitchen(aog)
    sampler = None if params.evidence == "progress" else make_sampler(
        params.sampler, kitchen, params.samples, seed, beta=params.sample_noise,
        iterations=params.rrt_iterations, max_range=params.rrt_range)
    speed = next((a.speed for a in aog.agents if a.name == player), 1.0)  # the spec's, not the recorded one's
    engine = Inference(kitchen, sampler, params, speed=speed, tick=h.tick, cache=cache)
    out = ReplayResult(player=player, kinds=kinds, policy=policy, params=params)
    started = time.perf_counter()
    if _uses_terminals(log):
        out.mode = "terminals"
        _replay_terminals(aog, log, player, params, engine, make_policy(policy, params), out, station_kinds)
    else:
        _replay_templates(aog, log, player, params, engine, make_policy(policy, params), out, station_kinds,
                          track, tables)
    out.seconds = time.perf_counter() - started
    return out


def _logged_params(log: Log) -> Params | None:
    """The parameters the run that wrote the log used, as its header records them (None: none, or
    not valid for this version)."""
    data = log.header.meta.get("params")
    if not isinstance(data, dict):
        return None
    try:
        return Params.model_validate(data)
    except ValueError:
        return None


def _replay_terminals(aog: ir.AoG, log: Log, player: str, params: Params, engine: Inference,
                      timing: TimingPolicy, out: ReplayResult, station_kinds: dict[str, str]) -> None:
    """A log whose events name AoG terminals (``xcook run``'s): the run's world is rebuilt from the
    recorded events and positions, and the engine, the disparity test, the timing policy and the
    explanation content are fed exactly what the run fed them. A record holds the state after one
    run tick; the run inferred, planned and explained on the state before it, so each record is
    replayed on the previous record's state (the first on the spec's initial state), then applied."""
    world = World(aog, tick=log.header.tick)
    plan_data = log.header.meta.get("plan")
    robots = [a.name for a in log.header.agents if a.role == "robot" and a.name in world.bodies]
    mind = _plan_reader(world, plan_data, params, robots, player)
    explained = _explained_by_tick(log, player)
    last: list[Event] = []
    for tk in log.ticks:
        world.step_index = max(0, tk.tick - 1)  # the run's tick this record is the outcome of
        obs = observe_agent(world, player, interacted=interacted(world, player, last),
                            messages=explained.get(world.step_index, ()))
        post = engine.update(obs, candidates(world, player, idle=params.idle_candidate,
                                             other=params.other_candidate, unready=params.unready_weight))
        replan = tk.extra.get("replan")
        if mind is not None and (isinstance(replan, dict) or "replan_failed" in tk.extra):
            if isinstance(replan, dict) and isinstance(replan.get("plan"), dict):
                mind.schedule = Schedule.model_validate(replan["plan"])  # the run replanned: its new plan
            mind.disparities = dict.fromkeys(mind.humans)
        if timing.name != "control":
            body = world.bodies[player]
            if mind is not None:
                disparity, p_match = mind.disparity(player, post), mind.p_match(player, post)
                evident = mind.evident(player)
            else:
                disparity, p_match, evident = None, max(post.probs.values()), True
            trigger = timing.decide(Signals(world.t, body.last_action_time, body.busy, p_match, disparity,
                                            evident))
            talking = timing.name == "mind" and mind is not None and mind.reading(player)  # as the run
            if trigger is not None and (robots or mind is None) and not talking:
                timing.fired(world.t)
                out.decisions.append(_decision(world, mind, player, post, bool(disparity), params.level,
                                               world.step_index, trigger))
                if mind is not None:
                    mind.explained(player, len(out.decisions[-1].text.split()))
        st = tk.agents.get(player)
        out.ticks.append(_result(world.step_index, world.t, tk.source_step, post, out.kinds, station_kinds,
                                 st.event.kind + "@" + (st.event.station_kind or "?")
                                 if st is not None and st.event is not None else None))
        last = _apply(world, tk)


def _apply(world: World, tk: Tick) -> list[Event]:
    """Apply a record to the rebuilt world: its actions' starts (on the run's tick), then their ends
    (one tick later), then the recorded positions. Returns the ends."""
    finished = []
    world.step_index = max(0, tk.tick - 1)
    events = _events(world, tk)
    for kind, agent, tid in events:
        if kind == "start" and tid not in world.running and tid not in world.done:
            world.replay_start(agent, tid)
    world.step_index = tk.tick
    for kind, agent, tid in events:
        if kind in ("finish", "done") and tid not in world.done:
            world.replay_finish(agent, tid)
            finished.append(Event("finish", agent, tid, world.t))
    for name, st in tk.agents.items():
        if name in world.bodies:
            world.place_agent(name, (float(st.pos[0]), float(st.pos[1])), moving=st.action == "move")
    return finished


def _events(world: World, tk: Tick) -> list[tuple[str, str, str]]:
    """The record's actions in order: ``extra.events`` (all of them, from ``xcook run``), else each
    agent's one interaction event; those not naming an agent and a terminal of the spec are skipped."""
    raw = tk.extra.get("events")
    found: list[tuple[str, str, str]] = []
    if isinstance(raw, list):
        for item in raw:
            if isinstance(item, list) and len(item) == 3 and all(isinstance(x, str) for x in item):
                found.append((item[0], item[1], item[2]))
    else:
        found = [(st.event.kind, name, st.event.terminal) for name, st in tk.agents.items()
                 if st.event is not None and st.event.terminal]
    return [(k, a, t) for k, a, t in found if a in world.bodies and t in world.aog.index
            and isinstance(world.aog.node(t), ir.Terminal)]


def _replay_templates(aog: ir.AoG, log: Log, player: str, params: Params, engine: Inference,
                      timing: TimingPolicy, out: ReplayResult, station_kinds: dict[str, str], track: Track,
                      tables: LayoutTables) -> None:
    """An imported log (events name stations): template candidates from what is held and the objects."""
    kinds = out.kinds
    kitchen = engine.kitchen
    off_task: list[Candidate] = []
    kind_prior: np.ndarray | None = None
    if params.off_task > 0:  # one per reachable kind, at its first station, its distance the kind's
        by_kind = kind_distances(log)
        for kind in kinds:
            rep = next((s for s, k in station_kinds.items() if k == kind and s in kitchen.stations), None)
            if rep is not None:
                off_task.append(Candidate(f"{OFF}{kind}", f"other ({kind})", rep))
                engine.distances[f"{OFF}{kind}"] = by_kind[kind]
    if tables.transitions:
        kind_prior = transition_rows(tables, track)
    cells = {s.name: [(int(c[0]), int(c[1])) for c in s.cells] for s in aog.layout.stations}
    source = TemplateCandidates(templates(aog, station_kinds), cells)
    explained = _explained_by_tick(log, player)
    last_state: tuple[object, ...] | None = None
    cands: list[Candidate] = []
    last_action = 0.0
    for i, tk in enumerate(log.ticks):
        st = tk.agents.get(player)
        pos = st.pos if st is not None else track.positions[i]
        prev = log.ticks[i - 1].agents.get(player) if i else None
        interacted = prev is not None and prev.event is not None and prev.event.kind != "noop"
        state = (track.held[i], track.objects[i], track.coming[i],
                 tuple(kind_prior[i]) if kind_prior is not None else None)
        if state != last_state:  # the candidates change only with what is held, the objects, the context
            found, blocked = source(track.held[i], track.objects[i], player, track.coming[i])
            row = dict(zip(kinds, state[3], strict=True)) if state[3] is not None else None
            cands = with_priors(found + off_task, blocked, tables, row, station_kinds, params.off_task,
                                params.blocked_floor) if found else []
            last_state = state
        obs = Observation(tk.t, (float(pos[0]), float(pos[1])), st.held if st is not None else None,
                          st.facing if st is not None else None, None, interacted, explained.get(tk.tick, ()))
        post = engine.update(obs, cands) if cands else None
        if st is not None and (st.event is not None and st.event.kind != "noop"):
            last_action = tk.t
        if post is not None and timing.name != "control":
            trigger = timing.decide(Signals(tk.t, last_action, False, max(post.probs.values()), None))
            if trigger is not None:
                timing.fired(tk.t)
                label = post.labels.get(post.best(), post.best())
                out.decisions.append(Decision(tk.tick, tk.t, trigger, f"I think you are doing {label}; tell me if not.",
                                              None, label))
        out.ticks.append(_result(tk.tick, tk.t, tk.source_step, post, kinds, station_kinds,
                                 st.event.kind + "@" + (st.event.station_kind or "?")
                                 if st is not None and st.event is not None else None, tables.sharpness))


def _explained_by_tick(log: Log, player: str) -> dict[int, tuple[str, ...]]:
    """The sub-tasks the logged explanations told ``player`` it is expected to do, by tick."""
    out: dict[int, tuple[str, ...]] = {}
    for m in log.messages:
        expected = m.data.get("human_subtask") if isinstance(m.data, dict) else None
        if m.receiver == player and isinstance(expected, str):  # counted on the next tick, as in the run
            out[m.tick + 1] = (*out.get(m.tick + 1, ()), expected)
    return out


def transition_rows(tables: LayoutTables, track: Track) -> np.ndarray:
    """P(next interaction's kind | context) per tick of ``track`` from a layout's fitted counts."""
    counts = {tuple(t.context): Counter(t.counts) for t in tables.transitions}
    rows = transition_table(track, tables.target_counts, counts, tables.context)
    return with_habits(track, rows, tables.context, tables.habit_strength)


def _plan_reader(world: World, plan: object, params: Params, robots: list[str],
                 player: str) -> RobotMind | None:
    """The robot mind over the logged plan (it never plans: the log's replans replace its plan)."""
    if not isinstance(plan, dict):
        return None
    schedule = Schedule.model_validate(plan)
    return RobotMind(world, lambda *_: schedule, params, robots=robots, humans=[player])


def _decision(world: World, mind: RobotMind | None, player: str, post: Posterior, disparity: bool,
              level: int, tick: int, trigger: str) -> Decision:
    """The explanation the run gives here: the robot mind's content over the logged plan."""
    inferred = post.best()
    if mind is None:
        label = post.labels.get(inferred, inferred)
        return Decision(tick, world.t, trigger, f"I think you are doing {label}; tell me if not.", None, label)
    c = mind.explanation(player, post, disparity)
    expected = mind.planned(player)[0]
    pg_r = set(mind.schedule.parse_graph)
    inferred_sub = inferred if inferred in world.tasks.subtasks else None
    pg_h = human_parse_graph(world.tasks, pg_r, expected, inferred_sub)
    return Decision(tick, world.t, trigger, c.text(level), expected, inferred, sorted(pg_r), sorted(pg_h))


def _result(tick: int, t: float, source_step: int | None, post: Posterior | None, kinds: list[str],
            station_kinds: dict[str, str], event: str | None, sharpness: float = 1.0) -> TickResult:
    """The tick's posterior by label and ``next_target`` (the stations' probabilities summed by kind,
    then the calibration step, :func:`~xcook.evaluation.calibration.sharpen_row`, with ``sharpness``)."""
    if post is None:
        return TickResult(tick, t, source_step, {}, {k: 1.0 / len(kinds) for k in kinds}, event)
    nt = dict.fromkeys(kinds, 0.0)
    for station, p in post.stations.items():
        kind = station_kinds.get(station, station)
        if kind in nt:
            nt[kind] += p
    z = sum(nt.values())
    if z <= 0:
        nt = {k: 1.0 / len(kinds) for k in kinds}
    else:
        nt = {k: v / z for k, v in nt.items()}
        if sharpness != 1.0:
            nt = dict(zip(kinds, sharpen_row([nt[k] for k in kinds], sharpness), strict=True))
    labels = {post.labels.get(c, c): p for c, p in post.probs.items()}
    return TickResult(tick, t, source_step, labels, nt, event)


class MindPredictor:
    """xcook's human mind inference as a next-interaction predictor (for ``xcook evaluate``): the
    replay above with the tables fitted per layout on the train tracks (or given by a model)."""

    name = "xcook"

    def __init__(self, aogs: dict[str, ir.AoG], logs: dict[str, Log], params: Params | None = None,
                 seed: int = 0, *, context: list[str] | None = None, habits: bool = True,
                 calibrate: bool = True) -> None:
        self.aogs = aogs  # layout -> AoG
        self.logs = logs  # track.log -> Log
        self.params = params or Params()
        self.seed = seed
        self.context = context or list(CONTEXT_DEFAULT)
        self.habits = habits  # fit the players' own habits' strength (else none)
        self.calibrate = calibrate  # fit the calibration step (else none)
        self.caches: dict[tuple[str, str, int], dict[tuple[float, str], np.ndarray]] = {}
        self.tables: dict[str, LayoutTables] = {}
        self.seconds = 0.0
        self.ticks = 0

    def fit(self, tracks: list[Track]) -> None:
        """Per layout, every table from the train tracks (parameters come from ``xcook fit``), then the
        calibration step's exponent from a cross-validation by trial inside them."""
        self.tables = {}
        for lay, group in by_layout(tracks).items():
            aog = self.aogs.get(lay)
            if aog is not None:
                self.tables[lay] = fit_tables(aog, self.logs[group[0].log], group, self.context, habits=self.habits)
        if self.calibrate:
            for lay, a in self._sharpness(tracks).items():
                self.tables[lay] = self.tables[lay].model_copy(update={"sharpness": a})

    def _sharpness(self, tracks: list[Track]) -> dict[str, float]:
        """Per layout, the calibration exponent fitted on the raw next-target predictions of the
        tracks made by tables counted without their trials (:data:`CALIBRATION_FOLDS` folds by trial;
        a layout of one trial keeps 1)."""
        folds = folds_by_trial([tr for tr in tracks if tr.layout in self.tables], CALIBRATION_FOLDS)
        if len(folds) < 2:
            return {}
        made: dict[str, list[tuple[np.ndarray, Track]]] = {}
        for fold in folds:
            inner = MindPredictor(self.aogs, self.logs, self.params, self.seed, context=self.context,
                                  habits=self.habits, calibrate=False)
            inner.caches = self.caches
            inner.fit([tr for tr in tracks if tr.log not in fold])
            for tr in tracks:
                if tr.log in fold and tr.layout in inner.tables:
                    made.setdefault(tr.layout, []).append((raw_next_target(inner.replay(tr), tr), tr))
            self.seconds, self.ticks = self.seconds + inner.seconds, self.ticks + inner.ticks
        return {lay: fit_sharpness(pairs) for lay, pairs in made.items()}

    def replay(self, track: Track) -> ReplayResult:
        aog = self.aogs.get(track.layout)
        if aog is None:
            raise XcookError(f"no spec for layout {track.layout!r}", Kind.IO)
        params = self.params.for_layout(track.layout)
        key = (track.log, track.player, _window_ticks(params, self.logs[track.log].header.tick))
        res = replay(aog, self.logs[track.log], track.player, self.params, seed=self.seed, track=track,
                     cache=self.caches.setdefault(key, {}), tables=self.tables.get(track.layout),
                     policy="control")  # explanation decisions do not change the prediction
        self.seconds += res.seconds
        self.ticks += len(res.ticks)
        return res

    def predict(self, track: Track) -> np.ndarray:
        return next_target_matrix(self.replay(track), track)


def model_predictor(model: Model, aogs: dict[str, ir.AoG], logs: dict[str, Log]) -> MindPredictor:
    """The predictor of a fitted model as it is: its parameters and its tables, nothing refitted."""
    mind = MindPredictor(aogs, logs, model.params)
    mind.tables = dict(model.layouts)
    return mind


def raw_next_target(result: ReplayResult, track: Track) -> np.ndarray:
    """The replay's per-tick ``next_target`` as rows over ``track.kinds``."""
    probs = np.array([[r.next_target.get(k, 0.0) for k in track.kinds] for r in result.ticks], dtype=float)
    return probs.reshape(len(result.ticks), len(track.kinds))


def next_target_matrix(result: ReplayResult, track: Track) -> np.ndarray:
    """The replay's per-tick ``next_target`` as the probability rows ``evaluate`` scores."""
    return floored(raw_next_target(result, track))


CONTEXT_DEFAULT = ("held", "last", "demand", "partner")
CALIBRATION_FOLDS = 5  # the cross-validation inside the train tracks that the calibration step is fitted on


def fit_tables(aog: ir.AoG, log: Log, tracks: list[Track], context: list[str] | None = None, *,
               habits: bool = True) -> LayoutTables:
    """Everything replay uses that is counted on one layout's train tracks (``habits``: with the
    players' own habits' strength fitted, else none)."""
    names = list(context or CONTEXT_DEFAULT)
    kinds = dict(log.header.layout.station_kinds)
    tpls = templates(aog, kinds)
    cells = {st.name: [(int(c[0]), int(c[1])) for c in st.cells] for st in aog.layout.stations}
    targets: Counter[str] = Counter(g for tr in tracks for g in tr.target if g is not None)
    seen = sorted({k for tr in tracks for k in tr.kinds})
    per_log = {log: count_transitions([tr for tr in tracks if tr.log == log], names)
               for log in dict.fromkeys(tr.log for tr in tracks)}
    counts: dict[tuple[str | None, ...], Counter[str]] = {}
    for part in per_log.values():
        for ctx, c in part.items():
            counts[ctx] = counts.get(ctx, Counter()) + c
    target_counts = {k: float(targets.get(k, 0)) + 1.0 for k in seen}
    return LayoutTables(
        kinds=seen, target_counts=target_counts, context=names,
        transitions=[Transition(context=list(ctx), counts=dict(c)) for ctx, c in sorted(
            counts.items(), key=lambda kv: (len(kv[0]), [str(x) for x in kv[0]]))],
        template_weights=fit_weights(tpls, tracks), blocked_by=fit_blocked(TemplateCandidates(tpls, cells), tracks),
        ticks=sum(len(tr.ticks) for tr in tracks),
        habit_strength=fit_strength(tracks, _rows_without_own_trial(tracks, counts, per_log, target_counts, names),
                                    names) if habits else 0.0)


Counts = dict[tuple[str | None, ...], Counter[str]]


def _rows_without_own_trial(tracks: list[Track], counts: Counts, per_log: dict[str, Counts],
                            prior: dict[str, float], names: list[str]) -> dict[int, np.ndarray]:
    """Each track's P(kind | context) rows from the counts of the other trials (the counts minus its
    own trial's, ``per_log``): the population as a player new to it meets it."""
    out: dict[int, np.ndarray] = {}
    for tr in tracks:
        own = per_log[tr.log]
        rest = {ctx: c - own.get(ctx, Counter()) for ctx, c in counts.items()}
        out[id(tr)] = transition_table(tr, prior, {ctx: c for ctx, c in rest.items() if c}, names)
    return out


def fit_weights(tpls: list[Template], tracks: list[Track], alpha: float = 1.0) -> dict[str, float]:
    """How often each template's consecutive steps (station kind a, then kind b while holding h)
    occur in the tracks' interactions, add-``alpha`` smoothed, normalised to mean 1: the maximum
    likelihood Or-branch probabilities of the AoG, per layout."""
    counts = dict.fromkeys((t.id for t in tpls), 0.0)
    pairs: dict[tuple[str | None, str | None, str], list[str]] = {}
    for t in tpls:
        prev: str | None = None
        for k, step in enumerate(t.steps):
            if k or len(t.steps) == 1:  # a step taken after the first tells templates apart
                pairs.setdefault((prev, step.held, step.kind), []).append(t.id)
            prev = step.kind
    for tr in tracks:
        last: str | None = None
        for i, _kind, station_kind in tr.events:
            held = tr.held[i]
            ids = pairs.get((last, held, station_kind), [])
            for tid in ids:
                counts[tid] += 1.0 / len(ids)
            last = station_kind
    total = sum(counts.values()) + alpha * len(counts)
    return {tid: (c + alpha) * len(counts) / total for tid, c in counts.items()}


def fit_blocked(source: TemplateCandidates, tracks: list[Track], lo: float = 0.02) -> dict[str, float]:
    """How much less often people pursue a candidate whose step cannot happen yet, per blocked
    action: at the start of every segment (after each interaction), the rate at which blocked
    candidates turn out to be the one taken, relative to the rate of unblocked ones (credit shared
    among candidates whose target kind is the kind actually interacted with next). Clipped to
    [lo, 1]."""
    kind_of = {name: name for name in source.station_cells}
    for tpl in source.templates:
        for step in tpl.steps:
            kind_of[step.station] = step.kind
    offered: dict[str, float] = {}  # "" = unblocked, else the blocked action
    chosen: dict[str, float] = {}
    for tr in tracks:
        starts = [i for i in [0, *(e[0] + 1 for e in tr.events)] if i < len(tr.ticks)]  # a log may have no ticks
        for i in starts:
            if tr.target[i] is None:
                continue
            cands, blocked = source(tr.held[i], tr.objects[i], tr.player, tr.coming[i])
            match = [c for c in cands if kind_of.get(c.station or "", "") == tr.target[i]]
            for c in cands:
                b = blocked.get(c.id, "")
                offered[b] = offered.get(b, 0.0) + 1
                if c in match:
                    chosen[b] = chosen.get(b, 0.0) + 1.0 / len(match)
    base = chosen.get("", 0.0) / offered[""] if offered.get("") else 0.0
    if base <= 0:
        return {}
    return {why: float(min(1.0, max(lo, ((chosen.get(why, 0.0) + 0.5) / n) / base)))
            for why, n in offered.items() if why}


def _window_ticks(params: Params, tick: float) -> int:
    return max(2, int(round(params.window / tick)) + 1)


def iter_json(result: ReplayResult) -> Iterator[dict[str, object]]:
    """The ``--json`` records: one per tick (with the decisions made on it)."""
    by_tick: dict[int, list[Decision]] = {}
    for d in result.decisions:
        by_tick.setdefault(d.tick, []).append(d)
    for r in result.ticks:
        rec: dict[str, object] = {"tick": r.tick, "t": r.t, "source_step": r.source_step,
                                  "posterior": {k: round(v, 5) for k, v in r.posterior.items()},
                                  "next_target": {k: round(v, 5) for k, v in r.next_target.items()},
                                  "event": r.event}
        if r.tick in by_tick:
            rec["explanations"] = [{"trigger": d.trigger, "text": d.text, "expected": d.expected,
                                    "inferred": d.inferred} for d in by_tick[r.tick]]
        yield rec
