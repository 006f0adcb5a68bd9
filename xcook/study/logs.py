"""Participants from recorded episode logs (``xcook-log/1``), for ``xcook study analyze``.

From each log: the condition and seed from the header (``condition`` is required), the orders'
delivery times from the outcome record, the explanations from the ``message`` records (``kind``
explanation, to any of the humans; ``data.retained`` and ``data.human_erring`` when the writer
recorded them), the humans' idle time from the ticks, summed over them as ``xcook run`` does (ticks
on which a human waits - action ``wait``, or, when the log records no action, neither moving nor
interacting - as it did on the tick before), and replans from ``outcome.data``.
The participant's name is ``header.source.details.participant`` when present, else the file's path
under the logs folder without ``.jsonl``. A log of ``xcook serve`` names the agent the participant
played (``source.details.agent``): it is the log's only human for these measures (another human of
the spec was simulated), and its traits are unknown (``meta.traits`` are the simulated humans').

A log must be a plausible episode (:func:`implausible`): ticks, an outcome within one tick of the
last tick, order times within the ticks and no more of them than the spec has orders (the spec is
the one given with ``--spec`` or named in the header, matched by its AoG hash) or than there are
ticks, and ``replans`` a non-negative integer. Duplicates - two logs of the same episode (the same
records in the same condition), one
participant twice, one participant in two conditions, two survey rows of one participant - are
errors, or warnings with ``allow_duplicates`` (every log is then counted; of two survey rows, the
first).
"""

from __future__ import annotations

import csv
import hashlib
import sys
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path

from xcook.csvfile import plain
from xcook.diagnostics import Diagnostic, Kind, Span, XcookError, sorted_diagnostics
from xcook.logs.schema import Log, dumps, problems_summary, read_log
from xcook.study.participant import Explanation, Participant, order_of
from xcook.study.survey import LIKERT


def find_logs(folder: str | Path) -> list[Path]:
    root = Path(folder)
    if not root.is_dir():
        raise XcookError(f"{folder}: not a directory of logs", Kind.IO)
    paths = sorted(p for p in root.rglob("*.jsonl") if p.is_file())
    if not paths:
        raise XcookError(f"{folder}: no logs (*.jsonl) found", Kind.IO)
    return paths


def spec_orders(specs: Sequence[str | Path]) -> dict[str, int]:
    """AoG hash -> number of orders, of each spec (``study analyze --spec``)."""
    from xcook.compiler.pipeline import compile_file
    from xcook.logs.match import aog_digest
    from xcook.runtime.tasks import build_task_model

    out = {}
    for spec in specs:
        aog = compile_file(str(spec)).aog
        out[aog_digest(aog)] = len(build_task_model(aog).order_roots())
    return out


def _orders_of(log: Log, known: dict[str, int], tried: set[str]) -> int | None:
    """How many orders the log's spec has: a ``--spec`` with its AoG hash, else the spec its header
    names when that file is there and has the same hash (each compiled once: ``tried``); None when
    neither is at hand."""
    h = log.header
    if h.aog and h.aog not in known and h.spec and h.spec not in tried:
        tried.add(h.spec)
        if Path(h.spec).is_file():
            try:
                known.update(spec_orders([h.spec]))
            except XcookError:
                pass
    return known.get(h.aog or "")


def implausible(log: Log, orders: int | None) -> list[str]:
    """Why ``log`` is not a plausible episode of its spec (``orders``: the spec's number of orders,
    when known); empty when it is."""
    if not log.ticks:
        return ["no tick records: a header and an outcome alone are no episode"]
    out = []
    tick, first, last = log.header.tick, log.ticks[0].t, log.ticks[-1].t
    slack = tick * (1 + log.skipped) + 1e-9  # a skipped line may have been a tick
    o = log.outcome
    if o is not None:
        if not last - tick - 1e-9 <= o.t <= last + slack:
            out.append(f"the outcome at t = {o.t:g} s is not at the end of the ticks ({len(log.ticks)} ticks, the "
                       f"last at t = {last:g} s)")
        late = [t for t in o.order_times if not first - tick - 1e-9 <= t <= last + slack]
        if late:
            out.append(f"order time {late[0]:g} s is outside the ticks ({first:g} - {last:g} s)")
        if orders is not None and len(o.order_times) > orders:
            out.append(f"{len(o.order_times)} order times, but the spec has {orders} order(s)")
        elif len(o.order_times) > len(log.ticks):
            out.append(f"{len(o.order_times)} order times in {len(log.ticks)} ticks")
        replans = o.data.get("replans")
        if replans is not None and (isinstance(replans, bool) or not isinstance(replans, int) or replans < 0):
            out.append(f"outcome.data.replans {str(replans)[:40]} is not a count (an integer >= 0)")
    return out


