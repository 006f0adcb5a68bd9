"""What a study measures of each participant, and the CSV files that hold it.

``results.csv`` has one row per participant; ``explanations.csv`` one row per explanation. The
measures that stand in for the paper's questionnaire are *proxies*, named so everywhere:

* ``helpfulness_proxy`` (for perceived helpfulness, "the robot's ability to provide necessary help"):
  the share of a participant's explanations that came while its belief was misleading it - help
  given only when needed (a simulated human only; not applicable without explanations, so never
  under control);
* ``help_recall_proxy`` (the same perception, its other side: help given when needed): of the
  participants whose belief misled them at least ``MISLED`` seconds, 1 for one the robot explained
  to while it erred, 0 otherwise (0 under control); not applicable to a participant never misled;
* ``efficiency_proxy`` (for perceived efficiency and fluency): the share of the episode the human
  was busy, i.e. 1 - human idle time / total time (Hoffman's objective fluency); with several
  humans, 1 - their summed idle time / (total time x their number): the humans' mean.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

from xcook.csvfile import csv_text
from xcook.study.participant import Participant
from xcook.study.survey import LIKERT

CONDITION_ORDER = ("control", "heuristic", "mind")
LABELS = {"control": "control", "heuristic": "heuristic", "mind": "mind modeling"}


@dataclass(frozen=True)
class Measure:
    name: str
    label: str
    unit: str
    value: Callable[[Participant], float | None]
    proxy_of: str | None = None
    questionnaire: bool = False  # a post-survey item (recorded participants)
    # why a condition's participants have no value (a proxy not applicable there): (its participants, condition)
    missing: Callable[[Sequence[Participant], str], str] | None = None


def _order_time(k: int) -> Callable[[Participant], float | None]:
    def value(p: Participant) -> float | None:
        times = p.order_times
        return times[k] if k < len(times) else None

    return value


def _helpfulness(p: Participant) -> float | None:
    known = [e.erring for e in p.explanations if e.erring is not None]
    return round(sum(known) / len(known), 4) if known else None


MISLED = 1.0  # seconds misled for a participant to have needed help (the explanation benchmark's recall)


def _help_recall(p: Participant) -> float | None:
    if p.misled_time is None or p.misled_time < MISLED:
        return None
    return 1.0 if any(e.erring for e in p.explanations) else 0.0


def _helpfulness_missing(ps: Sequence[Participant], condition: str) -> str:
    if not any(p.explanations for p in ps):
        never = " (control never explains)" if condition == "control" else ""
        return f"no explanations were given under {condition}{never}, and a share of explanations needs one"
    return "whether the human's belief misled it when an explanation came is not recorded (no human_erring)"


def _help_recall_missing(ps: Sequence[Participant], condition: str) -> str:
    if all(p.misled_time is None for p in ps):
        return "whether the participant's belief misled it is not recorded (a person's belief is not known)"
    return f"no participant under {condition} was misled by its belief for {MISLED:g} s or more: nobody needed help"


def _efficiency(p: Participant) -> float | None:
    return round(1 - p.idle_time / (p.total_time * p.humans), 4) if p.total_time > 0 else None


def survey_items(participants: Sequence[Participant]) -> list[str]:
    """The questionnaire items some participant answered, in the survey's order."""
    asked = {k for p in participants for k in p.survey}
    return [k for k in LIKERT if k in asked]


def _answer(item: str) -> Callable[[Participant], float | None]:
    return lambda p: p.survey.get(item)


