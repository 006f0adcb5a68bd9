"""The study file of ``xcook serve --study`` and what it configures, through FastAPI's test client:
validation with the file's line and column, recruitment ids (stored, exported, a returning id
resumes), the decline, the comprehension quiz, the survey per condition with its attention and
manipulation checks, balance on the participants who may still finish, the inactivity timeout,
the dashboard's data, and ``study analyze --exclude-failed-checks``."""

from __future__ import annotations

import csv
import json
import sqlite3
import time
from pathlib import Path
from typing import Any

import pytest
from fastapi.testclient import TestClient

from tests.test_server import SALAD, _auth, _play, _study
from xcook.cli import main
from xcook.diagnostics import XcookError
from xcook.runtime.params import DEFAULT
from xcook.server.app import Study, create_app
from xcook.server.studyfile import DEFAULT_STUDY, StudyFile, parse_study, read_study

ROOT = Path(__file__).resolve().parent.parent
QUIZ = """
quiz:
  attempts: 2
  questions:
    - {id: keys, text: Which key works at a station, options: [space, enter], answer: space}
"""
SURVEY = """
conditions: {mind: 1, control: 1}
survey:
  - {id: helpful, text: The explanations helped., conditions: [mind]}
  - {id: trust, text: I would work with this robot again.}
attention: {text: Choose 5 here., answer: 5}
manipulation: {text: "Did the robot explain?", options: ["yes", "no"], expected: {mind: "yes", control: "no"}}
platform: {name: prolific, completion_code: OK123, no_consent_code: NO123, excluded_code: OUT123}
"""
CHECKS = SURVEY + QUIZ
PROLIFIC = {"PROLIFIC_PID": "pp1", "STUDY_ID": "st1", "SESSION_ID": "se1"}


def _with(tmp_path: Path, text: str, **kw: Any) -> tuple[Study, TestClient]:
    file = parse_study(text, "study.yaml")
    study = _study(tmp_path / "study.sqlite", file=file, conditions=tuple(file.conditions), **kw)
    return study, TestClient(create_app(study))


def _consent(client: TestClient, **recruitment: str) -> dict[str, Any]:
    r = client.post("/api/consent", json={"consent": True, "recruitment": recruitment, "viewport": "1280x800"})
    assert r.status_code == 200, r.text
    body: dict[str, Any] = r.json()
    return body


def test_a_bad_study_file_is_an_error_at_its_line_and_column(tmp_path: Path, capsys: pytest.CaptureFixture[str]
                                                             ) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("title: x\nconditions: {mind: 1}\nsurvey:\n  - {id: trust, text: t, kind: likrt}\n"
                   "quiz:\n  questions:\n    - {id: q, text: t, options: [a, b], answer: c}\ncolour: red\n")
    with pytest.raises(XcookError) as err:
        read_study(bad)
    where = sorted((d.span.line, d.span.col, d.message) for d in err.value.diagnostics if d.span)
    assert [(line, col) for line, col, _ in where] == [(4, 32), (7, 7), (8, 9)]
    assert "survey.0.kind" in where[0][2] and "the answer 'c' is not one of the options" in where[1][2]
    assert where[2][2] == "unknown field 'colour'"
    assert main(["serve", SALAD, "--db", str(tmp_path / "s.sqlite"), "--study", str(bad)]) == 1  # before serving
    assert f"{bad}:4:32: error:" in capsys.readouterr().err and not (tmp_path / "s.sqlite").exists()
    for text, message in (("conditions: {mnd: 1}", "not 'mnd'"), ("survey: [{id: a, text: x}, {id: a, text: y}]",
                                                                 "the id 'a' is given twice"),
                          ("survey: [{id: attention, text: x}]", "the attention check's"),
                          ("platform: {redirect: 'http://x.example'}", "platform.redirect")):
        with pytest.raises(XcookError, match=message):
            parse_study(text, "s.yaml")


