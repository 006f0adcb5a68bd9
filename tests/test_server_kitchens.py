"""``xcook serve`` on kitchens other than the salad's, as a new research group would run it: the
scripted participant (tests/server_bot.py) plays complete sessions over the real protocol - the
training try, then the main task under each condition - and the database's export is read back by
``xcook replay`` (the same explanations at the same ticks) and ``xcook study analyze``. Then a
spec with two humans, participants who abandon, reconnect or play at once, and databases that are
not the study's."""

from __future__ import annotations

import csv
import json
import random
import sqlite3
from pathlib import Path
from typing import Any

import pytest
from fastapi.testclient import TestClient
from starlette.testclient import WebSocketTestSession

from tests.server_bot import Bot, planned_stations
from tests.test_logs_unfamiliar import two_humans
from tests.test_server import SURVEY, _auth, _join
from tests.test_server_process import _free_port
from xcook.cli import main
from xcook.compiler.pipeline import compile_file
from xcook.diagnostics import XcookError
from xcook.evaluation.replay import replay
from xcook.logs.schema import read_log
from xcook.runtime.params import DEFAULT
from xcook.server.app import Study, create_app
from xcook.server.db import Store
from xcook.server.export import export

ROOT = Path(__file__).resolve().parent.parent
KITCHENS = [  # (spec, condition): one human and one or two robots, agents of any name, YAML, passive cooking
    (ROOT / "specs" / "soup.xcook", "mind"),
    (ROOT / "tests" / "data" / "tea.xcook", "heuristic"),
    (ROOT / "tests" / "data" / "bakery.yaml", "control"),
    (ROOT / "tests" / "data" / "deli.xcook", "mind"),
    (ROOT / "specs" / "burger.xcook", "heuristic"),
]


def _study(spec: Path, db: Path, conditions: tuple[str, ...], max_time: float = 60.0, **kw: Any) -> Study:
    params = DEFAULT.model_copy(update={"max_time": max_time})
    study = Study(compile_file(str(spec)).aog, str(spec), Store(db), "admin", params=params, speed=100.0,
                  conditions=conditions, **{"tries": 1, "training_time": 60.0, **kw})
    study.rng = random.Random(7)  # type: ignore[assignment]  # the seeds, so the test is repeatable
    return study


def _play(ws: WebSocketTestSession, study: Study, *, idle: bool = False,
          stop_after: float | None = None) -> dict[str, Any]:
    """Play the current game: the bot follows the recorded plan (main task) or explores (training),
    or stands ``idle``; ``stop_after``: leave after that many game seconds (None: play to the end)."""
    start = ws.receive_json()
    assert start["type"] == "start", start
    header = json.loads(next(s.header for s in study.store.sessions() if s.id == start["session"]))
    plan = planned_stations(study.aog, header, start["you"]) if start["kind"] == "main" and not idle else []
    bot = Bot(start, plan, aog=study.aog, explore=not idle)
    states, shown, errors = [], [], []
    while True:
        msg = ws.receive_json()
        if msg["type"] == "end":
            return {**msg, "states": states, "explanations": shown, "errors": errors, "start": start}
        if msg["type"] == "error":
            errors.append(msg)
        if msg["type"] == "explanation":
            shown.append(msg)
            bot.heard(msg)
        if msg["type"] == "state":
            states.append(msg)
            if stop_after is not None and msg["t"] >= stop_after:
                return {"states": states, "explanations": shown, "errors": errors, "start": start}
            step = bot.decide(msg)
            if step is not None:
                ws.send_json(step)


def _session(client: TestClient, study: Study, token: str, kind: str, **kw: Any) -> dict[str, Any]:
    r = client.post("/api/game", json={"kind": kind}, headers=_auth(token))
    assert r.status_code == 200, r.text
    with client.websocket_connect(f"/api/ws?token={token}") as ws:
        return _play(ws, study, **kw)


def _replays_the_served_explanations(study: Study, out: Path) -> list[Path]:
    logs = export(study.store, out).logs
    for path in logs:
        log = read_log(path, strict=True)
        res = replay(study.aog, log)
        assert res.mode == "terminals"
        you = log.header.source.details["agent"]  # replay explains to the participant's agent
        served = [(m.tick, m.text) for m in log.messages if m.receiver == you]
        assert [(d.tick, d.text) for d in res.decisions] == served, path.name
    return logs


