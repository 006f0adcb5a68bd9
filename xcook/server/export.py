"""``xcook export``: the study database as files - one xcook-log per main session (what ``xcook
replay``, ``evaluate``, ``fit`` and ``study analyze`` read; the condition and the participant in
the header), ``surveys.csv`` (one row per participant who answered) and ``training.csv`` (every
training try). Every file is written atomically; every log is parsed back before it is written.
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass
from pathlib import Path

from xcook.diagnostics import Kind, XcookError
from xcook.fileio import write_atomic
from xcook.logs.schema import parse_log
from xcook.server.db import Store
from xcook.server.protocol import SURVEY_FIELDS


@dataclass(frozen=True)
class Exported:
    logs: list[Path]
    ticks: int
    surveys: int
    unfinished: int  # main sessions without an outcome (the server stopped during the game)


def session_lines(store: Store, session: int, header: str, outcome: str | None) -> list[str]:
    """The session's log: header, each tick followed by the explanations shown on it, the outcome."""
    shown: dict[int, list[str]] = {}
    for tick, rec in store.explanations(session):
        shown.setdefault(tick, []).append(rec)
    lines = [header]
    for tick, rec in store.ticks(session):
        lines.append(rec)
        lines.extend(shown.get(tick, []))
    if outcome is not None:
        lines.append(outcome)
    return lines


def _csv(header: list[str], rows: list[list[object]]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    w.writerows(rows)
    return buf.getvalue()


def export(store: Store, out: str | Path) -> Exported:
    root = Path(out)
    if root.exists() and not root.is_dir():
        raise XcookError(f"{out}: exists and is not a folder", Kind.IO)
    try:
        (root / "logs").mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise XcookError(f"{out}: cannot create the folder: {err.strerror}", Kind.IO) from None
    paths, ticks, unfinished = [], 0, 0
    for s in store.sessions("main"):
        lines = session_lines(store, s.id, s.header, s.outcome)
        path = root / "logs" / f"{s.participant}-{s.id}.jsonl"
        parse_log(lines, path=str(path), strict=True)  # what we write is a valid log
        write_atomic(path, "\n".join(lines) + "\n")
        paths.append(path)
        ticks += store.tick_count(s.id)
        unfinished += s.outcome is None
    surveys = store.surveys()
    write_atomic(root / "surveys.csv", _csv(["participant", "condition", *SURVEY_FIELDS],
                                            [[p, c, *(a.get(f, "") for f in SURVEY_FIELDS)] for p, c, a in surveys]))
    training = [[s.participant, s.id, store.tick_count(s.id), "" if s.outcome is None else
                 parse_log([s.header, s.outcome]).outcome.success]  # type: ignore[union-attr]
                for s in store.sessions("training")]
    write_atomic(root / "training.csv", _csv(["participant", "session", "ticks", "passed"], training))
    return Exported(paths, ticks, len(surveys), unfinished)
