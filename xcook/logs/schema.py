"""The xcook episode log: a versioned JSON Lines format, its writer and its reader.

One JSON object per line, each with a ``record`` field:

* ``header`` (exactly one, the first line): format and version, the spec, the layout, the agents,
  the tick length, and where the log came from (``source``: simulation, an importer, a study);
* ``tick`` (one per time step, in increasing ``tick`` order): the time and, per agent, its position,
  orientation, held object, the action it took and the interaction event it caused, if any;
* ``message`` (any number, interleaved): an explanation or other message shown to an agent;
* ``outcome`` (at most one, usually last): how the episode ended.

Positions are continuous floats in the layout's cell units, ``(row, col)`` like the IR's layout
(the centre of grid cell ``(r, c)`` is ``(r, c)``); a grid world is the special case of integral
positions. Orientation is a direction vector ``(drow, dcol)``. The full description is docs/logs.md.

The reader reports each bad line with its line number and what is wrong: ``strict=True`` raises
at the first bad line; otherwise bad records are skipped and counted (``Log.problems``).
"""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Iterable, Iterator
from pathlib import Path
from types import TracebackType
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, TypeAdapter, ValidationError

from xcook.diagnostics import Diagnostic, Kind, Span, XcookError

FORMAT = "xcook-log"
VERSION = 1

JSON = Any  # a JSON value (kept loose on purpose: importers put source-specific data here)