def test_the_shipped_example_study_file_is_valid_and_an_empty_one_is_the_default() -> None:
    example = read_study(ROOT / "studies" / "example.yaml")
    assert example.quiz is not None and example.attention is not None and example.manipulation is not None
    assert example.platform.url(example.platform.completion_code) == \
        "https://app.prolific.com/submissions/complete?cc=C1A2B3C4"
    assert [i.id for i in example.items("control")] == ["efficient", "understood", "trust", "age", "games", "comments"]
    assert parse_study("", "empty.yaml") == DEFAULT_STUDY
    assert "helpful" not in [i.id for i in DEFAULT_STUDY.items("control")]  # control gives no explanations


def test_a_declined_consent_stores_nothing_and_gives_the_no_consent_code(tmp_path: Path) -> None:
    study, client = _with(tmp_path, CHECKS)
    r = client.post("/api/consent", json={"consent": False, "recruitment": PROLIFIC})
    assert r.json() == {"phase": "declined", "code": "NO123", "redirect": None}
    assert study.store.details() == []


def test_the_same_platform_id_resumes_its_session_instead_of_enrolling_again(tmp_path: Path) -> None:
    study, client = _with(tmp_path, CHECKS)
    first = _consent(client, **PROLIFIC)
    assert not first["resumed"]
    again = _consent(client, **PROLIFIC)  # the link opened a second time, in another browser
    assert again["resumed"] and again["participant"] == first["participant"] and again["token"] != first["token"]
    assert client.get("/api/me", headers=_auth(first["token"])).status_code == 403  # the old token is replaced
    other = _consent(client, workerId="W1", assignmentId="A1", hitId="H1")  # an MTurk worker
    (p1, p2) = study.store.details()
    assert (p1["platform"], p1["platform_id"], p1["study_id"], p1["platform_session"]) == \
        ("prolific", "pp1", "st1", "se1")
    assert (p2["id"], p2["platform"], p2["platform_id"], p2["study_id"]) == (other["participant"], "mturk", "W1", "H1")
    assert p1["viewport"] == "1280x800"
    bad = client.post("/api/consent", json={"consent": True, "recruitment": {"PROLIFIC_PID": "a b"}})
    assert bad.status_code == 422 and "a b" not in bad.text  # refused, not echoed
    assert client.post("/api/consent", json={"consent": True, "recruitment": {"pid": "x"}}).status_code == 422


def test_failing_the_quiz_its_attempts_excludes_and_passing_it_opens_the_training(tmp_path: Path) -> None:
    study, client = _with(tmp_path, CHECKS)
    a, b = _consent(client)["token"], _consent(client)["token"]
    assert client.post("/api/game", json={"kind": "training"}, headers=_auth(a)).status_code == 409  # quiz first
    me = client.get("/api/me", headers=_auth(a)).json()
    assert me["quiz_needed"] and me["quiz_attempts_left"] == 2
    wrong = client.post("/api/quiz", json={"answers": {"keys": "enter"}}, headers=_auth(a)).json()
    assert wrong == {"passed": False, "wrong": 1, "attempts_left": 1, "phase": "instructions"}
    assert client.post("/api/quiz", json={"answers": {"nope": "space"}}, headers=_auth(a)).status_code == 422
    assert client.post("/api/quiz", json={"answers": {}}, headers=_auth(a)).json()["phase"] == "excluded"
    me = client.get("/api/me", headers=_auth(a)).json()
    assert me["phase"] == "excluded" and me["code"] == "OUT123"  # the platform's code for a screened-out one
    right = client.post("/api/quiz", json={"answers": {"keys": "space"}}, headers=_auth(b)).json()
    assert right["passed"] and right["phase"] == "instructions"
    assert client.post("/api/game", json={"kind": "training"}, headers=_auth(b)).status_code == 200
    rows = {r["participant"]: r for r in _export(study, tmp_path, "participants.csv")}
    excluded = next(r for r in rows.values() if r["phase"] == "excluded")
    assert (excluded["dropout_stage"], excluded["quiz_attempts"], excluded["quiz_passed"]) == ("quiz", "2", "false")
    attempts = {(q["participant"], q["attempt"]): q["passed"] for q in _export(study, tmp_path, "quiz.csv")}
    assert attempts == {(excluded["participant"], "1"): "false", (excluded["participant"], "2"): "false",
                        (next(p for p in rows if p != excluded["participant"]), "1"): "true"}


