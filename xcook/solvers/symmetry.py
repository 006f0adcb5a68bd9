"""Symmetry of a problem under renaming objects (identical apples, identical orders), for pruning.

Swapping two objects (``apple1`` <-> ``apple2``) maps every task to the task whose ``key`` is the
renamed key. When that map preserves everything (durations, stations, resources, options,
precedences, requires, goals, commitments) it is an automorphism: any schedule and its renamed
image have the same makespan. Objects whose pairwise swaps are automorphisms form a class; within a
class the DP may require one representative task per object to be appended in object order
(lex-leader): :func:`symmetry_chains`.

Whole groups of objects can be interchangeable although no single swap is: two juice orders (cup1
with apple1-3, cup2 with apple4-6), two burgers. :func:`block_chains` finds such *blocks* (the
simultaneous swap of two disjoint object tuples is an automorphism) and orders them too, consistently
with the object chains (see its docstring for why both orders may be imposed together).
"""

from __future__ import annotations

from xcook.solvers.problem import Problem, Task


def _rename(key: tuple[str, ...], a: str, b: str) -> tuple[str, ...]:
    return tuple(b if tok == a else a if tok == b else tok for tok in key)


def _swap(key: tuple[str, ...], pairs: dict[str, str]) -> tuple[str, ...]:
    """Rename by an involution given as ``pairs`` (both directions present)."""
    return tuple(pairs.get(tok, tok) for tok in key)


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


def _shape(t: Task) -> tuple[object, ...]:
    """What a symmetric image of a task keeps, its Or option aside (an automorphism may map options)."""
    return (tuple(sorted(t.duration.items())), t.start_station, t.end_station, t.step, t.process, t.station_use)


def _signature(t: Task) -> tuple[object, ...]:
    return (*_shape(t), t.option)


def _option_map(problem: Problem, perm: dict[str, str]) -> dict[str, str] | None:
    """The permutation of Or options that the task permutation ``perm`` induces (each task's option goes
    to its image's; options without tasks stay), if it keeps the Or structure (siblings stay siblings,
    parents go to the images' parents) and the forced options; else None."""
    omap: dict[str | None, str | None] = {None: None}
    for tid, image in perm.items():
        mine, theirs = problem.task(tid).option, problem.task(image).option
        if omap.setdefault(mine, theirs) != theirs:
            return None
    for o in problem.options:
        omap.setdefault(o.id, o.id)
    if len(set(omap.values())) != len(omap):
        return None
    by_id = {o.id: o for o in problem.options}
    nodes: dict[str, str] = {}
    for o in problem.options:
        to = by_id[omap[o.id] or ""]  # (an option never maps to None: None is None's image)
        if nodes.setdefault(o.or_node, to.or_node) != to.or_node or omap[o.parent] != to.parent:
            return None
    if {omap[o] for o in problem.forced} != set(problem.forced):
        return None
    return {o: i for o, i in omap.items() if o is not None and i is not None}


def swap_map(problem: Problem, a: str, b: str) -> dict[str, str] | None:
    """The task permutation induced by swapping objects a and b, if it is an automorphism."""
    return swaps_map(problem, {a: b, b: a})


def swaps_map(problem: Problem, pairs: dict[str, str]) -> dict[str, str] | None:
    """The task permutation induced by swapping objects pairwise at once (``pairs`` maps each object to
    its partner, both directions), if it is an automorphism."""
    by_key = {_canon(t.key): t for t in problem.tasks}
    if len(by_key) != len(problem.tasks):
        return None
    perm: dict[str, str] = {}
    for t in problem.tasks:
        image = by_key.get(_canon(_swap(t.key, pairs)))
        if image is None or _shape(image) != _shape(t):
            return None
        if frozenset(_swap(tuple(sorted(t.resources)), pairs)) != image.resources:
            return None
        perm[t.id] = image.id
    if len(set(perm.values())) != len(perm) or any(perm[f] != f for f in problem.fixed):
        return None
    if _option_map(problem, perm) is None:
        return None
    edges = set(problem.precedences)
    if {(perm[x], perm[y]) for x, y in edges} != edges:
        return None
    req = {(c, frozenset(ps)) for c, ps in problem.requires}
    if {(perm[c], frozenset(perm[p] for p in ps)) for c, ps in req} != req:
        return None
    goals = {(g.value, g.holds, frozenset(g.makers), frozenset(g.breakers)) for g in problem.goals}
    if {(v, h, frozenset(perm.get(x, x) for x in ms), frozenset(perm.get(x, x) for x in bs))
            for v, h, ms, bs in goals} != goals:
        return None
    waits = {(w.task, w.lag, frozenset(w.producers)) for w in (*problem.waits, *problem.inside)}
    if {(c, lag, frozenset(perm.get(x, x) for x in ps)) for c, lag, ps in waits} != waits:
        return None
    return perm


