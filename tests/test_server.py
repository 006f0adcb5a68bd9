"""The online study server (``xcook serve``): HTTP and websocket through FastAPI's test client, the
database (nothing acknowledged is lost), isolation of sessions, admin endpoints, bad messages, and
the export read back by ``xcook replay`` and ``xcook study analyze``."""

from __future__ import annotations

import csv
import io
import json
import zipfile
from pathlib import Path
from typing import Any

import pytest
from fastapi.testclient import TestClient
from starlette.testclient import WebSocketTestSession

from tests.server_bot import Bot
from xcook.cli import main
from xcook.compiler.pipeline import compile_file
from xcook.logs.schema import read_log
from xcook.runtime.params import DEFAULT
from xcook.server.app import Study, create_app
from xcook.server.db import Store
from xcook.server.export import export

SALAD = str(Path(__file__).resolve().parent.parent / "specs" / "salad.xcook")
ADMIN = "admin-secret"
SURVEY = {"helpful": 6, "efficient": 5, "understood": 4, "trust": 5, "age": 30, "games": "sometimes"}


def _study(db: Path, **kw: Any) -> Study:
    params = DEFAULT.model_copy(update={"max_time": 15.0})
    defaults: dict[str, Any] = {"params": params, "speed": 10.0, "training_time": 60.0}
    return Study(compile_file(SALAD).aog, SALAD, Store(db), ADMIN, **{**defaults, **kw})


@pytest.fixture
def study(tmp_path: Path) -> Study:
    return _study(tmp_path / "study.sqlite")


def _auth(token: str) -> dict[str, str]:
    return {"Authorization": f"Bearer {token}"}


def _join(client: TestClient) -> str:
    r = client.post("/api/consent", json={"consent": True})
    assert r.status_code == 200, r.text
    return str(r.json()["token"])


def _play(ws: WebSocketTestSession, plan: list[str], *, limit: int = 100_000) -> dict[str, Any]:
    """Play the game with a scripted participant to its end; the end message, with the states seen."""
    start = ws.receive_json()
    assert start["type"] == "start"
    bot, states, shown = Bot(start, plan), [], []
    for _ in range(limit):
        msg = ws.receive_json()
        if msg["type"] == "end":
            return {**msg, "states": states, "explanations": shown}
        if msg["type"] == "explanation":
            shown.append(msg)
        if msg["type"] == "state":
            states.append(msg)
            step = bot.decide(msg)
            if step is not None:
                ws.send_json(step)
    raise AssertionError("the game did not end")


