"""Property-based fuzzing of the log reader and the Overcooked trials reader (issue 11).

Random bytes, random nesting, NaN/inf/huge numbers, truncation and Unicode line separators, on
top of valid inputs. What must hold: the command exits 0 or 1, a failure is one located message
(``FILE...: error: ...``) and never a traceback, nothing in the output directory changes on
failure, and whatever the reader accepts is clean (bounded, ordered, and written back unchanged).
``XCOOK_FUZZ_SCALE=20`` multiplies the number of examples for a long run.
"""

from __future__ import annotations

import io
import json
import math
import os
import pickle
import tempfile
from pathlib import Path

import pandas as pd
import pytest
from hypothesis import HealthCheck, assume, event, given, settings
from hypothesis import strategies as st

from xcook.cli import main
from xcook.compiler.pipeline import compile_file
from xcook.diagnostics import Kind, XcookError
from xcook.logs import schema as L

MINI = Path(__file__).parent / "data" / "mini.xcook"
CSV = Path(__file__).parent / "data" / "overcooked" / "hh_2020_sample.csv"
SEPARATORS = "\n\r\u2028\u2029\u0085\x0b\x0c\x1c\x1d\x1e"
SCALE = int(os.environ.get("XCOOK_FUZZ_SCALE", "1"))  # e.g. 20 for a long run


def fuzz(n: int) -> settings:
    return settings(max_examples=n * SCALE, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                           HealthCheck.function_scoped_fixture])

numbers = st.one_of(
    st.integers(min_value=-(10**40), max_value=10**40),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0, -1, 1e-300, 1e300, 2**63, 10**30, -0.0]),
)
texts = st.text(alphabet=st.characters(codec="utf-8") | st.sampled_from(SEPARATORS), max_size=20)
json_values = st.recursive(st.none() | st.booleans() | numbers | texts,
                           lambda c: st.lists(c, max_size=4) | st.dictionaries(texts, c, max_size=4),
                           max_leaves=12)


def deep(n: int) -> str:
    return "[" * n + "]" * n


def dump(value: object) -> str:
    return json.dumps(value, allow_nan=True, ensure_ascii=False)


