"""Issue 30: calibration (reliability bins, ECE, the calibration step), bootstrap intervals over
trials, each player's own habits online, and dish demand from every pot, on hand-made logs."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from xcook.evaluation.baselines import Markov, count_transitions, dish_demand, tracks_of, transition_table
from xcook.evaluation.calibration import fit_sharpness, sharpen, sharpen_row
from xcook.evaluation.evaluate import Score, bootstrap, evaluate, table
from xcook.evaluation.habits import fit_strength, own_counts, with_habits
from xcook.evaluation.report import write_evaluation_report
from xcook.logs import schema as L

# a corridor: station A above (1,1), a counter C above (1,3), station B above (1,5)
ROWS = ["XAXCXBX", "X     X", "XXXXXXX"]
LAYOUT = L.LayoutInfo(name="corridor", rows=ROWS, stations={"a": [(0, 1)], "c": [(0, 3)], "b": [(0, 5)]},
                      station_kinds={"a": "A", "b": "B", "c": "C"})
COL = {"A": 1, "C": 3, "B": 5}


def tour(kinds: str, name: str) -> L.Log:
    """A player who walks along the corridor and interacts with the stations of ``kinds`` in order."""
    ticks: list[L.Tick] = []
    col = 1
    for kind in kinds:
        goal = COL[kind]
        while col != goal:
            col += 1 if goal > col else -1
            ticks.append(L.Tick(tick=len(ticks), t=len(ticks) * 0.2,
                                agents={"h": L.AgentState(pos=(1.0, float(col)), action="move")}))
        ev = L.Interaction(kind="pickup", station=kind.lower(), station_kind=kind)
        ticks.append(L.Tick(tick=len(ticks), t=len(ticks) * 0.2,
                            agents={"h": L.AgentState(pos=(1.0, float(col)), action="interact", event=ev)}))
    header = L.Header(layout=LAYOUT, agents=[L.AgentInfo(name="h", role="human")], tick=0.2,
                      source=L.Source(kind="test", file="train.pickle"))
    return L.Log(path=f"{name}.jsonl", header=header, ticks=ticks)


def one_hot(tr_kinds: list[str], targets: list[str | None], p_right: float) -> np.ndarray:
    """Rows that give the true kind ``p_right`` and share the rest."""
    k = len(tr_kinds)
    rows = np.full((len(targets), k), (1 - p_right) / (k - 1))
    for i, g in enumerate(targets):
        rows[i, tr_kinds.index(g or tr_kinds[0])] = p_right
    return rows


def test_ece_is_the_gap_between_confidence_and_accuracy() -> None:
    tr = tracks_of(tour("ABABAB", "t1"))[0]
    idx = tr.scored()
    # always 0.9 on the true kind: accurate every time, 0.9 confident: ECE = 0.1, all in the last bin
    s = Score()
    s.add(one_hot(tr.kinds, tr.target, 0.9), tr)
    summ = s.summary()
    assert summ["top1"] == 1.0 and abs(summ["ece"] - 0.1) < 1e-9  # type: ignore[operator]
    assert summ["reliability_ticks"]["0.9-1.0"] == len(idx)  # type: ignore[index]
    assert summ["reliability"]["0.9-1.0"] == 1.0  # type: ignore[index]
    assert "top1_ci" not in summ  # one trial: no interval (resampling it gives itself)
    # 0.6 on a wrong kind every tick: never right, 0.6 confident
    wrong = np.roll(one_hot(tr.kinds, tr.target, 0.6), 1, axis=1)
    s = Score()
    s.add(wrong, tr)
    assert s.summary()["top1"] == 0.0 and abs(s.summary()["ece"] - 0.6) < 1e-9  # type: ignore[operator]


def test_bootstrap_intervals_resample_trials() -> None:
    good, bad = tracks_of(tour("ABABABAB", "good"))[0], tracks_of(tour("ABABABAB", "bad"))[0]
    s = Score()
    s.add(one_hot(good.kinds, good.target, 0.9), good)
    s.add(np.roll(one_hot(bad.kinds, bad.target, 0.9), 1, axis=1), bad)
    summ = s.summary()
    lo, hi = summ["top1_ci"]["lo"], summ["top1_ci"]["hi"]  # type: ignore[index]
    # two equal trials, one always right and one never: resamples of them range from 0 to 1
    assert summ["top1"] == 0.5 and lo == 0.0 and hi == 1.0
    assert summ["mean_ll_ci"]["lo"] < summ["mean_ll"] < summ["mean_ll_ci"]["hi"]  # type: ignore[index,operator]
    # identical trials: no spread at all
    same = bootstrap(np.stack([s.parts["good.jsonl"]] * 5))
    assert same["top1"] == (1.0, 1.0)
    assert "[" in table({"x": {"corridor": summ, "overall": summ}})


def test_the_calibration_step_keeps_the_top_kind_and_softens_over_confidence() -> None:
    p = np.array([[0.7, 0.2, 0.1], [0.2, 0.5, 0.3]])
    for a in (0.5, 1.0, 1.7):
        q = sharpen(p, a)
        assert np.allclose(q.sum(axis=1), 1) and (q.argmax(axis=1) == p.argmax(axis=1)).all()
    assert np.array_equal(sharpen(p, 1.0), p)
    assert np.allclose([sharpen_row(list(row), 0.6) for row in p], sharpen(p, 0.6))  # replay's, per tick
    assert sharpen(p, 0.5)[0, 0] < 0.7 < sharpen(p, 2.0)[0, 0]
    tr = tracks_of(tour("ABABABABAB", "c"))[0]
    right = one_hot(tr.kinds, tr.target, 0.98)
    # 0.98 confident, right on 3 ticks in 4: over-confident, softened (a < 1)
    rows = right.copy()
    scored = tr.scored()
    rows[scored[::4]] = np.roll(right[scored[::4]], 1, axis=1)
    assert fit_sharpness([(rows, tr)]) < 1.0
    # 0.4 on the true kind (0.3 on each other) and always right: under-confident, sharpened (a > 1)
    assert fit_sharpness([(one_hot(tr.kinds, tr.target, 0.4), tr)]) > 1.0


def test_own_habits_count_only_what_the_player_did_before() -> None:
    tr = tracks_of(tour("ACACACAC", "h"))[0]
    own = own_counts(tr, ["held", "last"])
    first = tr.events[0][0]
    assert not own[: first + 1].any()  # nothing is known before the first interaction is over
    c = tr.kinds.index("C")
    # after A the player went to C; known once the second segment (A -> C) is over, never before
    second = tr.events[1][0]
    after_a = [i for i in range(len(tr.ticks)) if tr.last[i] == "A"]
    assert all(own[i].sum() == 0 for i in after_a if i <= second)
    assert all(own[i, c] > 0 for i in after_a if i > second)
    rows = np.full((len(tr.ticks), len(tr.kinds)), 1 / len(tr.kinds))
    assert np.array_equal(with_habits(tr, rows, ["held", "last"], 0.0), rows)
    mixed = with_habits(tr, rows, ["held", "last"], 1.0)
    assert np.allclose(mixed.sum(axis=1), 1) and mixed[after_a[-1], c] > rows[after_a[-1], c]


def test_habit_strength_is_fitted_to_players_unlike_the_population() -> None:
    names = ["held", "last"]
    population = [tracks_of(tour("ABABABABAB", f"p{i}"))[0] for i in range(3)]
    counts = count_transitions(population, names)
    prior = {"A": 1.0, "B": 1.0, "C": 1.0}
    # a player who goes to the counter after A, unlike everyone else: its own habits win
    odd = [tracks_of(tour("ACACACACACAC", f"odd{i}"))[0] for i in range(2)]
    rows = {id(tr): transition_table(tr, prior, counts, names) for tr in odd}
    k = fit_strength(odd, rows, names)
    assert k > 0
    tr = odd[0]
    late = [i for i in range(len(tr.ticks)) if tr.last[i] == "A" and i > tr.events[3][0]]
    c = tr.kinds.index("C")
    mixed = with_habits(tr, rows[id(tr)], names, k)
    assert all(mixed[i, c] > 0.5 > rows[id(tr)][i, c] for i in late)  # the population says B, the player C


def test_dish_demand_counts_every_pot_minus_the_dishes_on_their_way() -> None:
    pots = ["0,1", "0,2"]
    assert dish_demand({}, pots, 0, 0) == "none"
    assert dish_demand({"0,1": "soup:3:cooking"}, pots, 0, 0) == "one"
    assert dish_demand({"0,1": "soup:3:cooking", "0,2": "soup:3:ready"}, pots, 0, 0) == "more"
    assert dish_demand({"0,1": "soup:3:cooking", "0,2": "soup:3:ready"}, pots, 0, 1) == "one"  # a partner's dish
    assert dish_demand({"0,1": "soup:2:idle"}, pots, 0, 0) == "none"
    assert dish_demand({"0,1": "soup:2:idle"}, pots, 1, 0) == "one"  # full once the partner's onion is in
    assert dish_demand({"5,5": "soup:3:ready"}, pots, 0, 0) == "none"  # a soup on a counter is no pot's


def test_evaluate_report_has_the_reliability_diagram(tmp_path: Path) -> None:
    train = [tracks_of(tour("ABABABAB", f"r{i}"))[0] for i in range(3)]
    results = evaluate(train, train, [Markov()])
    files = write_evaluation_report(results, "in-sample, for the test", tmp_path / "rep")
    png = (tmp_path / "rep" / "reliability.png").read_bytes()
    page = (tmp_path / "rep" / "index.html").read_text()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 5000
    assert "Expected calibration error" in page and "reliability.png" in page and "[" in page
    assert sorted(Path(f).name for f in files) == ["index.html", "reliability.png"]