@pytest.mark.slow
def test_a_participant_goes_through_training_main_task_and_survey(tmp_path: Path) -> None:
    # under mind (the condition drawn would otherwise decide whether "helpful" is asked: not under control)
    study = _study(tmp_path / "study.sqlite", conditions=("mind",))
    client = TestClient(create_app(study))
    token = _join(client)
    assert client.get("/api/me", headers=_auth(token)).json()["phase"] == "instructions"
    assert client.post("/api/game", json={"kind": "main"}, headers=_auth(token)).status_code == 409  # train first
    assert client.post("/api/game", json={"kind": "training"}, headers=_auth(token)).status_code == 200
    with client.websocket_connect(f"/api/ws?token={token}") as ws:
        end = _play(ws, ["plate-rack", "serve"])  # fetch the plate alone: a sub-task
    assert end["success"] and end["phase"] == "main"
    me = client.get("/api/me", headers=_auth(token)).json()
    assert me["training_passed"] and me["tries_left"] == 2
    assert client.post("/api/game", json={"kind": "main"}, headers=_auth(token)).status_code == 200
    with client.websocket_connect(f"/api/ws?token={token}") as ws:
        end = _play(ws, ["basket", "board"])
    states = end["states"]
    assert [s["tick"] for s in states] == list(range(1, len(states) + 1))  # every tick, in order
    assert states[-1]["t"] == pytest.approx(15.0)  # the time limit
    robot = [s["agents"]["robot"]["pos"] for s in states]
    assert robot[0] != robot[-1]  # the robot mind works alongside
    assert end["phase"] == "survey" and states[-1]["ack"] >= 1
    assert client.post("/api/survey", json={**SURVEY, "helpful": 9}, headers=_auth(token)).status_code == 422
    assert client.post("/api/survey", json=SURVEY, headers=_auth(token)).status_code == 200
    assert client.get("/api/me", headers=_auth(token)).json()["phase"] == "done"

    out = tmp_path / "export"
    assert main(["export", "--db", str(study.store.path), "--out", str(out)]) == 0
    logs = sorted((out / "logs").glob("*.jsonl"))
    assert len(logs) == 1
    log = read_log(logs[0], strict=True)
    assert log.header.condition in ("control", "heuristic", "mind") and log.header.source.kind == "study"
    assert len(log.ticks) == len(states) and log.outcome is not None
    assert [tk.agents["robot"].pos for tk in log.ticks][-1] == tuple(robot[-1])
    applied = [i for tk in log.ticks for i in tk.extra.get("input", [])]  # type: ignore[union-attr]
    assert applied and all(i["seq"] >= 1 for i in applied)  # type: ignore[index]
    survey = list(csv.DictReader((out / "surveys.csv").open()))
    assert survey[0]["helpful"] == "6" and survey[0]["condition"] == log.header.condition
    training = list(csv.DictReader((out / "training.csv").open()))
    assert [t["passed"] for t in training] == ["true"]
    assert main(["replay", SALAD, str(logs[0])]) == 0
    assert main(["study", "analyze", "--logs", str(out / "logs"), "--out", str(tmp_path / "analysis")]) == 0
    # the questionnaire beside the logs is compared across the conditions too (it was left out)
    (row,) = csv.DictReader((tmp_path / "analysis" / "results.csv").open())
    assert row["survey_helpful"] == "6" and row["survey_understood"] == "4"
    stats = json.loads((tmp_path / "analysis" / "stats.json").read_text())
    assert stats["measures"]["survey_trust"]["groups"][log.header.condition]["mean"] == 5.0
    assert "Questionnaire, \"the robot's explanations were helpful (1-7)\"" in (
        tmp_path / "analysis" / "report.md").read_text()
    bad = tmp_path / "bad.csv"
    bad.write_text((out / "surveys.csv").read_text().replace(",6,", ",9,"))
    assert main(["study", "analyze", "--logs", str(out / "logs"), "--surveys", str(bad), "--out",
                 str(tmp_path / "a2")]) == 1


def test_failed_training_three_times_excludes_the_participant(tmp_path: Path) -> None:
    study = _study(tmp_path / "s.sqlite", training_time=2.0)
    client = TestClient(create_app(study))
    token = _join(client)
    for i in range(3):
        assert client.post("/api/game", json={"kind": "training"}, headers=_auth(token)).status_code == 200
        with client.websocket_connect(f"/api/ws?token={token}") as ws:
            end = _play(ws, [])
        assert not end["success"] and end["phase"] == ("excluded" if i == 2 else "training")
    r = client.post("/api/game", json={"kind": "training"}, headers=_auth(token))
    assert r.status_code == 409
    assert client.post("/api/game", json={"kind": "main"}, headers=_auth(token)).status_code == 409


def test_conditions_are_assigned_balanced(study: Study) -> None:
    client = TestClient(create_app(study))
    for _ in range(9):
        _join(client)
    assert study.store.condition_counts(study.conditions) == {"control": 3, "heuristic": 3, "mind": 3}
    declined = client.post("/api/consent", json={"consent": False})  # nothing stored, no slot taken
    assert declined.status_code == 200 and declined.json()["phase"] == "declined"
    assert len(study.store.details()) == 9
    assert client.post("/api/consent", json={"consent": "yes"}).status_code == 422  # was taken as consent
    assert client.post("/api/consent", json={"consent": 1}).status_code == 422


