"""Load on the study server: N concurrent scripted websocket clients play the main task at 10 Hz.

Starts ``xcook serve`` as a process (``--tries 0``), connects N clients (each a participant; each
presses an arrow key every half second), runs for the given seconds, then reads the server's own
loop statistics (``/api/admin/progress``: latency from each tick's deadline until its ``state`` is
sent - the tick's computation and its database commit included - and ticks missed, i.e. sent more
than one period late) and the clients' view (gaps between ``state`` messages). Then it kills the
server with SIGKILL, exports the database and checks that every tick a client saw acknowledged is in
the export. The baseline is the single-client run of the same invocation (ratios beside it).

Target (issue 15): 20 clients with under 1% missed ticks at 10 Hz on the 2-core machine.
Run: .venv/bin/python benchmarks/bench_server.py [--clients 1,20,50] [--seconds 10,60,20]
"""

from __future__ import annotations

import argparse
import asyncio
import json
import os
import random
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import httpx
import numpy as np
import websockets

ROOT = Path(__file__).resolve().parent.parent
SPEC = str(ROOT / "specs" / "salad.xcook")
MOVES = ["up", "down", "left", "right"]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def serve(db: Path, port: int, params: Path) -> subprocess.Popen[bytes]:
    proc = subprocess.Popen([sys.executable, "-m", "xcook", "serve", SPEC, "--port", str(port), "--db", str(db),
                             "--admin-token", "T", "--tries", "0", "--params", str(params)],
                            stderr=subprocess.DEVNULL)
    for _ in range(400):
        try:
            httpx.get(f"http://127.0.0.1:{port}/api/kitchen", timeout=1.0)
            return proc
        except httpx.TransportError:
            time.sleep(0.05)
    proc.kill()
    raise SystemExit("the server did not start")


async def client(port: int, token: str, seconds: float, seen: dict[str, int], gaps: list[float]) -> None:
    rng = random.Random(token)
    async with websockets.connect(f"ws://127.0.0.1:{port}/api/ws?token={token}") as ws:
        json.loads(await ws.recv())
        end, last, seq = time.monotonic() + seconds, None, 0
        while time.monotonic() < end:
            msg = json.loads(await ws.recv())
            if msg["type"] != "state":
                continue
            now = time.monotonic()
            if last is not None:
                gaps.append(now - last)
            last = now
            seen[token] = msg["tick"]
            if msg["tick"] % 5 == 0:
                seq += 1
                await ws.send(json.dumps({"type": "input", "seq": seq, "move": rng.choice(MOVES)}))


def run(n: int, seconds: float) -> dict[str, float]:
    with tempfile.TemporaryDirectory() as tmp:
        db, port = Path(tmp) / "study.sqlite", free_port()
        params = Path(tmp) / "params.json"
        params.write_text(json.dumps({"max_time": 3600, "stuck_time": 3600}))
        proc = serve(db, port, params)
        try:
            base = f"http://127.0.0.1:{port}"
            tokens = []
            for _ in range(n):
                token = httpx.post(f"{base}/api/consent", json={"consent": True}).json()["token"]
                httpx.post(f"{base}/api/game", json={"kind": "main"}, headers={"Authorization": f"Bearer {token}"})
                tokens.append(token)
            seen: dict[str, int] = {}
            gaps: list[float] = []

            async def all_clients() -> None:
                await asyncio.gather(*(client(port, t, seconds, seen, gaps) for t in tokens))

            asyncio.run(all_clients())
            stats = httpx.get(f"{base}/api/admin/progress", headers={"Authorization": "Bearer T"}).json()
            os.kill(proc.pid, signal.SIGKILL)
            proc.wait(10)
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait(10)
        from xcook.server.db import Store
        from xcook.server.export import export

        store = Store(db)
        out = export(store, Path(tmp) / "out")
        stored = {s.participant: store.tick_count(s.id) for s in store.sessions("main")}
        store.close()
        by_token = dict(zip(tokens, stored.values(), strict=True))  # sessions in the order they were made
        lost = sum(max(0, seen.get(t, 0) - by_token[t]) for t in tokens)
        loop = stats["loop"]
        g = np.array(gaps or [0.0]) * 1e3
        return {"clients": n, "seconds": seconds, "ticks": loop["ticks"],
                "missed_pct": 100 * loop["missed"] / max(1, loop["ticks"]), "p50": loop["latency_ms_p50"],
                "p95": loop["latency_ms_p95"], "p99": loop["latency_ms_p99"], "commit_p50": stats["commit_ms_p50"],
                "commit_p99": stats["commit_ms_p99"], "batch": stats["ticks_per_commit"],
                "gap_p99": float(np.percentile(g, 99)), "rate": loop["ticks"] / seconds, "lost": lost,
                "exported": out.ticks}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--clients", default="1,20,50")
    ap.add_argument("--seconds", default="10,60,20")
    args = ap.parse_args()
    ns = [int(x) for x in args.clients.split(",")]
    secs = [float(x) for x in args.seconds.split(",")]
    if len(secs) == 1:
        secs *= len(ns)
    rows = [run(n, s) for n, s in zip(ns, secs, strict=True)]
    base = rows[0]
    print(f"xcook serve {Path(SPEC).name}, 10 Hz ticks; latency = tick deadline -> state sent (compute + commit); "
          f"baseline: the {base['clients']}-client run")
    print("| clients | s | ticks/s served | missed % | latency p50 / p95 / p99 ms | p99 vs baseline | "
          "commit p50 / p99 ms | ticks per commit | client gap p99 ms | acked ticks lost |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        ratio = r["p99"] / base["p99"] if base["p99"] else float("nan")
        print(f"| {r['clients']} | {r['seconds']:g} | {r['rate']:.0f} | {r['missed_pct']:.2f} | "
              f"{r['p50']:.2f} / {r['p95']:.2f} / {r['p99']:.2f} | {ratio:.1f}x | "
              f"{r['commit_p50']:.2f} / {r['commit_p99']:.2f} | {r['batch']:.1f} | {r['gap_p99']:.0f} | {r['lost']} |")
    ok = next((r for r in rows if r["clients"] == 20), None)
    if ok is not None:
        print(f"target (20 clients, < 1% missed): {'met' if ok['missed_pct'] < 1 else 'NOT met'} "
              f"({ok['missed_pct']:.2f}%)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