def _episode_digest(log: Log) -> str:
    """What two copies of one episode share whatever their file names and participants: its condition
    and every record after the header (two participants of different conditions may have the same
    episode: a simulated human with the same seed, to whom no policy explained anything)."""
    h = hashlib.sha256((log.header.condition or "").encode() + b"\n")
    for rec in log.records():
        h.update(dumps(rec).encode())
        h.update(b"\n")
    return h.hexdigest()


def participants_from_logs(folder: str | Path, *, strict: bool = False, allow_duplicates: bool = False,
                           specs: Sequence[str | Path] = ()) -> list[Participant]:
    """Every log under ``folder``; all bad logs are reported together (see the module docstring for
    what makes a log bad, and for duplicates)."""
    out, errors = [], []
    tasks: dict[str, list[str]] = {}  # the AoG hash (else the spec) -> the specs its logs name
    known, tried = spec_orders(specs), set[str]()
    unchecked: set[str] = set()
    seen: dict[str, Path] = {}  # episode digest -> its first log
    who: dict[str, tuple[str, Path]] = {}  # participant -> (condition, its first log)
    duplicates: list[Diagnostic] = []
    for path in find_logs(folder):
        try:
            log = read_log(path, strict=strict)
            p = participant_from_log(log, name=path.relative_to(folder).with_suffix("").as_posix())
            orders = _orders_of(log, known, tried)
            why = implausible(log, orders)
            if why:
                raise XcookError([Diagnostic(Kind.BAD_LOG, f"not a plausible episode: {w}", Span(str(path), 0, 0))
                                  for w in why])
        except XcookError as err:
            errors.extend(err.diagnostics)
            continue
        if orders is None:
            unchecked.add(log.header.spec or path.name)
        for w in problems_summary(log):
            print(w, file=sys.stderr)
        h = log.header
        tasks.setdefault(h.aog or h.spec or "?", []).append(h.spec or path.name)
        digest = _episode_digest(log)
        if digest in seen:
            duplicates.append(Diagnostic(Kind.DUPLICATE, f"the same episode as {seen[digest]} (a copy)",
                                         Span(str(path), 0, 0)))
        seen.setdefault(digest, path)
        if p.participant in who:
            cond, first = who[p.participant]
            what = (f"participant {p.participant!r} is in two conditions: {cond!r} in {first}, {p.condition!r} here"
                    if cond != p.condition else f"participant {p.participant!r} again (also in {first})")
            duplicates.append(Diagnostic(Kind.DUPLICATE, what, Span(str(path), 0, 0)))
        who.setdefault(p.participant, (p.condition, path))
        out.append(p)
    errors += _duplicates(duplicates, allow_duplicates)
    if errors:
        raise XcookError(errors)
    if unchecked:
        print(f"{folder}: warning: the number of orders was not checked for the logs of "
              f"{', '.join(sorted(unchecked)[:3])}{' ...' if len(unchecked) > 3 else ''}: their spec was not found "
              "(give it with --spec)", file=sys.stderr)
    if len(tasks) > 1:
        what = "; ".join(f"{names[0]} ({len(names)} log{'s' if len(names) > 1 else ''})" for names in tasks.values())
        print(f"{folder}: warning: the logs are of {len(tasks)} different tasks (specs or AoG hashes): {what}; "
              "their order times are compared as if of one task", file=sys.stderr)
    return out


def _duplicates(found: list[Diagnostic], allowed: bool, kept: str = "counted") -> list[Diagnostic]:
    """The duplicates as errors, or (``allowed``) printed as warnings (saying what is ``kept``) and none returned."""
    if not allowed:
        return [replace(d, message=f"{d.message} (with --allow-duplicates: {kept}, with a warning)") for d in found]
    for d in found:
        print(replace(d, severity="warning", message=f"{d.message}: {kept}").render(), file=sys.stderr)
    return []


