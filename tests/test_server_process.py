"""``xcook serve`` as a real process (its games in its own process or in ``--workers 2`` processes): a
websocket client plays, the server is killed with SIGKILL mid-session, and the export still has every
tick the server had acknowledged; a restart on the database resumes the game."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import httpx
import pytest
from websockets.sync.client import connect

from xcook.cli import main
from xcook.logs.schema import read_log

pytestmark = pytest.mark.slow  # a server process

SALAD = str(Path(__file__).resolve().parent.parent / "specs" / "salad.xcook")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _serve(db: Path, port: int, *extra: str) -> subprocess.Popen[bytes]:
    proc = subprocess.Popen([sys.executable, "-m", "xcook", "serve", SALAD, "--port", str(port), "--db", str(db),
                             "--admin-token", "T", "--tries", "0", *extra], stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 180  # worker processes warm up before serving: slow on a loaded machine
    while time.monotonic() < deadline and proc.poll() is None:
        try:
            httpx.get(f"http://127.0.0.1:{port}/api/kitchen", timeout=1.0)
            return proc
        except httpx.TransportError:
            time.sleep(0.05)
    proc.kill()
    raise AssertionError(f"the server did not start (exit code {proc.poll()})")


@pytest.mark.parametrize("workers", [0, 2])  # the games in the server's process, or in 2 worker processes
def test_sigkill_mid_session_loses_no_acknowledged_tick(tmp_path: Path, workers: int) -> None:
    db, port = tmp_path / "study.sqlite", _free_port()
    proc = _serve(db, port, "--workers", str(workers))
    try:
        base = f"http://127.0.0.1:{port}"
        token = httpx.post(f"{base}/api/consent", json={"consent": True}, timeout=60).json()["token"]
        auth = {"Authorization": f"Bearer {token}"}
        assert httpx.post(f"{base}/api/game", json={"kind": "main"}, headers=auth, timeout=60).status_code == 200
        acked_tick, acked_seq, seq = 0, 0, 0
        with connect(f"ws://127.0.0.1:{port}/api/ws?token={token}") as ws:
            assert json.loads(ws.recv())["type"] == "start"
            while acked_tick < 20 or acked_seq < 2:  # by ticks, not seconds: a busy machine only takes longer
                msg = json.loads(ws.recv(timeout=60))
                if msg["type"] == "state":
                    acked_tick, acked_seq = msg["tick"], msg["ack"]
                    if msg["tick"] % 5 == 0:
                        seq += 1
                        ws.send(json.dumps({"type": "input", "seq": seq, "move": "up" if seq % 2 else "down"}))
            os.kill(proc.pid, signal.SIGKILL)
        proc.wait(5)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(5)
    assert acked_tick >= 10 and acked_seq >= 1
    out = tmp_path / "out"
    assert main(["export", "--db", str(db), "--out", str(out)]) == 0
    (path,) = (out / "logs").glob("*.jsonl")
    log = read_log(path, strict=True)
    assert [tk.tick for tk in log.ticks][:acked_tick] == list(range(1, acked_tick + 1))
    seqs = [i["seq"] for tk in log.ticks for i in tk.extra.get("input", [])]  # type: ignore[union-attr, index]
    assert acked_seq in seqs and log.outcome is None  # unfinished: the server died
    # the server restarts on the same database: the game is rebuilt from its inputs and goes on
    stored = len(log.ticks)
    proc = _serve(db, port, "--workers", str(workers))
    try:
        r = httpx.get(f"http://127.0.0.1:{port}/api/admin/progress", headers={"Authorization": "Bearer T"}, timeout=60)
        assert r.json()["participants"] == 1 and r.json()["open_games"] == 1
        with connect(f"ws://127.0.0.1:{port}/api/ws?token={token}") as ws:
            start = json.loads(ws.recv())
            assert abs(start["resumed_at"] - stored * 0.1) < 1e-6
            nxt = json.loads(ws.recv())
            assert nxt["tick"] == stored + 1 and nxt["ack"] == seqs[-1]
    finally:
        proc.terminate()
        proc.wait(10)


def test_the_server_closes_a_dropout_after_the_timeout_and_gives_its_slot_to_the_next(tmp_path: Path) -> None:
    study = tmp_path / "study.yaml"
    study.write_text("conditions: {mind: 1, control: 1}\ninactivity_timeout: 4\n")
    port = _free_port()
    proc = _serve(tmp_path / "study.sqlite", port, "--study", str(study))
    base, admin = f"http://127.0.0.1:{port}", {"Authorization": "Bearer T"}
    try:
        a, b = (httpx.post(f"{base}/api/consent", json={"consent": True}).json() for _ in range(2))
        phases: dict[str, str] = {}
        for _ in range(600):  # a leaves (no more requests); b goes on working (a request every 0.05 s)
            assert httpx.get(f"{base}/api/me", headers={"Authorization": f"Bearer {b['token']}"}).status_code == 200
            rows = httpx.get(f"{base}/api/admin/participants", headers=admin).json()["participants"]
            phases = {r["participant"]: r["phase"] for r in rows}
            if phases[a["participant"]] == "dropped":
                break
            time.sleep(0.05)
        assert phases == {a["participant"]: "dropped", b["participant"]: "main"}  # closed by the server itself
        conditions = {r["participant"]: r["condition"] for r in rows}
        c = httpx.post(f"{base}/api/consent", json={"consent": True}).json()
        rows = httpx.get(f"{base}/api/admin/participants", headers=admin).json()["participants"]
        assert {r["participant"]: r["condition"] for r in rows}[c["participant"]] == conditions[a["participant"]]
    finally:
        proc.terminate()
        proc.wait(10)
