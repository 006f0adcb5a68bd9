"""Issue 27, item 1: every CSV cell xcook writes is safe for spreadsheets (OWASP's CSV injection:
text that starts with = + - @ tab or CR gets a leading quote; control characters are escaped),
numbers stay numbers, and every CSV writer goes through the one helper, xcook.csvfile."""

from __future__ import annotations

import csv
import json
import re
from pathlib import Path

import pytest

from tests.study_db import SURVEY, formula_cells, make_db
from xcook.cli import main
from xcook.csvfile import cell, csv_text, plain

ROOT = Path(__file__).resolve().parent.parent
SALAD = ROOT / "specs" / "salad.xcook"
ATTACKS = ["=cmd|' /C calc'!A0", "+SUM(1,2)", "@SUM(A1)", "\t=1+1", "\r=1+1", "-2+3", " =1", "\uff1d1+1",
           '=HYPERLINK("http://evil.example/?"&A1,"click")']


@pytest.mark.parametrize("text", ATTACKS)
def test_text_a_spreadsheet_would_run_gets_a_leading_quote(text: str) -> None:
    assert cell(text) == "'" + text
    assert plain(cell(text)) == text


@pytest.mark.parametrize("value", [-1.5, "-1.5", -3, "-3", "1e-05", "-1e-05", 0.0, "+2", 12345678901234567890])
def test_numbers_stay_numbers(value: object) -> None:
    assert cell(value) == str(value)


def test_control_characters_are_escaped_and_our_quote_is_kept_reversible() -> None:
    assert cell("a\x00b\x1bc\x7f\u2028d") == "a\\x00b\\x1bc\\x7f\\u2028d"
    assert cell("two\nlines\r\nand\ttab") == "two\nlines\r\nand\ttab"  # CSV quotes them; a spreadsheet shows text
    assert cell("'quoted") == "''quoted" and plain("''quoted") == "'quoted"
    assert plain("'plain") == "'plain"  # a quote xcook did not add stays
    assert (cell(None), cell(True), cell(False), cell(float("-inf"))) == ("", "true", "false", "'-inf")


def test_csv_text_neutralises_every_cell_the_header_too() -> None:
    text = csv_text(["=h", "n"], [["@x", -2.5], ["ok", None]])
    assert list(csv.reader(text.splitlines())) == [["'=h", "n"], ["'@x", "-2.5"], ["ok", ""]]


def test_every_csv_writer_goes_through_the_one_helper() -> None:
    offenders = []
    for path in sorted((ROOT / "xcook").rglob("*.py")):
        if path.name == "csvfile.py":
            continue
        text = path.read_text(encoding="utf-8")
        if re.search(r"csv\.writer|DictWriter|\.to_csv\(", text):
            offenders.append(str(path.relative_to(ROOT)))
    assert offenders == []


def _log_with(tmp: Path, name: str, **header: object) -> Path:
    """A run log of salad whose header fields are replaced (condition, participant)."""
    log = tmp / "run.jsonl"
    if not log.exists():
        assert main(["run", str(SALAD), "--seed", "3", "--condition", "mind", "--log", str(log)]) == 0
    lines = log.read_text().splitlines()
    h = json.loads(lines[0])
    h.update({k: v for k, v in header.items() if k != "participant"})
    if "participant" in header:
        h["source"] = {"kind": "study", "details": {"participant": header["participant"]}}
    out = tmp / "logs" / f"{name}.jsonl"
    out.parent.mkdir(exist_ok=True)
    out.write_text("\n".join([json.dumps(h), *lines[1:]]) + "\n")
    return out


def test_no_csv_any_command_writes_holds_a_formula(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """export (surveys.csv, training.csv, quiz.csv, participants.csv), study analyze (results.csv,
    explanations.csv), a simulated study and a sweep: participants' text and ids, and conditions from
    log headers, arrive as text."""
    db = make_db(tmp_path / "study.sqlite", {
        "@SUM(A1)": {"survey": {**SURVEY, "comments": "=cmd|' /C calc'!A0\x00\x1b"}},
        "+p2": {"survey": {**SURVEY, "comments": "\t=1+1"}, "condition": "control", "seconds": 2.0},
    })
    assert main(["export", "--db", str(db), "--out", str(tmp_path / "export")]) == 0
    surveys = list(csv.DictReader((tmp_path / "export" / "surveys.csv").open(newline="")))
    assert [r["comments"] for r in surveys] == ["'=cmd|' /C calc'!A0\\x00\\x1b", "'\t=1+1"]
    assert [r["participant"] for r in surveys] == ["'@SUM(A1)", "'+p2"]

    _log_with(tmp_path, "a", condition='=HYPERLINK("http://evil.example","x")', participant="-SUM(1)")
    _log_with(tmp_path, "b", condition="@cond", participant="=1+1")
    analysis = tmp_path / "analysis"
    assert main(["study", "analyze", "--logs", str(tmp_path / "logs"), "--out", str(analysis)]) == 0
    rows = list(csv.DictReader((analysis / "results.csv").open(newline="")))
    assert {r["condition"] for r in rows} == {"'@cond", "'=HYPERLINK(\"http://evil.example\",\"x\")"}
    assert {r["participant"] for r in rows} == {"'-SUM(1)", "'=1+1"}

    assert main(["study", str(SALAD), "--participants", "1", "--seed", "1", "--out", str(tmp_path / "sim"),
                 "--quiet", "--max-time", "20"]) == 0
    assert main(["study", "sweep", str(SALAD), "--vary", "tau=0.2,0.5", "--participants", "1", "--seed", "1",
                 "--out", str(tmp_path / "sweep"), "--quiet", "--max-time", "20"]) == 0
    capsys.readouterr()
    written = sorted(tmp_path.rglob("*.csv"))
    assert len(written) == 10, written  # export: surveys, training, quiz, participants
    for path in written:
        assert formula_cells(path) == [], path
    sweep = list(csv.DictReader((tmp_path / "sweep" / "sweep.csv").open(newline="")))
    assert all(float(r["value"]) in (0.2, 0.5) for r in sweep)  # numbers are still numbers
