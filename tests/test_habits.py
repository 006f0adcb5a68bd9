"""The population's habits are fitted from the Overcooked-AI human trials, not guessed (issue 25,
point 2): the defaults are the fit on the 2019 trials, and the 2020 trials are held out."""

from __future__ import annotations

from pathlib import Path

import pytest

from xcook.logs.overcooked.source import Player, Row, State, Trial, read_trials
from xcook.study.habits import PAUSE_CAP, fit, pauses, walking_speed
from xcook.study.population import Population

CORPUS = Path(__file__).resolve().parent / "corpus" / "overcooked"
TRAINING = CORPUS / "dummy_2019_hh_trials_all.pickle"
HELD_OUT = CORPUS / "dummy_2020_hh_trials.csv"


def _trial(track: list[tuple[tuple[int, int], str]], other: list[tuple[tuple[int, int], str]] | None = None,
           step: float = 0.15) -> Trial:
    """A two-player trial from per-step (position, action) of player 0 (player 1 stands still, or
    follows ``other``)."""
    other = other or [((5, 5), "stay")] * len(track)
    rows = [Row(index=i, step=i, time=round(i * step, 6),
                state=State(players=(Player(p, (0, 1), None), Player(q, (0, 1), None)), objects={}),
                next_state=None, actions=(a, b), score=0.0)
            for i, ((p, a), (q, b)) in enumerate(zip(track, other, strict=True))]
    return Trial(schema="2020", layout_name="test", grid=[], identity={"trial_id": "t"}, rows=rows)


def test_a_trip_is_its_moves_over_its_duration() -> None:
    # four moves one step apart, then a stop longer than a trip's gap, then two moves two steps apart
    cells = [(0, 0), (1, 0), (2, 0), (3, 0), (4, 0)] + [(4, 0)] * 5 + [(5, 0), (5, 0), (6, 0), (6, 0)]
    trial = _trial([(c, "right") for c in cells])
    # trip 1: moves at steps 0-3 -> 4 / (3 x 0.15 + 0.15); trip 2: moves at steps 9 and 11 -> 2 / (0.3 + 0.15)
    assert walking_speed(trial, 0) == pytest.approx((4 / 0.6 + 2 / 0.45) / 2)
    assert walking_speed(trial, 1) is None  # it never moves


def test_a_pause_runs_from_an_interaction_to_the_next_move_and_long_waits_are_left_out() -> None:
    track = [((0, 0), "interact"), ((0, 0), "stay"), ((0, 0), "stay"), ((0, 0), "right"), ((1, 0), "stay")]
    wait = [((1, 0), "interact")] + [((1, 0), "stay")] * int(PAUSE_CAP / 0.15 + 2) + [((1, 0), "up"), ((1, 1), "stay")]
    trial = _trial(track + wait)
    assert pauses(trial, 0) == [pytest.approx(0.45)]  # the second gap is longer than PAUSE_CAP: a wait


def test_the_population_defaults_are_the_fit_on_the_training_trials() -> None:
    habits = fit(read_trials(TRAINING))
    defaults = Population()
    assert defaults.speed_sd == round(habits.speed_sd, 2)
    assert defaults.pause == round(habits.pause, 2)
    assert defaults.pause_spread == round(habits.pause_spread, 2)
    assert habits.trials == 3 and habits.pauses > 100 and len(habits.ratios) == 3


def test_the_held_out_trials_fall_in_the_fits_intervals_for_speed_and_pause() -> None:
    """The 2020 trials (other players, other kitchens): their walking-speed spread and median pause
    are inside the 2019 fit's 95% intervals; their pauses spread more (docs/studies.md says so)."""
    training, held_out = fit(read_trials(TRAINING)), fit(read_trials(HELD_OUT))
    holds = training.holds(held_out)
    assert holds["speed_sd"] and holds["pause"]
    lo, hi = training.pause_spread_ci
    assert lo < training.pause_spread < hi


def test_too_little_data_is_a_clear_error() -> None:
    trial = _trial([((0, 0), "stay")] * 5)
    with pytest.raises(ValueError, match="too few trips or pauses"):
        fit([trial])
