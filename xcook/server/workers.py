"""Where the games run: the server holds a :class:`Handle` per running game and asks it for ticks.

``xcook serve --workers 0`` (the default): the games live in the server's process and each tick is
computed in a thread pool, off the event loop, so that a replan or a slow game never holds up the
websockets of the others (:class:`LocalGame`). ``--workers K``: the games live in K worker processes
(each takes the next game when it has the fewest; :class:`Workers`), so that K cores compute ticks;
the server's process keeps the websockets and the database (one writer: a tick is committed there
before its ``state`` is sent, whatever process computed it).

A handle keeps what the event loop reads and writes between ticks (the inputs that arrived, the
highest seqs received, applied and acknowledged); the game itself is touched only by :meth:`step`,
one tick at a time.
"""

from __future__ import annotations

import asyncio
import concurrent.futures as cf
import contextlib
import gc
import itertools
import multiprocessing
import multiprocessing.connection
import threading
from abc import ABC, abstractmethod
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from xcook.compiler import ir
from xcook.diagnostics import Kind, XcookError
from xcook.logs import schema as logs
from xcook.phrasing import gerund, is_verb
from xcook.runtime.params import Params
from xcook.runtime.replanning import BUDGET
from xcook.server.game import Game
from xcook.server.protocol import Input
from xcook.solvers import Schedule

Plans = Mapping[int, tuple[str, Schedule | None]]  # a game's recorded plans (xcook.runtime.replanning)
THREADS = 8  # --workers 0: ticks computed at once (a replan in one thread leaves the others to go on)


@dataclass(frozen=True)
class Step:
    """One tick of a game, as the server commits and sends it."""

    tick: int
    record: str  # the xcook-log tick record (logs.dumps)
    messages: tuple[logs.Message, ...]
    applied: list[dict[str, object]]  # the inputs applied on it, as recorded
    state: dict[str, object]  # the ``state`` message (its ``ack`` set by the server once committed)
    t: float  # the game's time after it
    done: bool
    outcome: logs.Outcome | None  # when done


def advance(game: Game, inputs: list[Input]) -> Step:
    """Apply ``inputs`` and advance the game one tick."""
    game.inputs = list(inputs)
    record, messages, applied = game.step()
    done = game.done()
    return Step(record.tick, logs.dumps(record), tuple(messages), applied, game.state(record), game.episode.world.t,
                done, game.outcome() if done else None)


def replay(game: Game, ticks: list[list[Input]], plans: Plans) -> list[Step]:
    """Play recorded ticks again, the robots adopting the recorded plans on their ticks."""
    steps = []
    with game.replaying(plans) as recorded:
        for inputs in ticks:
            recorded.tick = game.episode.world.step_index + 1  # the record this tick writes
            steps.append(advance(game, inputs))
    return steps


@dataclass(frozen=True)
class Opened:
    """What the server keeps of a game that does not change, and where it stands."""

    kitchen: dict[str, object]
    header: logs.Header
    tick: float  # seconds per tick
    t: float
    done: bool


def _opened(game: Game) -> Opened:
    return Opened(game.kitchen(), game.header(), game.episode.world.tick, game.episode.world.t, game.done())


