"""The episode log format: round trip, streaming writer, and bad lines reported by line number."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from xcook.cli import main
from xcook.diagnostics import Kind, XcookError
from xcook.logs import schema as L


def header() -> L.Header:
    return L.Header(spec="x.xcook", agents=[L.AgentInfo(name="human", role="human"), L.AgentInfo(name="robot")],
                    tick=0.1, source=L.Source(kind="test", file="src.csv", trial="7", details={"trial_id": "7"}))


def tick(i: int, x: float = 1.0) -> L.Tick:
    return L.Tick(tick=i, t=round(i * 0.1, 3), source_step=i + 1, agents={
        "human": L.AgentState(pos=(x, 2.5), facing=(0.0, 1.0), held="onion" if i % 2 else None, action="move"),
        "robot": L.AgentState(pos=(3.0, 3.0), event=L.Interaction(kind="pickup", station="pot1", station_kind="pot",
                                                                  cell=(0, 2), object="soup")),
    })


def test_round_trip(tmp_path: Path) -> None:
    path = tmp_path / "a.jsonl"
    msg = L.Message(tick=1, t=0.1, sender="robot", receiver="human", level=1, text="hello", trigger="mind")
    out = L.Outcome(tick=2, t=0.2, success=True, order_times=[0.2])
    L.write_log(path, header(), [tick(0), tick(1), msg, tick(2), out])
    log = L.read_log(path, strict=True)
    assert log.header == header()
    assert log.ticks == [tick(0), tick(1), tick(2)]
    assert log.messages == [msg] and log.outcome == out and log.skipped == 0
    assert list(log.records()) == [tick(0), tick(1), msg, tick(2), out]
    first = json.loads(path.read_text().splitlines()[0])
    assert first["record"] == "header" and first["format"] == "xcook-log" and first["version"] == L.VERSION


@settings(max_examples=30, deadline=None)
@given(st.lists(st.floats(min_value=-50, max_value=50, allow_nan=False), min_size=1, max_size=20))
def test_positions_are_continuous_floats(xs: list[float]) -> None:
    lines = [L.dumps(header())] + [L.dumps(tick(i, x)) for i, x in enumerate(xs)]
    log = L.parse_log(lines, strict=True)
    assert [t.agents["human"].pos[0] for t in log.ticks] == xs


def test_writer_leaves_nothing_when_the_block_fails(tmp_path: Path) -> None:
    path = tmp_path / "b.jsonl"
    with pytest.raises(RuntimeError):
        with L.LogWriter(path, header()) as w:
            w.write(tick(0))
            raise RuntimeError("boom")
    assert not path.exists() and list(tmp_path.iterdir()) == []


def test_writer_refuses_out_of_order_ticks_and_unknown_agents(tmp_path: Path) -> None:
    with L.LogWriter(tmp_path / "c.jsonl", header()) as w:
        w.write(tick(3))
        with pytest.raises(ValueError, match="after tick 3"):
            w.write(tick(2))
        with pytest.raises(ValueError, match="not in the header"):
            w.write(L.Tick(tick=4, t=0.4, agents={"ghost": L.AgentState(pos=(0, 0))}))


BAD = [
    ("{not json", "not valid JSON"),
    ('["a list"]', "must be a JSON object"),
    ('{"record": "frame", "tick": 5}', "unknown record kind 'frame'"),
    ('{"record": "tick", "tick": 9, "t": 0.9, "agents": {"human": {"pos": "here"}}}', "agents.human.pos"),
    ('{"record": "tick", "tick": 0, "t": 0.0, "agents": {}}', "not after the previous tick 1"),
    ('{"record": "tick", "tick": 7, "t": 0.7, "agents": {"ghost": {"pos": [0, 0]}}}',
     "not declared in the header: ghost"),
]


@pytest.mark.parametrize(("line", "what"), BAD)
def test_bad_line_is_skipped_and_counted_or_stops_in_strict_mode(tmp_path: Path, line: str, what: str) -> None:
    path = tmp_path / "bad.jsonl"
    good = [L.dumps(header()), L.dumps(tick(0)), L.dumps(tick(1))]
    path.write_text("\n".join([*good, line, L.dumps(tick(2))]) + "\n")
    log = L.read_log(path)
    assert [t.tick for t in log.ticks] == [0, 1, 2]
    assert log.skipped == 1 and log.problems[0].line == 4 and what in log.problems[0].message
    with pytest.raises(XcookError) as err:
        L.read_log(path, strict=True)
    d = err.value.diagnostics[0]
    assert d.kind == Kind.BAD_LOG and d.span is not None and d.span.line == 4 and what in d.message


@pytest.mark.parametrize(("text", "what"), [
    ("", "no header"),
    ('{"record": "tick", "tick": 0, "t": 0, "agents": {}}', "must be the header"),
    ('{"record": "header", "format": "other", "version": 1}', "not an xcook log"),
    ('{"record": "header", "format": "xcook-log", "version": 99, "agents": [], "tick": 0.1}',
     "unsupported log version 99"),
    ('{"record": "header", "format": "xcook-log", "version": 1, "agents": [{"name": "a"}], "tick": -1}',
     "bad header: tick"),
])
def test_bad_header_is_always_an_error(tmp_path: Path, text: str, what: str) -> None:
    path = tmp_path / "h.jsonl"
    path.write_text(text + "\n")
    with pytest.raises(XcookError) as err:
        L.read_log(path)
    assert err.value.kinds == [Kind.BAD_LOG] and what in err.value.diagnostics[0].message


def test_commands_warn_about_skipped_lines_and_strict_fails(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from xcook.logs.overcooked.importer import import_overcooked

    data = Path(__file__).parent / "data" / "overcooked" / "hh_2019_json_sample.pickle"
    res = import_overcooked(data, tmp_path / "imp")
    log = res.logs[0]
    lines = log.read_text().splitlines()
    lines.insert(5, "garbage")
    log.write_text("\n".join(lines) + "\n")
    assert main(["replay", str(res.specs[0]), str(log), "--policy", "control"]) == 0
    err = capsys.readouterr().err
    assert f"{log}:6: warning: skipped: not valid JSON" in err and "skipped 1 bad record" in err
    assert main(["replay", str(res.specs[0]), str(log), "--strict"]) == 1
    assert f"{log}:6:1: error: not valid JSON" in capsys.readouterr().err
