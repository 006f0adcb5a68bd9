"""The mind model file (xcook-model/2): written by fit, read strictly, the same numbers in replay and evaluate."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from xcook.cli import main
from xcook.diagnostics import XcookError
from xcook.evaluation.evaluate import all_tracks, load_logs, logs_by_key
from xcook.evaluation.model import LayoutTables, Model, load_model, save_model
from xcook.evaluation.replay import load_aog, model_predictor
from xcook.logs.overcooked.importer import import_overcooked
from xcook.runtime.params import Params

DATA = Path(__file__).resolve().parent / "data" / "overcooked"


@pytest.fixture(scope="module")
def fitted(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    root = tmp_path_factory.mktemp("model")
    import_overcooked(DATA / "train_2019_sample.pickle", root)
    out = root / "model.json"
    start = root / "start.json"
    start.write_text('{"evidence": "progress", "off_task": 0.1}')
    assert main(["fit", "--specs", str(root / "specs"), "--logs", str(root / "logs"), "--params", str(start),
                 "--no-search", "--folds", "0", "-o", str(out)]) == 0
    return root, out


def test_replay_with_a_model_gives_the_probabilities_evaluate_scores(
        fitted: tuple[Path, Path], capsys: pytest.CaptureFixture[str]) -> None:
    root, fitted_out = fitted
    # and with the habits and the calibration step on (the fixture's two trials are too few to fit them)
    tuned = root / "tuned.json"
    base = load_model(fitted_out)
    save_model(base.model_copy(update={"layouts": {lay: t.model_copy(update={"habit_strength": 2.0, "sharpness": 0.7})
                                                   for lay, t in base.layouts.items()}}), tuned)
    logs = load_logs(root / "logs", quiet=True)
    by_name = logs_by_key(logs)
    tracks = all_tracks(logs)
    aogs = {tr.layout: load_aog(root / "specs" / f"{tr.layout}.xcook") for tr in tracks}
    compared = 0
    predicted = []
    for out in (fitted_out, tuned):
        model = load_model(out)
        mind = model_predictor(model, aogs, by_name)  # what `xcook evaluate --model M --in-sample` scores
        for tr in tracks:
            scored = mind.predict(tr)
            predicted.append(scored)
            capsys.readouterr()
            assert main(["replay", str(root / "specs" / f"{tr.layout}.xcook"), str(root / "logs" / tr.log),
                         "--player", tr.player, "--model", str(out), "--json"]) == 0
            recs = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
            assert recs[0]["model"] == str(out)
            ticks = [r for r in recs if r["record"] == "tick"]
            assert len(ticks) == len(scored)
            replayed = np.array([[r["next_target"][k] for k in tr.kinds] for r in ticks])
            eps = 1e-3
            assert np.allclose((1 - eps) * replayed + eps / len(tr.kinds), scored, atol=2e-5)
            compared += len(ticks)
    assert not np.allclose(predicted[0], predicted[len(tracks)])  # the habits and the calibration step act
    assert compared >= 2 * 4 * 100  # every player of every log, tick by tick


def test_model_holds_the_tables_and_the_training_logs(fitted: tuple[Path, Path]) -> None:
    root, out = fitted
    model = load_model(out)
    assert model.format == "xcook-model" and model.version == 2
    assert model.params.evidence == "progress"
    for tables in model.layouts.values():
        assert tables.template_weights and tables.transitions and tables.ticks > 0
        assert tables.context[:2] == ["held", "last"]
    import hashlib

    for t in model.training:
        assert t.sha256 == hashlib.sha256((root / "logs" / t.name).read_bytes()).hexdigest()
    # the tables change what replay predicts: without them (the AoG's own weights) it differs
    logs = load_logs(root / "logs", quiet=True)
    tr = all_tracks(logs)[0]
    aogs = {tr.layout: load_aog(root / "specs" / f"{tr.layout}.xcook")}
    with_tables = model_predictor(model, aogs, {tr.log: logs[0]}).predict(tr)
    bare = model_predictor(model.model_copy(update={"layouts": {}}), aogs, {tr.log: logs[0]}).predict(tr)
    assert not np.allclose(with_tables, bare)


def test_model_files_are_validated_strictly(tmp_path: Path) -> None:
    good = Model(params=Params(), layouts={"x": LayoutTables(kinds=["a"])})
    path = tmp_path / "m.json"
    save_model(good, path)
    assert load_model(path) == good
    doc = json.loads(path.read_text())
    for change, message in [({"version": 3}, "version 3 is not supported"),
                            ({"layouts": {"x": {"kinds": ["a"], "habit_strength": 2.0}}, "version": 1},
                             "version 1, but layout 'x' has habit_strength, sharpness or the context variable "
                             "demand, which are version 2's"),
                            ({"format": "xcook-log"}, "not an xcook-model"),
                            ({"surprise": 1}, "surprise: Extra inputs"),
                            ({"params": {"temperature": -1}}, "params.temperature")]:
        bad = tmp_path / "bad.json"
        bad.write_text(json.dumps({**doc, **change}, indent=1))
        with pytest.raises(XcookError, match=message) as err:
            load_model(bad)
        assert "bad.json:" in str(err.value)
    # a version 1 file (before the habits) is read: the same tables, no habits
    old = tmp_path / "v1.json"
    old.write_text(json.dumps({**doc, "version": 1, "layouts": {"x": {"kinds": ["a"], "context": ["held", "pot"]}}}))
    v1 = load_model(old)
    assert v1.version == 1 and v1.layouts["x"].habit_strength == 0.0 and v1.layouts["x"].context == ["held", "pot"]
    (tmp_path / "broken.json").write_text("{")
    with pytest.raises(XcookError, match="not JSON"):
        load_model(tmp_path / "broken.json")
    broken = str(tmp_path / "broken.json")
    assert main(["evaluate", "--specs", str(tmp_path), "--logs", str(tmp_path), "--model", broken]) == 1


def test_run_takes_a_model_and_uses_its_parameters(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from xcook.logs.schema import read_log

    model = tmp_path / "m.json"
    save_model(Model(params=Params(evidence="dtw", window=2.0, temperature=0.2,
                                   by_layout={"salad-two-agents": {"switch_probability": 0.05}})), model)
    log = tmp_path / "ep.jsonl"
    salad = str(Path(__file__).resolve().parent.parent / "specs" / "salad.xcook")
    assert main(["run", salad, "--condition", "control", "--seed", "1", "--model", str(model), "--json",
                 "--log", str(log)]) == 0
    assert json.loads(capsys.readouterr().out)["success"]
    used = read_log(log).header.meta["params"]
    assert used["evidence"] == "dtw" and used["switch_probability"] == 0.05  # the spec's overrides applied
    with pytest.raises(SystemExit) as err:  # one source of parameters
        main(["run", salad, "--model", str(model), "--params", str(model)])
    assert err.value.code == 2


def test_study_takes_the_model_fit_writes_or_a_parameters_file(tmp_path: Path,
                                                               capsys: pytest.CaptureFixture[str]) -> None:
    spec = str(Path(__file__).resolve().parent / "data" / "study_two_orders.xcook")
    model = tmp_path / "m.json"
    save_model(Model(params=Params(tau=0.4, by_layout={"mini-1": {"tau": 0.45}})), model)
    params = tmp_path / "p.json"
    params.write_text('{"tau": 0.3}')
    for source, tau in ((model, 0.45), (params, 0.3)):  # the model's overrides for this spec's problem
        out = tmp_path / source.stem
        assert main(["study", spec, "--participants", "1", "--conditions", "mind", "--seed", "1", "--quiet",
                     "--model", str(source), "--out", str(out)]) == 0
        capsys.readouterr()
        assert json.loads((out / "stats.json").read_text())["design"]["params"]["tau"] == tau


def test_scoring_a_model_as_it_is_says_whether_the_people_were_in_its_training(
        fitted: tuple[Path, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    root, out = fitted
    src = next((root / "logs").glob("random0*.jsonl"))
    cases = {"copy": ("train_2019_sample.pickle", "another_export.pickle"),  # same trial, other file
             "other": ('"trial":"2"', '"trial":"99"')}  # a trial the model never saw
    kinds = {}
    for name, (old, new) in cases.items():
        text = src.read_text()
        assert old in text.splitlines()[0]
        folder = tmp_path / name
        folder.mkdir()
        (folder / src.name).write_text(text.replace(old, new, 1))
        assert main(["evaluate", "--specs", str(root / "specs"), "--logs", str(folder), "--model", str(out),
                     "--in-sample", "--json", "--baselines", "frequent"]) == 0
        kinds[name] = json.loads(capsys.readouterr().out)["evaluation"]
    assert kinds == {"copy": "in-sample", "other": "held-out"}


def test_the_calibration_step_is_fitted_on_predictions_of_trials_the_tables_did_not_see(
        fitted: tuple[Path, Path], tmp_path: Path) -> None:
    from xcook.evaluation.calibration import fit_sharpness
    from xcook.evaluation.replay import MindPredictor, raw_next_target

    root, out = fitted
    src = next((root / "logs").glob("cramped_room*.jsonl"))
    for name in ("one", "two"):  # two trials of one layout (the same people, as files of two trials)
        (tmp_path / f"{name}.jsonl").write_text(src.read_text())
    logs = load_logs(tmp_path, quiet=True)
    tracks = all_tracks(logs)
    by_name = logs_by_key(logs)
    aogs = {"cramped_room": load_aog(root / "specs" / "cramped_room.xcook")}
    params = load_model(out).params
    mind = MindPredictor(aogs, by_name, params)
    mind.fit(tracks)
    made = []
    for log in sorted({tr.log for tr in tracks}):  # each trial predicted by tables counted on the other
        inner = MindPredictor(aogs, by_name, params, calibrate=False)
        inner.fit([tr for tr in tracks if tr.log != log])
        made += [(raw_next_target(inner.replay(tr), tr), tr) for tr in tracks if tr.log == log]
    assert len(made) == len(tracks) == 4
    assert mind.tables["cramped_room"].sharpness == fit_sharpness(made)
    plain = MindPredictor(aogs, by_name, params, calibrate=False)
    plain.fit(tracks)
    assert plain.tables["cramped_room"].sharpness == 1.0
    assert plain.tables["cramped_room"].transitions == mind.tables["cramped_room"].transitions