def _humans(log: Log) -> list[str]:
    """The people of the episode: the agent a study's participant played
    (``source.details.agent``, as ``xcook serve`` writes; any other human of the spec was
    simulated), else its ``human`` agents, else every agent that is not a robot."""
    names = log.header.agent_names()
    played = log.header.played()
    if played is not None:
        return [played]
    humans = [a.name for a in log.header.agents if a.role == "human"]
    others = humans or [a.name for a in log.header.agents if a.role != "robot"]
    if not others:
        raise XcookError(Diagnostic(Kind.BAD_LOG, f"no human agent in the header (agents: {', '.join(names)})",
                                    Span(log.path or "<log>", 1, 1)))
    return others


def idle_time(log: Log, human: str) -> float:
    """Seconds the human stood still: ticks on which it waits, as on the tick before (a single
    waiting tick is the hand-over from one action to the next, not idleness); before its first
    record it waits at its start, so a human idle from the start counts from there, as ``xcook
    run`` does."""
    idle = 0.0
    start = next((a.start for a in log.header.agents if a.name == human), None)
    # before the first record the human stands at its start, waiting (as the run counts it)
    prev: tuple[float, tuple[float, float] | None, bool] | None = None  # (t, pos, waiting)
    if log.ticks and start is not None:
        prev = (log.ticks[0].t - log.header.tick, (float(start[0]), float(start[1])), True)
    for tk in log.ticks:
        st = tk.agents.get(human)
        if st is None:
            continue
        waiting = st.action == "wait" or (st.action is None and st.event is None
                                          and prev is not None and st.pos == prev[1])
        if prev is not None and waiting and prev[2]:
            idle += tk.t - prev[0]
        prev = (tk.t, st.pos, waiting)
    return round(idle, 3)


def participant_from_log(log: Log, name: str | None = None) -> Participant:
    """The participant of ``log``, named by its header (``source.details.participant``), else ``name``,
    else the log's file name."""
    path = log.path or "<log>"
    h = log.header
    if not h.condition:
        raise XcookError(Diagnostic(Kind.BAD_LOG, "the header has no 'condition' (control, heuristic, mind, ...)",
                                    Span(path, 1, 1)))
    humans = _humans(log)
    outcome = log.outcome
    delivered = tuple(sorted(outcome.order_times)) if outcome else ()
    end = outcome.t if outcome else (log.ticks[-1].t if log.ticks else 0.0)
    if outcome is None:
        print(f"{path}: warning: no outcome record: counted as not finished", file=sys.stderr)
    explanations = []
    for m in log.messages:
        if m.kind != "explanation" or (m.receiver is not None and m.receiver not in humans):
            continue
        retained, erring = m.data.get("retained"), m.data.get("human_erring")
        explanations.append(Explanation(
            time=m.t, level=m.level or 0, order=order_of(m.t, delivered),
            erring=erring if isinstance(erring, bool) else None,
            retained=retained if isinstance(retained, bool) else None, trigger=m.trigger or ""))
    replans = outcome.data.get("replans") if outcome else None
    named = h.source.details.get("participant")
    name = str(named) if named not in (None, "") else name or Path(path).stem
    traits = h.meta.get("traits")
    if h.played() is not None:  # a person: its traits are not known (meta.traits: the simulated humans')
        traits = None
    return Participant(
        condition=h.condition, participant=name, seed=h.seed,
        success=bool(outcome.success) if outcome and outcome.success is not None else bool(delivered),
        delivered=delivered, total_time=round(end, 3), idle_time=round(sum(idle_time(log, h) for h in humans), 3),
        humans=len(humans),
        replans=replans if isinstance(replans, int) else None,
        traits=dict(traits) if isinstance(traits, dict) else {},
        explanations=tuple(explanations),
    )


@dataclass(frozen=True)
class SurveyRow:
    condition: str
    answers: dict[str, float]  # the 7-point items
    checks_passed: bool | None  # the attention and manipulation checks (None: none asked, or no such column)


