"""Episodes: the three explanation conditions, the robot mind's replanning (the paper's salad
example), precision and recall of mind-modelling explanations, the run command and its files."""

from __future__ import annotations

import json
from dataclasses import replace
from functools import cache
from pathlib import Path

import pytest

from xcook.cli import main
from xcook.compiler.ir import AoG
from xcook.compiler.pipeline import compile_file
from xcook.logs.schema import read_log
from xcook.phrasing import Speech
from xcook.runtime.episode import Episode, EpisodeConfig, run_episode
from xcook.runtime.explain import Heuristic, Mind, Signals, diagnose
from xcook.runtime.humans import Heard, HumanTraits, sample_population
from xcook.runtime.mind import default_planner
from xcook.runtime.params import DEFAULT, Params

SPECS = Path(__file__).resolve().parent.parent / "specs"
SALAD = str(SPECS / "salad.xcook")
JUICE = str(SPECS / "apple_juice.xcook")
PLATED = str(SPECS / "salad_plated.xcook")


@cache
def aog_of(path: str) -> AoG:
    return compile_file(path).aog


# -- timing policies ------------------------------------------------------------------------------


def test_heuristic_fires_exactly_after_9_3_seconds_without_a_human_action() -> None:
    h = Heuristic(idle=9.3, cooldown=8.0)
    fired = []
    for i in range(0, 400):
        t = round(i * 0.1, 9)
        last = 2.0 if t < 25.0 else 25.0  # the human acts at 2.0 s and at 25.0 s
        if h.decide(Signals(t, last, False, 1.0)) is not None:
            h.fired(t)
            fired.append(t)
    # 9.3 s after 2.0, 9.3 s after that explanation, then 9.3 s after the action at 25.0
    assert fired == [11.3, 20.6, 34.3]
    busy = Heuristic()
    assert all(busy.decide(Signals(t, 0.0, True, 1.0)) is None for t in (10.0, 50.0))  # acting is activity


def test_mind_policy_needs_disparity_for_its_patience_and_respects_the_cooldown() -> None:
    m = Mind(tau=0.35, patience=1.0, cooldown=8.0)
    fired = []
    for i in range(0, 200):
        t = round(i * 0.1, 9)
        p = 0.1 if 5.0 <= t < 15.0 else 0.9
        if m.decide(Signals(t, 0.0, False, p)) is not None:
            m.fired(t)
            fired.append(t)
    assert fired == [6.0, 14.0]


def test_mind_policy_explains_once_the_disparity_has_been_evident_for_its_patience() -> None:
    """The patience runs while the disparity is on evidence (the Bayes factor), not while P(match)
    < tau alone holds it: a break in the evidence starts the clock again, for the first
    explanation as for a later one (after the cool-down)."""
    m = Mind(tau=0.35, patience=1.0, cooldown=8.0)
    fired = []
    for i in range(0, 200):
        t = round(i * 0.1, 9)
        evident = not (0.5 <= t < 3.0 or 9.0 <= t < 12.0)  # held, not evident, in these spans
        if m.decide(Signals(t, 0.0, False, 0.1, True, evident)) is not None:
            m.fired(t)
            fired.append(t)
    # evident 0.0-0.5 s (too short), again from 3.0 s: at 4.0; the cool-down ends at 12.0 s, when
    # the evidence is back: at 13.0
    assert fired == [4.0, 13.0]


def test_a_fluent_human_walking_back_from_its_look_is_not_explained_to_again() -> None:
    """Burger, a participant who believes the tomato already on the board: it is explained to on
    its walk to the board, sees the truth there and walks back past the grill to the fridge. The
    walk there keeps P(match) below tau on the way back, but not against the plan by the Bayes
    factor: no second explanation when the cool-down ends (before: one at 8 s after the first, to
    a human no longer erring)."""
    burger = aog_of(str(SPECS / "burger.xcook"))
    traits = replace(sample_population(10, 100)[0], error="fluent")
    s = run_episode(burger, EpisodeConfig(condition="mind", seed=0, traits=traits))
    assert s.misled_time > 2.0
    # every explanation came while it erred: none to the human walking back (reading the first one, it
    # stood 4.5 s, so it was still on its way to the board, misled, when the cool-down ended)
    assert s.explanations and all(e.human_erring for e in s.explanations)


def _heuristic_gaps(log_path: Path) -> list[float]:
    """For each explanation of a log: seconds since the later of the human's last action event and
    the previous explanation."""
    log = read_log(log_path, strict=True)
    gaps = []
    last_expl = float("-inf")
    for m in log.messages:
        events = [tk.t for tk in log.ticks if tk.t <= m.t and tk.agents["human"].event is not None]
        quiet_since = max(events[-1] if events else 0.0, last_expl)
        gaps.append(round(m.t - quiet_since, 6))
        last_expl = m.t
    return gaps


