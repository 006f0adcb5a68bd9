"""Symmetry of a problem under renaming objects (identical apples), for the DP's symmetry pruning.

Swapping two objects (``apple1`` <-> ``apple2``) maps every task to the task whose ``key`` is the
renamed key. When that map preserves everything (durations, stations, resources, options,
precedences, requires, commitments) it is an automorphism: any schedule and its renamed image have
the same makespan. Objects whose pairwise swaps are automorphisms form a class; within a class the
DP may require one representative task per object to be appended in object order (lex-leader).
"""

from __future__ import annotations

from xcook.solvers.problem import Problem, Task


def _rename(key: tuple[str, ...], a: str, b: str) -> tuple[str, ...]:
    return tuple(b if tok == a else a if tok == b else tok for tok in key)


def _canon(key: tuple[str, ...]) -> tuple[str, ...]:
    """A key with each action's arguments sorted: ``run-juicer x y z`` matches ``run-juicer y x z``.

    Only a way to propose candidate maps; :func:`swap_map` checks the map is an automorphism.
    """
    out: list[str] = []
    segment: list[str] = []
    for tok in (*key, "|"):
        if tok == "|":
            if segment:
                out += [segment[0], *sorted(segment[1:]), "|"]
            segment = []
        else:
            segment.append(tok)
    return tuple(out)


def _signature(t: Task) -> tuple[object, ...]:
    return (tuple(sorted(t.duration.items())), t.start_station, t.end_station, t.option, t.step, t.process,
            t.station_use)


def swap_map(problem: Problem, a: str, b: str) -> dict[str, str] | None:
    """The task permutation induced by swapping objects a and b, if it is an automorphism."""
    by_key = {_canon(t.key): t for t in problem.tasks}
    if len(by_key) != len(problem.tasks):
        return None
    perm: dict[str, str] = {}
    for t in problem.tasks:
        image = by_key.get(_canon(_rename(t.key, a, b)))
        if image is None or _signature(image) != _signature(t):
            return None
        if frozenset(_rename(tuple(sorted(t.resources)), a, b)) != image.resources:
            return None
        perm[t.id] = image.id
    if len(set(perm.values())) != len(perm) or any(perm[f] != f for f in problem.fixed):
        return None
    edges = set(problem.precedences)
    if {(perm[x], perm[y]) for x, y in edges} != edges:
        return None
    req = {(c, frozenset(ps)) for c, ps in problem.requires}
    if {(perm[c], frozenset(perm[p] for p in ps)) for c, ps in req} != req:
        return None
    return perm


def symmetry_chains(problem: Problem) -> list[list[str]]:
    """Chains of tasks the DP may append in order without losing an optimal schedule."""
    used = sorted({tok for t in problem.tasks for tok in t.key if tok in problem.objects})
    parent = {o: o for o in used}

    def find(o: str) -> str:
        while parent[o] != o:
            parent[o] = parent[parent[o]]
            o = parent[o]
        return o

    # a cheap necessary condition first: the tasks mentioning a and b look alike
    profile: dict[str, list[tuple[object, ...]]] = {o: [] for o in used}
    for t in problem.tasks:
        for tok in set(t.key) & profile.keys():
            profile[tok].append((_signature(t), tuple(sorted("*" if r == tok else r for r in t.resources))))
    looks = {o: tuple(sorted(map(repr, ps))) for o, ps in profile.items()}
    perms: dict[tuple[str, str], dict[str, str]] = {}
    for i, a in enumerate(used):
        for b in used[i + 1:]:
            if find(a) == find(b) or looks[a] != looks[b]:
                continue
            perm = swap_map(problem, a, b)
            if perm is not None and any(k != v for k, v in perm.items()):
                perms[(a, b)] = perm
                parent[find(b)] = find(a)
    classes: dict[str, list[str]] = {}
    for o in used:
        classes.setdefault(find(o), []).append(o)
    classed = {o for c in classes.values() if len(c) > 1 for o in c}
    order = {t.id: i for i, t in enumerate(problem.tasks)}
    by_key = {_canon(t.key): t for t in problem.tasks}
    chains: list[list[str]] = []
    for members in classes.values():
        if len(members) < 2:
            continue
        first = members[0]
        # a sub-task's first step stands for it (its later steps follow it with the same agent)
        reps = [t for t in problem.tasks if t.step == 0 and {tok for tok in t.key if tok in classed} == {first}]
        for rep in sorted(reps, key=lambda t: order[t.id]):
            chain = [rep.id]
            for other in members[1:]:
                image = by_key.get(_canon(_rename(rep.key, first, other)))
                if image is None or image.id in problem.fixed:
                    break
                chain.append(image.id)
            else:
                if rep.id not in problem.fixed:
                    chains.append(chain)
                    break
    return chains
