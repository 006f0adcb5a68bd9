"""Issue 27, item 4: model files (xcook-model/2) and populations are read as strictly as --params:
strict types, no duplicate keys, counts and weights non-negative, factors and probabilities in
range, known contexts, bounded sizes; a bad file is one located error and exit 1 in every command
that reads it (run, serve, study, study sweep), never a traceback or a silently different model."""

from __future__ import annotations

import copy
import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from xcook.cli import main

ROOT = Path(__file__).resolve().parent.parent
SALAD = str(ROOT / "specs" / "salad.xcook")
MODEL = json.loads((ROOT / "models" / "overcooked-2019-train.json").read_text())


def run(capsys: pytest.CaptureFixture[str], *argv: str | Path) -> tuple[int, str]:
    try:
        code = main([str(a) for a in argv])
    except SystemExit as exit_:
        code = int(exit_.code or 0)
    err = capsys.readouterr().err
    assert "Traceback" not in err
    return code, err


def changed(path: list[str | int], value: Any) -> dict[str, Any]:
    doc = copy.deepcopy(MODEL)
    where = doc
    for key in path[:-1]:
        where = where[key]
    where[path[-1]] = value
    return doc


ROOM = ["layouts", "cramped_room"]
BAD_MODELS = {
    "negative count": (changed([*ROOM, "target_counts", "pot"], -5.0), "target_counts.pot: Input should be greater"),
    "negative weight": (changed([*ROOM, "template_weights", "fetch-onion[onion-dispenser>pot1]"], -1.0),
                        "Input should be greater than or equal to 0"),
    "negative transition count": (changed([*ROOM, "transitions", 0, "counts", "pot"], -2.0),
                                  "transitions.0.counts.pot: Input should be greater"),
    "blocked_by 7": (changed([*ROOM, "blocked_by", "pick"], 7), "blocked_by.pick: Input should be less than or equal"),
    "version true": (changed(["version"], True), "version True is not supported"),
    "all-zero counts": (changed([*ROOM, "target_counts"], dict.fromkeys(MODEL["layouts"]["cramped_room"]["kinds"],
                                                                        0.0)), "target_counts: every count is 0"),
    "all-zero transition": (changed([*ROOM, "transitions", 3, "counts"], {"pot": 0.0}),
                            "transitions.3.counts: every count is 0"),
    "unknown context": (changed([*ROOM, "context"], ["held", "mood"]), "context: unknown variable 'mood'"),
    "context longer than the tables'": (changed([*ROOM, "context"], ["held"]), "1 variables (held)"),
    "count as text": (changed([*ROOM, "target_counts", "pot"], "9045"),
                      "target_counts.pot: Input should be a valid number"),
    "count true": (changed([*ROOM, "ticks"], True), "ticks: Input should be a valid integer"),
    "unknown kind": (changed([*ROOM, "target_counts", "fridge"], 1.0), "'fridge' is not one of the kinds"),
    "too many kinds": (changed([*ROOM, "kinds"], [f"k{i}" for i in range(300)]), "kinds: List should have at most 256"),
}


@pytest.mark.parametrize("name", sorted(BAD_MODELS))
def test_bad_model_files_are_refused_at_their_place(name: str, tmp_path: Path,
                                                    capsys: pytest.CaptureFixture[str]) -> None:
    doc, message = BAD_MODELS[name]
    model = tmp_path / "model.json"
    model.write_text(json.dumps(doc, indent=1))
    code, err = run(capsys, "run", SALAD, "--model", model)
    assert code == 1, err
    assert err.startswith(f"{model}:") and ": error: " in err and message in err, err


def test_serve_refuses_a_bad_model_before_it_opens_the_database(tmp_path: Path,
                                                                capsys: pytest.CaptureFixture[str]) -> None:
    for name in ("unknown context", "all-zero counts", "blocked_by 7"):
        model = tmp_path / "model.json"
        model.write_text(json.dumps(BAD_MODELS[name][0]))
        code, err = run(capsys, "serve", SALAD, "--db", tmp_path / "study.sqlite", "--model", model, "--port", "1")
        assert code == 1 and err.startswith(f"{model}:"), err
        assert not (tmp_path / "study.sqlite").exists()


