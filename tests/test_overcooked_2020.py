"""The Overcooked importer under the 2020 rules (issue s21): rules read from the play, a spec with
tomatoes, chosen orders and an explicit cooking start, every interaction a sub-task."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pandas as pd
import pytest

from xcook.cli import main
from xcook.compiler import ir
from xcook.compiler.pipeline import compile_file
from xcook.evaluation.baselines import tracks_of
from xcook.evaluation.replay import TemplateCandidates, replay, templates
from xcook.logs.overcooked.importer import import_overcooked
from xcook.logs.overcooked.rules import detect
from xcook.logs.overcooked.source import read_trials
from xcook.logs.schema import read_log

DATA = Path(__file__).parent / "data" / "overcooked"

# a tiny 2020 kitchen: onions, tomatoes, a pot on top, dishes and the window below
GRID = ["XOTPX",
        "X   X",
        "X  2X",
        "XDSXX"]
MOVES = {"up": (0, -1), "down": (0, 1), "left": (-1, 0), "right": (1, 0), "stay": (0, 0)}
COOK = {"onion": 4, "tomato": 2}  # cook steps per ingredient in the simulation


def simulate(script: list[str], orders: list[list[str]], start: tuple[int, int] = (1, 1)) -> list[dict[str, Any]]:
    """Rows of a 2020-schema trial: player 0 follows ``script``, player 1 stays at the ``2`` cell.
    A minimal Overcooked: moving into a non-floor cell only turns; interact picks from a dispenser,
    puts an ingredient in the pot, starts an idle pot empty-handed, scoops a ready soup, delivers."""
    players = [{"position": list(start), "orientation": [0, -1], "held_object": None},
               {"position": [3, 2], "orientation": [0, -1], "held_object": None}]
    pot: dict[str, Any] | None = None
    rows = []
    for n, act in enumerate([*script, "stay"]):
        objects = [pot] if pot else []
        state = {"players": json.loads(json.dumps(players)), "objects": json.loads(json.dumps(objects)),
                 "bonus_orders": [], "all_orders": [{"ingredients": o} for o in orders], "timestep": n}
        joint = ["interact" if act == "interact" else list(MOVES[act]), [0, 0]]
        rows.append({"state": json.dumps(state), "joint_action": json.dumps(joint), "reward": 0, "score": 0,
                     "time_elapsed": 0.15 * n, "cur_gameloop": n + 1, "layout": json.dumps([list(r) for r in GRID]),
                     "layout_name": "tiny", "trial_id": "t1", "player_0_id": "a", "player_1_id": "b"})
        p = players[0]
        x, y = p["position"]
        held = p["held_object"]["name"] if p["held_object"] else None
        if act == "interact":
            fx, fy = x + p["orientation"][0], y + p["orientation"][1]
            ch = GRID[fy][fx]
            if ch in "OTD" and held is None:
                p["held_object"] = {"name": {"O": "onion", "T": "tomato", "D": "dish"}[ch], "position": [x, y]}
            elif ch == "P" and held in ("onion", "tomato") and (pot is None or pot["is_idle"]):
                pot = pot or {"name": "soup", "position": [fx, fy], "_ingredients": [], "is_idle": True,
                              "is_cooking": False, "is_ready": False, "cook_time": -1, "_cooking_tick": -1}
                pot["_ingredients"].append({"name": held, "position": [fx, fy]})
                p["held_object"] = None
            elif ch == "P" and held is None and pot and pot["is_idle"]:
                pot.update(is_idle=False, is_cooking=True, _cooking_tick=0,
                           cook_time=sum(COOK[i["name"]] for i in pot["_ingredients"]))
            elif ch == "P" and held == "dish" and pot and pot["is_ready"]:
                p["held_object"], pot = {"name": "soup", "position": [x, y]}, None
            elif ch == "S" and held == "soup":
                p["held_object"] = None
        elif act != "stay":
            dx, dy = MOVES[act]
            p["orientation"] = [dx, dy]
            if GRID[y + dy][x + dx] == " ":
                p["position"] = [x + dx, y + dy]
        if pot and pot["is_cooking"]:
            pot["_cooking_tick"] += 1
            if pot["_cooking_tick"] >= pot["cook_time"]:
                pot.update(is_cooking=False, is_ready=True)
    return rows


# onion, then tomato, into the pot; start it; a dish; wait; scoop; deliver
SCRIPT = ["interact", "right", "right", "up", "interact",
          "left", "up", "interact", "right", "up", "interact",
          "interact",
          "left", "left", "down", "down", "interact",
          "up", "right", "right", "up", "stay", "stay", "interact",
          "left", "down", "down", "interact"]
EXPECTED = [("pickup", "onion_dispenser"), ("put", "pot"), ("pickup", "tomato_dispenser"), ("put", "pot"),
            ("use", "pot"), ("pickup", "dish_dispenser"), ("scoop", "pot"), ("deliver", "serving")]
# the sub-task (method) each of those interactions is a step of
EXPECTED_METHOD = ["fetch-onion", "fetch-onion", "fetch-tomato", "fetch-tomato", "cook-by-hand",
                   "dish-and-deliver", "dish-and-deliver", "dish-and-deliver"]


def write_csv(path: Path, rows: list[dict[str, Any]]) -> Path:
    pd.DataFrame(rows).to_csv(path, index=False)
    return path


@pytest.fixture
def tiny(tmp_path: Path) -> Path:
    return write_csv(tmp_path / "tiny.csv", simulate(SCRIPT, [["onion", "tomato"], ["tomato"]]))


def test_a_known_2020_sequence_gives_exactly_its_targets_and_sub_tasks(tiny: Path, tmp_path: Path) -> None:
    res = import_overcooked(tiny, tmp_path / "out")
    assert res.warnings == []
    log = read_log(res.logs[0], strict=True)
    assert log.header.source.details["rules"] == "2020"
    events = [(i, tk.agents["p0"].event) for i, tk in enumerate(log.ticks)
              if tk.agents["p0"].event is not None and tk.agents["p0"].event.kind != "noop"]
    assert [(e.kind, e.station_kind) for _, e in events] == EXPECTED
    (track,) = tracks_of(log, ["p0"])
    # every tick up to an interaction targets it; after the last one nothing is left to predict
    want: list[str | None] = []
    last = -1
    for i, e in events:
        want += [e.station_kind] * (i - last)
        last = i
    want += [None] * (len(log.ticks) - 1 - last)
    assert track.target == want
    aog = compile_file(res.specs[0]).aog
    kinds = dict(log.header.layout.station_kinds)
    source = TemplateCandidates(templates(aog, kinds), {s.name: [(int(r), int(c)) for r, c in s.cells]
                                                        for s in aog.layout.stations})
    assert source.explicit_cook
    for (i, e), method in zip(events, EXPECTED_METHOD, strict=True):
        cands, blocked = source(track.held[i], track.objects[i], "p0", track.coming[i])
        # the interaction is the step of a candidate of that sub-task, at that kind of station, not blocked
        match = [c for c in cands if c.label.split(" ")[0] == method and kinds[c.station or ""] == e.station_kind]
        assert match, (i, e, [c.label for c in cands])
        assert all(c.id not in blocked for c in match)
    # the mind inference, on its own AoG weights, ranks that sub-task first when the player interacts
    result = replay(aog, log, "p0")
    for (i, _), method in zip(events, EXPECTED_METHOD, strict=True):
        post = result.ticks[i].posterior
        assert max(post, key=post.__getitem__).split(" ")[0] == method, (i, post)


def test_the_2020_spec_checks_plans_and_models_the_orders(tiny: Path, tmp_path: Path,
                                                          capsys: pytest.CaptureFixture[str]) -> None:
    res = import_overcooked(tiny, tmp_path / "out")
    text = res.specs[0].read_text()
    assert "; 2020 rules (read from the trials)" in text and "; The orders: onion+tomato, tomato." in text
    assert main(["check", str(res.specs[0])]) == 0
    aog = compile_file(res.specs[0]).aog
    by_method = {n.method: n for n in aog.nodes if getattr(n, "method", None)}
    assert {"soup-onion-tomato", "soup-tomato", "fetch-tomato", "relay-tomato", "cook-by-hand",
            "dish-and-deliver", "relay-dish"} <= set(by_method)
    assert "cook-at-three" not in by_method and "soup-onion-onion-onion" not in by_method
    # make-soup is an Or over the two orders, equally likely
    (orn,) = [n for n in aog.nodes if isinstance(n, ir.OrNode) and n.task == "make-soup"]
    assert {getattr(aog.node(c), "method", None) for c in orn.children} == {"soup-onion-tomato", "soup-tomato"}
    assert orn.probabilities == pytest.approx([0.5, 0.5])
    starts = [n for n in aog.nodes if isinstance(n, ir.Terminal) and n.action == "start-cook"]
    assert starts and {n.station for n in starts} == {"pot1"} and {a for n in starts for a in n.agents} == {"p0", "p1"}
    capsys.readouterr()
    assert main(["plan", str(res.specs[0]), "--json"]) == 0
    plan = json.loads(capsys.readouterr().out)["dp"]
    labels = [s["label"].split(" ")[0] for steps in plan["schedule"]["agents"].values() for s in steps]
    assert plan["valid"] and "cook-by-hand" in labels and any(m.startswith("fetch-tomato") for m in labels)


def test_rules_are_read_from_the_play_not_the_schema(tmp_path: Path) -> None:
    # the re-release of the 2019 data: 2020 schema, every recipe listed in all_orders, 2019 play
    (trial,) = read_trials(DATA / "hh_2019_json_sample.pickle")
    assert trial.schema == "2020" and len(trial.rows[0].state.orders) == 9
    assert detect([trial]).year == "2019"
    res = import_overcooked(DATA / "hh_2019_json_sample.pickle", tmp_path / "a")
    assert "2019 rules: three onions into a pot, cooking starts at three" in res.specs[0].read_text()
    assert "rules" not in read_log(res.logs[0]).header.source.details
    # the 2020 trials
    for lay, trials in _by_layout(read_trials(DATA / "hh_2020_sample.csv")).items():
        rules = detect(trials)
        assert rules.year == "2020" and rules.evidence.startswith("row "), lay
    # each kind of evidence alone, on an onion-only trial of the tiny kitchen
    onions = ["interact", "right", "right", "up", "interact"]
    two = [*onions, "left", "left", "up", "interact", "right", "right", "up", "interact"]
    cases = {
        "started by hand below three": (two + ["interact"], "a soup of 2 ingredient(s) is cooking"),
        "three waiting": (two + ["left", "left", "up", "interact", "right", "right", "up", "interact"],
                          "a pot of 3 ingredients waits to be started"),
        "a tomato held": (["right", "up", "interact"], "player 0 holds a tomato"),
    }
    for name, (script, why) in cases.items():
        trials = read_trials(write_csv(tmp_path / "c.csv", simulate(script, [["onion"] * 3])))
        rules = detect(trials)
        assert rules.year == "2020" and rules.evidence.endswith(why), name
    # onions put in, nobody starts the pot (the three-onion soup would start itself): 2019 rules
    trials = read_trials(write_csv(tmp_path / "d.csv", simulate(two, [["onion"] * 3])))
    assert detect(trials).year == "2019"


def _by_layout(trials: list[Any]) -> dict[str, list[Any]]:
    out: dict[str, list[Any]] = {}
    for t in trials:
        out.setdefault(t.layout_name, []).append(t)
    return out


def test_the_2020_samples_import_without_the_onion_soup_warning(tmp_path: Path,
                                                              capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["import", "overcooked", str(DATA / "hh_2020_sample.csv"), "--out", str(tmp_path / "a")]) == 0
    err = capsys.readouterr().err
    assert "warning" not in err
    for spec in (tmp_path / "a" / "specs").iterdir():
        assert main(["check", str(spec)]) == 0
        assert "(:action start-cook" in spec.read_text()
    assert main(["import", "overcooked", str(DATA / "train_2019_sample.pickle"), "--out", str(tmp_path / "b")]) == 0
    err = capsys.readouterr().err
    assert "warning" not in err and "tomato" not in err
    for spec in (tmp_path / "b" / "specs").iterdir():
        text = spec.read_text()
        assert "(:action start-cook" not in text and "tomato" not in text.split("(define (problem")[1]


def test_what_is_still_not_modelled_is_named(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # the orders take only onions, yet the player fetches a tomato (and puts it in)
    script = ["right", "up", "interact", "right", "up", "interact", "interact"]
    src = write_csv(tmp_path / "t.csv", simulate(script, [["onion"], ["onion", "onion"]]))
    assert main(["import", "overcooked", str(src), "--out", str(tmp_path / "a")]) == 0
    err = capsys.readouterr().err
    assert (f"{src}: warning: layout 'tiny': the players of 1 trial(s) use tomatoes but no order of the spec "
            "takes one, so their tomato interactions have no sub-task") in err
    # an order of an ingredient the kitchen has no dispenser of is left out, and said so
    rows = simulate(["interact", "right", "right", "up", "interact", "interact"], [["onion"], ["tomato"]])
    grid = json.dumps([list(r.replace("T", "X")) for r in GRID])
    src = write_csv(tmp_path / "u.csv", [{**r, "layout": grid} for r in rows])
    assert main(["import", "overcooked", str(src), "--out", str(tmp_path / "b")]) == 0
    err = capsys.readouterr().err
    assert "no dispenser for the order(s) tomato: the spec leaves them out" in err
    text = (tmp_path / "b" / "specs" / "tiny.xcook").read_text()
    assert "soup-onion" in text and "soup-tomato" not in text and "fetch-tomato" not in text


def _state_with(rows: list[dict[str, Any]], n: int, **change: Any) -> list[dict[str, Any]]:
    state = json.loads(rows[n]["state"])
    for k, v in change.items():
        if k == "soup":
            state["objects"] = [{"name": "soup", "position": [3, 0], "_ingredients": v, "is_idle": True,
                                 "is_cooking": False, "is_ready": False, "cook_time": -1}]
        elif k == "held":
            state["players"][0]["held_object"] = {"name": v, "position": [1, 1]}
        else:
            state[k] = v
    return [*rows[:n], {**rows[n], "state": json.dumps(state)}, *rows[n + 1:]]


BAD_2020 = [
    ({"soup": [{"name": "cheese"}]}, "a soup's ingredient 'cheese' is not an ingredient (onion or tomato)"),
    ({"soup": [{"name": "onion"}] * 4}, "a soup of 4 ingredients (a pot takes at most 3)"),
    ({"soup": "onion"}, "a soup's _ingredients 'onion' is not a list"),
    ({"all_orders": [{"ingredients": ["onion"] * 4}]}, "is not a list of 1 to 3 ingredients"),
    ({"all_orders": [{"ingredients": []}]}, "is not a list of 1 to 3 ingredients"),
    ({"bonus_orders": [{"ingredients": ["onion", "lettuce"]}]},
     "an order of bonus_orders's ingredient 'lettuce' is not an ingredient"),
    ({"all_orders": {"ingredients": ["onion"]}}, "the state's all_orders {'ingredients': ['onion']} is not a list"),
    ({"bonus_orders": 0}, "the state's bonus_orders 0 is not a list"),
    ({"all_orders": ["onion"]}, "an order of all_orders is 'onion', not an object"),
    ({"held": "lettuce"}, "player 0 holds 'lettuce' (not one of onion, tomato, dish, soup)"),
]


@pytest.mark.parametrize(("change", "what"), BAD_2020)
def test_bad_2020_cells_are_located_errors(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                           change: dict[str, Any], what: str) -> None:
    rows = _state_with(simulate(SCRIPT, [["onion", "tomato"]]), 6, **change)
    src = write_csv(tmp_path / "trials.csv", rows)
    capsys.readouterr()
    assert main(["import", "overcooked", str(src), "--out", str(tmp_path / "out")]) == 1
    err = capsys.readouterr().err
    first = err.splitlines()[0]
    assert first.startswith(f"{src}:8:1: error: line 8 (layout 'tiny', trial_id 't1'): "), err
    assert what in first and "Traceback" not in err
    assert not (tmp_path / "out").exists()
