"""The researcher's view of the participants (``/dashboard``, ``/api/admin/participants``, and
``participants.csv`` of the export): per participant its platform ids, condition, phase, wall-clock
times and durations, where it left the study and why, its checks, reconnects and pauses, measured
latency and viewport; totals per condition."""

from __future__ import annotations

import datetime as dt
import json
import statistics
from collections.abc import Sequence

from xcook.server.db import Store

COLUMNS = ["participant", "platform", "platform_id", "study_id", "platform_session", "condition", "phase",
           "started", "ended", "minutes", "training_s", "main_s", "dropout_stage", "end_reason", "quiz_attempts",
           "quiz_passed", "training_tries", "training_passed", "attention_ok", "manipulation_ok", "checks_passed",
           "connects", "reconnects", "paused_s", "latency_ms_median", "latency_ms_p95", "viewport"]


def _iso(t: object) -> str:
    return "" if not isinstance(t, int | float) else dt.datetime.fromtimestamp(t, dt.UTC).isoformat(timespec="seconds")


def _flag(v: object) -> bool | None:
    return None if v is None else bool(v)


def checks_passed(attention: bool | None, manipulation: bool | None) -> bool | None:
    """False when a check asked was failed; None when none was asked (or not yet answered)."""
    asked = [c for c in (attention, manipulation) if c is not None]
    return all(asked) if asked else None


def rows(store: Store) -> list[dict[str, object]]:
    """One row per participant, :data:`COLUMNS`."""
    played: dict[tuple[str, str], float] = {}
    games: dict[str, int] = {}
    for pid, kind, start, end in store.session_times():
        games[pid] = games.get(pid, 0) + 1
        if end is not None:
            played[pid, kind] = played.get((pid, kind), 0.0) + end - start
    connects: dict[str, int] = {}
    paused: dict[str, float] = {}
    rtts: dict[str, list[float]] = {}
    left: dict[tuple[str, int | None], float] = {}  # the last disconnect of a session, not yet reconnected
    for pid, session, kind, wall, value in store.events():
        if kind == "connect":
            connects[pid] = connects.get(pid, 0) + 1
            if (pid, session) in left:
                paused[pid] = paused.get(pid, 0.0) + wall - left.pop((pid, session))
        elif kind == "disconnect":
            left[pid, session] = wall
        elif kind == "rtt":
            rtts.setdefault(pid, []).extend(float(x) for x in json.loads(value))
    out = []
    for d in store.details():
        pid = str(d["id"])
        created, ended = d["created"], d["ended"]
        lat = sorted(rtts.get(pid, []))
        att, man = _flag(d["attention_ok"]), _flag(d["manipulation_ok"])
        out.append({
            "participant": pid, "platform": d["platform"], "platform_id": d["platform_id"], "study_id": d["study_id"],
            "platform_session": d["platform_session"], "condition": d["condition"], "phase": d["phase"],
            "started": _iso(created), "ended": _iso(ended),
            "minutes": round((float(ended) - float(created)) / 60, 2)  # type: ignore[arg-type]
            if isinstance(ended, int | float) else None,
            "training_s": round(played.get((pid, "training"), 0.0), 1),
            "main_s": round(played.get((pid, "main"), 0.0), 1),
            "dropout_stage": d["dropout_stage"], "end_reason": d["end_reason"], "quiz_attempts": d["quiz_attempts"],
            "quiz_passed": _flag(d["quiz_passed"]), "training_tries": d["training_tries"],
            "training_passed": bool(d["training_passed"]), "attention_ok": att, "manipulation_ok": man,
            "checks_passed": checks_passed(att, man), "connects": connects.get(pid, 0),
            "reconnects": max(0, connects.get(pid, 0) - games.get(pid, 0)), "paused_s": round(paused.get(pid, 0.0), 1),
            "latency_ms_median": round(statistics.median(lat), 1) if lat else None,
            "latency_ms_p95": round(lat[min(len(lat) - 1, int(0.95 * len(lat)))], 1) if lat else None,
            "viewport": d["viewport"]})
    return out


def totals(rows: Sequence[dict[str, object]], conditions: Sequence[str]) -> dict[str, dict[str, int]]:
    """Per condition: how many participants are in each phase (``done``, ``dropped``, ...) and in all."""
    out: dict[str, dict[str, int]] = {c: {"all": 0} for c in conditions}
    for r in rows:
        t = out.setdefault(str(r["condition"]), {"all": 0})
        t["all"] += 1
        t[str(r["phase"])] = t.get(str(r["phase"]), 0) + 1
    return out
