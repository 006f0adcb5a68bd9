"""Replay of simulated episodes recovers the simulated human's sub-tasks; the replay contract."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from xcook.cli import main
from xcook.evaluation.replay import load_aog, next_target_matrix, replay
from xcook.logs.schema import read_log
from xcook.runtime.tasks import build_task_model

SPEC = Path(__file__).resolve().parents[1] / "specs" / "salad.xcook"
DATA = Path(__file__).parent / "data" / "overcooked"


def test_replay_recovers_the_simulated_humans_subtasks(tmp_path: Path) -> None:
    aog = load_aog(SPEC)
    tasks = build_task_model(aog)
    hit = n = 0
    for seed in (1, 2, 3):
        path = tmp_path / f"s{seed}.jsonl"
        assert main(["run", str(SPEC), "--condition", "control", "--human", "simulated", "--seed", str(seed),
                     "--log", str(path)]) == 0
        log = read_log(path, strict=True)
        res = replay(aog, log, "human", policy="control")
        assert res.mode == "terminals" and len(res.ticks) == len(log.ticks)
        acts = [tk.agents["human"].action for tk in log.ticks]
        for i, a in enumerate(acts):
            if a != "move":
                continue
            # while walking: the sub-task of the action the human starts within the next 5 ticks
            j = next((k for k in range(i, min(i + 6, len(acts))) if acts[k] in tasks.subtask_of), None)
            if j is None:
                continue
            truth = tasks.subtasks[tasks.subtask_of[acts[j]]].label  # type: ignore[index]
            post = res.ticks[i].posterior
            n += 1
            hit += max(post, key=lambda c: post[c]) == truth
    assert n >= 30 and hit / n >= 0.7


def test_replay_json_contract(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["import", "overcooked", str(DATA / "hh_2019_json_sample.pickle"), "--out", str(tmp_path)]) == 0
    capsys.readouterr()
    log = next((tmp_path / "logs").glob("*.jsonl"))
    spec = tmp_path / "specs" / "cramped_room.xcook"
    assert main(["replay", str(spec), str(log), "--json", "--player", "p1", "--report", str(tmp_path / "rep")]) == 0
    lines = [json.loads(x) for x in capsys.readouterr().out.splitlines()]
    head, ticks = lines[0], lines[1:]
    assert head["record"] == "header" and head["player"] == "p1" and len(ticks) == 150
    src = read_log(log)
    for rec, tk in zip(ticks, src.ticks, strict=True):
        assert rec["tick"] == tk.tick and rec["source_step"] == tk.source_step and rec["t"] == tk.t
        assert set(rec["next_target"]) == {"counter", "dish_dispenser", "onion_dispenser", "pot", "serving"}
        assert abs(sum(rec["next_target"].values()) - 1) < 1e-3
        assert abs(sum(rec["posterior"].values()) - 1) < 1e-3
    page = (tmp_path / "rep" / "index.html").read_text()
    assert "timeline.png" in page and (tmp_path / "rep" / "timeline.png").stat().st_size > 1000
    assert main(["replay", str(spec), str(log), "--player", "nobody"]) == 1


def test_the_report_of_an_xcook_run_log_scores_and_marks_its_interactions(tmp_path: Path) -> None:
    from matplotlib.lines import Line2D
    from matplotlib.patches import Rectangle

    from xcook.evaluation.baselines import tracks_of
    from xcook.evaluation.evaluate import Score
    from xcook.evaluation.report import summary_figure, timeline_figure

    path = tmp_path / "run.jsonl"
    assert main(["run", str(SPEC), "--condition", "control", "--seed", "2", "--log", str(path)]) == 0
    log = read_log(path, strict=True)
    track = tracks_of(log, ["human"])[0]
    starts = sum(1 for tk in log.ticks if tk.agents["human"].event is not None)
    assert starts > 0 and len(track.events) == starts  # every interaction the run logged
    res = replay(load_aog(SPEC), log, "human", policy="control")
    fig = timeline_figure(res, track)
    triangles = [ln for ln in fig.axes[0].get_lines() if isinstance(ln, Line2D) and ln.get_marker() == "v"]
    assert len(triangles) == len(track.events)
    assert "triangles: actual interactions" in fig.axes[0].get_title()
    score = Score()
    score.add(next_target_matrix(res, track), track)
    bars = [p for p in summary_figure(score).axes[0].patches if isinstance(p, Rectangle)]
    assert bars and any(b.get_height() > 0 for b in bars)
    # a tick that predicts nothing still gives every kind EPS of the uniform (the report's log-likelihood
    # was -inf once: it scored the raw rows)
    blank = replace(res, ticks=[replace(r, next_target={}) for r in res.ticks])
    probs = next_target_matrix(blank, track)
    assert probs.shape == (len(res.ticks), len(track.kinds)) and probs.min() > 0
    worst = Score()
    worst.add(probs, track)
    assert np.isfinite(worst.ll) and worst.n == score.n
    assert next_target_matrix(replace(res, ticks=[]), track).shape == (0, len(track.kinds))
    assert main(["replay", str(SPEC), str(path), "--report", str(tmp_path / "rep")]) == 0
    assert (tmp_path / "rep" / "summary.png").stat().st_size > 1000
