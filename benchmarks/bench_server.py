"""Load on the study server: N concurrent scripted websocket clients play the main task at 10 Hz.

First the CPU cost of one runtime tick (a salad game stepped as the server does, a scripted player
pressing an arrow key every half second; the fewest ms of CPU per tick over interleaved repeats),
beside the same measurement of the code at each ``--baseline REV`` (a temporary ``git worktree``), and
whether both produced the same tick records. Then, for each run ``CLIENTS:WORKERS``, it starts
``xcook serve --workers WORKERS`` as a process (``--tries 0``), connects CLIENTS clients (each a participant; each
presses an arrow key every half second), runs for the given seconds, then reads the server's own
loop statistics (``/api/admin/progress``: latency from each tick's deadline until its ``state`` is
sent - the tick's computation and its database commit included - and ticks missed, i.e. sent more
than one period late) and the clients' view (gaps between ``state`` messages; the clients run in this
process, whose CPU is printed: so that one sees whether they take the server's CPU). Then it kills the
server with SIGKILL, exports the database and checks that every tick a client saw acknowledged is in
the export. The baseline is the single-client run of the same invocation (ratios beside it). The machine's
load (1-minute average) is printed before and after each run.

Targets (issue 26): one tick ~0.2 ms of CPU on salad; 50 clients under 1% missed ticks at 10 Hz on the
2-core machine (threads); 100 clients with ``--workers 2`` under 1%; no acknowledged tick lost.
Run: .venv/bin/python benchmarks/bench_server.py [--runs 1:0,50:0,100:2] [--seconds 20]
[--baseline REV[,REV...]] [--ticks 800]
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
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


def serve(db: Path, port: int, params: Path, workers: int) -> subprocess.Popen[bytes]:
    proc = subprocess.Popen([sys.executable, "-m", "xcook", "serve", SPEC, "--port", str(port), "--db", str(db),
                             "--admin-token", "T", "--tries", "0", "--params", str(params),
                             "--workers", str(workers)], stderr=subprocess.DEVNULL)
    for _ in range(400):
        try:
            httpx.get(f"http://127.0.0.1:{port}/api/kitchen", timeout=1.0)
            return proc
        except httpx.TransportError:
            time.sleep(0.05)
    proc.kill()
    raise SystemExit("the server did not start")


def cpu_seconds(pid: int) -> float:
    """CPU time (user + system) of a process and its live descendants (the worker processes), from /proc."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
        children = Path(f"/proc/{pid}/task/{pid}/children").read_text().split()
    except OSError:
        return 0.0
    own = (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    return own + sum(cpu_seconds(int(c)) for c in children)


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


def run(n: int, workers: int, seconds: float) -> dict[str, float]:
    load_before = os.getloadavg()[0]
    with tempfile.TemporaryDirectory() as tmp:
        db, port = Path(tmp) / "study.sqlite", free_port()
        params = Path(tmp) / "params.json"
        params.write_text(json.dumps({"max_time": 3600, "stuck_time": 3600}))
        proc = serve(db, port, params, workers)
        try:
            base = f"http://127.0.0.1:{port}"
            tokens = []
            for _ in range(n):
                token = httpx.post(f"{base}/api/consent", json={"consent": True}, timeout=60).json()["token"]
                httpx.post(f"{base}/api/game", json={"kind": "main"}, headers={"Authorization": f"Bearer {token}"},
                           timeout=60)
                tokens.append(token)
            seen: dict[str, int] = {}
            gaps: list[float] = []

            async def all_clients() -> None:
                await asyncio.gather(*(client(port, t, seconds, seen, gaps) for t in tokens))

            cpu0, mine0 = cpu_seconds(proc.pid), time.process_time()
            asyncio.run(all_clients())
            cpu, mine = cpu_seconds(proc.pid) - cpu0, time.process_time() - mine0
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
        return {"clients": n, "workers": workers, "load": load_before, "load_after": os.getloadavg()[0],
                "seconds": seconds, "ticks": loop["ticks"],
                "missed_pct": 100 * loop["missed"] / max(1, loop["ticks"]), "p50": loop["latency_ms_p50"],
                "p95": loop["latency_ms_p95"], "p99": loop["latency_ms_p99"], "commit_p50": stats["commit_ms_p50"],
                "commit_p99": stats["commit_ms_p99"], "batch": stats["ticks_per_commit"],
                "gap_p99": float(np.percentile(g, 99)), "rate": loop["ticks"] / seconds, "lost": lost,
                "exported": out.ticks, "cpu_ms": 1e3 * cpu / max(1, loop["ticks"]),
                "clients_cpu_pct": 100 * mine / seconds}


TICK_COST = """
import hashlib, json, random, sys, time
sys.path.insert(0, sys.argv[1])
from xcook.compiler.pipeline import compile_file
from xcook.logs.schema import dumps
from xcook.runtime.params import Params
from xcook.server.game import Game
from xcook.server.protocol import Input

aog = compile_file(sys.argv[2]).aog
params = Params.model_validate({"max_time": 3600, "stuck_time": 3600})
game = Game(aog, sys.argv[2], "main", "mind", 1, params, "p")
rng, seq, records, cpu = random.Random(1), 0, [], 0.0
for k in range(int(sys.argv[3])):
    if k % 5 == 0:
        seq += 1
        move = rng.choice(["up", "down", "left", "right"])
        game.inputs = [Input.model_validate({"type": "input", "seq": seq, "move": move})]
    t0 = time.process_time()
    record, messages, applied = game.step()
    text = [dumps(record), *(dumps(m) for m in messages)]
    game.state(record)
    cpu += time.process_time() - t0
    records.append(json.loads(text[0]))
    records[-1].get("extra", {}).get("replan", {}).get("plan", {}).pop("seconds", None)  # wall-clock solve time
print(json.dumps({"ms": 1e3 * cpu / int(sys.argv[3]),
                  "digest": hashlib.sha256(json.dumps(records, sort_keys=True).encode()).hexdigest()}))
"""


def tick_cost(tree: Path, ticks: int) -> dict[str, object]:
    """ms of CPU per tick of the code in ``tree`` (a process of its own) and a digest of its records."""
    out = subprocess.run([sys.executable, "-c", TICK_COST, str(tree), SPEC, str(ticks)], capture_output=True,
                         text=True, check=False, cwd=tree)
    if out.returncode != 0:
        raise SystemExit(f"the tick measurement failed in {tree}:\n{out.stderr[-3000:]}")
    return dict(json.loads(out.stdout.splitlines()[-1]))


def tick_costs(refs: list[str], ticks: int, repeats: int = 3) -> list[dict[str, object]]:
    """The fewest ms per tick over interleaved repeats: this tree's, then each baseline commit's."""
    with contextlib.ExitStack() as stack:
        trees = [ROOT]
        for ref in refs:
            tmp = stack.enter_context(tempfile.TemporaryDirectory())
            subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "-q", "--detach", tmp, ref], check=True)
            stack.callback(subprocess.run, ["git", "-C", str(ROOT), "worktree", "remove", "--force", tmp], check=False)
            trees.append(Path(tmp))
        runs = [[tick_cost(tree, ticks) for tree in trees] for _ in range(repeats)]
    return [min((r[i] for r in runs), key=lambda x: float(x["ms"])) for i in range(len(trees))]  # type: ignore[arg-type]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", default="1:0,50:0,100:2", help="CLIENTS:WORKERS, comma-separated; the first is "
                    "the baseline (default 1:0,50:0,100:2)")
    ap.add_argument("--seconds", type=float, default=20.0, help="seconds per run (default 20)")
    ap.add_argument("--baseline", default="5ebe1cb", metavar="REV[,REV...]",
                    help="the commits whose tick cost is measured beside, comma-separated (default 5ebe1cb: before "
                    "issue 26; its tick records differ since the explanation changes merged after it)")
    ap.add_argument("--ticks", type=int, default=800, help="ticks per tick-cost measurement (default 800)")
    args = ap.parse_args()
    runs = [tuple(int(x) for x in r.split(":")) for r in args.runs.split(",")]
    print(f"machine: {os.cpu_count()} cores, load average {' / '.join(f'{x:.2f}' for x in os.getloadavg())}")
    refs = args.baseline.split(",")
    now, *then = tick_costs(refs, args.ticks)
    print(f"\none runtime tick, {Path(SPEC).name} (mind condition, a scripted player; fewest ms of CPU per tick of "
          f"3 interleaved runs of {args.ticks} ticks; tick records: this tree's against each baseline's)")
    print("| code | ms CPU per tick | this tree vs it | target | tick records |")
    print("|---|---|---|---|---|")
    for ref, t in zip(refs, then, strict=True):
        same = "identical" if now["digest"] == t["digest"] else "DIFFERENT"
        print(f"| baseline {ref} | {float(t['ms']):.3f} | {float(t['ms']) / float(now['ms']):.2f}x faster | | "  # type: ignore[arg-type]
              f"{same} |")
    print(f"| this tree | {float(now['ms']):.3f} | | 0.2 | |")  # type: ignore[arg-type]
    rows = [run(n, w, args.seconds) for n, w in runs]
    base = rows[0]
    print(f"\nxcook serve {Path(SPEC).name}, 10 Hz ticks; latency = tick deadline -> state sent (compute + commit); "
          f"baseline: the {base['clients']}-client run")
    print("| clients | workers | load before / after | s | ticks/s served | missed % | latency p50 / p95 / p99 ms | "
          "p99 vs baseline | server CPU ms per tick | clients' CPU % of a core | commit p50 / p99 ms | "
          "ticks per commit | client gap p99 ms | acked ticks lost |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        ratio = r["p99"] / base["p99"] if base["p99"] else float("nan")
        print(f"| {r['clients']} | {r['workers']} | {r['load']:.2f} / {r['load_after']:.2f} | {r['seconds']:g} | "
              f"{r['rate']:.0f} | {r['missed_pct']:.2f} | {r['p50']:.2f} / {r['p95']:.2f} / {r['p99']:.2f} | "
              f"{ratio:.1f}x | {r['cpu_ms']:.2f} | {r['clients_cpu_pct']:.0f} | "
              f"{r['commit_p50']:.2f} / {r['commit_p99']:.2f} | {r['batch']:.1f} | "
              f"{r['gap_p99']:.0f} | {r['lost']} |")
    for n, w in ((50, 0), (100, 2)):
        r = next((r for r in rows if r["clients"] == n and r["workers"] == w), None)
        if r is not None:
            print(f"target ({n} clients, --workers {w}, < 1% missed): {'met' if r['missed_pct'] < 1 else 'NOT met'} "
                  f"({r['missed_pct']:.2f}%, load {r['load']:.2f})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