def measures(orders: int, items: Sequence[str] = ()) -> list[Measure]:
    """Order times first (order 1 .. ``orders``), then the other measures, then the questionnaire's
    ``items``."""
    out = [Measure(f"order{k + 1}_time", f"completion time of order {k + 1}", "s", _order_time(k))
           for k in range(orders)]
    out += [
        Measure("total_time", "total time", "s", lambda p: p.total_time if p.success else None),
        Measure("explanations", "number of explanations", "", lambda p: float(len(p.explanations))),
        Measure("idle_time", "human idle time", "s", lambda p: p.idle_time),
        Measure("replans", "replans", "", lambda p: None if p.replans is None else float(p.replans)),
        Measure("helpfulness_proxy", "share of explanations while the human erred", "", _helpfulness,
                proxy_of="perceived helpfulness", missing=_helpfulness_missing),
        Measure("help_recall_proxy", f"explained to while erring, of the participants misled >= {MISLED:g} s", "",
                _help_recall, proxy_of="perceived helpfulness", missing=_help_recall_missing),
        Measure("efficiency_proxy", "share of the episode the human was busy", "", _efficiency,
                proxy_of="perceived efficiency"),
    ]
    out += [Measure(f"survey_{k}", f"{LIKERT[k]} (1-7)", "", _answer(k), questionnaire=True)
            for k in items]
    return out


def order_conditions(names: Sequence[str]) -> list[str]:
    """The paper's conditions first (control, heuristic, mind), then any others by name."""
    known = [c for c in CONDITION_ORDER if c in names]
    return known + sorted(set(names) - set(known))


def number_of_orders(participants: Sequence[Participant]) -> int:
    return max((len(p.delivered) for p in participants), default=0)


def _cell(x: object) -> str:
    if x is None:
        return ""
    if isinstance(x, bool):
        return "true" if x else "false"
    if isinstance(x, float):
        return f"{x:.6g}" if abs(x) < 1e-3 and x != 0 else f"{round(x, 4):g}"
    return str(x)


def results_csv(participants: Sequence[Participant]) -> str:
    """One row per participant, in the order given."""
    orders = number_of_orders(participants)
    items = survey_items(participants)
    ms = measures(orders, items)
    trait_keys = sorted({k for p in participants for k in p.traits})
    sweep = any(p.point for p in participants)
    head = (["point"] if sweep else []) + ["condition", "participant", "seed", "success"]
    head += [m.name for m in ms[:orders]] + [f"delivered{k + 1}" for k in range(orders)]
    head += ["total_time", "explanations", "explanations_level1", "explanations_level2", "explanations_level3",
             "explanations_retained", "explanations_erring", "helpfulness_proxy", "help_recall_proxy",
             "efficiency_proxy", "idle_time", "erring_time", "misled_time", "robot_idle_time", "replans"]
    head += [f"survey_{k}" for k in items] + trait_keys
    rows = []
    for p in participants:
        ex = p.explanations
        row: list[object] = ([p.point] if sweep else []) + [p.condition, p.participant, p.seed, p.success]
        row += [m.value(p) for m in ms[:orders]]
        row += [p.delivered[k] if k < len(p.delivered) else None for k in range(orders)]
        row += [p.total_time, len(ex), *[sum(1 for e in ex if e.level == lv) for lv in (1, 2, 3)],
                _count(e.retained for e in ex), _count(e.erring for e in ex), _helpfulness(p), _help_recall(p),
                _efficiency(p), p.idle_time, p.erring_time, p.misled_time, p.robot_idle_time, p.replans]
        row += [p.survey.get(k) for k in items] + [p.traits.get(k) for k in trait_keys]
        rows.append([_cell(x) for x in row])
    return csv_text(head, rows)


def _count(flags: object) -> int | None:
    values = list(flags)  # type: ignore[call-overload]
    if any(v is None for v in values):
        return None
    return sum(1 for v in values if v)


def explanations_csv(participants: Sequence[Participant]) -> str:
    """One row per explanation: who got it, when, at which level, and (simulation) whether the
    human was erring and retained it."""
    sweep = any(p.point for p in participants)
    head = (["point"] if sweep else []) + ["condition", "participant", "time", "order", "level", "erring", "retained",
                                           "trigger"]
    return csv_text(head, [[_cell(x) for x in ([p.point] if sweep else []) + [
        p.condition, p.participant, e.time, e.order, e.level, e.erring, e.retained, e.trigger]]
        for p in participants for e in p.explanations])