def test_tokens_isolate_sessions_and_admin_endpoints_need_the_admin_token(study: Study) -> None:
    client = TestClient(create_app(study))
    a, b = _join(client), _join(client)
    assert a != b and len(a) >= 40
    assert client.post("/api/game", json={"kind": "training"}, headers=_auth(a)).status_code == 200
    with client.websocket_connect(f"/api/ws?token={b}") as ws:  # b has no game; a's is not reachable
        assert "no game" in ws.receive_json()["reason"]
    with client.websocket_connect("/api/ws?token=guess") as ws:
        assert ws.receive_json()["reason"] == "unknown session token"
    assert client.get("/api/me", headers=_auth("guess")).status_code == 403
    assert client.get("/api/me").status_code == 401
    me_b = client.get("/api/me", headers=_auth(b)).json()
    assert me_b["playing"] is False and me_b["phase"] == "instructions"
    for path in ("/api/admin/progress", "/api/admin/export"):
        assert client.get(path).status_code == 401
        assert client.get(path, headers=_auth(a)).status_code == 403
        assert client.get(path, headers=_auth(ADMIN + "x")).status_code == 403
        accented = {"Authorization": "Bearer \u00e9t\u00e9".encode()}
        assert client.get(path, headers=accented).status_code == 403  # was 500
    progress = client.get("/api/admin/progress", headers=_auth(ADMIN)).json()
    assert progress["participants"] == 2 and progress["open_games"] == 1
    z = zipfile.ZipFile(io.BytesIO(client.get("/api/admin/export", headers=_auth(ADMIN)).content))
    assert {"surveys.csv", "training.csv"} <= set(z.namelist())


def test_bad_messages_are_rejected_with_a_reason_and_the_game_goes_on(study: Study) -> None:
    client = TestClient(create_app(study))
    token = _join(client)
    client.post("/api/game", json={"kind": "training"}, headers=_auth(token))
    with client.websocket_connect(f"/api/ws?token={token}") as ws:
        assert ws.receive_json()["type"] == "start"
        bad = ["not json", json.dumps({"type": "teleport"}), json.dumps({"type": "input", "seq": 1, "move": "up",
                                                                          "cheat": True}),
               json.dumps({"type": "input", "seq": -1}), json.dumps({"type": "input", "seq": 1, "move": "north"}),
               json.dumps({"type": "input", "seq": 1, "x": "a" * 5000}),
               json.dumps({"type": "input", "seq": True}),  # not coerced to 1
               json.dumps({"type": "input", "seq": 2, "interact": "yes"}),
               json.dumps({"type": "input", "seq": 2, "action": 7})]  # an action is named by its id
        for text in bad:
            ws.send_text(text)
        ws.send_bytes(b"\x00\xff binary")
        ws.send_json({"type": "input", "seq": 5, "move": "up"})
        ws.send_json({"type": "input", "seq": 3, "move": "up"})  # not above the last
        errors: list[str] = []
        last: dict[str, Any] = {}
        while len(errors) < len(bad) + 2 or last.get("ack", -1) < 5:
            msg = ws.receive_json()
            if msg["type"] == "error":
                errors.append(msg["reason"])
            elif msg["type"] == "state":
                last = msg
        assert any("too large" in e for e in errors) and any("seq 3" in e for e in errors)
        assert any("move" in e for e in errors) and any("type" in e or "discriminator" in e for e in errors)
        assert last["ack"] == 5  # the good input was applied and acknowledged


