"""A human played by keyboard commands inside the runtime's Episode (the browser game's hook)."""

from __future__ import annotations

from pathlib import Path

import pytest

from xcook.compiler.pipeline import compile_file
from xcook.diagnostics import XcookError
from xcook.runtime.episode import Episode, EpisodeConfig
from xcook.runtime.mind import default_planner
from xcook.runtime.player import Command, Player

SALAD = str(Path(__file__).resolve().parent.parent / "specs" / "salad.xcook")


def _episode(**kw: object) -> Episode:
    aog = compile_file(SALAD).aog
    cfg = EpisodeConfig(**{"players": ("human",), **kw})  # type: ignore[arg-type]
    return Episode(aog, cfg, default_planner(seed=0), spec=SALAD)


def _run(ep: Episode, ticks: int) -> None:
    for _ in range(ticks):
        ep.tick()


def _walk(ep: Episode, moves: list[str]) -> None:
    player = ep.humans["human"]
    assert isinstance(player, Player)
    for m in moves:
        player.push(Command(move=m))  # type: ignore[arg-type]
        _run(ep, 12)  # one cell at 1 cell/s is 10 ticks


def test_the_player_walks_only_where_commanded_and_the_robot_plays_on() -> None:
    ep = _episode()
    start = tuple(ep.world.bodies["human"].pos)
    robot_start = tuple(ep.world.bodies["robot"].pos)
    _run(ep, 30)
    assert tuple(ep.world.bodies["human"].pos) == start  # no command, no move
    assert tuple(ep.world.bodies["robot"].pos) != robot_start  # the robot mind acts
    _walk(ep, ["up", "right"])
    r0, c0 = start
    assert tuple(ep.world.bodies["human"].pos) == (r0 - 1, c0 + 1)


def test_a_wall_turns_the_player_and_space_starts_the_action_at_the_faced_station() -> None:
    ep = _episode()
    aog = ep.aog
    basket = next(s for s in aog.layout.stations if s.name == "basket")
    # walk to the basket's access cell, then face it
    r, c = (int(v) for v in ep.world.bodies["human"].pos)
    (ar, ac), = [tuple(a) for a in basket.access][:1]
    moves = (["up"] * (r - ar) + ["down"] * (ar - r) + ["right"] * (ac - c) + ["left"] * (c - ac))
    _walk(ep, moves)
    assert ep.world.kitchen.cell_of(ep.world.bodies["human"].pos) == (ar, ac)
    br, bc = basket.cells[0]
    face = {(-1, 0): "up", (1, 0): "down", (0, -1): "left", (0, 1): "right"}[(br - ar, bc - ac)]
    player = ep.humans["human"]
    assert isinstance(player, Player)
    player.push(Command(move=face))  # type: ignore[arg-type]
    _run(ep, 1)
    assert ep.world.kitchen.cell_of(ep.world.bodies["human"].pos) == (ar, ac)  # turned, did not move
    assert player.startable() is not None
    player.push(Command(interact=True))
    _run(ep, 1)
    label = ep.world.tasks.terminal(ep.world.bodies["human"].activity.terminal).label  # type: ignore[union-attr]
    assert label.startswith("pick lettuce") and label.endswith("basket")
    _run(ep, 15)
    assert any(f.startswith("(holding human lettuce") for f in ep.world.fluents)


def test_space_where_nothing_can_start_does_nothing_and_explanations_leave_retention_unknown() -> None:
    ep = _episode(condition="heuristic")
    player = ep.humans["human"]
    assert isinstance(player, Player)
    player.push(Command(interact=True))
    _run(ep, 1)
    assert ep.world.bodies["human"].activity is None
    _run(ep, 150)  # the heuristic explains to an idle human after its idle time
    assert ep.explanations
    assert all(e.retained is None and e.human_erring is None for e in ep.explanations)
    assert player.heard


def test_players_must_be_human_agents() -> None:
    with pytest.raises(XcookError, match="players must be human agents"):
        _episode(players=("robot",))


def test_solo_keeps_the_robots_still() -> None:
    ep = _episode(solo=True)
    robot_start = tuple(ep.world.bodies["robot"].pos)
    _run(ep, 50)
    assert tuple(ep.world.bodies["robot"].pos) == robot_start and not ep.world.done


def test_a_digit_chooses_among_the_actions_possible_at_a_station() -> None:
    ep = _episode()
    basket = next(s for s in ep.aog.layout.stations if s.name == "basket")
    r, c = (int(v) for v in ep.world.bodies["human"].pos)
    (ar, ac), = [tuple(a) for a in basket.access][:1]
    _walk(ep, ["up"] * (r - ar) + ["down"] * (ar - r) + ["right"] * (ac - c) + ["left"] * (c - ac))
    player = ep.humans["human"]
    assert isinstance(player, Player)
    options = player.options()
    labels = [ep.world.tasks.terminal(t).label for t in options]
    assert len(options) >= 2 and all(label.startswith("pick ") for label in labels), labels
    assert player.startable() == options[0]  # space: the first
    player.push(Command(action=options[1]))
    _run(ep, 1)
    assert ep.world.bodies["human"].activity.terminal == options[1]  # type: ignore[union-attr]
    assert player.options() == []  # busy
    player.push(Command(action=options[0]))  # not startable now: nothing happens, nothing is kept
    _run(ep, 1)
    assert ep.world.bodies["human"].activity.terminal == options[1]  # type: ignore[union-attr]
