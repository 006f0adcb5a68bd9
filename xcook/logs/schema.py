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
at the first bad line; otherwise bad records are skipped and counted (``Log.problems``). Lines end
at ``\n`` only (U+2028, U+0085 ... inside strings are text, and the writer escapes them); numbers
are finite and bounded (``MAX_TICK``, ``MAX_SECONDS``, ``MAX_COORD``); ticks that are out of order
are found as the fewest records to drop so that the rest increase, so one wrong tick costs one line.
"""

from __future__ import annotations

import bisect
import json
import math
from collections.abc import Iterable, Iterator
from pathlib import Path
from types import TracebackType
from typing import Annotated, Any, Literal

from pydantic import AfterValidator, BaseModel, ConfigDict, Field, TypeAdapter, ValidationError, model_validator

from xcook.diagnostics import Diagnostic, Kind, Span, XcookError
from xcook.fileio import AtomicFile

FORMAT = "xcook-log"
VERSION = 1



def _json_value(value: Any) -> Any:
    """Any JSON value but NaN and the infinities (pydantic would write them as null)."""
    kind = type(value)
    if kind is float:
        if not math.isfinite(value):
            raise ValueError(f"{value} is not JSON (numbers must be finite)")
    elif kind is dict or kind is list or kind is tuple:
        stack = [value]
        while stack:
            v = stack.pop()
            if isinstance(v, float) and not math.isfinite(v):
                raise ValueError(f"{v} is not JSON (numbers must be finite)")
            if isinstance(v, dict):
                stack.extend(v.values())
            elif isinstance(v, list | tuple):
                stack.extend(v)
    return value


# a JSON value (kept loose on purpose: importers put source-specific data here)
JSON = Annotated[Any, AfterValidator(_json_value)]

# bounds on numbers (a record outside them is a bad line, with the bound in the message)
MAX_TICK = 10**9  # ticks in one episode
MAX_SECONDS = 1e9  # t, durations (about 31 years)
MAX_COORD = 1e6  # |row|, |col| of a position when the header has no grid
MAX_INT = 2**63 - 1  # seed, source_step and other integers
MIN_TICK_SECONDS, MAX_TICK_SECONDS = 1e-4, 3600.0  # the header's seconds per tick
MAX_SPEED = 1e6  # cells per second

Tickno = Annotated[int, Field(ge=0, le=MAX_TICK)]
Seconds = Annotated[float, Field(ge=0, le=MAX_SECONDS)]
Coord = Annotated[float, Field(ge=-MAX_COORD, le=MAX_COORD)]
Cell = Annotated[int, Field(ge=-MAX_INT, le=MAX_INT)]
BoundedInt = Annotated[int, Field(ge=-MAX_INT, le=MAX_INT)]


class _Model(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)


# -- header -------------------------------------------------------------------------------------


class AgentInfo(_Model):
    """An agent of the episode."""

    name: str
    role: Literal["human", "robot", "agent"] = "agent"
    speed: float | None = Field(default=None, gt=0, le=MAX_SPEED, description="cells per second, when known")
    start: tuple[Coord, Coord] | None = Field(default=None, description="(row, col) at tick 0")


class LayoutInfo(_Model):
    """The kitchen the episode ran in. ``rows`` is the spec's grid when there is one."""

    name: str | None = None
    rows: list[str] | None = None
    stations: dict[str, list[tuple[Cell, Cell]]] = Field(
        default={}, description="station name -> its cells (row, col)"
    )
    station_kinds: dict[str, str] = Field(default={}, description="station name -> kind (e.g. 'pot')")

    def size(self) -> tuple[int, int] | None:
        """(rows, columns) of the grid, when the header has one."""
        return (len(self.rows), max((len(r) for r in self.rows), default=0)) if self.rows else None

    def on_grid(self, pos: tuple[float, float]) -> bool:
        """Whether a position lies on the grid (cell centres are integral: a cell spans +-0.5)."""
        size = self.size()
        return size is None or (-0.5 <= pos[0] <= size[0] - 0.5 and -0.5 <= pos[1] <= size[1] - 0.5)

    @model_validator(mode="after")
    def _cells_on_grid(self) -> LayoutInfo:
        size = self.size()
        if size is not None:
            for name, cells in self.stations.items():
                off = [c for c in cells if not (0 <= c[0] < size[0] and 0 <= c[1] < size[1])]
                if off:
                    raise ValueError(f"station {name!r}: cell {list(off[0])} is not on the {size[0]}x{size[1]} grid")
        return self