def test_a_disconnect_pauses_and_a_reconnect_resumes(study: Study) -> None:
    client = TestClient(create_app(study))
    token = _join(client)
    client.post("/api/game", json={"kind": "training"}, headers=_auth(token))
    with client.websocket_connect(f"/api/ws?token={token}") as ws:
        ws.receive_json()
        ticks = [ws.receive_json()["tick"] for _ in range(5)]
    sid = study.store.sessions("training")[0].id
    import time

    game = next(g for s_, g in study.games.values() if s_ == sid)
    # wait for states, not for seconds: the server has seen the disconnect and stored every tick it played
    while study.connected or study.store.tick_count(sid) < round(game.t / game.tick):
        time.sleep(0.01)
    paused = study.store.tick_count(sid)
    time.sleep(0.3)  # a game that went on ticking would tick in here (a busy machine cannot make this fail)
    assert study.store.tick_count(sid) == paused >= ticks[-1]  # nothing ticks while nobody is connected
    with client.websocket_connect(f"/api/ws?token={token}") as ws:
        start = ws.receive_json()
        assert start["resumed_at"] == pytest.approx(paused * 0.1)
        assert ws.receive_json()["tick"] == paused + 1


def test_reopening_the_database_loses_no_acknowledged_tick(tmp_path: Path) -> None:
    db = tmp_path / "study.sqlite"
    study = _study(db)
    client = TestClient(create_app(study))
    token = _join(client)
    client.post("/api/game", json={"kind": "training"}, headers=_auth(token))
    with client.websocket_connect(f"/api/ws?token={token}") as ws:
        ws.receive_json()
        seen = []
        for i in range(40):
            seen.append(ws.receive_json())
            if i % 4 == 0:
                ws.send_json({"type": "input", "seq": i + 1, "move": "right" if i < 20 else "up"})
    acked = max(m["tick"] for m in seen if m["type"] == "state")
    study.store.close()  # the server goes away mid-session
    store = Store(db)
    out = export(store, tmp_path / "out")
    assert out.logs == [] and store.tick_count(store.sessions()[0].id) >= acked
    assert [t for t, _ in store.ticks(store.sessions()[0].id)][:acked] == list(range(1, acked + 1))
    # a new server on the database rebuilds the game from its inputs: the participant goes on
    again = Study(study.aog, SALAD, store, ADMIN, params=study.params, speed=study.speed,
                  training_time=study.training_time)
    notes = again.recover()
    assert len(notes) == 1 and "resumed" in notes[0]
    sid, game = again.games[next(iter(again.games))]
    assert game.ticks == store.tick_count(sid)


