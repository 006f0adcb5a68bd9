"""Where the server's games run (xcook.server.workers): a game in a worker process plays the ticks a
game in the server's process plays, a tick begun is not lost when its caller is cancelled, and a
study with worker processes serves a participant through the app."""

from __future__ import annotations

import asyncio
import json
import random
import subprocess
import sys
from pathlib import Path

import pytest
from fastapi.testclient import TestClient

from xcook.compiler.pipeline import compile_file
from xcook.runtime.params import DEFAULT
from xcook.server.app import Study, _same_tick, create_app
from xcook.server.db import Store
from xcook.server.protocol import Input
from xcook.server.workers import Runner, Setup

SALAD = str(Path(__file__).resolve().parent.parent / "specs" / "salad.xcook")


def _inputs(n: int) -> list[list[Input]]:
    rng = random.Random(5)
    moves = ["up", "down", "left", "right"]
    return [[Input(type="input", seq=i // 5 + 1, move=rng.choice(moves))] if i % 5 == 0 else [] for i in range(n)]


def _setup() -> Setup:
    return Setup(compile_file(SALAD).aog, SALAD, DEFAULT.model_copy(update={"max_time": 30.0}), 60.0)


def test_a_game_in_a_worker_process_plays_what_it_plays_here() -> None:
    setup = _setup()
    here, there = Runner(setup, 0), Runner(setup, 2)
    try:
        a, b = here.open("main", "mind", 11, "p1"), there.open("main", "mind", 11, "p1")
        assert a.kitchen() == b.kitchen() and a.human == b.human
        assert a.header().model_copy(update={"meta": {}}) == b.header().model_copy(update={"meta": {}})  # plan time
        ticks = _inputs(60)
        ra, rb = a.replay(ticks[:40], {}), b.replay(ticks[:40], {})
        assert all(_same_tick(x, y) for x, y in zip(ra, rb, strict=True)) and len(ra) == 40
        assert a.ticks == b.ticks == 40 and a.ack == b.ack == 8

        async def more(h: object, rest: list[list[Input]]) -> list[str]:
            out = []
            for inputs in rest:
                h.inputs = list(inputs)  # type: ignore[attr-defined]
                out.append((await h.step()).record)  # type: ignore[attr-defined]
            return out

        sa, sb = asyncio.run(more(a, ticks[40:])), asyncio.run(more(b, ticks[40:]))
        assert all(_same_tick(x, y) for x, y in zip(sa, sb, strict=True))
        assert [json.loads(r)["tick"] for r in sb] == list(range(41, 61))
        assert a.t == b.t == pytest.approx(6.0)
        b.close()
        assert there.workers[0].games == set() or there.workers[1].games == set()
    finally:
        here.close()
        there.close()


@pytest.mark.parametrize("workers", [0, 1])
def test_a_tick_begun_is_not_lost_when_its_caller_is_cancelled(workers: int) -> None:
    runner = Runner(_setup(), workers)
    try:
        game = runner.open("main", "control", 3, "p1")
        game.inputs = [Input(type="input", seq=1, move="right")]

        async def cancelled_then_again() -> list[int]:
            task = asyncio.create_task(game.step())
            await asyncio.sleep(0)  # the tick has begun (in a thread or a worker process)
            task.cancel()
            with pytest.raises(asyncio.CancelledError):
                await task
            return [(await game.step()).tick, (await game.step()).tick]

        assert asyncio.run(cancelled_then_again()) == [1, 2]  # the cancelled tick is the next one given
        assert game.applied == 1 and game.ticks == 2  # with its input
    finally:
        runner.close()


def test_a_study_with_worker_processes_serves_and_commits_every_acknowledged_tick(tmp_path: Path) -> None:
    params = DEFAULT.model_copy(update={"max_time": 15.0})
    study = Study(compile_file(SALAD).aog, SALAD, Store(tmp_path / "s.sqlite"), "admin", params=params, speed=10.0,
                  tries=0, workers=2)
    try:
        client = TestClient(create_app(study))
        tokens = [client.post("/api/consent", json={"consent": True}).json()["token"] for _ in range(2)]
        for t in tokens:
            assert client.post("/api/game", json={"kind": "main"}, headers={"Authorization": f"Bearer {t}"}).is_success
        assert sorted(len(w.games) for w in study.runner.workers) == [1, 1]  # one game in each process
        with client.websocket_connect(f"/api/ws?token={tokens[0]}") as ws:
            assert ws.receive_json()["type"] == "start"
            ws.send_json({"type": "input", "seq": 1, "move": "down"})
            states = []
            while not states or states[-1]["ack"] < 1 or len(states) < 10:
                msg = ws.receive_json()
                if msg["type"] == "state":
                    states.append(msg)
        assert [s["tick"] for s in states] == list(range(1, len(states) + 1))
        sid = study.store.sessions("main")[0].id
        stored = dict(study.store.ticks(sid))
        assert all(s["tick"] in stored for s in states)  # committed before it was sent
        assert any(i["seq"] == 1 for _, inputs in study.store.inputs(sid) for i in inputs)
    finally:
        study.runner.close()
        study.store.close()


WARMED = """
import gc, json, sys
from lemminflect.codecs import InflectionLUCodec, LemmaLUCodec
from xcook.compiler.pipeline import compile_file
from xcook.runtime.params import DEFAULT
from xcook.server.protocol import Input
from xcook.server.workers import Runner, Setup, advance

loads = []
for codec in (InflectionLUCodec.InflectionLUCodec, LemmaLUCodec.LemmaLUCodec):
    original = codec.load
    codec.load = staticmethod(lambda *a, _o=original, _n=codec.__name__: loads.append(_n) or _o(*a))
runner = Runner(Setup(compile_file(sys.argv[1]).aog, sys.argv[1], DEFAULT, 60.0), 0)
warm = sorted(set(loads))
loads.clear()
game = runner.open("main", "mind", 2, "p").game
said = 0
for k in range(400):  # until the robot has explained twice (each wording both dictionaries' words)
    said += len(advance(game, [Input(type="input", seq=k + 1, move="left")] if k % 5 == 0 else []).messages)
    if said >= 2:
        break
print(json.dumps({"warm": warm, "said": said, "loads": loads, "frozen": gc.get_freeze_count()}))
"""


def test_the_server_loads_the_dictionaries_before_it_serves() -> None:
    """lemminflect's tables take seconds to load, holding the GIL: loaded on a game's first explanation,
    every game of the process would stall. The runner loads them (a fresh process: they are global), then
    freezes what is alive, so that no full garbage collection over it stalls the games either."""
    out = subprocess.run([sys.executable, "-c", WARMED, SALAD], capture_output=True, text=True, check=True)
    seen = json.loads(out.stdout.splitlines()[-1])
    assert seen["warm"] == ["InflectionLUCodec", "LemmaLUCodec"]  # both, by the runner
    assert seen["said"] >= 2 and seen["loads"] == []  # explaining loaded nothing more
    assert seen["frozen"] > 10_000  # what the warm-up left alive is out of the collector's full passes