def _classes(problem: Problem) -> list[list[str]]:
    """Classes of pairwise interchangeable objects (two or more members each), members sorted."""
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
            tools = tuple(sorted("*" if r == tok else r for r in t.resources))
            profile[tok].append((_shape(t), t.option is None, tools))
    looks = {o: tuple(sorted(map(repr, ps))) for o, ps in profile.items()}
    for i, a in enumerate(used):
        for b in used[i + 1:]:
            if find(a) == find(b) or looks[a] != looks[b]:
                continue
            perm = swap_map(problem, a, b)
            if perm is not None and any(k != v for k, v in perm.items()):
                parent[find(b)] = find(a)
    classes: dict[str, list[str]] = {}
    for o in used:
        classes.setdefault(find(o), []).append(o)
    return [c for c in classes.values() if len(c) > 1]


def _class_chain(problem: Problem, members: list[str], classed: set[str]) -> list[str] | None:
    """One representative task per member (a sub-task's first step mentioning only the first member
    among classed objects, and its renamed images), or None."""
    order = {t.id: i for i, t in enumerate(problem.tasks)}
    by_key = {_canon(t.key): t for t in problem.tasks}
    first = members[0]
    # a sub-task's first step stands for it (its later steps follow it with the same agent)
    # and it is always present (its order with a task that may be absent would say nothing)
    reps = [t for t in problem.tasks if t.step == 0 and t.option is None
            and {tok for tok in t.key if tok in classed} == {first}]
    for rep in sorted(reps, key=lambda t: order[t.id]):
        chain = [rep.id]
        for other in members[1:]:
            image = by_key.get(_canon(_rename(rep.key, first, other)))
            if image is None or image.id in problem.fixed:
                break
            chain.append(image.id)
        else:
            if rep.id not in problem.fixed:
                return chain
    return None


def symmetry_chains(problem: Problem) -> list[list[str]]:
    """Chains of tasks the DP may append in order without losing an optimal schedule."""
    classes = _classes(problem)
    classed = {o for c in classes for o in c}
    return [chain for members in classes if (chain := _class_chain(problem, members, classed)) is not None]


def _block_partner(problem: Problem, t: Task, u: Task, classes: list[list[str]]) -> dict[str, str] | None:
    """The swap of two disjoint object tuples that turns task t's key into task u's (position by
    position; a class it moves goes onto its partner class member by member, in order, which composing
    with swaps inside the classes allows): t's objects -> u's, or None."""
    if len(t.key) != len(u.key):
        return None
    forward: dict[str, str] = {}
    for x, y in zip(t.key, u.key, strict=True):
        if x != y:
            if x not in problem.objects or y not in problem.objects or forward.setdefault(x, y) != y:
                return None
    return _aligned(forward, classes)


def _subtree_partner(problem: Problem, t: Task, u: Task, classes: list[list[str]]) -> dict[str, str] | None:
    """The swap of two disjoint object tuples that the AoG suggests when no key names a whole block (an
    order whose sub-tasks each name one item): below the lowest common ancestor of t's and u's sub-tasks,
    the two subtrees leading to them walked in parallel, child by child; the tasks of paired sub-tasks
    (the same step) map their keys position by position. Only a proposal: :func:`swaps_map` checks it."""
    parent = {kid: node for node, kids in problem.tree.items() for kid in kids}

    def path(node: str) -> list[str]:
        out = [node]
        while out[-1] in parent:
            out.append(parent[out[-1]])
        return out[::-1]

    one, two = path(t.sub), path(u.sub)
    depth = next((k for k, (x, y) in enumerate(zip(one, two, strict=False)) if x != y), None)
    if depth is None:
        return None
    paired: dict[str, str] = {}
    stack = [(one[depth], two[depth])]
    while stack:
        x, y = stack.pop()
        paired[x] = y
        kx, ky = problem.tree.get(x, ()), problem.tree.get(y, ())
        if len(kx) != len(ky):
            return None
        stack.extend(zip(kx, ky, strict=True))
    by_step = {(w.sub, w.step): w for w in problem.tasks}
    forward: dict[str, str] = {}
    for w in problem.tasks:
        if w.sub not in paired:
            continue
        image = by_step.get((paired[w.sub], w.step))
        if image is None or len(image.key) != len(w.key):
            return None
        for x, y in zip(w.key, image.key, strict=True):
            if x != y and (x not in problem.objects or y not in problem.objects or forward.setdefault(x, y) != y):
                return None
    # an object interchangeable with its image on its own (an item the dish leaves unordered) stays put:
    # its class's chain orders it
    same = [set(c) for c in classes]
    forward = {x: y for x, y in forward.items() if not any(x in c and y in c for c in same)}
    return _aligned(forward, classes)


