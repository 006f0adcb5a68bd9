"""A human agent played by a person: its actions come from keyboard commands, not from a model.

The browser game (``xcook serve``) pushes one :class:`Command` per input; on each tick the
:class:`Episode` calls :meth:`Player.act`, which applies what arrived since the last tick:

- a move (``up``/``down``/``left``/``right``) walks one cell that way when the agent is free (not
  walking, not in an action); a move that arrives while it walks is kept and applied on arrival
  (the last one wins), so holding an arrow walks on and a tap is never lost;
- ``interact`` (space), after the move of the same tick (so a turn towards a station and space
  work together), starts an action the agent can start where it stands: one at the station it
  faces (its last move's direction) first, else at any station it is at; nothing when none can start;
- ``action`` (a digit key on the page: one of the :meth:`Player.options` the last state listed)
  starts that action instead, if it can still start (else nothing), so a participant at a station
  with several possible actions (a fridge with patties and tomatoes) chooses which.

It has the interface the episode uses of a :class:`~xcook.runtime.humans.SimulatedHuman`, with what
is unknown about a person left unknown: ``erring``, ``misled`` and ``receive`` (was an explanation taken in?)
return None.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from xcook.runtime.humans import Heard
from xcook.runtime.world import World

Move = Literal["up", "down", "left", "right"]
STEPS: dict[str, tuple[int, int]] = {"up": (-1, 0), "down": (1, 0), "left": (0, -1), "right": (0, 1)}


@dataclass(frozen=True)
class Command:
    move: Move | None = None
    interact: bool = False
    action: str | None = None  # a terminal id: start this one (one of options())


class Player:
    def __init__(self, world: World, name: str) -> None:
        self.world = world
        self.name = name
        self.facing: tuple[int, int] = (1, 0)
        self.current: str | None = None  # the sub-task of its last action
        self.initial_error = "unknown"
        self.truth = None
        self.heard: list[Heard] = []
        self._move: Move | None = None
        self._interact = False
        self._action: str | None = None

    def push(self, command: Command) -> None:
        if command.move is not None:
            self._move = command.move
        self._interact = self._interact or command.interact
        if command.action is not None:
            self._action = command.action

    @property
    def erring(self) -> bool | None:
        return None

    @property
    def misled(self) -> bool | None:
        return None

    def receive(self, heard: Heard) -> bool | None:
        self.heard.append(heard)
        return None

    def act(self) -> None:
        w, body = self.world, self.world.bodies[self.name]
        if self._move is not None and not body.busy and not body.moving:
            step = STEPS[self._move]
            self._move = None
            self.facing = step
            r, c = w.kitchen.cell_of(body.pos)
            target = (r + step[0], c + step[1])
            if w.kitchen.is_floor(target):
                w.command_path(self.name, [target])
        if self._interact or self._action is not None:
            chosen, self._action, self._interact = self._action, None, False
            options = self.options()
            tid = (chosen if chosen in options else None) if chosen is not None else next(iter(options), None)
            if tid is not None:
                w.start(self.name, tid)
                self.current = w.tasks.subtask_of.get(tid, self.current)

    def options(self) -> list[str]:
        """The actions the agent could start now where it stands: those at the faced station first,
        then the others (AoG order); space starts the first."""
        w = self.world
        if w.bodies[self.name].busy or w.bodies[self.name].moving:
            return []
        r, c = w.kitchen.cell_of(w.bodies[self.name].pos)
        faced = (r + self.facing[0], c + self.facing[1])
        options = [t.id for t in w.aog.terminals() if w.can_start(self.name, t.id)]

        def faces(tid: str) -> bool:
            station = w.tasks.terminal(tid).station
            return station is not None and faced in {tuple(x) for x in w.kitchen.stations[station].cells}

        return sorted(options, key=lambda t: not faces(t))  # stable: AoG order within each group

    def startable(self) -> str | None:
        """The action space would start now (the first of :meth:`options`)."""
        return next(iter(self.options()), None)