@st.composite
def mutated_lines(draw: st.DrawFn, lines: list[str]) -> bytes:
    """A valid log with a few random mutations, as bytes."""
    out = list(lines)
    for _ in range(draw(st.integers(1, 3))):
        i = draw(st.integers(0, len(out) - 1) if draw(st.integers(0, 9)) == 0 else st.integers(1, len(out) - 1))
        op = draw(st.sampled_from(["value", "field", "separator", "deep", "drop", "duplicate"]))
        if op == "value":
            out[i] = dump(draw(json_values))
        elif op == "field":
            try:
                rec = json.loads(out[i])
                if isinstance(rec, dict) and rec:
                    key = draw(st.sampled_from(sorted(rec)))
                    rec[key] = draw(json_values)
                    out[i] = dump(rec)
            except (ValueError, RecursionError):  # a line an earlier mutation made unreadable
                continue
        elif op == "separator":
            j = draw(st.integers(0, len(out[i])))
            out[i] = out[i][:j] + draw(st.sampled_from(SEPARATORS)) + out[i][j:]
        elif op == "deep":
            out[i] = out[i].replace("{", '{"x":' + deep(draw(st.integers(500, 50_000))) + ",", 1)
        elif op == "drop":
            out.pop(i)
            if not out:
                out = [""]
        else:
            out.insert(i, out[i])
    data = "\n".join(out).encode("utf-8")
    how = draw(st.sampled_from(["as is", "truncate", "bytes"]))
    if how == "truncate":
        data = data[:draw(st.integers(0, len(data)) if draw(st.integers(0, 9)) == 0 else
                          st.integers(len(data) // 2, len(data)))]
    elif how == "bytes":
        j = draw(st.integers(0, len(data)))
        data = data[:j] + draw(st.binary(min_size=1, max_size=8)) + data[j:]
    return data


@pytest.fixture(scope="module")
def mini_log(tmp_path_factory: pytest.TempPathFactory) -> list[str]:
    log = tmp_path_factory.mktemp("run") / "mini.jsonl"
    assert main(["run", str(MINI), "--log", str(log), "--json"]) == 0
    return log.read_text(encoding="utf-8").split("\n")[:40]


def check_accepted(log: L.Log, n_lines: int) -> None:
    """Whatever the lenient reader keeps is ordered, bounded and written back unchanged."""
    assert all(1 <= p.line <= n_lines and len(p.message) < 500 for p in log.problems)
    ticks = [t.tick for t in log.ticks]
    assert ticks == sorted(set(ticks))
    assert all(a.t <= b.t for a, b in zip(log.ticks, log.ticks[1:], strict=False))
    for tk in log.ticks:
        for st_ in tk.agents.values():
            assert all(math.isfinite(x) and abs(x) <= L.MAX_COORD for x in st_.pos)
    with tempfile.TemporaryDirectory() as d:
        L.write_log_obj(Path(d) / "again.jsonl", log)
        again = L.read_log(Path(d) / "again.jsonl", strict=True)
    assert again.header == log.header and again.ticks == log.ticks and again.outcome == log.outcome
    assert sorted(m.model_dump_json() for m in again.messages) == sorted(m.model_dump_json() for m in log.messages)


@fuzz(150)
@given(data=st.data())
def test_the_log_reader_never_fails_unlocated(mini_log: list[str], data: st.DataObject) -> None:
    raw = data.draw(mutated_lines(mini_log))
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "log.jsonl"
        path.write_bytes(raw)
        n_lines = raw.count(b"\n") + 1
        try:
            log = L.read_log(path)
        except XcookError as err:
            event("header refused")
            (diag,) = err.diagnostics
            assert diag.kind == Kind.BAD_LOG and diag.span is not None and diag.span.path == str(path)
            assert 1 <= diag.span.line <= n_lines and len(diag.message) < 500
            return
        check_accepted(log, n_lines)
        event(f"read, {'some' if log.problems else 'no'} lines skipped")
        if log.problems:
            with pytest.raises(XcookError) as err:
                L.read_log(path, strict=True)
            span = err.value.diagnostics[0].span
            assert span is not None and span.line == log.problems[0].line


@fuzz(40)
@given(raw=st.binary(max_size=300) | st.text(alphabet=st.sampled_from(SEPARATORS + '{}[]":,0e.-x'),
                                            max_size=300).map(str.encode))
def test_random_bytes_are_a_located_error(raw: bytes) -> None:
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "log.jsonl"
        path.write_bytes(raw)
        with pytest.raises(XcookError) as err:
            L.read_log(path)
        span = err.value.diagnostics[0].span
        assert span is not None and span.path == str(path) and span.line >= 1


@pytest.mark.slow
@fuzz(12)
@given(data=st.data())
def test_replay_of_a_fuzzed_log_exits_0_or_1_and_changes_nothing_on_failure(
        mini_log: list[str], data: st.DataObject, capsys: pytest.CaptureFixture[str]) -> None:
    raw = data.draw(mutated_lines(mini_log))
    with tempfile.TemporaryDirectory() as d:
        log, report = Path(d) / "log.jsonl", Path(d) / "report"
        log.write_bytes(raw)
        report.mkdir()
        (report / "index.html").write_text("the previous report")
        capsys.readouterr()
        code = main(["replay", str(MINI), str(log), "--policy", "control", "--report", str(report)])
        err = capsys.readouterr().err
        assert code in (0, 1) and "Traceback" not in err
        event(f"replay exit {code}")
        if code == 1:  # located lines (warnings for skipped records may come first), one of them an error
            lines = [line for line in err.splitlines() if line and not line.startswith(" ")]
            assert lines and all(line.startswith(str(log)) for line in lines), err
            assert any(": error: " in line for line in lines), err
            assert (report / "index.html").read_text() == "the previous report"
            assert [p.name for p in report.iterdir()] == ["index.html"]


# -- the Overcooked trials reader -------------------------------------------------------------------

TRIAL = pd.read_csv(CSV).iloc[:10]
COLUMNS = ["state", "joint_action", "layout", "time_elapsed", "score", "cur_gameloop", "layout_name", "trial_id"]


@st.composite
def trial_cell(draw: st.DrawFn) -> str:
    """A random replacement for a cell: random JSON, a state with a random part changed, deep nesting."""
    kind = draw(st.sampled_from(["json", "state part", "deep", "text"]))
    if kind == "json":
        return dump(draw(json_values))
    if kind == "deep":
        return deep(draw(st.integers(100, 100_000)))
    if kind == "text":
        return draw(texts)
    state = json.loads(TRIAL["state"].iloc[0])
    player = state["players"][draw(st.integers(0, 1))]
    key = draw(st.sampled_from(["position", "orientation", "held_object"]))
    player[key] = draw(json_values)
    if draw(st.booleans()):
        state["players"] = state["players"][:draw(st.integers(0, 1))]
    return dump(state)


def import_result(src: Path, out: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out.mkdir()
    (out / "keep.txt").write_text("mine")
    capsys.readouterr()
    code = main(["import", "overcooked", str(src), "--out", str(out), "--json"])
    cap = capsys.readouterr()
    assert code in (0, 1) and "Traceback" not in cap.err
    event(f"import exit {code}")
    if code == 1:
        first = cap.err.splitlines()[0]
        assert first.startswith(str(src)) and ": error: " in first and len(first) < 600, cap.err
        assert [p.name for p in out.iterdir()] == ["keep.txt"] and (out / "keep.txt").read_text() == "mine"
        return
    written = json.loads(cap.out)
    assert len(set(written["logs"])) == len(written["logs"])
    for spec in written["specs"]:
        compile_file(spec)  # every spec written is valid
    for log in written["logs"]:
        assert L.read_log(log, strict=True).ticks  # every log written reads back without a bad line


@fuzz(25)
@given(changes=st.lists(st.tuples(st.integers(0, len(TRIAL) - 1), st.sampled_from(COLUMNS), trial_cell()),
                        min_size=1, max_size=3))
def test_the_trials_reader_on_fuzzed_csv_cells(changes: list[tuple[int, str, str]],
                                               capsys: pytest.CaptureFixture[str]) -> None:
    df = TRIAL.copy().astype(object)
    for row, col, value in changes:
        df.loc[row, col] = value
    with tempfile.TemporaryDirectory() as d:
        src = Path(d) / "trials.csv"
        df.to_csv(src, index=False)
        import_result(src, Path(d) / "out", capsys)


@fuzz(15)
@given(data=st.data())
def test_the_trials_reader_on_truncated_and_random_files(data: st.DataObject,
                                                         capsys: pytest.CaptureFixture[str]) -> None:
    buf = io.StringIO()
    TRIAL.to_csv(buf, index=False)
    text = buf.getvalue().encode("utf-8")
    kind = data.draw(st.sampled_from(["truncated csv", "random csv", "random pickle", "pickled value",
                                      "pickled frame"]))
    if kind == "truncated csv":
        raw, suffix = text[:data.draw(st.integers(0, len(text)))], ".csv"
    elif kind == "random csv":
        raw, suffix = data.draw(st.binary(max_size=400)), ".csv"
    elif kind == "random pickle":
        raw, suffix = b"\x80\x04" + data.draw(st.binary(max_size=200)), ".pkl"
    elif kind == "pickled value":
        raw, suffix = pickle.dumps(data.draw(json_values)), ".pickle"
    else:
        cols = data.draw(st.dictionaries(st.sampled_from(COLUMNS + ["workerid_num", "x"]),
                                         st.lists(json_values, min_size=2, max_size=2), max_size=9))
        assume(cols)
        raw, suffix = pickle.dumps(pd.DataFrame(cols)), ".pickle"
    with tempfile.TemporaryDirectory() as d:
        src = Path(d) / f"trials{suffix}"
        src.write_bytes(raw)
        import_result(src, Path(d) / "out", capsys)


# -- issue 27: study databases, survey rows, export -------------------------------------------------

from tests.study_db import SURVEY, formula_cells, make_db, sql  # noqa: E402


@pytest.fixture(scope="module")
def study_db(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return make_db(tmp_path_factory.mktemp("db") / "study.sqlite",
                   {"p1": {"survey": SURVEY}, "p2": {"condition": "control", "seconds": 2.0, "survey": SURVEY}})


def export_result(db: Path, out: Path, capsys: pytest.CaptureFixture[str]) -> int:
    """``xcook export``: exit 0 or 1, the database left as it was, nothing outside ``out``; on 1 a
    located first line and nothing written; on 0 logs that read back and CSVs without formulas."""
    before = db.read_bytes()
    out.mkdir()
    (out / "keep.txt").write_text("mine")
    capsys.readouterr()
    code = main(["export", "--db", str(db), "--out", str(out)])
    err = capsys.readouterr().err
    assert code in (0, 1) and "Traceback" not in err, err
    assert db.read_bytes() == before
    assert sorted(p.name for p in db.parent.iterdir()) == sorted([db.name, out.name])
    event(f"export exit {code}")
    if code == 1:
        first = err.splitlines()[0]
        assert first.startswith(f"{db}: error: ") and len(first) < 700, err
        assert [p.name for p in out.iterdir()] == ["keep.txt"]
        return code
    for log in (out / "logs").iterdir():
        assert log.parent == out / "logs"
        L.read_log(log, strict=True)
    for name in ("surveys.csv", "training.csv"):
        assert formula_cells(out / name) == []
    return code


@fuzz(25)
@given(data=st.data())
def test_fuzz_study_databases(study_db: Path, data: st.DataObject, capsys: pytest.CaptureFixture[str]) -> None:
    """Bit flips, cut pages and random bytes in a study database: export reports them, never a
    traceback, and never writes into the database."""
    raw = bytearray(study_db.read_bytes())
    kind = data.draw(st.sampled_from(["flip", "cut", "random", "page"]))
    if kind == "flip":
        for _ in range(data.draw(st.integers(1, 20))):
            i = data.draw(st.integers(0, len(raw) - 1))
            raw[i] ^= 1 << data.draw(st.integers(0, 7))
    elif kind == "cut":
        raw = raw[:data.draw(st.integers(0, len(raw)))]
    elif kind == "random":
        raw = bytearray(data.draw(st.binary(max_size=5000)))
    else:
        page = data.draw(st.integers(0, len(raw) // 4096 - 1))
        raw[page * 4096:(page + 1) * 4096] = data.draw(st.binary(min_size=4096, max_size=4096))
    with tempfile.TemporaryDirectory() as d:
        db = Path(d) / "study.sqlite"
        db.write_bytes(bytes(raw))
        export_result(db, Path(d) / "out", capsys)


@fuzz(25)
@given(answers=st.one_of(json_values.map(dump), st.dictionaries(st.sampled_from(list(SURVEY) + ["x"]), json_values,
                                                                  max_size=6).map(lambda d: dump({**SURVEY, **d})),
                         texts),
       participant=texts, column=st.sampled_from(["participants", "record", "header", "seed", "outcome"]),
       value=json_values.map(dump) | texts)
def test_fuzz_survey_rows_and_session_rows(study_db: Path, answers: str, participant: str, column: str, value: str,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    """Any survey answers, any participant id, any value in a session's or a tick's column: export
    exits 0 or 1, names the database, keeps every file inside --out, writes no formula."""
    with tempfile.TemporaryDirectory() as d:
        db = Path(d) / "study.sqlite"
        db.write_bytes(study_db.read_bytes())
        change = {"participants": "UPDATE sessions SET participant = ? WHERE id = 1",
                  "record": "UPDATE ticks SET record = ? WHERE session = 2 AND tick = 3",
                  "header": "UPDATE sessions SET header = ? WHERE id = 2",
                  "seed": "UPDATE sessions SET seed = ? WHERE id = 1",
                  "outcome": "UPDATE sessions SET outcome = ? WHERE id = 1"}[column]
        import sqlite3

        con = sqlite3.connect(db)
        con.execute("UPDATE surveys SET answers = ? WHERE participant = 'p1'", (answers,))
        con.execute("UPDATE sessions SET participant = ? WHERE id = 2", (participant,))
        con.execute("UPDATE participants SET id = ? WHERE id = 'p2'", (participant,))
        con.execute("UPDATE surveys SET participant = ? WHERE participant = 'p2'", (participant,))
        con.execute(change, (value,))
        con.commit()
        con.close()
        sql(db, "PRAGMA journal_mode=DELETE")
        export_result(db, Path(d) / "out", capsys)


@fuzz(30)
@given(rows=st.lists(st.lists(texts | st.sampled_from(["1", "7", "8", "0", "", "p1", "p1", "'=p1", "mind"]),
                              min_size=0, max_size=8), max_size=6),
       head=st.sampled_from(["participant,condition,helpful,efficient,understood,trust", "participant,helpful",
                             "helpful,trust", ""]),
       raw=st.one_of(st.none(), st.binary(max_size=300)))
def test_fuzz_surveys_csv(rows: list[list[str]], head: str, raw: bytes | None) -> None:
    """surveys.csv as study analyze reads it: answers from 1 to 7 keyed by participant, or an error
    at a line of the file."""
    import csv as csv_

    from xcook.study.logs import read_surveys

    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "surveys.csv"
        if raw is None:
            buf = io.StringIO()
            buf.write(head + "\n")
            csv_.writer(buf, lineterminator="\n").writerows(rows)
            raw = buf.getvalue().encode()
        path.write_bytes(raw)
        try:
            got = read_surveys(path)
        except XcookError as err:
            assert all(d.span is not None and d.span.path == str(path) and d.span.line >= 1
                       for d in err.diagnostics), err
            return
        for row in got.values():
            assert all(1 <= v <= 7 for v in row.answers.values())