@pytest.mark.parametrize(("spec", "condition"), KITCHENS, ids=lambda x: getattr(x, "name", x))
def test_a_complete_session_on_an_unfamiliar_kitchen(spec: Path, condition: str, tmp_path: Path) -> None:
    study = _study(spec, tmp_path / "s.sqlite", (condition,), max_time=20.0)
    client = TestClient(create_app(study))
    token = _join(client)
    training = _session(client, study, token, "training")
    assert training["success"] and training["phase"] == "main", training["reason"]
    end = _session(client, study, token, "main")
    assert end["phase"] == "survey" and not end["errors"]
    states = end["states"]
    assert [s["tick"] for s in states] == list(range(1, len(states) + 1))
    you, robots = end["start"]["you"], [a.name for a in study.aog.agents if a.kind == "robot"]
    assert all(states[0]["agents"][r]["pos"] != states[-1]["agents"][r]["pos"] or
               any(s["agents"][r]["action"] not in ("wait", "move") for s in states) for r in robots)
    asked = {k: v for k, v in SURVEY.items() if k != "helpful" or condition != "control"}  # control: no explanations
    assert client.post("/api/survey", json=asked, headers=_auth(token)).status_code == 200
    (path,) = _replays_the_served_explanations(study, tmp_path / "out")
    log = read_log(path)
    assert log.header.condition == condition and log.header.source.details["agent"] == you
    assert [(m.t, m.text) for m in log.messages] == [(e["t"], e["text"]) for e in end["explanations"]]
    assert condition != "control" or not log.messages
    did = [tk.agents[you].event for tk in log.ticks if tk.agents[you].event is not None]
    assert did and all(e.terminal for e in did)  # the participant's own actions, as AoG terminals
    assert main(["replay", str(spec), str(path)]) == 0
    plan = tmp_path / "plan.json"  # the robot's first plan, as the log's header has it, is a valid schedule
    plan.write_text(json.dumps(log.header.meta["plan"]))
    assert main(["validate", str(spec), str(plan)]) == 0
    if condition == "mind":  # (the figures take a while: two kitchens are enough)
        assert main(["study", "analyze", "--logs", str(tmp_path / "out" / "logs"), "--out", str(tmp_path / "a")]) == 0


def test_with_two_humans_the_participant_plays_the_first_and_sees_only_its_explanations(tmp_path: Path) -> None:
    spec = two_humans(tmp_path)  # ann, bo (people) and the robot: the participant is ann, bo is simulated
    study = _study(spec, tmp_path / "s.sqlite", ("heuristic",), max_time=40.0, tries=0)
    client = TestClient(create_app(study))
    assert client.get("/api/kitchen").json()["you"] == "ann"
    token = _join(client)
    end = _session(client, study, token, "main", idle=True)  # ann stands idle: the robot explains to her
    log = read_log(_replays_the_served_explanations(study, tmp_path / "out")[0])
    to = {m.receiver for m in log.messages}
    assert to == {"ann", "bo"}  # the simulated bo is explained to as well (in the log) ...
    assert [e["t"] for e in end["explanations"]] == [m.t for m in log.messages if m.receiver == "ann"]  # ... not shown
    assert {e["to"] for e in end["explanations"]} == {"ann"}
    example = client.get("/api/example").json()  # the instructions' example is one given to ann too
    assert example["text"] and example["to"] == "ann"
    assert log.header.source.details["agent"] == "ann"
    from xcook.evaluation.baselines import tracks_of

    assert [tr.player for tr in tracks_of(log)] == ["ann"]  # evaluate and fit score the person, not bo (was both)
    assert main(["study", "analyze", "--logs", str(tmp_path / "out" / "logs"), "--out", str(tmp_path / "a")]) == 0
    (row,) = csv.DictReader((tmp_path / "a" / "results.csv").open())
    from xcook.study.logs import idle_time

    assert float(row["idle_time"]) == idle_time(log, "ann")  # the participant's, not bo's added
    assert float(row["efficiency_proxy"]) == round(1 - idle_time(log, "ann") / log.outcome.t, 4)  # type: ignore[union-attr]
    assert int(row["explanations"]) == len(end["explanations"])
    assert "error" not in row  # a person's belief error is not known (meta.traits are bo's)
    report = (tmp_path / "a" / "report.md").read_text()
    assert "simulated counterpart" not in report and "measured on the episodes" in report  # people, not a simulation