@dataclass
class Handle(ABC):
    """A running game as the server sees it (see the module docstring); where its ticks are computed
    is the subclass's: :class:`LocalGame` (a thread) or :class:`RemoteGame` (a worker process)."""

    aog: ir.AoG
    kind: str  # "training" | "main"
    human: str
    opened: Opened
    inputs: list[Input] = field(default_factory=list)  # arrived since the last tick
    received: int = 0  # the highest input seq accepted
    applied: int = 0  # the highest seq applied to the world
    ack: int = 0  # the highest seq applied on a committed tick
    t: float = field(init=False)
    ticks: int = 0  # ticks played
    finished: bool = field(init=False)
    last: Step | None = None
    pending: cf.Future[Step] | None = None  # the tick being computed

    def __post_init__(self) -> None:
        self.t, self.finished = self.opened.t, self.opened.done
        self.ticks = round(self.t / self.opened.tick)

    @property
    def tick(self) -> float:
        return self.opened.tick

    def kitchen(self) -> dict[str, object]:
        return self.opened.kitchen

    def header(self) -> logs.Header:
        return self.opened.header

    def done(self) -> bool:
        return self.finished

    def outcome(self) -> logs.Outcome:
        assert self.last is not None and self.last.outcome is not None, "the game is not over"
        return self.last.outcome

    async def step(self) -> Step:
        """The next tick, with the inputs that arrived (computed off the event loop). A tick begun is
        not lost: when the caller is cancelled meanwhile (its participant left), the next call gets it."""
        if self.pending is None:
            inputs, self.inputs = self.inputs, []
            self.pending = self._start(inputs)
        step = await asyncio.shield(asyncio.wrap_future(self.pending))  # never cancels the computation
        self.pending = None
        return self._took(step)

    def replay(self, ticks: list[list[Input]], plans: Plans) -> list[str]:
        """Play recorded ticks again with the recorded plans (a restart rebuilds the game): their
        records. Afterwards every input is acknowledged."""
        records = [self._took(s).record for s in self._replay(ticks, plans)]
        self.ack = self.received = self.applied
        return records

    def _took(self, s: Step) -> Step:
        self.applied = max((int(i["seq"]) for i in s.applied), default=self.applied)  # type: ignore[call-overload]
        self.t, self.finished, self.last = s.t, s.done, s
        self.ticks += 1
        return s

    @abstractmethod
    def _start(self, inputs: list[Input]) -> cf.Future[Step]:
        """Begin computing the next tick with these inputs."""

    @abstractmethod
    def _replay(self, ticks: list[list[Input]], plans: Plans) -> list[Step]:
        """Play recorded ticks again, at once."""

    @abstractmethod
    def close(self) -> None:
        """The game is over or abandoned: free what holds it."""


class LocalGame(Handle):
    """A game in the server's process, its ticks computed in a thread pool."""

    def __init__(self, game: Game, pool: cf.ThreadPoolExecutor) -> None:
        super().__init__(game.aog, game.kind, game.human, _opened(game))
        self.game, self.pool = game, pool

    def _start(self, inputs: list[Input]) -> cf.Future[Step]:
        return self.pool.submit(advance, self.game, inputs)

    def _replay(self, ticks: list[list[Input]], plans: Plans) -> list[Step]:
        return replay(self.game, ticks, plans)

    def close(self) -> None:
        return None  # the game lives in this process: nothing else holds it


class RemoteGame(Handle):
    """A game in a worker process."""

    def __init__(self, worker: Worker, gid: int, opened: Opened, kind: str, human: str) -> None:
        super().__init__(worker.aog, kind, human, opened)
        self.worker, self.gid = worker, gid

    def _start(self, inputs: list[Input]) -> cf.Future[Step]:
        return self.worker.call("step", self.gid, inputs)

    def _replay(self, ticks: list[list[Input]], plans: Plans) -> list[Step]:
        steps: list[Step] = self.worker.call("replay", self.gid, (ticks, plans)).result()
        return steps

    def close(self) -> None:
        self.worker.games.discard(self.gid)
        self.worker.call("close", self.gid)


@dataclass(frozen=True)
class Setup:
    """What every game of the server shares (and a worker process is started with)."""

    aog: ir.AoG
    spec: str
    params: Params
    training_time: float
    replan_budget: float | None = BUDGET  # seconds (None: replans are exact)


class Runner:
    """Opens games: in this process (``workers`` 0) or in worker processes."""

    def __init__(self, setup: Setup, workers: int = 0) -> None:
        self.setup = setup
        self.pool = cf.ThreadPoolExecutor(THREADS, thread_name_prefix="xcook-tick") if workers == 0 else None
        if self.pool is not None:
            warm_up(setup)
        self.workers = [Worker(setup, i) for i in range(workers)]
        for w in self.workers:  # started together, each warming up (the first game's imports and tables)
            try:
                w.ready.result()
            except RuntimeError as err:
                self.close()
                raise XcookError(f"worker process {w.index} did not start: {err}", Kind.IO) from None

    def open(self, kind: str, condition: str, seed: int, participant: str) -> Handle:
        s = self.setup
        args = (kind, condition, seed, participant)
        if self.pool is not None:
            game = Game(s.aog, s.spec, kind, condition, seed, s.params, participant, training_time=s.training_time,
                        replan_budget=s.replan_budget)
            return LocalGame(game, self.pool)
        worker = min(self.workers, key=lambda w: (len(w.games), w.index))
        gid = next(worker.ids)
        worker.games.add(gid)
        opened, human = worker.call("open", gid, args).result()
        return RemoteGame(worker, gid, opened, kind, human)

    def close(self) -> None:
        if self.pool is not None:
            self.pool.shutdown(wait=False, cancel_futures=True)
        for w in self.workers:
            w.stop()