class _Model(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")


# -- header -------------------------------------------------------------------------------------


class AgentInfo(_Model):
    """An agent of the episode."""

    name: str
    role: Literal["human", "robot", "agent"] = "agent"
    speed: float | None = Field(default=None, description="cells per second, when known")
    start: tuple[float, float] | None = Field(default=None, description="(row, col) at tick 0")


class LayoutInfo(_Model):
    """The kitchen the episode ran in. ``rows`` is the spec's grid when there is one."""

    name: str | None = None
    rows: list[str] | None = None
    stations: dict[str, list[tuple[int, int]]] = Field(
        default={}, description="station name -> its cells (row, col)"
    )
    station_kinds: dict[str, str] = Field(default={}, description="station name -> kind (e.g. 'pot')")


class Source(_Model):
    """Provenance: what produced the log."""

    kind: str = Field(description="'simulation', 'replay', 'study', 'overcooked-2019', 'overcooked-2020'")
    file: str | None = Field(default=None, description="the source file the log was made from")
    layout: str | None = Field(default=None, description="the source's own layout name")
    trial: str | None = Field(default=None, description="the source's trial identity")
    tool: str | None = Field(default=None, description="program and version that wrote the log")
    details: dict[str, JSON] = Field(default={}, description="source-specific identity (e.g. workerid_num)")


class Header(_Model):
    record: Literal["header"] = "header"
    format: Literal["xcook-log"] = "xcook-log"
    version: int = VERSION
    spec: str | None = Field(default=None, description="path or name of the spec the episode ran on")
    layout: LayoutInfo = LayoutInfo()
    agents: list[AgentInfo]
    tick: float = Field(gt=0, description="seconds per tick (nominal; each record carries its own t)")
    source: Source = Source(kind="simulation")
    condition: str | None = Field(default=None, description="explanation policy: control|heuristic|mind")
    seed: int | None = None
    meta: dict[str, JSON] = {}

    def agent_names(self) -> list[str]:
        return [a.name for a in self.agents]


# -- records ------------------------------------------------------------------------------------


class Interaction(_Model):
    """An interaction with a station (or an object) that happened on this tick."""

    kind: str = Field(description="'pickup', 'drop', 'use', 'deliver', 'start', 'finish', 'interact', ...")
    station: str | None = Field(default=None, description="station name in the spec")
    station_kind: str | None = Field(default=None, description="the station's kind, e.g. 'pot', 'counter'")
    cell: tuple[int, int] | None = Field(default=None, description="(row, col) of the cell interacted with")
    object: str | None = Field(default=None, description="object involved (picked up, put down, used)")
    terminal: str | None = Field(default=None, description="the AoG terminal id, when known")


class AgentState(_Model):
    """One agent on one tick."""

    pos: tuple[float, float] = Field(description="(row, col) in cell units, continuous")
    facing: tuple[float, float] | None = Field(default=None, description="orientation (drow, dcol)")
    held: str | None = Field(default=None, description="what the agent holds, None = empty hands")
    action: str | None = Field(default=None, description="this tick: 'move', 'wait', a terminal id")
    event: Interaction | None = None


class Tick(_Model):
    record: Literal["tick"] = "tick"
    tick: int = Field(ge=0)
    t: float = Field(ge=0, description="seconds since the start")
    source_step: int | None = Field(default=None, description="the source's own step index")
    agents: dict[str, AgentState]
    fluents_added: list[str] = []
    fluents_deleted: list[str] = []
    extra: dict[str, JSON] = {}


class Message(_Model):
    """A message shown to an agent, typically an explanation from the robot."""

    record: Literal["message"] = "message"
    tick: int = Field(ge=0)
    t: float = Field(ge=0)
    sender: str | None = None
    receiver: str | None = None
    kind: str = "explanation"
    level: int | None = Field(default=None, description="explanation level 1-3")
    trigger: str | None = Field(default=None, description="why it was shown (policy name, ...)")
    text: str
    data: dict[str, JSON] = {}


class Outcome(_Model):
    record: Literal["outcome"] = "outcome"
    tick: int = Field(ge=0)
    t: float = Field(ge=0)
    success: bool | None = None
    score: float | None = None
    order_times: list[float] = []
    reason: str | None = None
    data: dict[str, JSON] = {}


Record = Annotated[Tick | Message | Outcome, Field(discriminator="record")]
_ANY = TypeAdapter(Annotated[Header | Tick | Message | Outcome, Field(discriminator="record")])


class Problem(_Model):
    """A bad line: where and what."""

    line: int
    message: str


class Log(_Model):
    """A whole log in memory."""

    path: str | None = None
    header: Header
    ticks: list[Tick]
    messages: list[Message] = []
    outcome: Outcome | None = None
    problems: list[Problem] = Field(default=[], description="bad lines that were skipped")

    @property
    def skipped(self) -> int:
        return len(self.problems)

    def records(self) -> Iterator[Tick | Message | Outcome]:
        """Ticks and messages in time order (a message after its tick), then the outcome."""
        msgs = sorted(self.messages, key=lambda m: m.tick)
        j = 0
        for tk in self.ticks:
            yield tk
            while j < len(msgs) and msgs[j].tick <= tk.tick:
                yield msgs[j]
                j += 1
        yield from msgs[j:]
        if self.outcome is not None:
            yield self.outcome


# -- writing ------------------------------------------------------------------------------------


def dumps(record: Header | Tick | Message | Outcome) -> str:
    """One record as one JSON line (no newline); defaults are left out to keep lines short."""
    data = record.model_dump(mode="json", exclude_defaults=True)
    data = {"record": record.record, **data}
    if isinstance(record, Header):
        data["format"], data["version"] = record.format, record.version
    return json.dumps(data, separators=(",", ":"), ensure_ascii=False)


class LogWriter:
    """A streaming writer: records go to a temporary file beside ``path``, renamed on ``close``.

    Use as a context manager; when the block raises, the temporary file is removed and ``path``
    is left untouched, so a reader never sees half a log.
    """

    def __init__(self, path: str | Path, header: Header) -> None:
        self.path = Path(path)
        self._last_tick = -1
        self._agents = set(header.agent_names())
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            fd, tmp = tempfile.mkstemp(prefix=f".{self.path.name}.", dir=self.path.parent)
        except OSError as err:
            raise XcookError(f"{path}: cannot write: {err.strerror or err}", Kind.IO) from None
        self._tmp = Path(tmp)
        self._file = os.fdopen(fd, "w", encoding="utf-8")
        self._write(header)

    def _write(self, record: Header | Tick | Message | Outcome) -> None:
        self._file.write(dumps(record))
        self._file.write("\n")

    def write(self, record: Tick | Message | Outcome) -> None:
        if isinstance(record, Tick):
            if record.tick <= self._last_tick:
                raise ValueError(f"tick {record.tick} written after tick {self._last_tick}")
            unknown = set(record.agents) - self._agents
            if unknown:
                raise ValueError(f"tick {record.tick}: agents not in the header: {sorted(unknown)}")
            self._last_tick = record.tick
        self._write(record)

    def write_all(self, records: Iterable[Tick | Message | Outcome]) -> None:
        for r in records:
            self.write(r)

    def close(self) -> None:
        if self._file.closed:
            return
        self._file.close()
        try:
            os.replace(self._tmp, self.path)
        except OSError as err:
            self._tmp.unlink(missing_ok=True)
            raise XcookError(f"{self.path}: cannot write: {err.strerror or err}", Kind.IO) from None

    def abort(self) -> None:
        if not self._file.closed:
            self._file.close()
        self._tmp.unlink(missing_ok=True)

    def __enter__(self) -> LogWriter:
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        if exc_type is None:
            self.close()
        else:
            self.abort()


def write_log(path: str | Path, header: Header, records: Iterable[Tick | Message | Outcome]) -> None:
    """Write a whole log atomically."""
    with LogWriter(path, header) as w:
        w.write_all(records)


def write_log_obj(path: str | Path, log: Log) -> None:
    write_log(path, log.header, log.records())


# -- reading ------------------------------------------------------------------------------------


def _describe(err: ValidationError) -> str:
    parts = []
    for e in err.errors()[:3]:
        loc = ".".join(str(x) for x in e["loc"])
        parts.append(f"{loc}: {e['msg']}" if loc else e["msg"])
    more = len(err.errors()) - 3
    return "; ".join(parts) + (f" (and {more} more)" if more > 0 else "")


def _fail(path: str, line: int, message: str, col: int = 1) -> XcookError:
    return XcookError(Diagnostic(Kind.BAD_LOG, message, Span(path, line, col)))


def read_log(path: str | Path, *, strict: bool = False) -> Log:
    """Read a log. A missing or bad header is always an error; other bad lines are skipped and
    recorded in ``Log.problems`` (``strict=True``: the first one raises :class:`XcookError` with its
    line number)."""
    name = str(path)
    try:
        text = Path(path).read_text(encoding="utf-8")
    except OSError as err:
        raise XcookError(f"{path}: cannot read: {err.strerror or err}", Kind.IO) from None
    except UnicodeDecodeError as err:
        raise XcookError(f"{path}: not UTF-8 text: {err}", Kind.BAD_LOG) from None
    return parse_log(text.splitlines(), path=name, strict=strict)


def parse_log(lines: Iterable[str], *, path: str = "<log>", strict: bool = False) -> Log:
    header: Header | None = None
    ticks: list[Tick] = []
    messages: list[Message] = []
    outcome: Outcome | None = None
    problems: list[Problem] = []
    agents: set[str] = set()
    last_tick = -1

    def bad(line: int, message: str, col: int = 1) -> None:
        if strict:
            raise _fail(path, line, message, col)
        problems.append(Problem(line=line, message=message))

    for no, raw in enumerate(lines, start=1):
        if not raw.strip():
            continue
        try:
            data = json.loads(raw)
        except json.JSONDecodeError as err:
            if header is None:
                raise _fail(path, no, f"the header is not valid JSON: {err.msg}", err.colno) from None
            bad(no, f"not valid JSON: {err.msg} (column {err.colno})", err.colno)
            continue
        if not isinstance(data, dict):
            if header is None:
                raise _fail(path, no, "the first record must be the header object")
            bad(no, f"a record must be a JSON object, not {type(data).__name__}")
            continue
        kind = data.get("record")
        if header is None:
            if kind != "header":
                raise _fail(path, no, f"the first record must be the header, not {kind!r}")
            if data.get("format") != FORMAT:
                fmt = data.get("format")
                raise _fail(path, no, f"not an xcook log (format {fmt!r}, expected {FORMAT!r})")
            version = data.get("version")
            if not isinstance(version, int) or version > VERSION or version < 1:
                raise _fail(path, no, f"unsupported log version {version!r} (this xcook reads 1..{VERSION})")
            try:
                header = Header.model_validate(data)
            except ValidationError as err:
                raise _fail(path, no, f"bad header: {_describe(err)}") from None
            agents = set(header.agent_names())
            continue
        if kind == "header":
            bad(no, "a second header")
            continue
        if kind not in ("tick", "message", "outcome"):
            bad(no, f"unknown record kind {kind!r} (expected tick, message or outcome)")
            continue
        try:
            rec = _ANY.validate_python(data)
        except ValidationError as err:
            bad(no, f"bad {kind} record: {_describe(err)}")
            continue
        if isinstance(rec, Tick):
            if rec.tick <= last_tick:
                bad(no, f"tick {rec.tick} is not after the previous tick {last_tick}")
                continue
            unknown = set(rec.agents) - agents
            if unknown:
                bad(no, f"tick {rec.tick}: agents not declared in the header: {', '.join(sorted(unknown))}")
                continue
            last_tick = rec.tick
            ticks.append(rec)
        elif isinstance(rec, Message):
            messages.append(rec)
        elif isinstance(rec, Outcome):
            if outcome is not None:
                bad(no, "a second outcome record")
                continue
            outcome = rec
    if header is None:
        raise _fail(path, 1, "empty log: no header")
    return Log(path=path, header=header, ticks=ticks, messages=messages, outcome=outcome, problems=problems)


def problems_summary(log: Log, limit: int = 5) -> list[str]:
    """Human-readable warnings about skipped lines (``path:line: warning: ...``)."""
    out = [f"{log.path}:{p.line}: warning: skipped: {p.message}" for p in log.problems[:limit]]
    if log.skipped > limit:
        out.append(f"{log.path}: warning: ... and {log.skipped - limit} more bad lines")
    if log.skipped:
        out.append(f"{log.path}: warning: skipped {log.skipped} bad record(s) of the log")
    return out
