"""Which Overcooked rules a layout's trials are played under, read from the play, not the schema.

2019 rules: onions only, a pot cooks by itself once its third onion is in, one recipe (three
onions). 2020 rules (overcooked_ai's ``2020_hh_trials``): onions and tomatoes, a pot takes 1-3
ingredients and cooks only when a player interacts with it (empty-handed), the orders are recipes.

The 2020 CSV schema is also that of the re-release of the 2019 data, whose states list all nine
recipes in ``all_orders`` although 2019 rules were played, so the orders are no evidence. A
layout's trials are played under 2020 rules when any of their states shows what 2019 rules never
allow: a tomato (held, on a counter or in a soup), a soup cooking or ready with fewer than three
ingredients, or a pot of three ingredients that is not cooking (cooking waits for a player).
"""

from __future__ import annotations

from dataclasses import dataclass

from xcook.logs.overcooked.source import COOK_TIME_2019, MAX_RECIPE, Row, Trial

ONION_SOUP = ("onion",) * MAX_RECIPE


@dataclass(frozen=True)
class Rules:
    year: str  # "2019" | "2020"
    orders: tuple[tuple[str, ...], ...]  # the recipes (ingredients sorted), in the order first seen
    cook_ticks: float  # mean cook time of the recipes cooked in the trials (steps)
    evidence: str = ""  # 2020: what showed it (a row and what was seen)


RULES_2019 = Rules("2019", (ONION_SOUP,), COOK_TIME_2019)


def _evidence(row: Row) -> str | None:
    """What in this row 2019 rules never allow, or None."""
    for i, pl in enumerate(row.state.players):
        if pl.held == "tomato":
            return f"player {i} holds a tomato"
    for th in row.state.objects.values():
        if th.name == "tomato" or "tomato" in th.ingredients:
            return "a tomato lies on a counter" if th.name == "tomato" else "a soup holds a tomato"
        if th.name == "soup" and th.status in ("cooking", "ready") and th.count < MAX_RECIPE:
            return f"a soup of {th.count} ingredient(s) is {th.status}"
        if th.name == "soup" and th.status == "idle" and th.count >= MAX_RECIPE:
            return f"a pot of {th.count} ingredients waits to be started"
    return None


def detect(trials: list[Trial]) -> Rules:
    """The rules of one layout's trials (see the module's docstring). The 2020 orders are those the
    states list (``all_orders``, ``bonus_orders``); without any, the recipes the players cooked;
    without those either, three onions."""
    evidence = None
    for trial in trials:
        for row in trial.rows:
            why = _evidence(row)
            if why is not None:
                evidence = f"row {row.index} (trial {trial.trial}): {why}"
                break
        if evidence:
            break
    if evidence is None:
        return RULES_2019
    listed: list[tuple[str, ...]] = []
    cooked: dict[tuple[str, ...], int] = {}  # recipe -> its cook time (steps; -1 unknown)
    for trial in trials:
        for row in trial.rows:
            listed += [o for o in row.state.orders if o not in listed]
            for th in row.state.objects.values():
                if th.name == "soup" and th.status in ("cooking", "ready") and th.ingredients:
                    cooked[th.ingredients] = max(cooked.get(th.ingredients, -1), th.cook_ticks)
    orders = tuple(listed or cooked or [ONION_SOUP])
    times = [t for t in cooked.values() if t >= 0]
    cook = sum(times) / len(times) if times else float(COOK_TIME_2019)
    return Rules("2020", orders, cook, evidence)
