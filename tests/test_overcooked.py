"""The Overcooked-AI importer: specs per layout, one log per trial, rows checked against the source."""

from __future__ import annotations

import ast
import io
import json
import tarfile
from pathlib import Path

import pandas as pd
import pytest

from xcook.cli import main
from xcook.compiler.pipeline import compile_file
from xcook.diagnostics import XcookError
from xcook.logs.overcooked import fetch
from xcook.logs.overcooked.importer import import_overcooked
from xcook.logs.schema import read_log

DATA = Path(__file__).parent / "data" / "overcooked"
SAMPLES = Path(__file__).parent / "corpus" / "overcooked"  # the samples overcooked_ai ships
FIXTURES = {
    "train_2019_sample.pickle": ("2019", "workerid_num"),
    "hh_2020_sample.csv": ("2020", "trial_id"),
    "hh_2019_json_sample.pickle": ("2020", "trial_id"),  # the later re-release: JSON states, trial_id
}
DIRS = {(0, -1): "up", (0, 1): "down", (1, 0): "right", (-1, 0): "left", (0, 0): "stay"}


def source_rows(path: Path) -> pd.DataFrame:
    return pd.read_csv(path) if path.suffix == ".csv" else pd.read_pickle(path)


def parse(text: str) -> object:
    try:
        return json.loads(text)
    except json.JSONDecodeError:
        return ast.literal_eval(text)


@pytest.mark.parametrize("name", list(FIXTURES))
def test_import_matches_the_source_rows(tmp_path: Path, name: str) -> None:
    schema, key = FIXTURES[name]
    res = import_overcooked(DATA / name, tmp_path)
    df = source_rows(DATA / name)
    trials = df.groupby(["layout_name", key], sort=False)
    assert len(res.logs) == trials.ngroups and res.ticks == len(df)
    assert {p.stem for p in res.specs} == set(df.layout_name)
    for spec in res.specs:
        compiled = compile_file(spec)
        assert {a.name for a in compiled.aog.agents} == {"p0", "p1"}
    for log_path in res.logs:
        log = read_log(log_path, strict=True)
        h = log.header
        assert h.source.kind == f"overcooked-{schema}" and h.source.file == name
        rows = df[(df.layout_name == h.source.layout) & (df[key].astype(str) == h.source.trial)]
        assert str(h.source.details[key]) == h.source.trial and len(rows) == len(log.ticks)
        events = 0
        for n, (tk, (_, row)) in enumerate(zip(log.ticks, rows.iterrows(), strict=True)):
            assert tk.tick == n and tk.source_step == int(row.cur_gameloop)
            state = parse(row.state)
            acts = parse(row.joint_action)
            for i, agent in enumerate(("p0", "p1")):
                p = state["players"][i]  # type: ignore[index]
                got = tk.agents[agent]
                x, y = p["position"]
                assert got.pos == (float(y), float(x))
                assert got.facing == (float(p["orientation"][1]), float(p["orientation"][0]))
                held = p.get("held_object")
                assert got.held == (held["name"] if held else None)
                a = acts[i]  # type: ignore[index]
                assert got.action == ("interact" if isinstance(a, str) else DIRS[tuple(a)])
                if got.event is not None:
                    events += 1
                    assert got.action == "interact"
                    fx, fy = x + p["orientation"][0], y + p["orientation"][1]
                    assert got.event.cell == (fy, fx)
                    symbol = parse(row.layout)[fy][fx]  # type: ignore[index]
                    if symbol in " 12":  # interacting with the floor does nothing
                        assert got.event.kind == "noop" and got.event.station_kind is None
                        continue
                    kind = {"O": "onion_dispenser", "T": "tomato_dispenser", "D": "dish_dispenser", "P": "pot",
                            "S": "serving", "X": "counter"}[symbol]
                    assert got.event.station_kind == kind
                    if got.event.kind == "pickup":
                        assert got.held is None and got.event.object is not None
                    if got.event.kind in ("put", "deliver", "drop"):
                        assert got.held is not None and got.event.object == got.held
        assert events > 0