def test_duplicate_keys_are_refused_in_models_parameters_and_populations(tmp_path: Path,
                                                                          capsys: pytest.CaptureFixture[str]) -> None:
    text = json.dumps(MODEL, indent=1).replace('"blocked": 0.3,', '"blocked": 0.3, "blocked": 0.9,', 1)
    model = tmp_path / "model.json"
    model.write_text(text)
    line = text[:text.index('"blocked": 0.9')].count("\n") + 1
    code, err = run(capsys, "run", SALAD, "--model", model)
    assert code == 1 and err.startswith(f"{model}:{line}:") and "the key 'blocked' is given twice" in err, err
    params = tmp_path / "params.json"
    params.write_text('{"tau": 0.3,\n "tau": 0.9}')
    code, err = run(capsys, "run", SALAD, "--params", params)
    assert code == 1 and err.startswith(f"{params}:2:2: error:") and "'tau' is given twice" in err, err
    pop = tmp_path / "pop.json"
    pop.write_text('{"knowledge": 0.4, "errors": {"order": 1, "order": 2}}')
    code, err = run(capsys, "study", SALAD, "--participants", "1", "--out", tmp_path / "o", "--population", pop)
    assert code == 1 and err.startswith(f"{pop}:1:") and "'order' is given twice" in err, err


BAD_POPULATIONS = {
    '{"knowledge": "0.4"}': "knowledge: Input should be a valid number",
    '{"knowledge": true}': "knowledge: Input should be a valid number",
    '{"rationality_spread": 1000}': "rationality_spread: Input should be less than or equal to 3",
    '{"rationality": 1e300}': "rationality: Input should be less than or equal to 100",
    '{"retention_a": 1e308, "retention_b": 1e-300}': "retention_a: Input should be less than or equal to 1000",
    '{"patience_max": 1e308}': "patience_max: Input should be less than or equal to 3600",
    '{"speed_sd": 50}': "speed_sd: Input should be less than or equal to 1",
    '{"errors": {"order": 1e309}}': "errors.order: Input should be a finite number",
    '{"errors": {"order": "1"}}': "errors.order: Input should be a valid number",
}


@pytest.mark.parametrize("text", sorted(BAD_POPULATIONS))
def test_populations_are_strict_and_bounded(text: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    pop = tmp_path / "pop.json"
    pop.write_text(text)
    code, err = run(capsys, "study", SALAD, "--participants", "1", "--out", tmp_path / "o", "--population", pop,
                    "--quiet")
    assert code == 1 and err.startswith(f"{pop}:1:") and BAD_POPULATIONS[text] in err, err
    assert not (tmp_path / "o").exists()


def test_a_sweep_cannot_vary_the_population_out_of_its_bounds(tmp_path: Path,
                                                              capsys: pytest.CaptureFixture[str]) -> None:
    code, err = run(capsys, "study", "sweep", SALAD, "--vary", "population.rationality_spread=0.3,1000",
                    "--participants", "1", "--out", tmp_path / "o", "--quiet")
    assert code == 1 and "rationality_spread = 1000: Input should be less than or equal to 3" in err, err


def _limited(argv: list[str], megabytes: int = 1024) -> subprocess.CompletedProcess[str]:
    code = (f"import resource, sys; resource.setrlimit(resource.RLIMIT_AS, ({megabytes << 20}, {megabytes << 20}));"
            f"from xcook.cli import main; sys.exit(main({argv!r}))")
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600,
                          env={**os.environ, "PYTHONPATH": str(ROOT)})


def _padded(path: Path, megabytes: float) -> Path:
    """The shipped model with one layout's transition table grown to about ``megabytes`` (every
    entry valid: many contexts of one layout, as a model fitted on a large kitchen might have)."""
    doc = copy.deepcopy(MODEL)
    room = doc["layouts"]["cramped_room"]
    entry = len(json.dumps({"context": ["held-00000", "last-00000"], "counts": dict.fromkeys(room["kinds"], 1.5)},
                           separators=(",", ":")))
    room["transitions"] += [{"context": [f"held-{i:05d}", f"last-{i:05d}"], "counts": dict.fromkeys(room["kinds"], 1.5)}
                            for i in range(int(megabytes * (1 << 20) / (entry + 1)))]
    path.write_text(json.dumps(doc, separators=(",", ":")))
    return path


def test_a_model_near_the_size_limit_loads_in_bounded_memory(tmp_path: Path) -> None:
    """63 MB (under the old 64 MB limit) took 1.9 GB: the limit is 8 MB, and a valid model just under
    it loads within 1 GB of address space; the 63 MB one is refused before it is read."""
    big = _padded(tmp_path / "big.json", 63)
    got = _limited(["run", SALAD, "--model", str(big)])
    assert got.returncode == 1 and got.stderr.startswith(f"{big}: error: the file is larger than the model size "
                                                         "limit of 8 MB"), got.stderr[-2000:]
    near = _padded(tmp_path / "near.json", 7.5)
    assert 7 << 20 < near.stat().st_size < 8 << 20
    got = _limited(["run", SALAD, "--model", str(near), "--condition", "control"])
    assert got.returncode == 0, got.stderr[-2000:]
