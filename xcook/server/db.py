"""The study database: SQLite in WAL mode (stdlib ``sqlite3``), one file.

Tables: ``participants`` (an id, the sha256 of its session token - never the token -, the assigned
condition, the protocol's progress, its recruitment platform's ids, when it was last seen and why
and where it left), ``sessions`` (one per game played: a training try or the main
task; its log header and outcome), ``ticks`` (every tick's state as an xcook-log tick record and the
participant's inputs applied on it), ``explanations`` (every explanation shown, as an xcook-log
message record), ``surveys``, ``quiz`` (every attempt), ``events`` (connects, disconnects, measured
round trips, timeouts) and ``meta`` (the study file). Every write is its own transaction with ``synchronous=FULL``:
when :meth:`Store.ticks_many` returns (or :meth:`Committer.commit`, which groups the game loops'
ticks into one transaction), the ticks are on disk, and only then does the server acknowledge them.

``Store(path, readonly=True)`` (what ``xcook export`` opens) never writes: SQLite's read-only URI
mode (``mode=ro``; with ``immutable=1`` when no write-ahead log is beside the file, so that not even
SQLite's ``-wal`` and ``-shm`` files are created), no journal mode set, no table created, and a file
that is not a whole study database (empty, another program's, a table or column missing) refused.
A row that cannot be read (a damaged file) is an error naming the database, never a traceback.
"""

from __future__ import annotations

import asyncio
import contextlib
import hashlib
import json
import sqlite3
import threading
import time
import urllib.parse
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from xcook.diagnostics import Kind, XcookError

# participants' columns added after the first version (a database without them gains them when serve opens it)
ADDED = (("platform", "TEXT NOT NULL DEFAULT ''"), ("platform_id", "TEXT NOT NULL DEFAULT ''"),
         ("study_id", "TEXT NOT NULL DEFAULT ''"), ("platform_session", "TEXT NOT NULL DEFAULT ''"),
         ("last_seen", "REAL"), ("ended", "REAL"), ("end_reason", "TEXT NOT NULL DEFAULT ''"),
         ("dropout_stage", "TEXT NOT NULL DEFAULT ''"), ("quiz_attempts", "INTEGER NOT NULL DEFAULT 0"),
         ("quiz_passed", "INTEGER"), ("attention_ok", "INTEGER"), ("manipulation_ok", "INTEGER"),
         ("viewport", "TEXT NOT NULL DEFAULT ''"))
SCHEMA = """
CREATE TABLE IF NOT EXISTS participants (
  id TEXT PRIMARY KEY, token_hash TEXT UNIQUE NOT NULL, condition TEXT NOT NULL, created REAL NOT NULL,
  phase TEXT NOT NULL, training_tries INTEGER NOT NULL DEFAULT 0, training_passed INTEGER NOT NULL DEFAULT 0,
  {added});
CREATE TABLE IF NOT EXISTS sessions (
  id INTEGER PRIMARY KEY AUTOINCREMENT, participant TEXT NOT NULL REFERENCES participants(id),
  kind TEXT NOT NULL, condition TEXT NOT NULL, seed INTEGER NOT NULL, header TEXT NOT NULL,
  started REAL NOT NULL, ended REAL, outcome TEXT);
CREATE TABLE IF NOT EXISTS ticks (
  session INTEGER NOT NULL REFERENCES sessions(id), tick INTEGER NOT NULL, record TEXT NOT NULL,
  inputs TEXT NOT NULL, wall REAL NOT NULL, PRIMARY KEY (session, tick));
CREATE TABLE IF NOT EXISTS explanations (
  session INTEGER NOT NULL REFERENCES sessions(id), tick INTEGER NOT NULL, record TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS surveys (
  participant TEXT PRIMARY KEY REFERENCES participants(id), answers TEXT NOT NULL, created REAL NOT NULL);
CREATE TABLE IF NOT EXISTS quiz (
  participant TEXT NOT NULL REFERENCES participants(id), attempt INTEGER NOT NULL, answers TEXT NOT NULL,
  passed INTEGER NOT NULL, created REAL NOT NULL, PRIMARY KEY (participant, attempt));
CREATE TABLE IF NOT EXISTS events (
  participant TEXT NOT NULL REFERENCES participants(id), session INTEGER, kind TEXT NOT NULL, wall REAL NOT NULL,
  value TEXT NOT NULL DEFAULT '');
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
""".replace("{added}", ", ".join(f"{name} {kind}" for name, kind in ADDED))

