"""``xcook export``: the study database as files - one xcook-log per main session (what ``xcook
replay``, ``evaluate``, ``fit`` and ``study analyze`` read; the condition, the participant and its
recruitment platform's ids in the header), ``surveys.csv`` (one row per participant who answered,
with its checks), ``training.csv`` (every training try), ``quiz.csv`` (every quiz attempt) and
``participants.csv`` (everyone who consented: phase, wall-clock times, durations, dropout stage and
reason, checks, reconnects and pauses, latency, viewport; :mod:`xcook.server.dashboard`). Every CSV
carries the platform ids (``platform``, ``platform_id``, ``study_id``, ``platform_session``).

Everything is checked before anything is written: each session's log is parsed (a record that is
not one is an error naming the session and the tick), each survey is validated as the server
validated it, and ticks missing from a session (a gap in its tick numbers) are reported as
warnings. Then every file is written atomically, named by :func:`xcook.fileio.safe_name` (a
participant id such as ``../../elsewhere/x`` cannot name a file outside ``OUT``), every CSV cell
made safe for spreadsheets (:mod:`xcook.csvfile`).
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

from pydantic import ValidationError

from xcook.csvfile import csv_text
from xcook.diagnostics import Kind, XcookError
from xcook.fileio import inside, safe_name, write_atomic
from xcook.inputs import load_json
from xcook.logs.schema import Log, parse_log
from xcook.server import dashboard
from xcook.server.db import SessionRow, Store
from xcook.server.studyfile import LEGACY_STUDY, StudyFile

RECRUIT = ["platform", "platform_id", "study_id", "platform_session"]


@dataclass(frozen=True)
class Exported:
    logs: list[Path]
    ticks: int
    surveys: int
    unfinished: int  # main sessions without an outcome (the server stopped during the game)
    warnings: list[str] = field(default_factory=list)  # ``DB: warning: ...`` lines (gaps in the ticks)


def session_lines(store: Store, session: int, header: str, outcome: str | None) -> list[str]:
    """The session's log: header, each tick followed by the explanations shown on it, the outcome."""
    return [line for line, _ in _labelled(store, session, header, outcome)]


def _labelled(store: Store, session: int, header: str, outcome: str | None) -> Iterator[tuple[str, str]]:
    """(line, what it is) of the session's log, in order."""
    shown: dict[int, list[str]] = {}
    for tick, rec in store.explanations(session):
        shown.setdefault(tick, []).append(rec)
    yield header, "its header"
    for tick, rec in store.ticks(session):
        yield rec, f"tick {tick}"
        for e in shown.get(tick, []):
            yield e, f"an explanation at tick {tick}"
    if outcome is not None:
        yield outcome, "its outcome"


def _parse(store: Store, s: SessionRow, labelled: list[tuple[str, str]]) -> Log:
    """The session's log, checked: a record that is not one is an error naming the session and the record."""
    try:
        return parse_log([line for line, _ in labelled], path=str(store.path), strict=True)
    except XcookError as err:
        d = err.diagnostics[0]
        what = labelled[d.span.line - 1][1] if d.span and 0 < d.span.line <= len(labelled) else "a record"
        raise XcookError(f"{store.path}: session {s.id} (participant {s.participant[:60]!r}), {what}: {d.message}",
                         Kind.BAD_LOG) from None


def gaps(store: Store, s: SessionRow, log: Log) -> list[str]:
    """Warnings for ticks missing from a session: its ticks are numbered 1, 2, ... up to the last
    (or the outcome's tick)."""
    numbers = [tk.tick for tk in log.ticks]
    end = max(numbers[-1] if numbers else 0, log.outcome.tick if log.outcome else 0)
    out, prev = [], 0
    for t in [*numbers, end + 1]:
        if t > prev + 1:
            missing = f"tick {prev + 1}" if t == prev + 2 else f"ticks {prev + 1}-{t - 1}"
            out.append(f"{store.path}: warning: session {s.id} (participant {s.participant[:60]!r}): {missing} "
                       f"missing ({t - prev - 1} of {end})")
        prev = t
    return out


