"""Participants from recorded episode logs (``xcook-log/1``), for ``xcook study analyze``.

From each log: the condition and seed from the header (``condition`` is required), the orders'
delivery times from the outcome record, the explanations from the ``message`` records (``kind``
explanation, to any of the humans; ``data.retained`` and ``data.human_erring`` when the writer
recorded them), the humans' idle time from the ticks, summed over them as ``xcook run`` does (ticks
on which a human waits - action ``wait``, or, when the log records no action, neither moving nor
interacting - as it did on the tick before), and replans from ``outcome.data``.
The participant's name is ``header.source.details.participant`` when present, else the file name.
A log of ``xcook serve`` names the agent the participant played (``source.details.agent``): it is
the log's only human for these measures (another human of the spec was simulated), and its traits
are unknown (``meta.traits`` are the simulated humans').
"""

from __future__ import annotations

import csv
import sys
from dataclasses import replace
from pathlib import Path

from xcook.diagnostics import Diagnostic, Kind, Span, XcookError
from xcook.logs.schema import Log, problems_summary, read_log
from xcook.server.protocol import LIKERT
from xcook.study.participant import Explanation, Participant, order_of


def find_logs(folder: str | Path) -> list[Path]:
    root = Path(folder)
    if not root.is_dir():
        raise XcookError(f"{folder}: not a directory of logs", Kind.IO)
    paths = sorted(p for p in root.rglob("*.jsonl") if p.is_file())
    if not paths:
        raise XcookError(f"{folder}: no logs (*.jsonl) found", Kind.IO)
    return paths


def participants_from_logs(folder: str | Path, *, strict: bool = False) -> list[Participant]:
    """Every log under ``folder``; all bad logs are reported together."""
    out, errors = [], []
    tasks: dict[str, list[str]] = {}  # the AoG hash (else the spec) -> the specs its logs name
    for path in find_logs(folder):
        try:
            log = read_log(path, strict=strict)
            out.append(participant_from_log(log))
        except XcookError as err:
            errors.extend(err.diagnostics)
            continue
        for w in problems_summary(log):
            print(w, file=sys.stderr)
        h = log.header
        tasks.setdefault(h.aog or h.spec or "?", []).append(h.spec or path.name)
    if errors:
        raise XcookError(errors)
    if len(tasks) > 1:
        what = "; ".join(f"{names[0]} ({len(names)} log{'s' if len(names) > 1 else ''})" for names in tasks.values())
        print(f"{folder}: warning: the logs are of {len(tasks)} different tasks (specs or AoG hashes): {what}; "
              "their order times are compared as if of one task", file=sys.stderr)
    return out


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


def participant_from_log(log: Log) -> Participant:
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
    name = h.source.details.get("participant") or Path(path).stem
    traits = h.meta.get("traits")
    if h.played() is not None:  # a person: its traits are not known (meta.traits: the simulated humans')
        traits = None
    return Participant(
        condition=h.condition, participant=str(name), seed=h.seed,
        success=bool(outcome.success) if outcome and outcome.success is not None else bool(delivered),
        delivered=delivered, total_time=round(end, 3), idle_time=round(sum(idle_time(log, h) for h in humans), 3),
        humans=len(humans),
        replans=replans if isinstance(replans, int) else None,
        traits=dict(traits) if isinstance(traits, dict) else {},
        explanations=tuple(explanations),
    )


def read_surveys(path: str | Path) -> dict[str, tuple[str, dict[str, float]]]:
    """``surveys.csv`` as ``xcook export`` writes it: participant -> (condition, 7-point answers)."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        raise XcookError(f"{path}: cannot read the surveys: {getattr(err, 'strerror', None) or err}", Kind.IO) from None
    rows = csv.DictReader(text.splitlines())
    if not rows.fieldnames or "participant" not in rows.fieldnames:
        raise XcookError(Diagnostic(Kind.BAD_LOG, "not a surveys.csv: no 'participant' column (xcook export writes "
                                    "participant, condition, " + ", ".join(LIKERT) + ", ...)", Span(str(path), 1, 1)))
    out, errors = {}, []
    for line, row in enumerate(rows, start=2):
        answers = {}
        for k in LIKERT:
            v = (row.get(k) or "").strip()
            if not v:
                continue
            if not (v.isdigit() and 1 <= int(v) <= 7):
                errors.append(Diagnostic(Kind.BAD_LOG, f"{k}: {v!r} is not an answer from 1 to 7",
                                         Span(str(path), line, 1)))
                continue
            answers[k] = float(v)
        out[str(row["participant"])] = (str(row.get("condition") or ""), answers)
    if errors:
        raise XcookError(errors)
    return out


def with_surveys(participants: list[Participant], path: str | Path) -> list[Participant]:
    """The participants with their questionnaire answers (matched by participant name)."""
    surveys = read_surveys(path)
    out = []
    for p in participants:
        condition, answers = surveys.get(p.participant, ("", {}))
        if condition and condition != p.condition:
            print(f"{path}: warning: participant {p.participant}: condition {condition!r} in the survey, "
                  f"{p.condition!r} in the log (the log's is used)", file=sys.stderr)
        out.append(replace(p, survey=answers))
    missing = sorted(set(surveys) - {p.participant for p in participants})
    if missing:
        print(f"{path}: warning: {len(missing)} survey(s) of no participant of the logs: {', '.join(missing[:5])}"
              + (" ..." if len(missing) > 5 else ""), file=sys.stderr)
    return out