def test_heuristic_episode_explains_exactly_after_9_3_s_of_inactivity(tmp_path: Path) -> None:
    traits = HumanTraits(error="assignment", patience=1e9, retention=0.0)  # stays idle, never listens
    log = tmp_path / "h.jsonl"
    config = EpisodeConfig(condition="heuristic", seed=1, traits=traits, params=Params(max_time=80.0))
    summary = run_episode(aog_of(SALAD), config, log=log)
    assert len(summary.explanations) >= 2, "the idle human should have drawn explanations"
    assert all(e.trigger.startswith("heuristic") for e in summary.explanations)
    assert _heuristic_gaps(log) == [9.3] * len(summary.explanations)


def test_control_never_explains() -> None:
    for error in ("none", "assignment", "precondition"):
        s = run_episode(aog_of(SALAD), EpisodeConfig(condition="control", seed=2, traits=HumanTraits(error=error)))
        assert s.explanations == []
        assert s.success


# -- mind modelling: precision and recall ---------------------------------------------------------


@pytest.mark.slow
def test_mind_explains_wrong_beliefs_and_rarely_right_ones() -> None:
    """Over seeded simulated participants: precision = explanations given while the human's belief
    misled it / all explanations; recall = episodes where the belief misled the human that got an
    explanation while it did / all such episodes; false alarms = explanations per episode of a
    human with the right belief."""
    population = sample_population(6, seed=11)
    given = warranted = misled = caught = 0
    right_belief_explanations = 0
    for error in ("none", "order", "assignment", "precondition"):
        for i, traits in enumerate(population):
            s = run_episode(aog_of(SALAD), EpisodeConfig(condition="mind", seed=i, traits=replace(traits, error=error)))
            assert s.success
            if error == "none":
                right_belief_explanations += len(s.explanations)
                continue
            given += len(s.explanations)
            warranted += sum(e.human_erring for e in s.explanations)
            if s.erring_time > 0:
                misled += 1
                caught += any(e.human_erring for e in s.explanations)
    precision, recall = warranted / given, caught / misled
    print(f"\nmind explanations: precision {precision:.2f} ({warranted}/{given}), recall {recall:.2f} "
          f"({caught}/{misled}), right-belief explanations {right_belief_explanations}/6 episodes")
    assert misled >= 10
    assert precision >= 0.8
    assert recall >= 0.8
    assert right_belief_explanations <= 1


def test_explanations_help_a_confused_human() -> None:
    """An idle, confused human (believes its sub-task is the robot's, slow to work it out alone)
    finishes sooner when the robot explains on mind disparity than without explanations."""
    traits = HumanTraits(error="assignment", patience=60.0, retention=1.0)
    ctl = run_episode(aog_of(SALAD), EpisodeConfig(condition="control", seed=4, traits=traits))
    mind = run_episode(aog_of(SALAD), EpisodeConfig(condition="mind", seed=4, traits=traits))
    assert mind.explanations and mind.success and ctl.success
    assert mind.total_time < ctl.total_time


# -- the robot mind -------------------------------------------------------------------------------


def sub(aog: AoG, label: str) -> str:
    return next(n.id for n in aog.nodes if n.label == label)


def test_salad_explain_first_then_the_human_insists_the_robot_replans_and_the_human_gets_the_plate_later() -> None:
    """The paper's example, end to end (Algorithm 1, Sec. V): the plan gives the human the plate;
    the human takes a lettuce instead; the robot explains with the paper's level-1 sentence; the
    human insists (it does not take the explanation in); the robot replans with the human committed
    to its lettuce, and the human fetches the plate later."""
    aog = aog_of(PLATED)
    plate = sub(aog, "human-fetches-plate plate1")
    fetch = next(n.id for n in aog.nodes if plate in getattr(n, "children", []))
    traits = HumanTraits(error="order", retention=0.0)  # it insists
    ep = Episode(aog, EpisodeConfig(condition="mind", seed=0, traits=traits, choices={fetch: plate}), default_planner())
    first = ep.mind.schedule
    assert first.agents["human"][0].subtask == plate
    believed = ep.humans["human"].belief.queue[0]
    assert aog.node(believed).label.startswith("prepare-lettuce")  # the human believes: lettuce first
    while not ep.done():
        ep.tick()
    assert ep.outcome == "goal reached"
    explanation = ep.explanations[0]
    assert explanation.text == ("My current goal is preparing the first lettuce. Meanwhile, your expected goal is "
                                "bringing the plate to the serving counter; your next step is to pick up the plate "
                                "from the plate rack.")
    assert explanation.human_erring and not explanation.retained
    replan = ep.mind.replans[0]
    assert replan.ok and replan.t > explanation.time  # explained first, replanned after it
    assert "after the explanation" in replan.reason and "prepare-lettuce" in replan.reason
    assert ("human", believed) in replan.commitments
    second = ep.mind.history[1]
    assert second.agents["human"][0].subtask == believed
    later = [s for s in second.agents["human"] if s.subtask == plate]
    assert later and later[0].start > replan.t  # the human gets the plate later
    assert ep.world.performer[aog.node(plate).children[0]] == "human"  # and so it does
    assert ep.world.started_at[aog.node(plate).children[0]] > ep.world.started_at[aog.node(believed).children[0]]