def test_bad_database_and_export_paths_are_clear_errors(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "bad.sqlite"
    bad.write_text("not a database at all, not at all" * 10)
    assert main(["export", "--db", str(bad), "--out", str(tmp_path / "o")]) == 1
    assert "not a study database" in capsys.readouterr().err
    assert main(["export", "--db", str(tmp_path / "missing.sqlite"), "--out", str(tmp_path / "o")]) == 1
    assert "no such database" in capsys.readouterr().err
    assert main(["serve", SALAD, "--db", str(tmp_path / "no" / "s.sqlite")]) == 1
    assert "cannot create the database: no folder" in capsys.readouterr().err  # was: "not a study database"
    Store(tmp_path / "good.sqlite").close()
    assert main(["export", "--db", str(tmp_path / "good.sqlite"), "--out", str(bad)]) == 1
    assert "is not a folder" in capsys.readouterr().err


@pytest.mark.slow
def test_the_page_is_served_and_the_robot_explains_during_the_main_task(tmp_path: Path) -> None:
    study = _study(tmp_path / "s.sqlite", conditions=("heuristic",))
    client = TestClient(create_app(study))
    page = client.get("/")
    assert page.status_code == 200 and '<canvas id="kitchen"' in page.text and "explanation" in page.text
    assert "function panel" in client.get("/static/app.js").text
    assert client.get("/static/style.css").headers["content-type"].startswith("text/css")
    assert client.get("/static/db.py").status_code == 404
    example = client.get("/api/example").json()
    assert example["text"] and example["human_goal"] and example["before"]
    token = _join(client)
    client.post("/api/game", json={"kind": "training"}, headers=_auth(token))
    with client.websocket_connect(f"/api/ws?token={token}") as ws:
        assert _play(ws, ["plate-rack", "serve"])["success"]
    client.post("/api/game", json={"kind": "main"}, headers=_auth(token))
    with client.websocket_connect(f"/api/ws?token={token}") as ws:
        end = _play(ws, [])  # the participant stands idle: the heuristic explains after 9.3 s
    shown = end["explanations"]
    assert shown and shown[0]["t"] == pytest.approx(9.3, abs=0.2)
    first = shown[0]
    assert first["text"] and first["human_goal"] and first["human_action"] and not first["human_action"].startswith("n")
    assert isinstance(first["before"], list) and isinstance(first["after_add"], list)
    log = read_log(export(study.store, tmp_path / "out").logs[0])
    assert [m.t for m in log.messages] == [m["t"] for m in shown]
    assert all(m.data["retained"] is None for m in log.messages)  # a person: not known


SPECS = sorted(p for p in (Path(SALAD).parent).iterdir() if p.suffix in (".xcook", ".yaml"))


@pytest.mark.parametrize("spec", SPECS, ids=lambda p: p.name)
def test_every_shipped_spec_can_be_served(spec: Path, tmp_path: Path) -> None:
    study = Study(compile_file(str(spec)).aog, str(spec), Store(tmp_path / "s.sqlite"), ADMIN, speed=10.0)
    client = TestClient(create_app(study))
    kitchen = client.get("/api/kitchen").json()
    assert kitchen["you"] in {a["name"] for a in kitchen["agents"] if a["kind"] == "human"}
    for st in kitchen["stations"]:  # the map names stations in words ("plate rack", not "plate-rack")
        assert st["label"] and "-" not in st["label"] and not st["label"].startswith("the "), st
    token = _join(client)
    assert client.post("/api/game", json={"kind": "training"}, headers=_auth(token)).status_code == 200
    with client.websocket_connect(f"/api/ws?token={token}") as ws:
        start = ws.receive_json()
        assert start["rows"] == list(study.aog.layout.rows)
        ws.send_json({"type": "input", "seq": 1, "move": "down"})
        states = [m for m in (ws.receive_json() for _ in range(30)) if m["type"] == "state"]
    assert states[-1]["ack"] == 1 and set(states[-1]["agents"]) == {a.name for a in study.aog.agents}


def test_serve_refuses_bad_options_before_touching_the_database(tmp_path: Path,
                                                                capsys: pytest.CaptureFixture[str]) -> None:
    db = tmp_path / "s.sqlite"
    for bad in (["--conditions", "mind,telepathy"], ["--speed", "0"]):  # a bad command line: exit 2, as documented
        with pytest.raises(SystemExit) as exit_info:
            main(["serve", SALAD, "--db", str(db), *bad])
        assert exit_info.value.code == 2 and bad[0] in capsys.readouterr().err
    assert not db.exists()
    with pytest.raises(SystemExit) as exit_info:
        main(["serve", SALAD])  # --db is required
    assert exit_info.value.code == 2


@pytest.mark.slow
def test_a_studys_export_is_scored_and_refitted(tmp_path: Path) -> None:
    study = _study(tmp_path / "s.sqlite", tries=0)  # no training: the main task at once
    client = TestClient(create_app(study))
    for plan in (["basket", "board"], ["plate-rack", "serve"]):
        token = _join(client)
        assert client.get("/api/me", headers=_auth(token)).json()["phase"] == "main"
        assert client.post("/api/game", json={"kind": "main"}, headers=_auth(token)).status_code == 200
        with client.websocket_connect(f"/api/ws?token={token}") as ws:
            _play(ws, plan)
    out, specs = tmp_path / "out", tmp_path / "specs"
    assert len(export(study.store, out).logs) == 2
    specs.mkdir()
    (specs / "salad.xcook").write_text(Path(SALAD).read_text())
    logs = str(out / "logs")
    assert main(["evaluate", "--specs", str(specs), "--logs", logs, "--in-sample"]) == 0
    model = tmp_path / "model.json"
    assert main(["fit", "--specs", str(specs), "--logs", logs, "-o", str(model), "--no-search", "--folds", "2"]) == 0
    fitted = json.loads(model.read_text())
    assert fitted["format"] == "xcook-model" and len(fitted["training"]) == 2
    from xcook.evaluation.model import load_model

    params = load_model(model).params.for_layout(study.aog.name)  # what serve --model uses
    params = params.model_copy(update={"max_time": 15.0})
    refitted = _study(tmp_path / "s2.sqlite", params=params, tries=0)
    client = TestClient(create_app(refitted))
    token = _join(client)
    client.post("/api/game", json={"kind": "main"}, headers=_auth(token))
    with client.websocket_connect(f"/api/ws?token={token}") as ws:
        assert _play(ws, [])["states"][-1]["t"] == pytest.approx(params.max_time)


def test_group_commit_writes_every_tick_and_reports_a_failed_commit(tmp_path: Path) -> None:
    import asyncio
    import sqlite3

    from xcook.server.db import Committer, TickRow

    store = Store(tmp_path / "s.sqlite")
    store.add_participant("p", "tok", "mind")
    sessions = [store.add_session("p", "main", "mind", 0, "{}") for _ in range(5)]
    committer = Committer(store)

    async def game(sid: int) -> None:
        for tick in range(1, 41):
            await committer.commit(TickRow(sid, tick, f"record {tick}", [{"seq": tick}]))

    async def everything() -> None:
        await asyncio.gather(*(game(s) for s in sessions))

    asyncio.run(everything())
    assert all(store.tick_count(s) == 40 for s in sessions)
    assert sum(committer.batches) == 200 and max(committer.batches) > 1  # ticks shared transactions
    assert store.inputs(sessions[0])[4] == (5, [{"seq": 5}])
    with pytest.raises(sqlite3.IntegrityError):  # the same tick twice: the waiting game loop hears of it
        asyncio.run(committer.commit(TickRow(sessions[0], 1, "again", [])))
    assert store.tick_count(sessions[0]) == 40


def test_the_writer_outlives_a_game_loop_that_closed_while_its_commit_ran(tmp_path: Path) -> None:
    import asyncio

    from xcook.server.db import Committer, TickRow

    store = Store(tmp_path / "s.sqlite")
    store.add_participant("p", "tok", "mind")
    sid = store.add_session("p", "main", "mind", 0, "{}")
    committer = Committer(store)

    async def leave() -> None:  # a participant leaves while its tick is being committed
        task = asyncio.ensure_future(committer.commit(TickRow(sid, 1, "r1", [])))
        await asyncio.sleep(0.05)
        task.cancel()

    with store._lock:  # the commit waits for the disk until the game's loop is gone
        asyncio.run(leave())
    asyncio.run(asyncio.wait_for(committer.commit(TickRow(sid, 2, "r2", [])), 5.0))  # was: hung for ever
    assert [t for t, _ in store.ticks(sid)] == [1, 2]


def test_closing_the_database_waits_for_the_transaction_in_flight(tmp_path: Path) -> None:
    import threading

    store = Store(tmp_path / "s.sqlite")
    with store._lock:  # as the writer thread holds it while it commits
        closing = threading.Thread(target=store.close)
        closing.start()
        closing.join(0.2)
        assert closing.is_alive()  # was: closed under the commit (a test run crashed in sqlite)
    closing.join(5.0)
    assert not closing.is_alive()


def test_agents_of_any_name_are_served_and_a_spec_without_a_human_is_refused(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from tests.test_runtime_episode import _renamed_salad

    spec = _renamed_salad(tmp_path, "(:agents (chef :start h :speed 1.0 :kind human)\n"
                                    "           (bot :start r :speed 0.8 :kind robot))", human="chef", robot="bot")
    study = Study(compile_file(str(spec)).aog, str(spec), Store(tmp_path / "s.sqlite"), ADMIN, speed=10.0)
    client = TestClient(create_app(study))
    assert client.get("/api/kitchen").json()["you"] == "chef"
    robots = _renamed_salad(tmp_path, "(:agents (chef :start h :speed 1.0 :kind robot)\n"
                                      "           (bot :start r :speed 0.8 :kind robot))", human="chef", robot="bot")
    db = tmp_path / "r.sqlite"
    assert main(["serve", str(robots), "--db", str(db)]) == 1
    err = capsys.readouterr().err
    assert "no human agent" in err and "Traceback" not in err and not db.exists()


def test_the_state_lists_the_actions_possible_here_and_an_input_picks_one() -> None:
    from xcook.server.game import Game
    from xcook.server.protocol import Input

    aog = compile_file(SALAD).aog
    game = Game(aog, SALAD, "main", "control", 0, DEFAULT, "p1")
    basket = next(s for s in aog.layout.stations if s.name == "basket")
    seq = 0

    def press(**kw: object) -> tuple[dict[str, Any], Any]:
        nonlocal seq
        seq += 1
        game.inputs.append(Input.model_validate({"type": "input", "seq": seq, **kw}))
        record, _, _ = game.step()
        return game.state(record), record

    r, c = (int(v) for v in game.episode.world.bodies[game.human].pos)
    (ar, ac), = [tuple(a) for a in basket.access][:1]
    for move in ["up"] * (r - ar) + ["down"] * (ar - r) + ["right"] * (ac - c) + ["left"] * (c - ac):
        state, _ = press(move=move)
        for _ in range(12):
            record, _, _ = game.step()
    state = game.state(record)
    labels = [o["label"] for o in state["options"]]
    assert len(labels) >= 2 and all(label.startswith("Pick up the ") for label in labels), labels  # in words
    second = state["options"][1]
    _, record = press(action=second["id"])
    assert record.agents[game.human].action == second["id"]
    assert record.extra["input"] == [{"seq": seq, "move": None, "interact": False, "action": second["id"]}]
    _, record = press(interact=True)  # busy: nothing starts, and an input without action records none
    assert record.extra["input"] == [{"seq": seq, "move": None, "interact": True}]


def test_the_kitchen_is_built_once_for_every_caller(study: Study, monkeypatch: pytest.MonkeyPatch) -> None:
    """GET /api/kitchen (every page load, every readiness poll) gives the map of a game without playing
    the planner again for each call."""
    from xcook.server import app as app_module

    built = []

    class Counted(app_module.Game):  # type: ignore[misc,name-defined]
        def __post_init__(self) -> None:
            built.append(self.kind)
            super().__post_init__()

    monkeypatch.setattr(app_module, "Game", Counted)
    client = TestClient(create_app(study))
    first = client.get("/api/kitchen").json()
    assert [client.get("/api/kitchen").json() for _ in range(3)] == [first] * 3
    assert built == ["training"]  # one game built, for the first call
    assert first == json.loads(json.dumps(Counted(study.aog, study.spec, "training", study.conditions[0], 0,
                                                  study.params, "-").kitchen()))


def test_the_pages_words_for_actions_are_worded_once_and_the_same() -> None:
    """The state's options and waits name actions through Game.words (worded once per action, performer
    and form): the same words as the Speech's, for every action of the spec."""
    from xcook.phrasing import Speech
    from xcook.server.game import Game
    from xcook.server.protocol import Input

    aog = compile_file(SALAD).aog
    game = Game(aog, SALAD, "main", "mind", 4, DEFAULT.model_copy(update={"max_time": 60.0}), "p")
    fresh = Speech(aog, listener=game.human)
    for t in aog.terminals():
        for who in (None, *(a.name for a in aog.agents)):
            for form in ("ing", "base"):
                assert game.words(t.id, who, form) == fresh.action(t, who, form)
    said = len(game._said)
    waits = set()
    for k in range(300):
        game.inputs = [Input(type="input", seq=k + 1, move="left")] if k % 7 == 0 else []
        game.step()
        waits |= {str(w["label"]) for w in game.waiting()}
    assert waits and len(game._said) == said  # the robot's running actions, worded before: nothing new
