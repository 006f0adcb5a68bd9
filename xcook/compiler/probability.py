"""Method probabilities, xcook's ``:probability`` (in specs and, as an extension, in HDDL files): the rule
that checks a task's given ones, and the shares the lowerings give the branches of an Or node.

A branch is one method binding ``(method name, its probability or None)``; a method with several bindings
under one task instance splits its share evenly over them. The two front ends' lowerings still differ in
what a method without a probability gets (see docs/compiler.md): a spec's gets an equal part of what the
given ones of the methods *that apply here* leave (:func:`spec_shares`), an HDDL file's an equal part of
what *all* the task's given ones leave, renormalised over the methods that apply (:func:`hddl_shares`).
"""

from __future__ import annotations

TOLERANCE = 1e-6


def in_range(p: float) -> bool:
    return 0.0 <= p <= 1.0


def wrong_sum(given: list[float], methods: int) -> float | None:
    """The sum of a task's given method probabilities when it is wrong - not 1 when all ``methods`` have
    one, more than 1 otherwise (the others share the rest) - else None."""
    total = sum(given)
    if (len(given) == methods and abs(total - 1.0) > TOLERANCE) or total > 1.0 + TOLERANCE:
        return total
    return None


def _counts(branches: list[tuple[str, float | None]]) -> dict[str, tuple[float | None, int]]:
    methods: dict[str, tuple[float | None, int]] = {}
    for name, p in branches:
        prob, count = methods.get(name, (p, 0))
        methods[name] = (prob, count + 1)
    return methods


def spec_shares(branches: list[tuple[str, float | None]]) -> list[float]:
    """Per branch: its method's probability (or a uniform share of what the applicable methods' given
    ones leave), split over the method's bindings; uniform when nothing is left."""
    methods = _counts(branches)
    given = sum(p for p, _ in methods.values() if p is not None)
    unspecified = [name for name, (p, _) in methods.items() if p is None]
    rest = max(0.0, 1.0 - given) / len(unspecified) if unspecified else 0.0
    raw = []
    for name, _ in branches:
        p, count = methods[name]
        raw.append((rest if p is None else p) / count)
    total = sum(raw)
    if total <= TOLERANCE:
        return [1.0 / len(raw)] * len(raw)
    return [round(r / total, 12) for r in raw]


def hddl_shares(branches: list[tuple[str, float | None]], task_methods: list[float | None]) -> list[float]:
    """Per branch: its method's probability or, without one, an equal part of what the given ones of all
    ``task_methods`` leave (HDDL has none: uniform); renormalised over the methods that have a branch here,
    each share split evenly over its bindings."""
    given = [p for p in task_methods if p is not None]
    rest = (1.0 - sum(given)) / (len(task_methods) - len(given)) if len(given) < len(task_methods) else 0.0
    counts = {name: count for name, (_, count) in _counts(branches).items()}
    raw = [(rest if p is None else p) / counts[name] for name, p in branches]
    total = sum(raw)
    if total <= 0.0:  # only methods given probability 0 apply here: uniform over them
        raw, total = [1.0 / counts[name] for name, _ in branches], float(len(counts))
    return [r / total for r in raw]