TABLES = frozenset({"participants", "sessions", "ticks", "explanations", "surveys", "quiz", "events", "meta"})


def _columns(db: sqlite3.Connection, table: str) -> tuple[str, ...]:
    return tuple(str(r[1]) for r in db.execute(f"PRAGMA table_info({table})"))


def _schema_columns() -> dict[str, tuple[str, ...]]:
    """Each table's columns, as :data:`SCHEMA` creates them."""
    db = sqlite3.connect(":memory:")
    try:
        db.executescript(SCHEMA)
        return {t: _columns(db, t) for t in sorted(TABLES)}
    finally:
        db.close()


COLUMNS = _schema_columns()


def token_hash(token: str) -> str:
    return hashlib.sha256(token.encode()).hexdigest()


@dataclass(frozen=True)
class TickRow:
    session: int
    tick: int
    record: str  # the xcook-log tick record
    inputs: list[dict[str, object]]
    explanations: tuple[str, ...] = ()  # xcook-log message records


@dataclass(frozen=True)
class ParticipantRow:
    id: str
    condition: str
    phase: str
    training_tries: int
    training_passed: bool
    quiz_attempts: int = 0
    quiz_passed: bool = False
    platform: str = ""
    platform_id: str = ""


@dataclass(frozen=True)
class Recruit:
    """Who recruited a participant, from the URL it arrived with (empty: nobody)."""

    platform: str = ""  # prolific | mturk
    platform_id: str = ""  # PROLIFIC_PID | workerId
    study_id: str = ""  # STUDY_ID | hitId
    session_id: str = ""  # SESSION_ID | assignmentId


@dataclass(frozen=True)
class SessionRow:
    id: int
    participant: str
    kind: str
    condition: str
    seed: int
    header: str
    outcome: str | None


class Committer:
    """Group commit for the game loops: :meth:`commit` hands a tick to a writer thread and returns
    when the transaction holding it is on disk. Ticks that arrive while a commit runs go into the
    next one, so the event loop never waits on the disk and fsyncs do not grow with the players."""

    def __init__(self, store: Store) -> None:
        self.store = store
        self._cond = threading.Condition()
        self._queue: list[tuple[TickRow, asyncio.AbstractEventLoop, asyncio.Future[None]]] = []
        self._thread: threading.Thread | None = None
        self.batches: list[int] = []

    async def commit(self, row: TickRow) -> None:
        loop = asyncio.get_running_loop()
        fut: asyncio.Future[None] = loop.create_future()
        with self._cond:
            if self._thread is None:
                self._thread = threading.Thread(target=self._run, name="xcook-db-writer", daemon=True)
                self._thread.start()
            self._queue.append((row, loop, fut))
            self._cond.notify()
        await fut

    def _run(self) -> None:
        while True:
            with self._cond:
                while not self._queue:
                    self._cond.wait()
                batch, self._queue = self._queue, []
            error: BaseException | None = None
            try:
                self.store.ticks_many([row for row, _, _ in batch])
            except BaseException as err:  # handed to every waiting game loop
                error = err
            self.batches.append(len(batch))
            if len(self.batches) > 100_000:
                del self.batches[:50_000]
            for _, loop, fut in batch:
                with contextlib.suppress(RuntimeError):  # its loop is closed: nobody waits (the thread must live on)
                    loop.call_soon_threadsafe(_settle, fut, error)


def _settle(fut: asyncio.Future[None], error: BaseException | None) -> None:
    if fut.done():
        return
    if error is None:
        fut.set_result(None)
    else:
        fut.set_exception(error)