def test_the_training_with_two_humans_is_alone(tmp_path: Path) -> None:
    study = _study(two_humans(tmp_path), tmp_path / "s.sqlite", ("mind",))
    client = TestClient(create_app(study))
    token = _join(client)
    end = _session(client, study, token, "training")
    assert end["success"]  # ann finished a sub-task herself ...
    assert {tuple(s["agents"]["bo"]["pos"]) for s in end["states"]} == {(1.0, 2.0)}  # ... bo stood still (was: worked)
    assert {tuple(s["agents"]["robot"]["pos"]) for s in end["states"]} == {(1.0, 3.0)}


def test_abandoned_reconnected_and_simultaneous_participants(tmp_path: Path,
                                                             capsys: pytest.CaptureFixture[str]) -> None:
    spec = ROOT / "specs" / "soup.xcook"
    study = _study(spec, tmp_path / "s.sqlite", ("control", "mind"), max_time=20.0, tries=0)
    client = TestClient(create_app(study))
    a, b, c = _join(client), _join(client), _join(client)
    for token in (a, b, c):
        assert client.post("/api/game", json={"kind": "main"}, headers=_auth(token)).status_code == 200
    with client.websocket_connect(f"/api/ws?token={a}") as ws:  # a leaves after 5 s and never comes back
        _play(ws, study, stop_after=5.0)
    with client.websocket_connect(f"/api/ws?token={b}") as ws:  # b leaves, then comes back and finishes
        first = _play(ws, study, stop_after=8.0)
    with client.websocket_connect(f"/api/ws?token={b}") as wb, client.websocket_connect(f"/api/ws?token={c}") as wc:
        sb, sc = wb.receive_json(), wc.receive_json()  # b and c play at once (no bot: they stand still)
        assert sb["resumed_at"] >= first["states"][-1]["t"] and sc["resumed_at"] == 0
        ends: dict[str, dict[str, Any]] = {}
        while len(ends) < 2:
            for name, ws in (("b", wb), ("c", wc)):
                if name not in ends:
                    msg = ws.receive_json()
                    if msg["type"] == "end":
                        ends[name] = msg
    assert ends["b"]["phase"] == ends["c"]["phase"] == "survey"
    progress = client.get("/api/admin/progress", headers=_auth("admin")).json()
    assert progress["open_games"] == 1 and progress["main_sessions_finished"] == 2  # a's game waits for a
    out = tmp_path / "out"
    assert main(["export", "--db", str(study.store.path), "--out", str(out)]) == 0
    assert "1 unfinished" in capsys.readouterr().err
    logs = {read_log(p).header.source.details["participant"]: read_log(p) for p in (out / "logs").glob("*.jsonl")}
    assert sorted(log.outcome is None for log in logs.values()) == [False, False, True]
    b_log = next(log for log in logs.values() if log.outcome is not None and len(log.ticks) > 0
                 and any(tk.extra.get("input") for tk in log.ticks))
    assert [tk.tick for tk in b_log.ticks] == list(range(1, len(b_log.ticks) + 1))  # no tick lost or doubled
    assert main(["study", "analyze", "--logs", str(out / "logs"), "--out", str(tmp_path / "a")]) == 0
    assert "no outcome record: counted as not finished" in capsys.readouterr().err


def test_a_database_of_another_spec_or_program_is_refused_unchanged(tmp_path: Path,
                                                                     capsys: pytest.CaptureFixture[str]) -> None:
    db = tmp_path / "soup.sqlite"
    study = _study(ROOT / "specs" / "soup.xcook", db, ("mind",), tries=0)
    client = TestClient(create_app(study))
    token = _join(client)
    assert client.post("/api/game", json={"kind": "main"}, headers=_auth(token)).status_code == 200
    with client.websocket_connect(f"/api/ws?token={token}") as ws:
        _play(ws, study, stop_after=2.0)  # unfinished: a restart on soup would resume it
    study.store.close()
    before = db.read_bytes()
    salad = str(ROOT / "specs" / "salad.xcook")
    with pytest.raises(XcookError, match="sessions were played on another spec"):
        Study(compile_file(salad).aog, salad, Store(db), "admin").recover()
    port = str(_free_port())  # (a taken port is refused first, before the database is opened)
    assert main(["serve", salad, "--db", str(db), "--port", port]) == 1
    err = capsys.readouterr().err
    assert "sessions were played on another spec" in err and "soup.xcook" in err and "Traceback" not in err
    store = Store(db)
    assert store.sessions()[0].outcome is None  # not closed as interrupted: the soup study goes on
    store.close()
    assert db.read_bytes()[:100] == before[:100]
    other = tmp_path / "other.sqlite"
    with sqlite3.connect(other) as con:
        con.execute("CREATE TABLE users (id INTEGER, name TEXT)")
    for argv in (["serve", salad, "--db", str(other), "--port", port], ["export", "--db", str(other), "--out",
                                                                       str(tmp_path / "o")]):
        assert main(argv) == 1
        err = capsys.readouterr().err
        assert "not a study database (it has the table(s) users" in err and "Traceback" not in err
    with sqlite3.connect(other) as con:  # nothing was added to it
        assert [r[0] for r in con.execute("SELECT name FROM sqlite_master WHERE type = 'table'")] == ["users"]