def test_a_uniform_prior_below_tau_is_not_a_disparity() -> None:
    """On the plated salad the plan's expectation (the plate) has less than tau of the uniform
    prior over the candidates; a human following the plan gets no explanation for it."""
    ep = Episode(aog_of(PLATED), EpisodeConfig(condition="mind", seed=1), default_planner())
    ep.tick()
    post = ep.posteriors["human"]
    assert post is not None and ep.mind.prior_match("human", post) < ep.config.params.tau
    for _ in range(100):
        ep.tick()
    assert ep.explanations == []


def test_apple_juice_two_orders_with_a_correct_human() -> None:
    s = run_episode(aog_of(JUICE), EpisodeConfig(condition="mind", seed=0))
    assert s.success
    assert len(s.order_times) == 2 and s.order_times[0] < s.order_times[1] == s.total_time
    assert s.explanations == []
    assert s.inference_ms > 0  # measured (its speed is benchmarks/bench_runtime.py's to report)


def test_idle_time_is_reported_per_agent(capsys: pytest.CaptureFixture[str]) -> None:
    """With two robot arms, robot_idle_time is their sum; idle_by_agent and `run` give each arm its own."""
    soup = str(SPECS / "soup.xcook")
    s = run_episode(aog_of(soup), EpisodeConfig(condition="mind", seed=0))
    robots = [a for a, kind in s.agents.items() if kind == "robot"]
    assert len(robots) == 2 and set(s.idle_by_agent) == set(s.agents)
    assert all(0 <= s.idle_by_agent[a] <= s.total_time for a in s.agents)
    assert sum(s.idle_by_agent[a] for a in robots) == pytest.approx(s.robot_idle_time, abs=1e-6)
    humans = [a for a, kind in s.agents.items() if kind == "human"]
    assert sum(s.idle_by_agent[a] for a in humans) == pytest.approx(s.idle_time, abs=1e-6)
    assert main(["run", soup, "--seed", "0", "--json"]) == 0
    ran = json.loads(capsys.readouterr().out)
    assert main(["run", soup, "--seed", "0"]) == 0
    line = next(x for x in capsys.readouterr().out.splitlines() if "idle (each agent)" in x)
    assert all(f"{a} {ran['idle_by_agent'][a]:.1f} s" in line for a in s.agents)


def test_episodes_are_deterministic_for_a_seed() -> None:
    traits = replace(sample_population(1, 7)[0], error="precondition")
    a = run_episode(aog_of(SALAD), EpisodeConfig(condition="mind", seed=7, traits=traits))
    b = run_episode(aog_of(SALAD), EpisodeConfig(condition="mind", seed=7, traits=traits))
    strip = {"inference_ms"}
    assert a.model_dump(exclude=strip) == b.model_dump(exclude=strip)


# -- the command ----------------------------------------------------------------------------------