class Store:
    """One connection shared by the server's event loop (and a lock for the test client's threads)."""

    def __init__(self, path: str | Path, *, readonly: bool = False) -> None:
        self.path = Path(path)
        self._lock = threading.Lock()
        self.commit_seconds: list[float] = []
        if self.path.is_dir():
            raise XcookError(f"{path}: is a directory, not a database file", Kind.IO)
        if readonly:
            self._db = self._open_readonly()
            return
        if not self.path.parent.is_dir():
            raise XcookError(f"{path}: cannot create the database: no folder {self.path.parent}", Kind.IO)
        try:
            self._db = sqlite3.connect(self.path, check_same_thread=False, isolation_level=None)
            self._db.execute("PRAGMA journal_mode=WAL")
            self._db.execute("PRAGMA synchronous=FULL")
            self._db.execute("PRAGMA foreign_keys=ON")
            tables = {str(r[0]) for r in self._db.execute("SELECT name FROM sqlite_master WHERE type = 'table' "
                                                          "AND name NOT LIKE 'sqlite_%'")}
            if tables - TABLES:  # another program's database: not ours to add tables to
                self._db.close()
                raise XcookError(f"{path}: not a study database (it has the table(s) "
                                 f"{', '.join(sorted(tables - TABLES))}; a study database has "
                                 f"{', '.join(sorted(TABLES))})", Kind.IO)
            had = _columns(self._db, "participants")
            if had and "platform" not in had:  # written by an earlier version: gains the new columns
                for name, kind in ADDED:
                    self._db.execute(f"ALTER TABLE participants ADD COLUMN {name} {kind}")
            self._db.executescript(SCHEMA)
        except (sqlite3.DatabaseError, UnicodeDecodeError) as err:  # a damaged schema: names not UTF-8
            raise XcookError(f"{path}: not a study database: {err}", Kind.IO) from None

    def _open_readonly(self) -> sqlite3.Connection:
        if not self.path.is_file():
            raise XcookError(f"{self.path}: no such database", Kind.IO)
        if self.path.stat().st_size == 0:
            raise XcookError(f"{self.path}: not a study database (the file is empty)", Kind.IO)
        wal = Path(f"{self.path}-wal").exists()  # a server may be writing: read through its log
        uri = f"file:{urllib.parse.quote(str(self.path.absolute()))}?mode=ro" + ("" if wal else "&immutable=1")
        try:
            db = sqlite3.connect(uri, uri=True, check_same_thread=False, isolation_level=None)
        except sqlite3.Error as err:
            raise XcookError(f"{self.path}: cannot open the database: {err}", Kind.IO) from None
        try:
            db.execute("PRAGMA query_only=ON")
            tables = {str(r[0]) for r in db.execute("SELECT name FROM sqlite_master WHERE type = 'table' "
                                                    "AND name NOT LIKE 'sqlite_%'")}
            problem = None
            if tables - TABLES:
                problem = (f"it has the table(s) {', '.join(sorted(tables - TABLES))}; a study database has "
                           f"{', '.join(sorted(TABLES))}")
            elif TABLES - tables:
                problem = (f"no table {', '.join(sorted(TABLES - tables))} (a study database has "
                           f"{', '.join(sorted(TABLES))})")
            else:
                for table, want in COLUMNS.items():
                    have = _columns(db, table)
                    if have != want:
                        problem = f"the table {table} has the columns {', '.join(have)}, not {', '.join(want)}"
                        break
        except (sqlite3.Error, UnicodeDecodeError) as err:
            problem = str(err)
        if problem is not None:
            db.close()
            raise XcookError(f"{self.path}: not a study database ({problem})", Kind.IO)
        return db

    def close(self) -> None:
        with self._lock:  # not under a transaction of the writer thread (closing it there can crash sqlite)
            self._db.close()

    @contextmanager
    def _tx(self) -> Iterator[sqlite3.Connection]:
        with self._lock:
            self._db.execute("BEGIN IMMEDIATE")
            try:
                yield self._db
            except BaseException:
                self._db.execute("ROLLBACK")
                raise
            self._db.execute("COMMIT")

    def _one(self, sql: str, args: Sequence[object] = ()) -> tuple[object, ...] | None:
        with self._lock, self.reading():
            row: tuple[object, ...] | None = self._db.execute(sql, args).fetchone()
            return row

    def _all(self, sql: str, args: Sequence[object] = ()) -> list[tuple[object, ...]]:
        with self._lock, self.reading():
            return list(self._db.execute(sql, args).fetchall())

    @contextmanager
    def reading(self, what: str = "") -> Iterator[None]:
        """A row that SQLite cannot read, or whose values are not of their columns' kinds (a damaged
        file), is an error naming the database (and ``what`` was read)."""
        try:
            yield
        except (sqlite3.Error, ValueError, TypeError, UnicodeDecodeError) as err:
            where = f" ({what})" if what else ""
            raise XcookError(f"{self.path}: cannot read the database{where}: {str(err)[:200]}", Kind.IO) from None

    # -- participants -------------------------------------------------------------------------

    def add_participant(self, pid: str, token: str, condition: str, phase: str = "instructions",
                        recruit: Recruit | None = None, viewport: str = "") -> None:
        r = recruit or Recruit()
        now = time.time()
        with self._tx() as db:
            db.execute("INSERT INTO participants (id, token_hash, condition, created, phase, platform, platform_id, "
                       "study_id, platform_session, last_seen, viewport) VALUES (?,?,?,?,?,?,?,?,?,?,?)",
                       (pid, token_hash(token), condition, now, phase, r.platform, r.platform_id, r.study_id,
                        r.session_id, now, viewport))

    def by_platform_id(self, platform: str, platform_id: str) -> ParticipantRow | None:
        """The participant a recruitment platform's id enrolled (the first one, if several)."""
        row = self._one("SELECT id FROM participants WHERE platform = ? AND platform_id = ? ORDER BY created",
                        (platform, platform_id))
        return None if row is None else self.participant(str(row[0]))

    def recruit(self, pid: str) -> Recruit:
        row = self._one("SELECT platform, platform_id, study_id, platform_session FROM participants WHERE id = ?",
                        (pid,))
        return Recruit() if row is None else Recruit(*(str(x) for x in row))

    def new_token(self, pid: str, token: str, viewport: str) -> None:
        """A returning participant's new session token (the old one no longer opens the session)."""
        with self._tx() as db:
            db.execute("UPDATE participants SET token_hash = ?, viewport = ?, last_seen = ? WHERE id = ?",
                       (token_hash(token), viewport, time.time(), pid))

    def seen(self, pid: str) -> None:
        with self._tx() as db:
            db.execute("UPDATE participants SET last_seen = ? WHERE id = ?", (time.time(), pid))

    def inactive(self, before: float, phases: Sequence[str]) -> list[ParticipantRow]:
        """The participants in one of ``phases`` with no sign of life since ``before`` (wall seconds)."""
        marks = ",".join("?" * len(phases))
        rows = self._all(f"SELECT id FROM participants WHERE phase IN ({marks}) AND COALESCE(last_seen, created) < ?",
                         (*phases, before))
        return [self.participant(str(r[0])) for r in rows]

    def end_participant(self, pid: str, phase: str, reason: str, stage: str = "") -> None:
        """The participant's study is over (done, excluded, dropped): when, why, at which stage it left."""
        with self._tx() as db:
            db.execute("UPDATE participants SET phase = ?, ended = ?, end_reason = ?, dropout_stage = ? WHERE id = ?",
                       (phase, time.time(), reason, stage, pid))

    def add_quiz(self, pid: str, answers: dict[str, str], passed: bool) -> int:
        """One attempt at the comprehension quiz; returns the attempts so far."""
        with self._tx() as db:
            n = int(db.execute("SELECT quiz_attempts FROM participants WHERE id = ?", (pid,)).fetchone()[0]) + 1
            db.execute("INSERT INTO quiz (participant, attempt, answers, passed, created) VALUES (?,?,?,?,?)",
                       (pid, n, json.dumps(answers), int(passed), time.time()))
            db.execute("UPDATE participants SET quiz_attempts = ?, quiz_passed = ? WHERE id = ?", (n, int(passed), pid))
        return n

    def quiz(self) -> list[tuple[str, int, str, bool]]:
        """(participant, attempt, answers as JSON text, passed) of every quiz attempt."""
        rows = self._all("SELECT participant, attempt, answers, passed FROM quiz ORDER BY participant, attempt")
        with self.reading("quiz"):
            return [(str(r[0]), int(r[1]), str(r[2]), bool(r[3])) for r in rows]  # type: ignore[call-overload]

    def event(self, pid: str, session: int | None, kind: str, value: str = "") -> None:
        """Something the export reports: ``connect``, ``disconnect``, ``rtt`` (ms), ``timeout``."""
        with self._tx() as db:
            db.execute("INSERT INTO events (participant, session, kind, wall, value) VALUES (?,?,?,?,?)",
                       (pid, session, kind, time.time(), value))

    def events(self) -> list[tuple[str, int | None, str, float, str]]:
        rows = self._all("SELECT participant, session, kind, wall, value FROM events ORDER BY rowid")
        with self.reading("events"):
            return [(str(r[0]), None if r[1] is None else int(r[1]), str(r[2]), float(r[3]), str(r[4]))  # type: ignore[call-overload, arg-type]
                    for r in rows]

    def details(self) -> list[dict[str, object]]:
        """Every participant's row (but the token's hash), in the order they came."""
        names = [c for c in COLUMNS["participants"] if c != "token_hash"]
        rows = self._all(f"SELECT {', '.join(names)} FROM participants ORDER BY created")
        return [dict(zip(names, r, strict=True)) for r in rows]

    def session_times(self) -> list[tuple[str, str, float, float | None]]:
        """(participant, kind, started, ended) of every session, wall-clock seconds."""
        rows = self._all("SELECT participant, kind, started, ended FROM sessions ORDER BY id")
        with self.reading("sessions"):
            return [(str(r[0]), str(r[1]), float(r[2]), None if r[3] is None else float(r[3]))  # type: ignore[arg-type]
                    for r in rows]

    def get_meta(self, key: str) -> str | None:
        row = self._one("SELECT value FROM meta WHERE key = ?", (key,))
        return None if row is None else str(row[0])

    def set_meta(self, key: str, value: str) -> None:
        with self._tx() as db:
            db.execute("INSERT OR REPLACE INTO meta (key, value) VALUES (?,?)", (key, value))

    def participant_by_token(self, token: str) -> ParticipantRow | None:
        return self._participant("token_hash", token_hash(token))

    def participant(self, pid: str) -> ParticipantRow:
        row = self._participant("id", pid)
        assert row is not None, pid
        return row

    def _participant(self, column: str, value: str) -> ParticipantRow | None:
        row = self._one("SELECT id, condition, phase, training_tries, training_passed, quiz_attempts, quiz_passed, "
                        f"platform, platform_id FROM participants WHERE {column} = ?", (value,))
        return None if row is None else ParticipantRow(str(row[0]), str(row[1]), str(row[2]), int(row[3]),  # type: ignore[call-overload]
                                                       bool(row[4]), int(row[5]), bool(row[6]), str(row[7]),  # type: ignore[call-overload]
                                                       str(row[8]))

    def condition_counts(self, conditions: Sequence[str]) -> dict[str, int]:
        """Participants per condition who finished or may still finish (a dropout or an exclusion
        frees its slot)."""
        counts = dict.fromkeys(conditions, 0)
        for cond, n in self._all("SELECT condition, COUNT(*) FROM participants WHERE phase NOT IN "
                                 "('excluded', 'dropped') GROUP BY condition"):
            if cond in counts:
                counts[str(cond)] = int(n)  # type: ignore[call-overload]
        return counts

    def set_phase(self, pid: str, phase: str, *, tries: int | None = None, passed: bool | None = None) -> None:
        with self._tx() as db:
            db.execute("UPDATE participants SET phase = ? WHERE id = ?", (phase, pid))
            if tries is not None:
                db.execute("UPDATE participants SET training_tries = ? WHERE id = ?", (tries, pid))
            if passed is not None:
                db.execute("UPDATE participants SET training_passed = ? WHERE id = ?", (int(passed), pid))

    # -- sessions -----------------------------------------------------------------------------

    def add_session(self, pid: str, kind: str, condition: str, seed: int, header: str) -> int:
        with self._tx() as db:
            cur = db.execute("INSERT INTO sessions (participant, kind, condition, seed, header, started) "
                             "VALUES (?,?,?,?,?,?)", (pid, kind, condition, seed, header, time.time()))
            assert cur.lastrowid is not None
            return int(cur.lastrowid)

    def ticks_many(self, rows: Sequence[TickRow]) -> None:
        """Several ticks (of any sessions) in one transaction: one fsync for all (group commit)."""
        t0 = time.perf_counter()
        now = time.time()
        with self._tx() as db:
            db.executemany("INSERT INTO ticks (session, tick, record, inputs, wall) VALUES (?,?,?,?,?)",
                           [(r.session, r.tick, r.record, json.dumps(r.inputs), now) for r in rows])
            db.executemany("INSERT INTO explanations (session, tick, record) VALUES (?,?,?)",
                           [(r.session, r.tick, e) for r in rows for e in r.explanations])
        self.commit_seconds.append(time.perf_counter() - t0)
        if len(self.commit_seconds) > 100_000:
            del self.commit_seconds[:50_000]

    def end_session(self, session: int, outcome: str) -> None:
        with self._tx() as db:
            db.execute("UPDATE sessions SET ended = ?, outcome = ? WHERE id = ?", (time.time(), outcome, session))

    def sessions(self, kind: str | None = None) -> list[SessionRow]:
        sql = "SELECT id, participant, kind, condition, seed, header, outcome FROM sessions"
        rows = self._all(sql + (" WHERE kind = ?" if kind else "") + " ORDER BY id", (kind,) if kind else ())
        with self.reading("sessions"):
            return [SessionRow(int(r[0]), str(r[1]), str(r[2]), str(r[3]), int(r[4]), str(r[5]),  # type: ignore[call-overload]
                               None if r[6] is None else str(r[6])) for r in rows]

    def ticks(self, session: int) -> list[tuple[int, str]]:
        rows = self._all("SELECT tick, record FROM ticks WHERE session = ? ORDER BY tick", (session,))
        with self.reading(f"the ticks of session {session}"):
            return [(int(r[0]), str(r[1])) for r in rows]  # type: ignore[call-overload]

    def inputs(self, session: int) -> list[tuple[int, list[dict[str, object]]]]:
        rows = self._all("SELECT tick, inputs FROM ticks WHERE session = ? ORDER BY tick", (session,))
        with self.reading(f"the inputs of session {session}"):
            return [(int(r[0]), json.loads(str(r[1]))) for r in rows]  # type: ignore[call-overload]

    def tick_count(self, session: int) -> int:
        row = self._one("SELECT COUNT(*) FROM ticks WHERE session = ?", (session,))
        return int(row[0]) if row else 0  # type: ignore[call-overload]

    def explanations(self, session: int) -> list[tuple[int, str]]:
        rows = self._all("SELECT tick, record FROM explanations WHERE session = ? ORDER BY rowid", (session,))
        with self.reading(f"the explanations of session {session}"):
            return [(int(r[0]), str(r[1])) for r in rows]  # type: ignore[call-overload]

    # -- surveys ------------------------------------------------------------------------------

    def add_survey(self, pid: str, answers: dict[str, object], checks: dict[str, bool | None] | None = None) -> None:
        """The answers; the participant is done (``checks``: whether it passed the attention and the
        manipulation check, None where not asked)."""
        c = checks or {}
        ok = [None if c.get(k) is None else int(bool(c.get(k))) for k in ("attention_ok", "manipulation_ok")]
        with self._tx() as db:
            db.execute("INSERT OR REPLACE INTO surveys (participant, answers, created) VALUES (?,?,?)",
                       (pid, json.dumps(answers), time.time()))
            db.execute("UPDATE participants SET phase = 'done', ended = ?, attention_ok = ?, manipulation_ok = ? "
                       "WHERE id = ?", (time.time(), *ok, pid))

    def surveys(self) -> list[tuple[str, str, str]]:
        """(participant, condition, answers as the JSON text stored) for every survey."""
        rows = self._all("SELECT s.participant, p.condition, s.answers FROM surveys s "
                         "JOIN participants p ON p.id = s.participant ORDER BY s.created")
        with self.reading("surveys"):
            return [(str(r[0]), str(r[1]), str(r[2])) for r in rows]

    def progress(self) -> dict[str, object]:
        phases = {str(p): int(n) for p, n in  # type: ignore[call-overload]
                  self._all("SELECT phase, COUNT(*) FROM participants GROUP BY phase")}
        conds = {str(c): int(n) for c, n in  # type: ignore[call-overload]
                 self._all("SELECT condition, COUNT(*) FROM participants GROUP BY condition")}
        row = self._one("SELECT COUNT(*) FROM ticks")
        done = self._one("SELECT COUNT(*) FROM sessions WHERE kind = 'main' AND ended IS NOT NULL")
        return {"participants": sum(phases.values()), "phases": phases, "conditions": conds,
                "ticks": int(row[0]) if row else 0, "main_sessions_finished": int(done[0]) if done else 0}  # type: ignore[call-overload]
