"""Does a log belong to a spec? The header names the spec and the sha256 of its compiled AoG; a log
replayed on another spec is refused with what differs (agents, layout, stations, AoG nodes), and a
log of an edited version of the same spec is replayed with a warning."""

from __future__ import annotations

import hashlib
import json

from xcook.compiler import ir
from xcook.compiler.emit import aog_json
from xcook.diagnostics import Diagnostic, Kind, Span, XcookError
from xcook.logs.schema import Log


def aog_digest(aog: ir.AoG) -> str:
    """``sha256:<hex>`` of the AoG's canonical JSON (without source positions)."""
    return "sha256:" + hashlib.sha256(aog_json(aog).encode("utf-8")).hexdigest()


def _grid(rows: list[str], starts: list[tuple[int, int]]) -> list[str]:
    """The rows with the agents' start cells blanked (trials of one layout start in different cells)."""
    out = [list(r) for r in rows]
    for r, c in starts:
        if 0 <= r < len(out) and 0 <= c < len(out[r]):
            out[r][c] = " "
    return ["".join(r) for r in out]


def _listed(names: set[str], limit: int = 5) -> str:
    items = sorted(names)
    return ", ".join(items[:limit]) + (f" (and {len(items) - limit} more)" if len(items) > limit else "")


def differences(log: Log, aog: ir.AoG, player: str | None = None) -> list[str]:
    """What keeps ``log`` from being replayed on ``aog``; empty when it can be."""
    h = log.header
    out: list[str] = []
    spec_agents = {a.name for a in aog.agents}
    foreign = set(h.agent_names()) - spec_agents
    if foreign:
        out.append(f"agents {_listed(foreign)} of the log are not agents of the spec (it has {_listed(spec_agents)})")
    if h.layout.rows is not None:
        # start cells are blanked on both sides: the log's (trials start in different cells) and the
        # spec's (a header need not record the starts)
        starts = [(int(round(a.start[0])), int(round(a.start[1]))) for a in h.agents if a.start is not None]
        starts += [(a.start[0], a.start[1]) for a in aog.agents]
        mine, theirs = _grid(h.layout.rows, starts), _grid(aog.layout.rows, starts)
        if mine != theirs:
            size = f"{len(h.layout.rows)}x{max((len(r) for r in h.layout.rows), default=0)}"
            spec_size = f"{len(aog.layout.rows)}x{max((len(r) for r in aog.layout.rows), default=0)}"
            if size != spec_size:
                out.append(f"the layout differs: {size} cells in the log, {spec_size} in the spec")
            else:
                r = next(i for i, (a, b) in enumerate(zip(mine, theirs, strict=True)) if a != b)
                out.append(f"the layout differs: row {r} is {h.layout.rows[r]!r} in the log, "
                           f"{aog.layout.rows[r]!r} in the spec")
    spec_stations = {s.name for s in aog.layout.stations}
    stations = set(h.layout.stations)
    nodes: set[str] = set()
    for tk in log.ticks:
        for st in tk.agents.values():
            if st.event is not None:
                if st.event.station:
                    stations.add(st.event.station)
                if st.event.terminal:
                    nodes.add(st.event.terminal)
    if stations - spec_stations:
        out.append(f"stations {_listed(stations - spec_stations)} of the log are not in the spec")
    missing = {n for n in nodes if n not in aog.index or aog.index[n].kind != "terminal"}
    if missing:
        out.append(f"events name actions {_listed(missing)} the spec's AoG does not have")
    who = player or h.default_player()
    if who not in h.agent_names():
        out.append(f"no agent {who!r} in the log (its agents: {_listed(set(h.agent_names()))})")
    return out


def check_log(log: Log, aog: ir.AoG, spec: str, player: str | None = None) -> list[str]:
    """Refuse (:class:`XcookError`, every difference) a log that does not belong to ``spec``;
    return warnings (``path: warning: ...``) when it was recorded on another version of it."""
    path = log.path or "<log>"
    digest = aog_digest(aog)
    recorded = f" (recorded on {log.header.spec!r})" if log.header.spec else ""
    diffs = differences(log, aog, player)
    if diffs:
        if log.header.aog and log.header.aog != digest:
            diffs.append(f"the AoG hashes differ: {log.header.aog[:19]}... in the log, {digest[:19]}... for {spec}")
        what = "\n  - ".join(diffs)
        raise XcookError(Diagnostic(Kind.BAD_LOG, f"the log does not match the spec {spec}{recorded}:\n  - {what}",
                                    Span(path, 0, 0)))
    out = _message_warnings(log, aog, spec)
    if log.header.aog and log.header.aog != digest:
        out.insert(0, f"{path}: warning: the log was recorded on another version of {spec}{recorded}: its AoG hash "
                   f"is {log.header.aog[:19]}..., this spec's is {digest[:19]}... (agents, layout and actions match)")
    return out


def _message_warnings(log: Log, aog: ir.AoG, spec: str) -> list[str]:
    """A message acts on the replayed mind only through ``data.human_subtask``, a sub-task node of the
    spec (docs/logs.md): say so where it names something else or is not a string (one line per
    message; the tick identifies it)."""
    path = log.path or "<log>"
    subtasks = {n.id for n in aog.nodes if isinstance(n, ir.AndNode) and n.subtask}
    out = []
    for m in log.messages:
        named = m.data.get("human_subtask")
        if named is None or isinstance(named, str) and named in subtasks:
            continue
        what = (f"names {named!r}, which is no sub-task node of {spec}" if isinstance(named, str)
                else f"is {json.dumps(named)}, not a sub-task node id")
        out.append(f"{path}: warning: the message at tick {m.tick} to {m.receiver or '?'}: its data.human_subtask "
                   f"{what}; the message changes no prediction")
    return out


def with_spec_layout(log: Log, aog: ir.AoG) -> Log:
    """``log`` with the grid and the stations of its spec where its header has none, and the kind of
    each station its events name with a ``station_kind`` where the header gives none (all optional in
    the format; distances, facing and the baselines need them; a spec does not know kinds)."""
    lay = log.header.layout
    kinds = dict(lay.station_kinds)
    for tk in log.ticks:
        for st in tk.agents.values():
            ev = st.event
            if ev is not None and ev.station and ev.station_kind and ev.station not in kinds:
                kinds[ev.station] = ev.station_kind
    if lay.rows is not None and lay.stations and kinds == lay.station_kinds:
        return log
    filled = lay.model_copy(update={
        "rows": lay.rows if lay.rows is not None else list(aog.layout.rows),
        "stations": lay.stations or {s.name: [(int(c[0]), int(c[1])) for c in s.cells] for s in aog.layout.stations},
        "station_kinds": kinds,
    })
    return log.model_copy(update={"header": log.header.model_copy(update={"layout": filled})})