class Source(_Model):
    """Provenance: what produced the log."""

    kind: str = Field(description="'simulation', 'replay', 'study', 'overcooked-2019', 'overcooked-2020'")
    file: str | None = Field(default=None, description="the source file the log was made from")
    layout: str | None = Field(default=None, description="the source's own layout name")
    trial: str | None = Field(default=None, description="the source's trial identity")
    tool: str | None = Field(default=None, description="program and version that wrote the log")
    details: dict[str, JSON] = Field(default={}, description="source-specific identity (e.g. workerid_num)")


class _PlanSlot(BaseModel):
    model_config = ConfigDict(extra="allow")
    subtask: str


class _Plan(BaseModel):
    """The shape replay relies on in ``meta.plan`` (a schedule as ``xcook plan --json`` writes it)."""

    model_config = ConfigDict(extra="allow")
    agents: dict[str, list[_PlanSlot]] = {}
    parse_graph: list[str] = []


class Header(_Model):
    record: Literal["header"] = "header"
    format: Literal["xcook-log"] = "xcook-log"
    version: int = VERSION
    spec: str | None = Field(default=None, description="path or name of the spec the episode ran on")
    aog: str | None = Field(default=None, description="'sha256:...' of the spec's compiled AoG (aog_digest)")
    layout: LayoutInfo = LayoutInfo()
    agents: list[AgentInfo] = Field(min_length=1)
    tick: float = Field(ge=MIN_TICK_SECONDS, le=MAX_TICK_SECONDS,
                        description="seconds per tick (nominal; each record carries its own t)")
    source: Source = Source(kind="simulation")
    condition: str | None = Field(default=None, description="explanation policy: control|heuristic|mind")
    seed: BoundedInt | None = None
    meta: dict[str, JSON] = {}

    @model_validator(mode="after")
    def _consistent(self) -> Header:
        names = self.agent_names()
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise ValueError(f"agent {dup[0]!r} is declared twice")
        for a in self.agents:
            if a.start is not None and not self.layout.on_grid(a.start):
                raise ValueError(f"agent {a.name!r}: start {list(a.start)} is off the grid")
        if "plan" in self.meta:
            try:
                _Plan.model_validate(self.meta["plan"])
            except ValidationError as err:
                raise ValueError(f"meta.plan is not a schedule: {_describe(err)}") from None
        return self

    def agent_names(self) -> list[str]:
        return [a.name for a in self.agents]

    def layout_key(self) -> str:
        """What evaluate, fit and the model group logs by: the layout's name, else the source's
        layout, else the spec's file stem (``"?"`` when the header names none of them)."""
        spec = Path(self.spec.replace("\\", "/")).stem if self.spec else None
        return self.layout.name or self.source.layout or spec or "?"

    def played(self) -> str | None:
        """The agent a study's participant played (``source.details.agent``, as ``xcook serve``
        writes; any other human of that log was simulated), when the header names one."""
        agent = self.source.details.get("agent")
        return agent if isinstance(agent, str) and agent in self.agent_names() else None

    def default_player(self) -> str:
        """The agent replay infers when none is named: the participant's agent, else the first
        human, else the first agent."""
        humans = [a.name for a in self.agents if a.role == "human"]
        return self.played() or (humans[0] if humans else self.agents[0].name)


# -- records ------------------------------------------------------------------------------------


class Interaction(_Model):
    """An interaction with a station (or an object) that happened on this tick."""

    kind: str = Field(description="'pickup', 'drop', 'use', 'deliver', 'start', 'finish', 'interact', ...")
    station: str | None = Field(default=None, description="station name in the spec")
    station_kind: str | None = Field(default=None, description="the station's kind, e.g. 'pot', 'counter'")
    cell: tuple[Cell, Cell] | None = Field(default=None, description="(row, col) of the cell interacted with")
    object: str | None = Field(default=None, description="object involved (picked up, put down, used)")
    terminal: str | None = Field(default=None, description="the AoG terminal id, when known")


class AgentState(_Model):
    """One agent on one tick."""

    pos: tuple[Coord, Coord] = Field(description="(row, col) in cell units, continuous")
    facing: tuple[Coord, Coord] | None = Field(default=None, description="orientation (drow, dcol)")
    held: str | None = Field(default=None, description="what the agent holds, None = empty hands")
    action: str | None = Field(default=None, description="this tick: 'move', 'wait', a terminal id")
    event: Interaction | None = None