class Worker:
    """A worker process and the calls waiting for its answers (a thread reads them)."""

    def __init__(self, setup: Setup, index: int) -> None:
        self.aog, self.index = setup.aog, index
        self.games: set[int] = set()
        self.ids = itertools.count(1)
        ctx = multiprocessing.get_context("spawn")  # the server's threads are not forked
        self.conn, child = ctx.Pipe()
        self.process = ctx.Process(target=_work, args=(child, setup), name=f"xcook-worker-{index}", daemon=True)
        self.process.start()
        child.close()
        self._calls = itertools.count(1)
        self.ready: cf.Future[Any] = cf.Future()  # answered (call 0) once the process has warmed up
        self._waiting: dict[int, cf.Future[Any]] = {0: self.ready}
        self._lock = threading.Lock()
        self._reader = threading.Thread(target=self._read, name=f"xcook-worker-{index}-reader", daemon=True)
        self._reader.start()

    def call(self, op: str, gid: int, arg: object = None) -> cf.Future[Any]:
        fut: cf.Future[Any] = cf.Future()
        with self._lock:
            rid = next(self._calls)
            self._waiting[rid] = fut
            try:
                self.conn.send((rid, op, gid, arg))
            except OSError:
                self._waiting.pop(rid, None)
                fut.set_exception(XcookError(f"worker process {self.index} is gone", Kind.IO))
        return fut

    def _read(self) -> None:
        while True:
            try:
                rid, ok, value = self.conn.recv()
            except (EOFError, OSError):
                break
            with self._lock:
                fut = self._waiting.pop(rid, None)
            if fut is not None:
                if ok:
                    fut.set_result(value)
                else:
                    fut.set_exception(value)
        self.conn.close()
        with self._lock:  # the process ended: nobody gets an answer
            waiting, self._waiting = self._waiting, {}
        for fut in waiting.values():
            fut.set_exception(XcookError(f"worker process {self.index} stopped", Kind.IO))

    def stop(self) -> None:
        """Ask the process to end (its end of the pipe closes: the reader thread stops), then wait."""
        with self._lock, contextlib.suppress(OSError):
            self.conn.send((0, "stop", 0, None))
        self.process.join(5)
        if self.process.is_alive():
            self.process.kill()
            self.process.join(5)
        self._reader.join(5)


def warm_up(setup: Setup) -> None:
    """Play a tick of a game and word an action, so that the first participant's game does not wait for
    the imports and the dictionaries loaded on first use (lemminflect's two - inflections and lemmas -
    take seconds, holding the GIL: every other game of the process would stall). Then move everything
    alive (the spec, the modules, the tables: some 150,000 objects) out of the garbage collector's
    reach: a full collection over them took 140 ms, holding the GIL, one or two ticks late in every
    game (``gc.freeze``)."""
    warm = Game(setup.aog, setup.spec, "main", "control", 0, setup.params, "-", training_time=setup.training_time)
    advance(warm, [])
    gerund("cut")
    is_verb("cut")
    del warm
    gc.collect()
    gc.freeze()


def _work(conn: multiprocessing.connection.Connection, setup: Setup) -> None:
    """A worker process: its games, one call at a time, until the server closes the pipe. First it warms
    up (:func:`warm_up`)."""
    games: dict[int, Game] = {}
    try:
        warm_up(setup)
        conn.send((0, True, None))
    except Exception as err:  # noqa: BLE001 - the server is told (the spec was checked before: unlikely)
        conn.send((0, False, RuntimeError(f"{type(err).__name__}: {err}")))
        return
    while True:
        try:
            rid, op, gid, arg = conn.recv()
        except (EOFError, OSError):
            return
        if op == "stop":
            return
        try:
            value: object = None
            if op == "open":
                kind, condition, seed, participant = arg
                game = games[gid] = Game(setup.aog, setup.spec, kind, condition, seed, setup.params, participant,
                                         training_time=setup.training_time, replan_budget=setup.replan_budget)
                value = (_opened(game), game.human)
            elif op == "step":
                value = advance(games[gid], arg)
            elif op == "replay":
                value = replay(games[gid], *arg)
            else:  # close
                games.pop(gid, None)
            conn.send((rid, True, value))
        except Exception as err:  # noqa: BLE001 - handed to the server's caller (as text: it may not pickle)
            conn.send((rid, False, RuntimeError(f"{type(err).__name__}: {err}")))