def read_surveys(path: str | Path, *, allow_duplicates: bool = False) -> dict[str, SurveyRow]:
    """``surveys.csv`` as ``xcook export`` writes it: participant -> its row. A second row of one
    participant is an error (``allow_duplicates``: a warning, the first row kept)."""
    p = Path(path)
    try:
        data = p.read_bytes()
    except OSError as err:
        raise XcookError(f"{path}: cannot read the surveys: {err.strerror or err}", Kind.IO) from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as err:
        line = data.count(b"\n", 0, err.start) + 1
        raise XcookError(Diagnostic(Kind.BAD_LOG, f"not UTF-8 text: byte 0x{data[err.start]:02x} cannot be decoded",
                                    Span(str(path), line, err.start - (data.rfind(b"\n", 0, err.start) + 1) + 1))
                         ) from None
    reader = csv.reader(line + "\n" for line in text.split("\n"))  # lines end at \\n only
    try:
        head = next(reader, None)
    except csv.Error as err:
        raise XcookError(Diagnostic(Kind.BAD_LOG, f"not CSV: {err}", Span(str(path), 1, 1))) from None
    if not head or "participant" not in head:
        raise XcookError(Diagnostic(Kind.BAD_LOG, "not a surveys.csv: no 'participant' column (xcook export writes "
                                    "participant, condition, " + ", ".join(LIKERT) + ", ...)", Span(str(path), 1, 1)))
    out: dict[str, SurveyRow] = {}
    first: dict[str, int] = {}
    errors, duplicates = [], []
    while True:
        line = reader.line_num + 1
        try:
            cells = next(reader, None)
        except csv.Error as err:
            errors.append(Diagnostic(Kind.BAD_LOG, f"not CSV: {err}", Span(str(path), line, 1)))
            break
        if cells is None:
            break
        if not any(c.strip() for c in cells):
            continue
        if len(cells) != len(head):
            errors.append(Diagnostic(Kind.BAD_LOG, f"{len(cells)} cells, the header has {len(head)}",
                                     Span(str(path), line, 1)))
            continue
        row = dict(zip(head, cells, strict=True))
        answers = {}
        for k in LIKERT:
            v = (row.get(k) or "").strip()
            if not v:
                continue
            if not (v.isdigit() and 1 <= int(v) <= 7):
                errors.append(Diagnostic(Kind.BAD_LOG, f"{k}: {v[:40]!r} is not an answer from 1 to 7",
                                         Span(str(path), line, 1)))
                continue
            answers[k] = float(v)
        pid = plain(row["participant"])
        if pid in first:
            duplicates.append(Diagnostic(Kind.DUPLICATE, f"a second survey row of participant {pid[:60]!r} (the first "
                                         f"is line {first[pid]})", Span(str(path), line, 1)))
            continue
        first[pid] = line
        checks = plain(row.get("checks_passed") or "").strip().lower()
        if checks not in ("", "true", "false"):
            errors.append(Diagnostic(Kind.BAD_LOG, f"checks_passed: {checks[:40]!r} is not true, false or empty",
                                     Span(str(path), line, 1)))
            continue
        out[pid] = SurveyRow(plain(row.get("condition") or ""), answers, None if not checks else checks == "true")
    errors += _duplicates(duplicates, allow_duplicates, "the first row is used")
    if errors:
        raise XcookError(sorted_diagnostics(errors))
    return out


def with_surveys(participants: list[Participant], path: str | Path, *, allow_duplicates: bool = False,
                 exclude_failed_checks: bool = True) -> tuple[list[Participant], list[str]]:
    """The participants with their questionnaire answers (matched by participant name), and the
    participants left out because their survey failed the attention or manipulation check (with
    ``exclude_failed_checks``; else they stay and the list is empty)."""
    surveys = read_surveys(path, allow_duplicates=allow_duplicates)
    out, failed = [], []
    for p in participants:
        row = surveys.get(p.participant, SurveyRow("", {}, None))
        if row.condition and row.condition != p.condition:
            print(f"{path}: warning: participant {p.participant}: condition {row.condition!r} in the survey, "
                  f"{p.condition!r} in the log (the log's is used)", file=sys.stderr)
        if exclude_failed_checks and row.checks_passed is False:
            failed.append(p.participant)
            continue
        out.append(replace(p, survey=row.answers))
    missing = sorted(set(surveys) - {p.participant for p in participants})
    if missing:
        print(f"{path}: warning: {len(missing)} survey(s) of no participant of the logs: {', '.join(missing[:5])}"
              + (" ..." if len(missing) > 5 else ""), file=sys.stderr)
    return out, failed