class Tick(_Model):
    record: Literal["tick"] = "tick"
    tick: Tickno
    t: Seconds = Field(description="seconds since the start")
    source_step: BoundedInt | None = Field(default=None, description="the source's own step index")
    agents: dict[str, AgentState]
    fluents_added: list[str] = []
    fluents_deleted: list[str] = []
    extra: dict[str, JSON] = {}


class Message(_Model):
    """A message shown to an agent, typically an explanation from the robot."""

    record: Literal["message"] = "message"
    tick: Tickno
    t: Seconds
    sender: str | None = None
    receiver: str | None = None
    kind: str = "explanation"
    level: int | None = Field(default=None, ge=1, le=3, description="explanation level 1-3")
    trigger: str | None = Field(default=None, description="why it was shown (policy name, ...)")
    text: str
    data: dict[str, JSON] = {}


class Outcome(_Model):
    record: Literal["outcome"] = "outcome"
    tick: Tickno
    t: Seconds
    success: bool | None = None
    score: float | None = None
    order_times: list[Seconds] = []
    reason: str | None = None
    data: dict[str, JSON] = {}


Record = Annotated[Tick | Message | Outcome, Field(discriminator="record")]
_ANY = TypeAdapter(Annotated[Header | Tick | Message | Outcome, Field(discriminator="record")])


class LogIssue(_Model):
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
    problems: list[LogIssue] = Field(default=[], description="bad lines that were skipped")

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

# characters a line-splitting reader may take for a line end; json.dumps escapes the control ones
_LINE_BREAKS = {"\u0085": "\\u0085", "\u2028": "\\u2028", "\u2029": "\\u2029"}


def dumps(record: Header | Tick | Message | Outcome) -> str:
    """One record as one JSON line (no newline); defaults are left out to keep lines short.
    NaN and infinities are refused (they are not JSON); U+0085, U+2028 and U+2029 are escaped so
    that the line stays one line for any reader."""
    data = record.model_dump(mode="json", exclude_defaults=True)
    data = {"record": record.record, **data}
    if isinstance(record, Header):
        data["format"], data["version"] = record.format, record.version
    try:
        text = json.dumps(data, separators=(",", ":"), ensure_ascii=False, allow_nan=False)
    except ValueError as err:
        raise ValueError(f"{record.record} record: {err} (NaN and infinities are not JSON)") from None
    for ch, esc in _LINE_BREAKS.items():
        if ch in text:
            text = text.replace(ch, esc)
    return text


class LogWriter:
    """A streaming writer: records go to a temporary file beside ``path``, renamed on ``close``
    (:class:`xcook.fileio.AtomicFile`: symlinks followed, the mode kept, temporary files removed
    on SIGTERM).

    Use as a context manager; when the block raises, the temporary file is removed and ``path``
    is left untouched, so a reader never sees half a log.
    """

    def __init__(self, path: str | Path, header: Header) -> None:
        self.path = Path(path)
        self._last_tick, self._last_t = -1, 0.0
        self._agents = set(header.agent_names())
        self._layout = header.layout
        self._file = AtomicFile(self.path, text=True)
        self._write(header)

    def _write(self, record: Header | Tick | Message | Outcome) -> None:
        self._file.write(dumps(record) + "\n")

    def write(self, record: Tick | Message | Outcome) -> None:
        if isinstance(record, Tick):
            if record.tick <= self._last_tick:
                raise ValueError(f"tick {record.tick} written after tick {self._last_tick}")
            if record.t < self._last_t:
                raise ValueError(f"tick {record.tick}: t = {record.t} is before t = {self._last_t}")
            unknown = set(record.agents) - self._agents
            if unknown:
                raise ValueError(f"tick {record.tick}: agents not in the header: {sorted(unknown)}")
            off = [a for a, st in record.agents.items() if not self._layout.on_grid(st.pos)]
            if off:
                raise ValueError(f"tick {record.tick}: agent {off[0]!r} at {list(record.agents[off[0]].pos)} "
                                 "is off the grid")
            self._last_tick, self._last_t = record.tick, record.t
        self._write(record)

    def write_all(self, records: Iterable[Tick | Message | Outcome]) -> None:
        for r in records:
            self.write(r)

    def close(self) -> None:
        self._file.commit()

    def abort(self) -> None:
        self._file.abort()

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
        msg = _cut(e["msg"].removeprefix("Value error, "), 200)
        loc = _cut(loc, 80)
        parts.append(f"{loc}: {msg}" if loc else msg)
    more = len(err.errors()) - 3
    return "; ".join(parts) + (f" (and {more} more)" if more > 0 else "")