def test_interaction_events_follow_the_held_objects(tmp_path: Path) -> None:
    res = import_overcooked(DATA / "train_2019_sample.pickle", tmp_path)
    log = read_log(next(p for p in res.logs if "cramped_room" in p.name))
    seq = [(tk.agents["p0"].event.kind, tk.agents["p0"].event.station_kind)  # type: ignore[union-attr]
           for tk in log.ticks if tk.agents["p0"].event and tk.agents["p0"].event.kind != "noop"]
    # the source: p0 fetches an onion at the dispenser and puts it into the pot, twice, first thing
    assert seq[:4] == [("pickup", "onion_dispenser"), ("put", "pot"), ("pickup", "onion_dispenser"), ("put", "pot")]
    for a, b in zip(log.ticks, log.ticks[1:], strict=False):
        ev = a.agents["p0"].event
        if ev is not None and ev.kind == "pickup":
            assert b.agents["p0"].held == ev.object


def test_forced_coordination_spec_passes_onions_over_the_counter(tmp_path: Path) -> None:
    import_overcooked(DATA / "train_2019_sample.pickle", tmp_path)
    aog = compile_file(tmp_path / "specs" / "random0.xcook").aog
    methods = {n.method for n in aog.nodes if getattr(n, "method", None)}
    assert "relay-onion" in methods and "fetch-onion" not in methods
    aog2 = compile_file(tmp_path / "specs" / "cramped_room.xcook").aog
    assert {"relay-onion", "fetch-onion"} <= {n.method for n in aog2.nodes if getattr(n, "method", None)}


def test_import_command_and_bad_input(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["import", "overcooked", str(DATA / "hh_2020_sample.csv"), "--out", str(tmp_path), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert len(out["logs"]) == 2 and out["ticks"] == 230
    bad = tmp_path / "bad.csv"
    bad.write_text("a,b\n1,2\n")
    assert main(["import", "overcooked", str(bad), "--out", str(tmp_path / "x")]) == 1
    assert "missing columns" in capsys.readouterr().err
    df = pd.read_csv(DATA / "hh_2020_sample.csv").iloc[:5]
    df.loc[3, "joint_action"] = "[[7, 7], [0, 0]]"
    df.to_csv(tmp_path / "row.csv", index=False)
    with pytest.raises(XcookError) as err:
        import_overcooked(tmp_path / "row.csv", tmp_path / "y")
    assert err.value.diagnostics[0].span is not None and err.value.diagnostics[0].span.line == 5


def fake_sdist(path: Path) -> None:
    with tarfile.open(path, "w:gz") as tar:
        for name, member in fetch.MEMBERS.items():
            data = f"fake {name}".encode()
            info = tarfile.TarInfo(member)
            info.size = len(data)
            tar.addfile(info, io.BytesIO(data))


def test_fetch_extracts_then_is_a_no_op(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                        capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.setenv("XCOOK_CACHE", str(tmp_path / "cache"))
    sdist = tmp_path / fetch.SDIST
    fake_sdist(sdist)
    assert main(["data", "fetch", "overcooked", "--sdist", str(sdist)]) == 0
    assert "fetched into" in capsys.readouterr().out
    where = tmp_path / "cache" / "overcooked"
    assert (where / "clean_train_trials.pickle").read_bytes() == b"fake clean_train_trials.pickle"
    sdist.unlink()  # a second fetch needs nothing
    assert main(["data", "fetch", "overcooked"]) == 0
    assert "already present" in capsys.readouterr().out


@pytest.mark.corpus
def test_upstream_samples_import(tmp_path: Path) -> None:
    for f in ("dummy_2020_hh_trials.csv", "dummy_2019_hh_trials_all.pickle"):
        res = import_overcooked(SAMPLES / f, tmp_path / f)
        assert len(res.logs) == 3
        for spec in res.specs:
            compile_file(spec)