def _aligned(forward: dict[str, str], classes: list[list[str]]) -> dict[str, str] | None:
    """``forward`` with every class it moves mapped onto its partner class member by member, in order,
    if the result swaps two disjoint object tuples; else None."""
    for members in classes:
        images = {forward.get(o, o) for o in members}
        other = next((c for c in classes if set(c) == images and c is not members), None)
        if other is not None and not set(members).isdisjoint(forward):
            forward.update(zip(members, other, strict=True))
    sides = set(forward), set(forward.values())
    if not forward or sides[0] & sides[1] or len(sides[1]) != len(forward):
        return None
    return forward


def block_chains(problem: Problem) -> list[list[str]]:
    """Object chains (as :func:`symmetry_chains`) plus chains between interchangeable *blocks* of objects.

    A block is a tuple of objects (cup1 apple1 apple2 apple3) whose simultaneous swap with another
    (cup2 apple4 apple5 apple6) is an automorphism. Blocks interchangeable with a first block form a
    family; the family's chain orders one representative task per block, the image of one task of the
    first block. The object chains of classes inside the blocks are built as the images of the first
    block's, so both orders together keep an optimal schedule: sort each class by its chain (object
    swaps), then sort the blocks by their representatives with the member-by-member block swaps, which
    move a sorted class onto a sorted class. A task may start no earlier than the previous one in a
    chain; the chains use task start order (CP-SAT), any total order of the tasks works the same way.
    """
    classes = _classes(problem)
    classed = {o for c in classes for o in c}
    class_of = {o: i for i, c in enumerate(classes) for o in c}
    chains_of = {i: _class_chain(problem, c, classed) for i, c in enumerate(classes)}
    tasks = [t for t in problem.tasks if t.step == 0 and t.option is None and t.id not in problem.fixed]
    by_key = {_canon(t.key): t for t in problem.tasks}
    taken: set[str] = set()
    out: list[list[str]] = []
    families: list[tuple[Task, list[dict[str, str]], set[str]]] = []
    for i, t in enumerate(tasks):
        if taken & set(t.key):
            continue
        maps: list[dict[str, str]] = []  # involutions swapping the first block with each other block
        partners: set[str] = set()
        block: set[str] = set()  # the first block's objects
        for u in tasks[i + 1:]:
            if _signature(u) != _signature(t) or taken & set(u.key):
                continue
            for propose in (_block_partner, _subtree_partner):  # the first block -> u's
                forward = propose(problem, t, u, classes)
                if forward is None or any(o in classed and y in classes[class_of[o]] for o, y in forward.items()):
                    continue  # not a block swap (a swap inside a class is an object symmetry)
                if not set(t.key) & set(forward):
                    continue  # t is not of the block
                if maps and set(forward) != block:
                    continue  # another block of t's objects
                if partners & set(forward.values()):
                    continue
                pairs = {**forward, **{y: x for x, y in forward.items()}}
                if swaps_map(problem, pairs) is not None:
                    block = set(forward)
                    maps.append(pairs)
                    partners |= set(forward.values())
                    break
        if maps:
            families.append((t, maps, block))
            taken |= {o for p in maps for o in p}
    used_classes: set[int] = set()
    for rep, maps, objects in families:
        inner = sorted({class_of[o] for o in objects if o in class_of})
        # the representative: a class chain's head when the block holds a class, else rep itself
        head = next((chain[0] for c in inner if (chain := chains_of[c]) is not None), rep.id)
        chain = [head]
        for pairs in maps:
            image = by_key.get(_canon(_swap(problem.task(head).key, pairs)))
            if image is None or image.id in problem.fixed:
                break
            chain.append(image.id)
        else:
            out.append(chain)
            for c in inner:  # the classes of the other blocks follow the first block's chains (or none)
                first = chains_of[c]
                used_classes |= {c, *(class_of[pairs[classes[c][0]]] for pairs in maps)}
                if first is None:
                    continue
                out.append(first)
                for pairs in maps:
                    images = [by_key.get(_canon(_swap(problem.task(x).key, pairs))) for x in first]
                    if all(im is not None for im in images):
                        out.append([im.id for im in images if im is not None])
    out += [chain for i, chain in chains_of.items() if chain is not None and i not in used_classes]
    return out