def test_a_spec_the_participant_cannot_play_is_refused_before_the_database(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    mini = (ROOT / "tests" / "data" / "mini.xcook").read_text()
    finish = ":location counter\n    :duration 1.0"
    assert finish in mini and ":duration ((human 1.0) (robot 2.0))" in mini
    by_human = mini[mini.index("  (:method cook-by-human"):mini.index("\n(define (problem")]
    mini = mini.replace(by_human, "  )\n").replace(":probability 0.5\n", "")  # the robot's way only
    robot_finishes = mini.replace(finish, ":location counter\n    :agents (robot)\n    :duration 1.0")
    robot_only = robot_finishes.replace(":duration ((human 1.0) (robot 2.0))", ":agents (robot)\n    :duration 2.0")
    db = tmp_path / "s.sqlite"
    for name, text, tries, why in [
            ("robot-only", robot_only, "0", "'human' can do none of the spec's actions"),
            ("robot-finishes", robot_finishes, "3", "no sub-task can be done by 'human' alone")]:
        spec = tmp_path / f"{name}.xcook"
        spec.write_text(text)
        assert main(["check", str(spec)]) == 0  # a valid spec ...
        capsys.readouterr()
        assert main(["serve", str(spec), "--db", str(db), "--tries", tries]) == 1  # ... that cannot be played
        err = capsys.readouterr().err
        assert why in err and "Traceback" not in err and not db.exists()
    assert "give --tries 0" in err
    pddl = ROOT / "tests" / "data" / "pddl"  # HDDL: no layout, one agent of no kind
    assert main(["serve", str(pddl / "route-domain.hddl"), str(pddl / "route-problem.hddl"), "--db", str(db)]) == 1
    err = capsys.readouterr().err
    assert "no kitchen to play in" in err and "Traceback" not in err and not db.exists()


def test_a_game_that_replanned_is_resumed_after_a_restart(tmp_path: Path) -> None:
    spec, db = ROOT / "specs" / "burger.xcook", tmp_path / "s.sqlite"
    study = _study(spec, db, ("mind",), max_time=40.0, tries=0)
    client = TestClient(create_app(study))
    token = _join(client)
    assert client.post("/api/game", json={"kind": "main"}, headers=_auth(token)).status_code == 200
    with client.websocket_connect(f"/api/ws?token={token}") as ws:  # the press at the fridge takes a patty,
        _play(ws, study, stop_after=25.0)                        # not the planned tomato: the robot replans
    sid = study.store.sessions()[0].id
    assert any('"replan"' in rec for _, rec in study.store.ticks(sid))
    study.store.close()  # the server stops; a new one on the database
    again = Study(study.aog, str(spec), Store(db), "admin", params=study.params, speed=100.0, conditions=("mind",),
                  tries=0)
    (note,) = again.recover()
    assert "resumed at t = 25" in note  # was: closed as interrupted (the new plan's solve time differed)
    client = TestClient(create_app(again))
    with client.websocket_connect(f"/api/ws?token={token}") as ws:
        end = _play(ws, again)
    assert end["phase"] == "survey" and end["states"][0]["tick"] == again.store.tick_count(sid) - len(end["states"]) + 1


def test_a_double_click_starts_one_game(tmp_path: Path) -> None:
    from concurrent.futures import ThreadPoolExecutor

    study = _study(ROOT / "specs" / "soup.xcook", tmp_path / "s.sqlite", ("mind",), tries=0)  # a game takes ~0.1 s
    client = TestClient(create_app(study))
    token = _join(client)
    with ThreadPoolExecutor(4) as pool:
        codes = sorted(pool.map(lambda _: client.post("/api/game", json={"kind": "main"},
                                                      headers=_auth(token)).status_code, range(4)))
    assert codes == [200, 409, 409, 409] and len(study.store.sessions()) == 1  # was: two or more main sessions