def _export(study: Study, tmp_path: Path, name: str) -> list[dict[str, str]]:
    out = tmp_path / "out"
    assert main(["export", "--db", str(study.store.path), "--out", str(out)]) == 0
    return list(csv.DictReader((out / name).open(newline="")))


def _to_survey(study: Study, client: TestClient, token: str, plan: list[str] | None = None) -> None:
    """Play the participant's main task (no training in these studies) through to the survey, walking to
    the stations of ``plan`` (participants who do the same thing play the same episode, which study
    analyze refuses as a copy)."""
    assert client.post("/api/game", json={"kind": "main"}, headers=_auth(token)).status_code == 200
    with client.websocket_connect(f"/api/ws?token={token}") as ws:
        assert _play(ws, plan or [])["phase"] == "survey"


@pytest.mark.slow
def test_the_survey_asks_per_condition_and_records_its_checks_for_study_analyze(tmp_path: Path) -> None:
    short = DEFAULT.model_copy(update={"max_time": 4.0})
    study, client = _with(tmp_path, SURVEY, tries=0, speed=50.0, params=short)  # no quiz, no training
    people = {}
    for _ in range(4):
        c = _consent(client)
        people[c["participant"]] = c["token"]
    conditions = {pid: study.store.participant(pid).condition for pid in people}
    assert sorted(conditions.values()) == ["control", "control", "mind", "mind"]
    for token, plan in zip(people.values(), ([], ["basket"], ["plate-rack"], ["board"]), strict=True):
        _to_survey(study, client, token, plan)
    mind = [p for p, c in conditions.items() if c == "mind"]
    control = [p for p, c in conditions.items() if c == "control"]
    me = client.get("/api/me", headers=_auth(people[control[0]])).json()
    assert [i["id"] for i in me["survey"]] == ["trust"] and me["manipulation"]["options"] == ["yes", "no"]
    helpful = client.post("/api/survey", json={"helpful": 5, "trust": 4, "attention": 5, "manipulation": "no"},
                          headers=_auth(people[control[0]]))
    assert helpful.status_code == 422 and "helpful" in helpful.text  # control is not asked about explanations
    assert client.post("/api/survey", json={"helpful": 5, "trust": 4, "manipulation": "yes"},
                       headers=_auth(people[mind[0]])).status_code == 422  # the attention item is required
    answers = {mind[0]: {"helpful": 6, "trust": 6, "attention": 5, "manipulation": "yes"},  # passes both
               mind[1]: {"helpful": 6, "trust": 2, "attention": 3, "manipulation": "yes"},  # fails attention
               control[0]: {"trust": 4, "attention": 5, "manipulation": "no"},  # passes both
               control[1]: {"trust": 5, "attention": 5, "manipulation": "yes"}}  # fails the manipulation check
    for pid, body in answers.items():
        r = client.post("/api/survey", json=body, headers=_auth(people[pid]))
        assert r.status_code == 200 and r.json() == {"phase": "done", "code": "OK123", "redirect": None}
    rows = {r["participant"]: r for r in _export(study, tmp_path, "surveys.csv")}
    assert {p: (r["attention_ok"], r["manipulation_ok"], r["checks_passed"]) for p, r in rows.items()} == {
        mind[0]: ("true", "true", "true"), mind[1]: ("false", "true", "false"),
        control[0]: ("true", "true", "true"), control[1]: ("true", "false", "false")}
    assert rows[control[0]]["helpful"] == "" and rows[mind[0]]["helpful"] == "6"
    out = tmp_path / "analysis"
    assert main(["study", "analyze", "--logs", str(tmp_path / "out" / "logs"), "--out", str(out), "--quiet"]) == 0
    analysed = {r["participant"] for r in csv.DictReader((out / "results.csv").open(newline=""))}
    assert analysed == {mind[0], control[0]}  # the two who failed a check are left out, by default
    report = (out / "report.md").read_text()
    assert "Excluded: 2 participant(s) whose survey failed the attention or manipulation check" in report
    assert main(["study", "analyze", "--logs", str(tmp_path / "out" / "logs"), "--out", str(out), "--quiet",
                 "--no-exclude-failed-checks"]) == 0
    assert len(list(csv.DictReader((out / "results.csv").open(newline="")))) == 4
    assert "are kept (`--no-exclude-failed-checks`)" in (out / "report.md").read_text()