def _fail(path: str, line: int, message: str, col: int = 1) -> XcookError:
    return XcookError(Diagnostic(Kind.BAD_LOG, message, Span(path, line, col)))


def _no_constant(name: str) -> float:
    raise ValueError(f"{name} is not a JSON number")


_DECODER = json.JSONDecoder(parse_constant=_no_constant)


def _json(raw: str) -> Any:
    """Strict JSON: no NaN/Infinity literals (a number that overflows a float, ``1e309``, becomes
    an infinity that the models refuse)."""
    return _DECODER.decode(raw)


def read_log(path: str | Path, *, strict: bool = False) -> Log:
    """Read a log. A missing or bad header is always an error; other bad lines are skipped and
    recorded in ``Log.problems`` (``strict=True``: the first one raises :class:`XcookError` with its
    line number). Lines are split at ``\\n`` only and decoded one by one, so a line that is not
    UTF-8 is one bad line."""
    try:
        data = Path(path).read_bytes()
    except OSError as err:
        raise XcookError(f"{path}: cannot read: {err.strerror or err}", Kind.IO) from None
    return parse_log(data.split(b"\n"), path=str(path), strict=strict)


def _increasing(keys: list[float], *, strictly: bool) -> set[int]:
    """Indices of the longest (strictly) increasing subsequence of ``keys``; of several, the one
    that keeps the earliest records (so a bad record is blamed, not the good one before it)."""
    longest = [0] * len(keys)  # longest[i]: the longest run that starts at i
    tails: list[float] = []  # over the reversed, negated keys: the smallest last key per run length
    for i in range(len(keys) - 1, -1, -1):
        k = -keys[i]
        j = bisect.bisect_left(tails, k) if strictly else bisect.bisect_right(tails, k)
        if j == len(tails):
            tails.append(k)
        else:
            tails[j] = k
        longest[i] = j + 1
    keep: set[int] = set()
    need = len(tails)
    last: float | None = None
    for i, k in enumerate(keys):
        if need and longest[i] == need and (last is None or (k > last if strictly else k >= last)):
            keep.add(i)
            last, need = k, need - 1
    return keep


def _in_order(ticks: list[tuple[int, Tick]]) -> tuple[list[Tick], list[LogIssue]]:
    """The ticks that increase in ``tick`` and do not go back in ``t``: the fewest lines are dropped."""
    problems = []
    by_tick = _increasing([tk.tick for _, tk in ticks], strictly=True)
    kept = []
    prev: Tick | None = None
    for n, (no, tk) in enumerate(ticks):
        if n in by_tick:
            kept.append((no, tk))
            prev = tk
        else:
            last = f"the previous tick {prev.tick}" if prev is not None else "the ticks after it"
            word = "after" if prev is not None else "before"
            problems.append(LogIssue(line=no, message=f"tick {tk.tick} is not {word} {last} (ticks must increase)"))
    by_t = _increasing([tk.t for _, tk in kept], strictly=False)
    out = []
    prev = None
    for n, (no, tk) in enumerate(kept):
        if n in by_t:
            out.append(tk)
            prev = tk
        else:
            what = f"before t = {prev.t} of tick {prev.tick}" if prev is not None else "after the ticks that follow"
            problems.append(LogIssue(line=no, message=f"tick {tk.tick}: t = {tk.t} goes back in time ({what})"))
    return out, problems


