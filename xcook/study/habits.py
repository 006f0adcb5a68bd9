"""People's walking speed and pauses, fitted from the Overcooked-AI human-human trials.

The population's habits (:class:`~xcook.study.population.Population`: ``speed_sd``, ``pause``,
``pause_spread``) are not guessed: they are what :func:`fit` gives on the trials of
``tests/corpus/overcooked`` (the 2019 trials fit, the 2020 trials are held out; ``benchmarks/
fit_habits.py`` prints both), and ``tests/test_habits.py`` checks that the defaults are that fit.

What is measured, per player of a trial (positions and actions every game step, about 0.15 s):

* **walking speed** - a *trip* is a run of moves (steps on which the player's cell changes) with
  at most :data:`TRIP_GAP` seconds between two of them; its speed is its moves over its duration
  (plus one step). A player's speed is the median over its trips of at least two moves. The kitchen
  and the game's step bound the speed, so only the spread between people is taken: the two players
  of one trial share the kitchen, so the log-ratio of their speeds has variance twice the
  between-person log-variance; ``speed_sd`` is ``sqrt(mean(log-ratio^2) / 2)`` over the trials.
* **pauses** - the seconds from an interaction (picking up, putting down) to the player's next move,
  when it moves before it interacts again. Gaps longer than :data:`PAUSE_CAP` are taken as waiting
  for something (the soup, the partner), not a habit, and left out. ``pause`` is the gaps' median,
  ``pause_spread`` the sd of their logarithms.

Each value comes with a 95% interval (``*_ci``): chi-square for the two log-sds, the order
statistics' binomial interval for the median; a held-out check asks whether the held-out trials'
values fall in the training fit's intervals.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy import stats

from xcook.logs.overcooked.source import Trial

TRIP_GAP = 0.5  # seconds between two moves of one trip (about three game steps)
PAUSE_CAP = 2.0  # seconds: a longer gap after an interaction is waiting, not a pause


@dataclass(frozen=True)
class Habits:
    """What :func:`fit` measured on some trials."""

    speed_sd: float  # between-person log-sd of the walking speed
    pause: float  # median seconds from an interaction to the next move
    pause_spread: float  # sd of the pauses' logarithms
    trials: int
    pauses: int  # the gaps the pause was fitted on
    ratios: tuple[float, ...]  # per trial: log of the two players' speed ratio
    speed_sd_ci: tuple[float, float]
    pause_ci: tuple[float, float]
    pause_spread_ci: tuple[float, float]

    def holds(self, other: Habits) -> dict[str, bool]:
        """Per habit: whether ``other``'s value (the held-out trials') is inside this fit's interval."""
        return {name: lo <= getattr(other, name) <= hi for name, (lo, hi) in
                (("speed_sd", self.speed_sd_ci), ("pause", self.pause_ci), ("pause_spread", self.pause_spread_ci))}


def _moves(trial: Trial, player: int) -> tuple[list[float], list[bool]]:
    rows = trial.rows
    times = [r.time for r in rows]
    pos = [r.state.players[player].pos for r in rows]
    moved = [pos[i + 1] != pos[i] for i in range(len(rows) - 1)] + [False]
    return times, moved


def walking_speed(trial: Trial, player: int) -> float | None:
    """The player's median trip speed (cells per second; None: no trip of two moves or more)."""
    times, moved = _moves(trial, player)
    step = float(np.median(np.diff(times))) if len(times) > 1 else 0.0
    at = [t for t, m in zip(times, moved, strict=True) if m]
    trips: list[list[float]] = []
    for t in at:
        if trips and t - trips[-1][-1] <= TRIP_GAP:
            trips[-1].append(t)
        else:
            trips.append([t])
    speeds = [len(trip) / (trip[-1] - trip[0] + step) for trip in trips if len(trip) >= 2]
    return float(np.median(speeds)) if speeds else None


def pauses(trial: Trial, player: int) -> list[float]:
    """Seconds from each interaction to the next move (when it moves before interacting again), up
    to :data:`PAUSE_CAP`."""
    times, moved = _moves(trial, player)
    acts = [r.actions[player] for r in trial.rows]
    out = []
    for i, a in enumerate(acts):
        if a != "interact":
            continue
        j = next((k for k in range(i + 1, len(acts)) if moved[k] or acts[k] == "interact"), None)
        if j is not None and moved[j] and times[j] - times[i] <= PAUSE_CAP:
            out.append(times[j] - times[i])
    return out


def fit(trials: Sequence[Trial]) -> Habits:
    """The habits of the players of these (two-player) trials (module docstring)."""
    ratios = []
    gaps: list[float] = []
    for trial in trials:
        a, b = walking_speed(trial, 0), walking_speed(trial, 1)
        if a is not None and b is not None:
            ratios.append(float(np.log(a / b)))
        for p in (0, 1):
            gaps += pauses(trial, p)
    if not ratios or len(gaps) < 2:
        raise ValueError("too few trips or pauses in these trials to fit the habits")
    logs = np.log(gaps)
    n, ss = len(ratios), float(np.sum(np.square(ratios)))  # sum r^2 / (2 sd^2) ~ chi2(n)
    spread = float(np.std(logs, ddof=1))
    m = len(gaps)
    lo, hi = stats.chi2.ppf([0.975, 0.025], m - 1)
    order = np.sort(gaps)
    k = stats.binom.ppf(0.025, m, 0.5)  # the median's interval: order statistics k and m - k + 1
    return Habits(speed_sd=float(np.sqrt(ss / n / 2)), pause=float(np.median(gaps)), pause_spread=spread,
                  trials=len(trials), pauses=m, ratios=tuple(round(r, 4) for r in ratios),
                  speed_sd_ci=_chi_interval(ss / 2, n),
                  pause_ci=(float(order[max(int(k) - 1, 0)]), float(order[min(m - int(k), m - 1)])),
                  pause_spread_ci=(spread * float(np.sqrt((m - 1) / lo)), spread * float(np.sqrt((m - 1) / hi))))


def _chi_interval(ss: float, df: int) -> tuple[float, float]:
    """The 95% interval of an sd whose ``ss / sd^2`` is chi-square with ``df`` degrees of freedom."""
    lo, hi = stats.chi2.ppf([0.975, 0.025], df)
    return float(np.sqrt(ss / lo)), float(np.sqrt(ss / hi))