def _last_seen(study: Study, pid: str, seconds_ago: float) -> None:
    """The participant's last request was ``seconds_ago`` (as if it had closed its tab then)."""
    db = sqlite3.connect(study.store.path)
    db.execute("UPDATE participants SET last_seen = ? WHERE id = ?", (time.time() - seconds_ago, pid))
    db.commit()
    db.close()


def test_an_abandoned_session_is_closed_after_the_timeout_and_frees_its_slot(tmp_path: Path) -> None:
    study, client = _with(tmp_path, "conditions: {mind: 1, control: 1}\ninactivity_timeout: 60\n")
    a, b = _consent(client), _consent(client)
    assert client.post("/api/game", json={"kind": "training"}, headers=_auth(a["token"])).status_code == 200
    left = study.store.participant(a["participant"]).condition
    assert study.close_inactive() == []  # both were seen just now
    _last_seen(study, a["participant"], 61)
    assert study.close_inactive() == [a["participant"]]
    assert a["participant"] not in study.games
    me = client.get("/api/me", headers=_auth(a["token"])).json()
    assert me["phase"] == "dropped" and not me["playing"]
    c = _consent(client)  # the dropout's slot goes to the next participant
    stayed = study.store.participant(b["participant"]).condition
    assert study.store.participant(c["participant"]).condition == left != stayed
    people = {r["participant"]: r for r in _export(study, tmp_path, "participants.csv")}
    gone = people[a["participant"]]
    assert (gone["phase"], gone["dropout_stage"], gone["end_reason"]) == ("dropped", "training",
                                                                          "inactive for more than 60 s")
    assert gone["started"] and gone["ended"] and gone["minutes"]  # wall-clock times
    (training,) = _export(study, tmp_path, "training.csv")
    assert training["passed"] == "false"  # the abandoned try ended (no longer left empty)


def test_the_dashboard_needs_the_admin_token_and_lists_every_participant(tmp_path: Path) -> None:
    study, client = _with(tmp_path, CHECKS)
    a = _consent(client, **PROLIFIC)
    _consent(client)
    assert client.get("/api/admin/participants").status_code == 401
    assert client.get("/api/admin/participants", headers=_auth("guess")).status_code == 403
    page = client.get("/dashboard")
    assert page.status_code == 200 and "/static/dashboard.js" in page.text and a["participant"] not in page.text
    data = client.get("/api/admin/participants", headers=_auth("admin-secret")).json()
    rows = {r["participant"]: r for r in data["participants"]}
    assert rows[a["participant"]]["platform_id"] == "pp1" and rows[a["participant"]]["phase"] == "instructions"
    assert {c: t["all"] for c, t in data["conditions"].items()} == {"mind": 1, "control": 1}
    assert client.get("/static/dashboard.js").status_code == 200
    assert client.get("/static/icon-apple.svg").headers["content-type"].startswith("image/svg+xml")


def test_a_database_keeps_the_study_file_its_participants_took_part_under(tmp_path: Path) -> None:
    study, client = _with(tmp_path, CHECKS)
    _consent(client)
    study.store.close()
    with pytest.raises(XcookError, match="another study file"):
        _study(tmp_path / "study.sqlite", file=StudyFile(title="Another study"))
    same = _study(tmp_path / "study.sqlite", file=parse_study(CHECKS, "study.yaml"))
    assert json.loads(same.store.get_meta("study") or "{}")["platform"]["completion_code"] == "OK123"