def study_file(store: Store) -> StudyFile:
    """The study file the database's participants took part under (before study files: the fixed survey
    of that version)."""
    text = store.get_meta("study")
    if text is None:
        return LEGACY_STUDY
    try:
        return StudyFile.model_validate_json(text, strict=False)
    except ValidationError as err:
        raise XcookError(f"{store.path}: its study file (table meta) cannot be read: {err.errors()[0]['msg']}",
                         Kind.BAD_LOG) from None


def _survey(store: Store, study: StudyFile, pid: str, condition: str, text: str) -> dict[str, object]:
    """The answers stored for ``pid``, validated as the server validates a survey."""
    where = f"{store.path}: the survey of participant {pid[:60]!r}"
    try:
        data = load_json(text, where)
        return study.survey_model(condition).model_validate(data).model_dump()
    except XcookError as err:
        raise XcookError(f"{where}: {err.diagnostics[0].message}", Kind.BAD_LOG) from None
    except ValidationError as err:
        e = err.errors()[0]
        field_ = ".".join(str(x) for x in e["loc"]) or "answers"
        raise XcookError(f"{where}: {field_}: {e['msg']}", Kind.BAD_LOG) from None


def _passed(store: Store, s: SessionRow) -> bool | None:
    """Whether a training try was passed (None: it did not end)."""
    if s.outcome is None:
        return None
    outcome = _parse(store, s, [(s.header, "its header"), (s.outcome, "its outcome")]).outcome
    return None if outcome is None else outcome.success


def export(store: Store, out: str | Path) -> Exported:
    root = Path(out)
    if root.exists() and not root.is_dir():
        raise XcookError(f"{out}: exists and is not a folder", Kind.IO)
    sessions = store.sessions("main")
    warnings: list[str] = []
    ticks = unfinished = 0
    for s in sessions:  # everything is checked before anything is written
        log = _parse(store, s, list(_labelled(store, s.id, s.header, s.outcome)))
        warnings += gaps(store, s, log)
        ticks += len(log.ticks)
        unfinished += s.outcome is None
    study = study_file(store)
    surveys = [(p, c, _survey(store, study, p, c, text)) for p, c, text in store.surveys()]
    people = {str(r["participant"]): r for r in dashboard.rows(store)}

    def ids(pid: str) -> list[object]:
        return [people.get(pid, {}).get(k, "") for k in RECRUIT]

    training = [[s.participant, *ids(s.participant), s.id, store.tick_count(s.id), _passed(store, s)]
                for s in store.sessions("training")]
    try:
        (root / "logs").mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise XcookError(f"{out}: cannot create the folder: {err.strerror}", Kind.IO) from None
    paths = []
    for s in sessions:
        lines = session_lines(store, s.id, s.header, s.outcome)
        path = inside(root / "logs", f"{safe_name(s.participant)}-{s.id}.jsonl")
        write_atomic(path, "\n".join(lines) + "\n")
        paths.append(path)
    checks = ["attention_ok", "manipulation_ok", "checks_passed"]
    columns = study.columns()
    write_atomic(root / "surveys.csv", csv_text(
        ["participant", "condition", *RECRUIT, *columns, *checks],
        [[p, c, *ids(p), *(a.get(f) for f in columns), *(people.get(p, {}).get(k) for k in checks)]
         for p, c, a in surveys]))
    write_atomic(root / "training.csv", csv_text(["participant", *RECRUIT, "session", "ticks", "passed"], training))
    write_atomic(root / "quiz.csv", csv_text(["participant", *RECRUIT, "attempt", "answers", "passed"],
                                             [[p, *ids(p), n, answers, ok] for p, n, answers, ok in store.quiz()]))
    write_atomic(root / "participants.csv", csv_text(dashboard.COLUMNS,
                                                     [[r[k] for k in dashboard.COLUMNS] for r in people.values()]))
    return Exported(paths, ticks, len(surveys), unfinished, warnings)