def parse_log(lines: Iterable[str | bytes], *, path: str = "<log>", strict: bool = False) -> Log:
    header: Header | None = None
    ticks: list[tuple[int, Tick]] = []
    messages: list[Message] = []
    outcome: Outcome | None = None
    problems: list[LogIssue] = []
    agents: set[str] = set()
    lo = hi_r = hi_c = math.inf

    def bad(line: int, message: str) -> None:
        problems.append(LogIssue(line=line, message=message))

    for no, item in enumerate(lines, start=1):
        if isinstance(item, bytes):
            try:
                raw = item.decode("utf-8")
            except UnicodeDecodeError as err:
                msg = f"not UTF-8 text: byte 0x{item[err.start]:02x} at column {err.start + 1}"
                if header is None:
                    raise _fail(path, no, msg, err.start + 1) from None
                bad(no, msg)
                continue
        else:
            raw = item
        if not raw.strip():
            continue
        try:
            data = _json(raw)
        except json.JSONDecodeError as err:
            if header is None:
                raise _fail(path, no, f"the header is not valid JSON: {err.msg}", err.colno) from None
            bad(no, f"not valid JSON: {err.msg} (column {err.colno})")
            continue
        except (ValueError, RecursionError) as err:
            msg = "nested too deeply" if isinstance(err, RecursionError) else str(err)
            if header is None:
                raise _fail(path, no, f"the header is not valid JSON: {msg}") from None
            bad(no, f"not valid JSON: {msg}")
            continue
        if not isinstance(data, dict):
            if header is None:
                raise _fail(path, no, "the first record must be the header object")
            bad(no, f"a record must be a JSON object, not {type(data).__name__}")
            continue
        kind = data.get("record")
        if header is None:
            if kind != "header":
                raise _fail(path, no, f"the first record must be the header, not {_short(kind)}")
            if data.get("format") != FORMAT:
                raise _fail(path, no, f"not an xcook log (format {_short(data.get('format'))}, expected {FORMAT!r})")
            version = data.get("version")
            if not isinstance(version, int) or isinstance(version, bool) or version > VERSION or version < 1:
                raise _fail(path, no, f"unsupported log version {_short(version)} (this xcook reads 1..{VERSION})")
            try:
                header = Header.model_validate(data)
            except (ValidationError, RecursionError) as err:
                why = _describe(err) if isinstance(err, ValidationError) else "nested too deeply"
                raise _fail(path, no, f"bad header: {why}") from None
            agents = set(header.agent_names())
            size = header.layout.size()
            lo, hi_r, hi_c = (-0.5, size[0] - 0.5, size[1] - 0.5) if size else (-math.inf, math.inf, math.inf)
            continue
        if kind == "header":
            bad(no, "a second header")
            continue
        if kind not in ("tick", "message", "outcome"):
            bad(no, f"unknown record kind {_short(kind)} (expected tick, message or outcome)")
            continue
        try:
            rec = _ANY.validate_python(data)
        except (ValidationError, RecursionError) as err:
            bad(no, f"bad {kind} record: {_describe(err) if isinstance(err, ValidationError) else 'nested too deeply'}")
            continue
        if isinstance(rec, Tick):
            unknown = set(rec.agents) - agents
            if unknown:
                names = ", ".join(_cut(a, 40) for a in sorted(unknown)[:3]) + (" ..." if len(unknown) > 3 else "")
                bad(no, f"tick {rec.tick}: agents not declared in the header: {names}")
                continue
            off = next((a for a, st in rec.agents.items()
                        if not (lo <= st.pos[0] <= hi_r and lo <= st.pos[1] <= hi_c)), None)
            if off is not None:
                size = header.layout.size() or (0, 0)
                bad(no, f"tick {rec.tick}: agent {_short(off)} at {list(rec.agents[off].pos)} is off the "
                        f"{size[0]}x{size[1]} grid")
                continue
            ticks.append((no, rec))
        elif isinstance(rec, Message):
            messages.append(rec)
        elif isinstance(rec, Outcome):
            if outcome is not None:
                bad(no, "a second outcome record")
                continue
            outcome = rec
    if header is None:
        raise _fail(path, 1, "empty log: no header")
    kept, order = _in_order(ticks)
    problems = sorted(problems + order, key=lambda p: p.line)
    if strict and problems:
        raise _fail(path, problems[0].line, problems[0].message)
    return Log(path=path, header=header, ticks=kept, messages=messages, outcome=outcome, problems=problems)


def _cut(text: str, n: int) -> str:
    return text if len(text) <= n else text[:n - 3] + "..."


def _short(value: object) -> str:
    """A value for a message, cut short."""
    return _cut(repr(value), 60)


def problems_summary(log: Log, limit: int = 5) -> list[str]:
    """Human-readable warnings about skipped lines (``path:line: warning: ...``)."""
    out = [f"{log.path}:{p.line}: warning: skipped: {p.message}" for p in log.problems[:limit]]
    if log.skipped > limit:
        out.append(f"{log.path}: warning: ... and {log.skipped - limit} more bad lines")
    if log.skipped:
        out.append(f"{log.path}: warning: skipped {log.skipped} bad record(s) of the log")
    return out
