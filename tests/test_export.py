"""Issue 27, items 2 and 3: ``xcook export`` (and ``/api/admin/export``) never writes outside
``--out`` whatever the participant ids, never writes into its database (read-only, no table
created, no journal mode changed), refuses what is not a study database, reports damaged rows with
the database's name (never a traceback), and warns about ticks missing from a session."""

from __future__ import annotations

import hashlib
import io
import shutil
import sqlite3
import zipfile
from pathlib import Path

import pytest
from fastapi.testclient import TestClient

from tests.study_db import SALAD, SURVEY, make_db, sql, survey_json
from xcook.cli import main
from xcook.compiler.pipeline import compile_file
from xcook.server.app import Study, create_app
from xcook.server.db import Store

ADMIN = "admin-secret"


def run(capsys: pytest.CaptureFixture[str], *argv: str | Path) -> tuple[int, str]:
    code = main([str(a) for a in argv])
    err = capsys.readouterr().err
    assert "Traceback" not in err
    return code, err


def snapshot(folder: Path) -> dict[str, str]:
    """Every file below ``folder`` (its path relative to it) and its sha256."""
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.fixture(scope="module")
def base_db(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return make_db(tmp_path_factory.mktemp("db") / "study.sqlite",
                   {"p1": {"survey": SURVEY}, "p2": {"condition": "control", "seconds": 2.0}})


def copy_db(base: Path, tmp: Path, name: str = "study.sqlite") -> Path:
    dest = tmp / "in" / name
    dest.parent.mkdir(exist_ok=True)
    shutil.copy(base, dest)
    return dest


IDS = ["../../../../elsewhere/EVIL", "/ABSOLUTE/EVIL", "..", ".", "a/../../../b", "..\\..\\win", "", "\u2028x\n",
       ".hidden", "con:nul", "x" * 500]


def test_participant_ids_cannot_name_a_file_outside_out(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    absolute = str(tmp_path / "elsewhere" / "ABS")
    ids = [*IDS, absolute]
    work = tmp_path / "a" / "b" / "c" / "d"
    work.mkdir(parents=True)
    db = make_db(work / "study.sqlite", {pid: {"seconds": 0.5} for pid in ids})
    before = snapshot(tmp_path)
    code, err = run(capsys, "export", "--db", db, "--out", work / "out")
    assert code == 0, err
    new = sorted(set(snapshot(tmp_path)) - set(before))
    assert all(p.startswith("a/b/c/d/out/") for p in new), new
    logs = sorted((work / "out" / "logs").iterdir())
    assert len(logs) == len(ids)  # one file per session, none lost to a collision
    assert all(p.parent == work / "out" / "logs" and not p.name.startswith(".") and len(p.name) < 100
               for p in logs)
    assert not (tmp_path / "elsewhere").exists()


def test_the_admin_zip_holds_only_plain_relative_names(tmp_path: Path) -> None:
    db = make_db(tmp_path / "study.sqlite", {"../../../../x/EVIL": {"seconds": 0.5}, "/abs/EVIL": {"seconds": 0.5}})
    study = Study(compile_file(SALAD).aog, SALAD, Store(db), ADMIN)
    r = TestClient(create_app(study)).get("/api/admin/export", headers={"Authorization": f"Bearer {ADMIN}"})
    assert r.status_code == 200
    names = zipfile.ZipFile(io.BytesIO(r.content)).namelist()
    assert sorted(names) == ["logs/abs-EVIL-2.jsonl", "logs/x-EVIL-1.jsonl", "participants.csv", "quiz.csv",
                            "surveys.csv", "training.csv"]


def test_export_never_writes_into_its_database(base_db: Path, tmp_path: Path,
                                               capsys: pytest.CaptureFixture[str]) -> None:
    db = copy_db(base_db, tmp_path)
    sql(db, "PRAGMA journal_mode=DELETE")  # as a collaborator's copy (sqlite3's .backup) may be
    before = snapshot(db.parent)
    code, err = run(capsys, "export", "--db", db, "--out", tmp_path / "out1")
    assert code == 0 and "2 session log(s)" in err, err
    assert snapshot(db.parent) == before  # not switched to WAL, no -wal or -shm file beside it
    live = Store(db)  # a server holding the database open (in WAL mode): export reads through its WAL
    try:
        before = snapshot(db.parent)
        code, err = run(capsys, "export", "--db", db, "--out", tmp_path / "out2")
        assert code == 0 and "2 session log(s)" in err, err
        assert snapshot(db.parent) == before
    finally:
        live.close()
    assert snapshot(tmp_path / "out1") == snapshot(tmp_path / "out2")


def foreign(tmp: Path) -> Path:
    path = tmp / "other.sqlite"
    db = sqlite3.connect(path)
    db.execute("CREATE TABLE inventory (item TEXT)")
    db.commit()
    db.close()
    return path


def no_ticks(tmp: Path, base: Path) -> Path:
    db = copy_db(base, tmp, "noticks.sqlite")
    sql(db, "DROP TABLE ticks")
    return db


def no_column(tmp: Path, base: Path) -> Path:
    db = copy_db(base, tmp, "nocolumn.sqlite")
    sql(db, "ALTER TABLE sessions DROP COLUMN seed")
    return db


def empty(tmp: Path) -> Path:
    path = tmp / "empty.sqlite"
    path.write_bytes(b"")
    return path


@pytest.mark.parametrize(("make", "why"), [
    (lambda tmp, base: empty(tmp), "the file is empty"),
    (lambda tmp, base: foreign(tmp), "it has the table(s) inventory"),
    (no_ticks, "no table ticks"),
    (no_column, "the table sessions has the columns"),
], ids=["0 bytes", "another program's", "no ticks table", "a column missing"])
def test_what_is_not_a_study_database_is_refused_untouched(make, why: str, base_db: Path,  # type: ignore[no-untyped-def]
                                                          tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    db = make(tmp_path, base_db)
    before = db.read_bytes()
    code, err = run(capsys, "export", "--db", db, "--out", tmp_path / "out")
    assert code == 1
    assert err.startswith(f"{db}: error: not a study database (") and why in err, err
    assert db.read_bytes() == before  # no table added, not switched to WAL (bytes 18-19 of the header)
    assert sorted(p.name for p in db.parent.iterdir()) == [db.name]  # no -wal, -shm or -journal beside it
    assert not (tmp_path / "out").exists()


def test_ticks_missing_from_a_session_are_warned_about(base_db: Path, tmp_path: Path,
                                                       capsys: pytest.CaptureFixture[str]) -> None:
    db = copy_db(base_db, tmp_path)
    code, err = run(capsys, "export", "--db", db, "--out", tmp_path / "whole")
    assert code == 0 and "warning" not in err
    sql(db, "DELETE FROM ticks WHERE session = 1 AND tick BETWEEN 5 AND 15", "DELETE FROM ticks WHERE session = 2 "
        "AND tick = 20")
    code, err = run(capsys, "export", "--db", db, "--out", tmp_path / "out")
    assert code == 0
    warnings = [line for line in err.splitlines() if ": warning: " in line]
    assert warnings == [f"{db}: warning: session 1 (participant 'p1'): ticks 5-15 missing (11 of 30)",
                        f"{db}: warning: session 2 (participant 'p2'): tick 20 missing (1 of 20)"]


@pytest.mark.parametrize(("change", "why"), [
    ("UPDATE surveys SET answers = '{not json'", "the survey of participant 'p1': not JSON"),
    (f"UPDATE surveys SET answers = '{survey_json(helpful=9)}'", "the survey of participant 'p1': helpful: "),
    ("UPDATE surveys SET answers = '[1, 2]'", "the survey of participant 'p1': answers: "),
    ("UPDATE surveys SET answers = '{\"helpful\": NaN}'", "not valid JSON: NaN is not a JSON number"),
    ("UPDATE ticks SET record = CAST(X'7B2272ff' AS TEXT) WHERE session = 1 AND tick = 7", "cannot read the database"),
    ("UPDATE ticks SET record = '{\"record\": \"tick\", \"tick\": 7' WHERE session = 1 AND tick = 7",
     "session 1 (participant 'p1'), tick 7: not valid JSON"),
    ("UPDATE sessions SET header = '{}' WHERE id = 2", "session 2 (participant 'p2'), its header: "),
    ("UPDATE sessions SET seed = 'abc' WHERE id = 2", "cannot read the database (sessions)"),
    ("UPDATE sessions SET outcome = '{\"record\": \"outcome\", \"tick\": -1, \"t\": 0}' WHERE id = 1",
     "session 1 (participant 'p1'), its outcome: "),
], ids=["survey not JSON", "survey out of range", "survey not an object", "survey NaN", "invalid UTF-8",
        "tick record cut", "header not a header", "seed not a number", "bad outcome"])
def test_damaged_rows_are_errors_naming_the_database(change: str, why: str, base_db: Path, tmp_path: Path,
                                                     capsys: pytest.CaptureFixture[str]) -> None:
    db = copy_db(base_db, tmp_path)
    sql(db, change)
    out = tmp_path / "out"
    out.mkdir()
    (out / "keep.txt").write_text("mine")
    code, err = run(capsys, "export", "--db", db, "--out", out)
    assert code == 1
    assert err.startswith(f"{db}: error: ") and why in err, err
    assert snapshot(out) == {"keep.txt": hashlib.sha256(b"mine").hexdigest()}  # nothing written
