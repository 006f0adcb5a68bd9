"""Replaying a log checks that it belongs to the spec (issue 11, items 7, 8 and 12)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from xcook.cli import main
from xcook.compiler.pipeline import compile_file
from xcook.logs.match import aog_digest
from xcook.logs.schema import read_log

MINI = Path(__file__).parent / "data" / "mini.xcook"
SPECS = Path(__file__).parents[1] / "specs"
CSV = Path(__file__).parent / "data" / "overcooked" / "hh_2020_sample.csv"


@pytest.fixture(scope="module")
def mini_log(tmp_path_factory: pytest.TempPathFactory) -> Path:
    log = tmp_path_factory.mktemp("run") / "mini.jsonl"
    assert main(["run", str(MINI), "--log", str(log), "--json"]) == 0
    return log


def replay(spec: Path | str, log: Path | str, capsys: pytest.CaptureFixture[str], *extra: str) -> tuple[int, str]:
    capsys.readouterr()
    code = main(["replay", str(spec), str(log), "--policy", "control", *extra])
    return code, capsys.readouterr().err


def edit_header(src: Path, dst: Path, change: dict[str, object]) -> Path:
    lines = src.read_text().split("\n")
    header = json.loads(lines[0])
    header.update(change)
    dst.write_text("\n".join([json.dumps(header), *lines[1:]]))
    return dst


def test_the_header_names_the_spec_and_its_aog_hash(mini_log: Path) -> None:
    h = read_log(mini_log, strict=True).header
    assert h.spec == str(MINI) and h.aog == aog_digest(compile_file(MINI).aog)
    assert h.aog.startswith("sha256:") and len(h.aog) == 7 + 64


def test_a_log_of_another_spec_is_refused_with_what_differs(mini_log: Path,
                                                             capsys: pytest.CaptureFixture[str]) -> None:
    code, err = replay(SPECS / "apple_juice.xcook", mini_log, capsys)
    assert code == 1 and "Traceback" not in err
    assert f"{mini_log}: error: the log does not match the spec {SPECS / 'apple_juice.xcook'}" in err
    assert "the layout differs" in err and "stations counter, shelf" in err and "the AoG hashes differ" in err


def test_a_salad_log_on_apple_juice_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    log = tmp_path / "salad.jsonl"
    assert main(["run", str(SPECS / "salad.xcook"), "--log", str(log), "--json"]) == 0
    code, err = replay(SPECS / "apple_juice.xcook", log, capsys)
    assert code == 1 and "does not match the spec" in err and "Traceback" not in err
    assert replay(SPECS / "salad.yaml", log, capsys)[0] == 0  # the same recipe in YAML: the same AoG


def test_an_imported_log_on_apple_juice_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["import", "overcooked", str(CSV), "--out", str(tmp_path)]) == 0
    log = sorted((tmp_path / "logs").iterdir())[0]
    code, err = replay(SPECS / "apple_juice.xcook", log, capsys)
    assert code == 1 and "agents p0, p1 of the log are not agents of the spec" in err
    spec = tmp_path / "specs" / (read_log(log).header.spec or "")
    assert replay(spec, log, capsys)[0] == 0


def test_an_edited_spec_is_a_warning(mini_log: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    edited = tmp_path / "mini.xcook"
    edited.write_text(MINI.read_text().replace(":duration 1.0\n", ":duration 1.5\n"))
    code, err = replay(edited, mini_log, capsys)
    assert code == 0 and "warning: the log was recorded on another version of" in err


@pytest.mark.parametrize(("change", "what"), [
    ({"agents": [{"name": "alice", "role": "human"}, {"name": "robot", "role": "robot"}]},
     "agents not declared in the header: human"),  # renamed agents: every tick is skipped
    ({"agents": []}, "bad header: agents"),
    ({"agents": [{"name": "human"}, {"name": "human"}]}, "agent 'human' is declared twice"),
    ({"tick": 1e-300}, "bad header: tick"),
    ({"meta": {"plan": {"agents": {"human": [{"start": 1}]}}}}, "meta.plan is not a schedule"),
    ({"meta": {"plan": {"agents": "human"}}}, "meta.plan is not a schedule"),
    ({"layout": {"name": "mini-1", "rows": ["XXSXX", "X   C", "XXXXX", "XXXXX"], "stations": {}}},
     "the layout differs: 4x5 cells in the log, 3x5 in the spec"),
])
def test_bad_headers_are_located_errors_not_tracebacks(mini_log: Path, tmp_path: Path,
                                                       capsys: pytest.CaptureFixture[str],
                                                       change: dict[str, object], what: str) -> None:
    code, err = replay(MINI, edit_header(mini_log, tmp_path / "bad.jsonl", change), capsys)
    assert code == 1 and what in err and "Traceback" not in err, err


def test_no_records_for_the_replayed_player(mini_log: Path, tmp_path: Path,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    lines = mini_log.read_text().split("\n")
    out = [lines[0]]
    for line in lines[1:]:
        if line.startswith('{"record":"tick"'):
            rec = json.loads(line)
            rec["agents"].pop("human")
            line = json.dumps(rec)
        out.append(line)
    log = tmp_path / "nohuman.jsonl"
    log.write_text("\n".join(out))
    code, err = replay(MINI, log, capsys)
    assert code == 1 and "no tick of the log records agent 'human'" in err
    code, err = replay(MINI, mini_log, capsys, "--player", "ghost")
    assert code == 1 and "no agent 'ghost' in the log" in err


@pytest.mark.parametrize(("old", "new", "what"), [
    ('"pos":[1.0,3.0]', '"pos":[NaN,3.0]', "NaN is not a JSON number"),
    ('"pos":[1.0,3.0]', '"pos":[1e400,3.0]', "finite number"),
    ('"pos":[1.0,3.0]', '"pos":[7.0,3.0]', "off the 3x5 grid"),
    ('"tick":3,', '"tick":1e-300,', "bad tick record: tick"),
    ('"tick":3,', f'"tick":{10**30},', "bad tick record: tick"),
])
def test_bad_ticks_are_skipped_in_replay_and_strict_names_the_line(
        mini_log: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str], old: str, new: str, what: str) -> None:
    lines = mini_log.read_text().split("\n")
    n = next(i for i, line in enumerate(lines) if line.startswith('{"record":"tick","tick":3,'))
    assert old in lines[n]
    lines[n] = lines[n].replace(old, new, 1)
    log = tmp_path / "bad.jsonl"
    log.write_text("\n".join(lines))
    code, err = replay(MINI, log, capsys)
    assert code == 0 and f"{log}:{n + 1}: warning: skipped: " in err and what in err, err
    code, err = replay(MINI, log, capsys, "--strict")
    assert code == 1 and f"{log}:{n + 1}:1: error: " in err and what in err and "Traceback" not in err


def test_evaluate_refuses_a_log_of_another_spec(mini_log: Path, tmp_path: Path,
                                                capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "specs").mkdir()
    (tmp_path / "logs").mkdir()
    (tmp_path / "specs" / "apple_juice.xcook").write_text((SPECS / "apple_juice.xcook").read_text())
    edit_header(mini_log, tmp_path / "logs" / "x.jsonl", {"spec": "apple_juice.xcook"})
    capsys.readouterr()
    assert main(["evaluate", "--specs", str(tmp_path / "specs"), "--logs", str(tmp_path / "logs")]) == 1
    err = capsys.readouterr().err
    assert "x.jsonl: error: the log does not match the spec" in err and "the layout differs" in err