def test_run_command_json_log_and_report(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    log, report = tmp_path / "ep.jsonl", tmp_path / "report"
    code = main(["run", SALAD, "--condition", "mind", "--human", "simulated", "--seed", "2",
                 "--belief", "precondition", "--json", "--log", str(log), "--report", str(report)])
    assert code == 0
    out = json.loads(capsys.readouterr().out)
    assert {"order_times", "total_time", "explanations", "replans", "idle_time"} <= set(out)
    assert len(out["order_times"]) == 1 and out["order_times"][0] == out["total_time"]
    assert out["explanations"] and {"time", "level", "text", "trigger"} <= set(out["explanations"][0])
    parsed = read_log(log, strict=True)
    assert parsed.header.condition == "mind" and parsed.header.seed == 2
    assert len(parsed.messages) == len(out["explanations"])
    assert parsed.outcome is not None and parsed.outcome.order_times == out["order_times"]
    assert parsed.ticks[-1].t == pytest.approx(out["total_time"])
    index = json.loads((report / "explanations.json").read_text())
    assert len(index["explanations"]) == len(out["explanations"])
    assert (report / "explanation-01-diff.dot").read_text().startswith("digraph")
    assert (report / "explanation-01-fluents.dot").read_text().startswith("digraph")


def test_run_command_rejects_bad_parameters(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "params.json"
    bad.write_text('{\n  "tau": 2.0,\n  "nonsense": 1\n}\n')
    assert main(["run", SALAD, "--params", str(bad)]) == 1
    err = capsys.readouterr().err
    assert f"{bad}:2:3: error: tau" in err and "nonsense" in err and "Traceback" not in err
    with pytest.raises(SystemExit) as exc:
        main(["run", SALAD, "--condition", "sometimes"])
    assert exc.value.code == 2


# -- any agents -----------------------------------------------------------------------------------


def _renamed_salad(tmp_path: Path, agents: str, **renames: str) -> Path:
    """salad.xcook with other agents: ``renames`` maps old agent names to new ones."""
    text = Path(SALAD).read_text()
    for old, new in renames.items():
        for form in (f"(pick {old} ", f"(place {old} ", f"({old} 3.0)", f"({old} 4.5)", f"(hand-empty {old})"):
            text = text.replace(form, form.replace(old, new))
    start = text.index("(:agents")
    end = text.index("(:layout")
    text = text[:start] + agents + "\n  " + text[end:]
    path = tmp_path / "renamed.xcook"
    path.write_text(text)
    return path


def test_agents_of_any_name_run_by_their_kind(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    spec = _renamed_salad(tmp_path, "(:agents (chef :start h :speed 1.0 :kind human)\n"
                                    "           (bot :start r :speed 0.8 :kind robot))", human="chef", robot="bot")
    code = main(["run", str(spec), "--seed", "2", "--belief", "assignment", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and out["outcome"] == "goal reached" and out["agents"] == {"chef": "human", "bot": "robot"}
    assert all(e["receiver"] == "chef" for e in out["explanations"])
    unknown = _renamed_salad(tmp_path, "(:agents (chef :start h :speed 1.0)\n           (bot :start r :speed 0.8))",
                             human="chef", robot="bot")
    assert main(["run", str(unknown)]) == 1
    err = capsys.readouterr().err
    assert "'chef', 'bot'" in err and ":kind human" in err and "Traceback" not in err


@pytest.mark.parametrize("kind", ["robot", "human"])
def test_a_third_agent_that_alone_may_fetch_the_plate_gets_it_and_the_episode_ends(tmp_path: Path, kind: str) -> None:
    text = Path(SALAD).read_text()
    # only 'helper' may fetch the plate: both fetch-plate methods name it
    for who in ("human", "robot"):
        text = text.replace(f"(pick {who} ?p plate-rack) (place {who} ?p serve)",
                            "(pick helper ?p plate-rack) (place helper ?p serve)")
    text = text.replace("(robot :start r :speed 0.8))",
                        f"(robot :start r :speed 0.8)\n           (helper :start g :speed 1.0 :kind {kind}))")
    text = text.replace('"X        X"\n           "X h    r P"', '"X   g    X"\n           "X h    r P"')
    text = text.replace("(hand-empty human) (hand-empty robot)",
                        "(hand-empty human) (hand-empty robot) (hand-empty helper)")
    text = text.replace("((human 3.0) (robot 4.5))", "((human 3.0) (robot 4.5) (helper 4.5))")
    spec = tmp_path / "three.xcook"
    spec.write_text(text)
    aog = compile_file(spec).aog
    ep = Episode(aog, EpisodeConfig(condition="mind", seed=0), default_planner())
    while not ep.done():
        ep.tick()
    s = ep.summary()
    assert s.outcome == "goal reached" and s.success
    assert s.agents == {"human": "human", "robot": "robot", "helper": kind}
    picks = [n.id for n in aog.nodes if n.label.startswith("pick helper plate1")]
    assert any(ep.world.performer.get(t) == "helper" for t in picks)  # the helper fetched the plate


def test_a_failed_episode_exits_non_zero_and_says_why(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    params = tmp_path / "p.json"
    params.write_text('{"max_time": 5.0}')
    assert main(["run", SALAD, "--params", str(params), "--json"]) == 1
    out = json.loads(capsys.readouterr().out)
    assert out["outcome"] == "time limit" and not out["success"] and "5 s reached" in out["reason"]


def test_agent_kinds_in_both_front_ends(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    yaml_spec = tmp_path / "kinds.yaml"
    yaml_spec.write_text((SPECS / "salad.yaml").read_text().replace(
        "{name: robot, start: r, speed: 0.8}", "{name: robot, start: r, speed: 0.8, kind: human}"))
    assert [a.kind for a in compile_file(yaml_spec).aog.agents] == ["human", "human"]
    bad = tmp_path / "bad.xcook"
    bad.write_text(Path(SALAD).read_text().replace("(robot :start r :speed 0.8)",
                                                   "(robot :start r :speed 0.8 :kind droid)"))
    assert main(["check", str(bad)]) == 1
    err = capsys.readouterr().err
    assert f"{bad}:" in err and "kind 'droid' of agent 'robot' must be 'human' or 'robot'" in err


# -- believed fluents and what the human takes in -------------------------------------------------


def test_a_fluent_belief_sends_the_human_where_it_believes_and_looking_corrects_it() -> None:
    """On apple juice the ``fluent`` participant believes its first apple already on the board (an
    atom of the spec that the next action of its sub-task needs): f^h differs from the world in that
    one atom, so it goes straight to the board to slice - not to the box, where the same human
    without the error goes - and, at the board, sees that the apple is not there and goes for it."""
    aog = aog_of(JUICE)
    ep = Episode(aog, EpisodeConfig(condition="control", seed=0, traits=HumanTraits(error="fluent")),
                 default_planner())
    human, w = ep.humans["human"], ep.world
    apple = sub(aog, "slice-and-pass apple1")
    assert ep.mind.schedule.agents["human"][0].subtask == apple
    assert human.belief.fluents == {"(at apple1 board)": True}
    assert human.belief.believed(w.fluents) - w.fluents == {"(at apple1 board)"}
    ep.tick()
    label = w.tasks.terminal
    assert human.intention() == apple and label(human.next_action(apple, human.belief) or "").label == "slice apple1"
    assert label(human.next_action(apple, human.truth) or "").label == "pick apple1 box"
    assert human.erring  # the same sub-task, another action: what the error makes it do
    board = w.kitchen.station_distances("board")
    box = w.kitchen.station_distances("box")
    while w.t < 5 and human.belief.fluents:
        ep.tick()
    here = w.cell("human")
    assert board[here] == 0 and box[here] > 0  # it walked to the board, where it saw the truth
    assert human.belief.fluents == {} and not human.erring
    # what the robot saw (the walk to the board) is best explained by that wrong atom
    post = ep.posteriors["human"]
    assert post is not None and post.path[-1] == here and len(post.path) >= 2
    cause = diagnose(w, "human", post, ep.mind.expected("human"), apple,
                     {s: ep.mind.owner(s) for s in w.tasks.subtasks})
    assert (cause.kind, cause.inferred, cause.fluent, cause.truth) == ("fluent", apple, "(at apple1 board)", False)
    for _ in range(30):
        ep.tick()
    assert "(holding human apple1)" in w.fluents  # then it fetched the apple from the box


def _arrive_at_the_board(search: float, retention: float = 0.0) -> tuple[Episode, float]:
    """A ``fluent`` apple-juice participant (it believes apple1 on the board) run until it stands
    at the board, where it sees that the apple is not there; returns the episode and that time.
    It takes in what it is told at once (no reaction; the tests' explanations have no text to read)."""
    ep = Episode(aog_of(JUICE), EpisodeConfig(condition="control", seed=0, traits=HumanTraits(
        error="fluent", search=search, retention=retention, reaction=0.0)), default_planner())
    human, w = ep.humans["human"], ep.world
    board = w.kitchen.station_distances("board")
    while not (board[w.cell("human")] == 0 and not w.bodies["human"].moving) and w.t < 5:
        ep.tick()
    assert board[w.cell("human")] == 0 and human.belief.fluents
    return ep, w.t


def test_a_fluent_human_looks_for_what_it_believed_before_it_accepts_that_it_is_not_there() -> None:
    """Arrived where it believed the apple, it stands looking for it ``search`` seconds - still
    believing it, so still misled - and only then goes to the box; with ``search`` 0 it knows at once."""
    ep, arrived = _arrive_at_the_board(search=2.0)
    human, w = ep.humans["human"], ep.world
    start = w.cell("human")
    while human.belief.fluents and w.t < arrived + 5:
        ep.tick()
        if human.belief.fluents:
            assert w.cell("human") == start and human.erring and human.misled
    assert w.t == pytest.approx(arrived + 2.0, abs=0.25) and not human.erring
    quick, arrived0 = _arrive_at_the_board(search=0.0)
    quick.tick()
    assert quick.humans["human"].belief.fluents == {} and quick.world.t <= arrived0 + 0.15


def test_an_explanation_naming_its_goal_ends_the_search() -> None:
    """Told its goal while it looks for the apple, it takes what it saw as so and goes on."""
    ep, _ = _arrive_at_the_board(search=30.0, retention=1.0)
    human = ep.humans["human"]
    for _ in range(5):
        ep.tick()
    assert human.belief.fluents and human.erring  # still looking
    apple = sub(ep.aog, "slice-and-pass apple1")
    assert human.receive(Heard(goal=apple))
    assert human.belief.fluents == {} and not human.erring
    ep.tick()
    assert ep.world.bodies["human"].moving  # off to the box


def test_a_human_looking_at_the_board_for_what_it_believed_is_diagnosed_fluent() -> None:
    """On ``salad_plated`` the board is one cell past the basket. A ``fluent`` human (it believes its
    lettuce on the board) stands there looking for it; 2 s into its look the walk and the stand fit
    the wrong atom exactly as well as an ordering it ignores (the plating of a lettuce, which also
    starts at the board, must wait): the robot names neither, and what it says answers both - the
    lettuce is not on the board, the plating has to wait. Standing on past its look, the human is
    no longer a fluent believer (it would have seen the truth): the fluent reading is gone."""
    aog = aog_of(PLATED)
    ep = Episode(aog, EpisodeConfig(condition="control", seed=0, traits=HumanTraits(error="fluent")),
                 default_planner())
    human, w = ep.humans["human"], ep.world
    (atom,) = human.belief.fluents
    board = w.kitchen.station_distances("board")
    while not (board[w.cell("human")] == 0 and not w.bodies["human"].moving) and w.t < 30:
        ep.tick()
    since = w.t
    while w.t < since + 2.0:
        ep.tick()
    assert human.belief.fluents and human.misled  # still looking
    post = ep.posteriors["human"]
    assert post is not None and post.still >= 1.5
    lettuce = human.intention()
    cause = diagnose(w, "human", post, ep.mind.expected("human"), ep.mind.planned("human")[0],
                     {s: ep.mind.owner(s) for s in w.tasks.subtasks})
    assert not cause.named
    fluent = next(c for c in (cause, *cause.rivals) if c.kind == "fluent")
    assert "order" in {cause.kind, *(r.kind for r in cause.rivals)}
    assert (fluent.inferred, fluent.fluent) == (lettuce, atom)
    owner = {s: ep.mind.owner(s) for s in w.tasks.subtasks}
    said = ep.mind.explanation("human", post, True)
    assert said.shown_fluents(3)[atom] is False and "has to wait" in said.text(3) and not said.claimed
    post = replace(post, still=DEFAULT.look + 2.0)
    later = diagnose(w, "human", post, ep.mind.expected("human"), ep.mind.planned("human")[0], owner)
    assert "fluent" not in {later.kind, *(r.kind for r in later.rivals)}


def test_a_precondition_human_tries_and_looks_before_it_works_out_why_alone() -> None:
    """Unaware that its sub-task must wait, it stands confused at its first action; however impatient
    (a hazard of 1 per tick), it first tries and looks ``search`` seconds before it works out why."""
    ep = Episode(aog_of(JUICE), EpisodeConfig(condition="control", seed=0, traits=HumanTraits(
        error="precondition", patience=0.01, search=1.5)), default_planner())
    human, w = ep.humans["human"], ep.world
    (victim,) = human.belief.unaware
    while not human.confused and w.t < 10:
        ep.tick()
    assert human.confused and human.current == victim
    since = w.t
    while human.current == victim and w.t < since + 5:
        ep.tick()
    assert w.t == pytest.approx(since + 1.5, abs=0.25) and victim not in human.belief.unaware


@pytest.mark.parametrize("spec", ["salad.xcook", "salad_plated.xcook", "apple_juice.xcook", "burger.xcook"])
def test_on_every_shipped_spec_a_fluent_error_sends_the_human_to_the_action_it_makes_possible(spec: str) -> None:
    """The false atom comes from the spec: false now, needed by the action the human heads for,
    made true by the step before it; the human is misled (the same human without the error would do
    another action) until it stands there and sees the truth."""
    aog = aog_of(str(SPECS / spec))
    ep = Episode(aog, EpisodeConfig(condition="control", seed=0, traits=HumanTraits(error="fluent")),
                 default_planner())
    human, w = ep.humans["human"], ep.world
    (atom,) = human.belief.fluents
    assert atom not in w.fluents and "human" not in atom.split()
    misled = 0.0
    while human.belief.fluents and w.t < 60:
        ep.tick()
        sid = human.intention()
        tid = human.next_action(sid, human.belief) if sid is not None and human.belief.fluents else None
        if tid is not None and atom in w.bound(tid, "human").pre:
            steps = w.tasks.subtasks[sid].terminals
            assert atom in w.bound(steps[steps.index(tid) - 1], "human").add  # the step it believes done
            misled += w.tick * human.erring
    assert not human.belief.fluents and misled >= 1.0 - 1e-6  # at least a second (one step on apple juice)


def test_the_robot_tells_a_fluent_error_from_an_order_error() -> None:
    """The robot reads the cause from where the human goes: on the salad (the robot fetches the
    plate) a fluent-error human walks to the board to cut a lettuce it believes there - the robot
    explains "fluent", naming that atom, and level 3 shows it (where the lettuce is; it claims no
    belief, as any of the three lettuces on the board would send the human there), after which the
    human knows; on the
    paper's setting (the human fetches the plate) an order-error human who takes a lettuce first is
    explained "order"."""
    aog = aog_of(SALAD)
    config = EpisodeConfig(condition="mind", seed=2, params=Params(level=3),
                           traits=HumanTraits(error="fluent", retention=1.0))
    ep = Episode(aog, config, default_planner())
    human = ep.humans["human"]
    (atom,) = human.belief.fluents
    lettuce = next(s for s in human.belief.queue if atom.split()[1] in aog.node(s).label.split())
    while not ep.explanations and ep.world.t < 20:
        ep.tick()
    e = ep.explanations[0]
    cause = e.data["cause"]
    assert e.human_erring and isinstance(cause, dict)
    assert {k: cause[k] for k in ("kind", "inferred", "fluent", "truth", "waits_for", "claimed")} == {
        "kind": "fluent", "inferred": lettuce, "fluent": atom, "truth": False, "waits_for": None, "claimed": False}
    say = Speech(aog, speaker="robot", listener="human")
    assert f"Note that {say.fluent(atom.replace(' board)', ' basket)'))}." in e.text and "think" not in e.text
    assert e.retained and human.belief.fluents and human.reading  # it reads first
    while human.reading:
        ep.tick()
    ep.tick()  # (read and reacted: it takes it in on its next step)
    assert human.belief.fluents == {}  # then it takes in the fluent it was shown
    now = human.intention()
    assert now is not None and not human.erring  # and acts on it: the first step of its sub-task (the basket)
    assert human.next_action(now, human.belief) == ep.world.tasks.subtasks[now].terminals[0]
    plate = sub(aog, "human-fetches-plate plate1")
    fetch = next(n.id for n in aog.nodes if plate in getattr(n, "children", []))
    order = Episode(aog, replace(config, traits=HumanTraits(error="order"), choices={fetch: plate}),
                    default_planner())
    while not order.explanations and order.world.t < 20:
        order.tick()
    o = order.explanations[0]
    assert o.human_erring and isinstance(o.data["cause"], dict) and o.data["cause"]["kind"] == "order"


def test_the_human_takes_in_what_was_said_not_what_the_plan_expects() -> None:
    aog = aog_of(JUICE)
    now = HumanTraits(retention=1.0, reaction=0.0)  # takes in a text-less explanation at once
    ep = Episode(aog, EpisodeConfig(condition="control", seed=0, traits=replace(now, error="fluent")),
                 default_planner())
    human = ep.humans["human"]
    ep.tick()
    before = list(human.belief.queue)
    assert human.receive(Heard())  # "you are expected to wait": nothing named, nothing changes
    assert human.belief.queue == before and human.belief.fluents
    assert human.receive(Heard(fluents={"(at apple1 board)": True}))  # shown what it believes: no change
    assert human.belief.fluents
    assert human.receive(Heard(fluents={"(at apple1 board)": False}))  # level 3 showed the fluent as it is
    assert human.belief.fluents == {} and not human.erring
    plated = aog_of(PLATED)
    plate = sub(plated, "human-fetches-plate plate1")
    ep2 = Episode(plated, EpisodeConfig(condition="control", seed=0, traits=replace(now, error="order")),
                  default_planner())
    h2 = ep2.humans["human"]
    ep2.tick()
    assert h2.intention() != plate and h2.erring
    h2.receive(Heard(goal=plate))  # told its goal: it goes to do it
    assert h2.belief.queue[0] == plate and h2.intention() == plate and not h2.erring


def test_level_3_shows_the_wrong_fluent_and_the_report_draws_it(tmp_path: Path) -> None:
    """A human who cut a lettuce and stands with it at the serving counter, where the plate is not
    (it believes the plate is there): the robot diagnoses the fluent, and level 3 - after levels 1
    and 2 - says it; the report marks it in the before/after picture."""
    aog = aog_of(SALAD)
    plate = sub(aog, "human-fetches-plate plate1")
    fetch = next(n.id for n in aog.nodes if plate in getattr(n, "children", []))
    config = EpisodeConfig(condition="mind", seed=0, params=Params(level=3),
                           traits=HumanTraits(error="fluent", retention=0.0), choices={fetch: plate})
    ep = Episode(aog, config, default_planner())
    w = ep.world
    first, lettuce = (s.subtask for s in ep.mind.schedule.agents["human"][:2])  # the plate, then a lettuce
    assert first == plate and aog.node(lettuce).label.startswith("prepare-lettuce")
    steps = w.tasks.subtasks[lettuce].terminals
    for tid in steps[:4]:  # picked, placed, cut and picked up again: it holds the cut lettuce
        w.force("human", tid)
    put = w.tasks.terminal(steps[4])
    w.place_agent("human", tuple(float(x) for x in w.kitchen.access(put.station or "")[0]))
    ep.humans["human"].current = lettuce
    while not ep.explanations and w.t < 5:
        ep.tick()
    e = ep.explanations[0]
    cause = e.data["cause"]
    assert isinstance(cause, dict) and (cause["kind"], cause["inferred"], cause["fluent"], cause["truth"]) == (
        "fluent", lettuce, "(at plate1 serve)", False)
    one = e.text.split(" Meanwhile, ")[0]
    assert one.startswith(("My current goal is", "I am waiting"))  # level 1 first, then 2, then 3
    if cause["claimed"]:
        assert "You may think the plate is at the serving counter, but the plate is at the plate rack." in e.text
    else:
        assert "Note that the plate is at the plate rack." in e.text
    from xcook.render.diff import write_report

    write_report(aog, ep.pictures(), tmp_path / "r")
    index = json.loads((tmp_path / "r" / "explanations.json").read_text())
    assert index["explanations"][0]["wrong_fluents"] == {"(at plate1 serve)": False}
    dot = (tmp_path / "r" / "explanation-01-fluents.dot").read_text()
    assert "the plate is not at the serving counter  (at plate1 serve) (you may believe otherwise)" in dot
    assert "legend" in dot and "purple: what really holds" in dot


def test_replay_reads_the_plans_in_the_log_for_its_explanations(tmp_path: Path) -> None:
    """Replay of a run's log: the explanations' robot half comes from the logged plan (not "I am
    waiting"), and the plan is replaced where the log records a replan."""
    from xcook.evaluation.replay import replay

    aog = aog_of(PLATED)
    plate = sub(aog, "human-fetches-plate plate1")
    fetch = next(n.id for n in aog.nodes if plate in getattr(n, "children", []))
    log = tmp_path / "run.jsonl"
    s = run_episode(aog, EpisodeConfig(condition="mind", seed=0, traits=HumanTraits(error="order", retention=0.0),
                                       choices={fetch: plate}), log=log)
    parsed = read_log(log, strict=True)
    replanned = [tk for tk in parsed.ticks if "replan" in tk.extra]
    assert len(replanned) == s.replans >= 1
    result = replay(aog, parsed, seed=0)
    assert result.decisions
    first = result.decisions[0]
    assert first.text.startswith("My current goal is preparing the first lettuce.")
    assert first.expected == plate


def test_a_pursued_sub_task_that_must_wait_is_explained_not_planned_around() -> None:
    """The mind replans when a human persists in another sub-task after the explanation, but not
    when that sub-task must wait for others: committing the human to it would not help."""
    from xcook.runtime.inference import Posterior
    from xcook.runtime.mind import Disparity, RobotMind
    from xcook.runtime.world import World

    aog = aog_of(SALAD)
    serve = sub(aog, "serve-plate plate1")

    def replans_after_persisting(pursued: str) -> int:
        world = World(aog)
        mind = RobotMind(world, default_planner(), Params(), robots=["robot"], humans=["human"])
        assert pursued not in mind.expected("human")
        mind.disparities["human"] = Disparity(since=-10.0, explained=-10.0)  # explained long ago
        mind.step({"human": Posterior(0.0, {pursued: 0.95, "idle": 0.05}, {})})
        return len(mind.replans)

    assert not World(aog).tasks.ready(serve, set())
    assert replans_after_persisting(serve) == 0
    robot_plate = sub(aog, "robot-fetches-plate plate1")  # ready, not what the plan expects of the human
    assert replans_after_persisting(robot_plate) == 1


def test_an_unexplained_disparity_is_planned_around_only_on_evidence_held_long_enough() -> None:
    """Without an explanation the mind replans around a persisting human only once the disparity
    has been evident (the Bayes factor against the plan on every tick) for ``mind_patience +
    replan_patience``: a disparity held by P(match) < tau alone, after a moment of evidence (an
    improbable step of a noisy walk), is not."""
    from xcook.runtime.inference import Posterior
    from xcook.runtime.mind import RobotMind
    from xcook.runtime.world import World

    aog = aog_of(SALAD)
    robot_plate = sub(aog, "robot-fetches-plate plate1")  # ready, not what the plan expects of the human

    def replans(evident_for: float, then: float) -> int:
        """The human looks like pursuing the robot's plate: strongly for ``evident_for`` seconds,
        then (as confidently, but no longer against the plan by the Bayes factor) ``then`` more."""
        world = World(aog)
        mind = RobotMind(world, default_planner(), Params(), robots=["robot"], humans=["human"])
        expected = sorted(mind.expected("human"))
        prior = {c: 0.2 / len(expected) for c in expected} | {robot_plate: 0.4, "idle": 0.4}  # share 0.2
        for i in range(round((evident_for + then) / world.tick)):
            match = 0.01 if i * world.tick < evident_for else 0.3  # 0.3: below tau, above the share
            probs = {c: match / len(expected) for c in expected} | {robot_plate: 0.95 - match, "idle": 0.05}
            post = Posterior(world.t, probs, {}, prior=prior)
            mind.disparity("human", post)
            mind.step({"human": post})
            if mind.replans:
                return 1
            world.step()
        return 0

    assert replans(0.5, 5.0) == 0  # a moment of evidence, then held only by P(match) < tau
    assert replans(2.5, 0.0) == 1  # evident for mind_patience + replan_patience


def test_a_disparity_begins_on_evidence_against_the_plan_and_lasts_while_p_match_is_below_tau() -> None:
    """Below tau is not enough: the evidence must be against the plan's expectation by the Bayes
    factor ``disparity_factor`` (prior odds / posterior odds) to begin a disparity; once begun, it
    lasts while P(match) < tau, and ends above it."""
    from xcook.runtime.inference import Posterior
    from xcook.runtime.mind import RobotMind
    from xcook.runtime.world import World

    world = World(aog_of(SALAD))
    mind = RobotMind(world, default_planner(), Params(), robots=["robot"], humans=["human"])
    expected = mind.expected("human")
    others = [f"c{i}" for i in range(7)]  # candidates the plan does not expect, uniform prior

    def post(p: float) -> Posterior:
        cands = [*sorted(expected), *others]
        probs = {c: p / len(expected) if c in expected else (1 - p) / len(others) for c in cands}
        return Posterior(0.0, probs, {}, prior=dict.fromkeys(cands, 1 / len(cands)))

    tau, share = mind.params.tau, len(expected) / (len(expected) + len(others))
    slight, strong = 0.9 * share, share / 5  # Bayes factors about 1.1 and 6
    assert slight < tau and mind.params.disparity_factor == 3.0
    assert not mind.disparity("human", post(slight))  # below tau and below the share: no evidence to speak of
    assert mind.disparity("human", post(strong))  # begins
    assert mind.evident("human")
    assert mind.disparity("human", post(slight))  # lasts while below tau
    assert not mind.evident("human")  # but is not on evidence now: no further explanation for it
    assert mind.disparity("human", post(tau - 0.01))
    assert not mind.disparity("human", post(tau + 0.01))  # ends
    assert not mind.disparity("human", post(slight))  # and must begin again on evidence


def test_misled_time_counts_only_what_the_belief_made_the_human_do_otherwise() -> None:
    """On salad_plated the board is a cell past the basket: a human who wrongly believes the lettuce
    already on the board walks the right way most of the time it errs, which is not misled time;
    the other errors are never misled longer than they err."""
    aog = compile_file(SPECS / "salad_plated.xcook").aog
    fluent = run_episode(aog, EpisodeConfig(condition="mind", seed=1, traits=HumanTraits(error="fluent")))
    assert 0 < fluent.misled_time < fluent.erring_time
    right = run_episode(aog, EpisodeConfig(condition="mind", seed=1, traits=HumanTraits()))
    assert right.erring_time == right.misled_time == 0
    for error in ("order", "precondition", "assignment"):
        s = run_episode(aog, EpisodeConfig(condition="mind", seed=2, traits=HumanTraits(error=error)))
        assert s.misled_time <= s.erring_time
