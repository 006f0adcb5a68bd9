"""Logs xcook writes it can read back, and bad records cost one line each (issue 11, items 3, 5, 7)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from xcook.diagnostics import Kind, XcookError
from xcook.logs import schema as L

SEPARATORS = ["\u2028", "\u2029", "\u0085", "\x0b", "\x0c", "\x1c", "\x1d", "\x1e", "\r"]


def header(**kw: object) -> L.Header:
    base: dict[str, object] = {"spec": "x.xcook", "tick": 0.1,
                               "agents": [L.AgentInfo(name="human", role="human"), L.AgentInfo(name="robot")]}
    return L.Header(**{**base, **kw})  # type: ignore[arg-type]


def tick(i: int, t: float | None = None, held: str | None = None) -> L.Tick:
    return L.Tick(tick=i, t=round(i * 0.1, 3) if t is None else t, agents={
        "human": L.AgentState(pos=(1.0, 1.0), held=held), "robot": L.AgentState(pos=(1.0, 2.0))})


def lines_of(*records: L.Header | L.Tick | L.Message | L.Outcome) -> list[str]:
    return [L.dumps(r) for r in records]


def write(path: Path, lines: list[str]) -> Path:
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


@pytest.mark.parametrize("sep", SEPARATORS)
def test_line_separators_in_names_round_trip(tmp_path: Path, sep: str) -> None:
    name = f"spec{sep}name.xcook"
    h = header(spec=name, layout=L.LayoutInfo(name=f"kitchen{sep}1"))
    path = tmp_path / "a.jsonl"
    L.write_log(path, h, [tick(0, held=f"on{sep}ion"), tick(1)])
    text = path.read_text(encoding="utf-8")
    assert text.count("\n") == 3 and sep not in text.replace("\n", "")  # escaped: one record per line
    log = L.read_log(path, strict=True)
    assert log.header.spec == name and log.ticks[0].agents["human"].held == f"on{sep}ion" and log.skipped == 0


def test_raw_separators_inside_strings_are_text_to_the_reader(tmp_path: Path) -> None:
    """Another program may write U+2028 raw inside a JSON string (valid JSON): still one line."""
    lines = lines_of(header(), tick(0), tick(1))
    lines[1] = lines[1].replace("}}}", '}},"extra":{"note":"a\u2028b\u0085c"}}')
    log = L.read_log(write(tmp_path / "r.jsonl", lines), strict=True)
    assert log.ticks[0].extra == {"note": "a\u2028b\u0085c"} and len(log.ticks) == 2


def test_nan_and_infinity_are_never_written(tmp_path: Path) -> None:
    for value in (float("nan"), float("inf"), [1.0, {"x": -float("inf")}]):
        with pytest.raises(ValueError, match="not JSON"):
            L.Tick(tick=0, t=0.0, agents={}, extra={"score": value})
    with pytest.raises(ValueError):
        L.Tick(tick=0, t=float("inf"), agents={})
    bad = L.Tick.model_construct(tick=0, t=float("nan"), agents={})  # built without validation
    with pytest.raises(ValueError, match="not JSON"):
        L.write_log(tmp_path / "n.jsonl", header(), [bad])
    assert not (tmp_path / "n.jsonl").exists() and list(tmp_path.iterdir()) == []


def test_a_huge_tick_is_one_bad_line_and_strict_blames_it(tmp_path: Path) -> None:
    lines = lines_of(header(), *[tick(i) for i in range(3)])
    lines.append(L.dumps(tick(3)).replace('"tick":3', f'"tick":{10**30}'))
    lines += lines_of(*[tick(i) for i in range(4, 620)])
    path = write(tmp_path / "h.jsonl", lines)
    log = L.read_log(path)
    assert len(log.ticks) == 619 and [p.line for p in log.problems] == [5]
    assert f"less than or equal to {L.MAX_TICK}" in log.problems[0].message
    with pytest.raises(XcookError) as err:
        L.read_log(path, strict=True)
    assert err.value.diagnostics[0].span is not None and err.value.diagnostics[0].span.line == 5


def test_a_tick_far_ahead_but_in_range_costs_one_line(tmp_path: Path) -> None:
    lines = lines_of(header(), tick(0), tick(1), tick(2))
    lines.append(L.dumps(tick(3)).replace('"tick":3', '"tick":999999'))
    lines += lines_of(*[tick(i) for i in range(4, 50)])
    path = write(tmp_path / "far.jsonl", lines)
    log = L.read_log(path)
    assert [p.line for p in log.problems] == [5] and "tick 999999 is not after the previous tick 2" in \
        log.problems[0].message and len(log.ticks) == 49
    with pytest.raises(XcookError) as err:
        L.read_log(path, strict=True)
    assert err.value.diagnostics[0].span is not None and err.value.diagnostics[0].span.line == 5


def test_time_going_backwards_is_located(tmp_path: Path) -> None:
    lines = lines_of(header(), tick(0), tick(1), tick(2, t=0.05), tick(3), tick(4))
    log = L.read_log(write(tmp_path / "t.jsonl", lines))
    assert [p.line for p in log.problems] == [4] and "t = 0.05 goes back in time" in log.problems[0].message
    assert [t.tick for t in log.ticks] == [0, 1, 3, 4]


def test_one_invalid_utf8_byte_skips_that_line_only(tmp_path: Path) -> None:
    lines = lines_of(header(), tick(0), tick(1), tick(2))
    data = "\n".join(lines).encode("utf-8").replace(b'"tick":1,', b'"tick":1,"x":"\xff",')
    path = tmp_path / "u.jsonl"
    path.write_bytes(data + b"\n")
    log = L.read_log(path)
    assert [t.tick for t in log.ticks] == [0, 2] and [p.line for p in log.problems] == [3]
    assert "not UTF-8 text: byte 0xff at column" in log.problems[0].message
    with pytest.raises(XcookError) as err:
        L.read_log(path, strict=True)
    assert err.value.diagnostics[0].span is not None and err.value.diagnostics[0].span.line == 3
    path.write_bytes(b"\xfe" + data)
    with pytest.raises(XcookError, match="not UTF-8 text: byte 0xfe at column 1"):
        L.read_log(path)


BAD_HEADERS = [
    ({"agents": [{"name": "a"}, {"name": "a"}]}, "agent 'a' is declared twice"),
    ({"agents": [{"name": "a", "speed": 0}]}, "agents.0.speed"),
    ({"agents": [{"name": "a", "speed": "NaN"}]}, "NaN is not a JSON number"),
    ({"agents": [{"name": "a", "speed": 1e300}]}, "agents.0.speed"),
    ({"agents": [{"name": "a", "start": [1, 9]}], "layout": {"rows": ["  ", "  "]}},
     "start [1.0, 9.0] is off the grid"),
    ({"agents": []}, "agents"),
    ({"agents": [{"name": "a"}], "tick": 1e-300}, "tick: Input should be greater than or equal to 0.0001"),
    ({"agents": [{"name": "a"}], "meta": {"plan": {"agents": ["a"]}}}, "meta.plan is not a schedule"),
    ({"agents": [{"name": "a"}], "meta": {"plan": {"parse_graph": 5}}}, "meta.plan is not a schedule"),
    ({"agents": [{"name": "a"}], "layout": {"rows": ["  "], "stations": {"pot": [[3, 0]]}}},
     "station 'pot': cell [3, 0] is not on the 1x2 grid"),
    ({"agents": [{"name": "a"}], "seed": 10**30}, "seed"),
]


@pytest.mark.parametrize(("fields", "what"), BAD_HEADERS)
def test_bad_headers_are_located_errors(tmp_path: Path, fields: dict[str, object], what: str) -> None:
    data = {"record": "header", "format": "xcook-log", "version": 1, "tick": 0.1, **fields}
    text = json.dumps(data).replace('"NaN"', "NaN")
    path = tmp_path / "h.jsonl"
    path.write_text(text + "\n")
    with pytest.raises(XcookError) as err:
        L.read_log(path)
    d = err.value.diagnostics[0]
    assert d.kind == Kind.BAD_LOG and d.span is not None and d.span.line == 1 and what in d.message, d.message


BAD_TICKS = [
    ('{"record":"tick","tick":5,"t":0.5,"agents":{"human":{"pos":[NaN,1]}}}', "NaN is not a JSON number"),
    ('{"record":"tick","tick":5,"t":0.5,"agents":{"human":{"pos":[1e309,1]}}}', "finite number"),
    ('{"record":"tick","tick":5,"t":Infinity,"agents":{}}', "Infinity is not a JSON number"),
    ('{"record":"tick","tick":5,"t":0.5,"agents":{"human":{"pos":[40,1]}}}', "off the 3x4 grid"),
    ('{"record":"tick","tick":5,"t":0.5,"agents":{"human":{"pos":[-0.6,1]}}}', "off the 3x4 grid"),
    ('{"record":"tick","tick":1e-300,"t":0.5,"agents":{}}', "tick"),
    ('{"record":"tick","tick":5,"t":0.5,"agents":{},"extra":' + "[" * 100000 + "]" * 100000 + "}",
     "nested too deeply"),
    ('{"record":"tick","tick":' + "9" * 5000 + ',"t":0.5,"agents":{}}', "not valid JSON"),
    ('{"record":"message","tick":5,"t":0.5,"text":"x","level":7}', "level"),
]


@pytest.mark.parametrize(("line", "what"), BAD_TICKS)
def test_bad_records_are_one_located_line(tmp_path: Path, line: str, what: str) -> None:
    h = header(layout=L.LayoutInfo(rows=["XXXX", "X  X", "XXXX"]))
    lines = lines_of(h, tick(0), tick(1)) + [line] + lines_of(tick(2), tick(6))
    path = write(tmp_path / "b.jsonl", lines)
    log = L.read_log(path)
    assert [t.tick for t in log.ticks] == [0, 1, 2, 6]
    assert [p.line for p in log.problems] == [4] and what in log.problems[0].message, log.problems
    assert len(log.problems[0].message) < 400


def test_the_writer_refuses_what_the_reader_would_skip(tmp_path: Path) -> None:
    h = header(layout=L.LayoutInfo(rows=["XXXX", "X  X", "XXXX"]))
    with pytest.raises(ValueError, match="is before t = 0.5"):
        with L.LogWriter(tmp_path / "w.jsonl", h) as w:
            w.write(tick(0, t=0.5))
            w.write(tick(1, t=0.2))
    off = L.Tick(tick=0, t=0.0, agents={"human": L.AgentState(pos=(9.0, 1.0))})
    with pytest.raises(ValueError, match="'human' at \\[9.0, 1.0\\] is off the grid"):
        L.write_log(tmp_path / "w.jsonl", h, [off])
    assert list(tmp_path.iterdir()) == []
