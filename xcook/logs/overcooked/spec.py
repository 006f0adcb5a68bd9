"""An xcook spec for an Overcooked-AI layout: the soup recipe on that kitchen.

Overcooked grid symbols: ``X`` counter, ``O`` onion dispenser, ``T`` tomato dispenser, ``D`` dish
dispenser, ``P`` pot, ``S`` serving window, ``1``/``2`` the players' start cells, space floor.
In the spec every Overcooked counter is a cell of one station ``counter`` (symbol ``C``), each pot is
its own station (``pot1`` = ``P``, ``pot2`` = ``Q``, ...), the two players are agents ``p0``
(start ``a``) and ``p1`` (start ``b``). Grid cells map one to one, ``(row, col) = (y, x)``.

The recipe follows the rules the trials were played under (:mod:`xcook.logs.overcooked.rules`).
2019 rules: three onions into a pot, cooking starts at three (the ``cook`` terminal, done at the pot,
not an interaction), a dish from the dish dispenser, the soup into it at the pot, delivery at the
serving window; the AoG's sub-tasks are ``add-onion`` (fetch an onion, put it in a pot) and
``serve-soup`` (fetch a dish, scoop, deliver). 2020 rules: ``make-soup`` is an Or over the orders
(one method per recipe, equally likely), each ingredient its own sub-task (``add-onion``,
``add-tomato``), then ``start-cooking`` (the ``start-cook`` interaction at the pot, empty-handed),
then ``serve-soup``. Ingredients and dishes are fetched directly or relayed over a counter, only
relayed where no single player reaches both ends. One soup per pot (``soups_per_pot`` more).
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass

from xcook.compiler.layout import bfs, read_grid
from xcook.diagnostics import Kind, XcookError
from xcook.logs.overcooked.rules import RULES_2019, Rules
from xcook.logs.overcooked.source import INGREDIENTS, TICK

# the layout names of the 2019 data and the names later releases gave them
LAYOUT_ALIASES = {"random0": "forced_coordination", "random3": "counter_circuit"}

# Overcooked symbol -> (station name, station kind); pots are numbered separately
_STATIONS = {
    "O": ("onion-dispenser", "onion_dispenser"),
    "T": ("tomato-dispenser", "tomato_dispenser"),
    "D": ("dish-dispenser", "dish_dispenser"),
    "S": ("serving", "serving"),
    "X": ("counter", "counter"),
}
_SYMBOL = {"O": "O", "T": "T", "D": "D", "S": "S", "X": "C"}
_POT_SYMBOLS = "PQRUVWYZ"
STATION_KINDS = ("onion_dispenser", "tomato_dispenser", "dish_dispenser", "pot", "serving", "counter")


@dataclass(frozen=True)
class Kitchen:
    """An Overcooked layout translated to xcook's grid."""

    name: str
    rows: list[str]  # xcook symbols
    station_cells: dict[str, list[tuple[int, int]]]  # station name -> cells (row, col)
    station_kind: dict[str, str]  # station name -> kind
    symbols: dict[str, str]  # station name -> xcook symbol
    starts: dict[str, tuple[int, int]]  # p0/p1 -> start cell

    def cell_station(self) -> dict[tuple[int, int], str]:
        return {cell: name for name, cells in self.station_cells.items() for cell in cells}

    @property
    def pots(self) -> list[str]:
        return [n for n, k in self.station_kind.items() if k == "pot"]


def kitchen(name: str, grid: list[str] | list[list[str]]) -> Kitchen:
    """Translate an Overcooked grid (rows of symbols) into a :class:`Kitchen`."""
    rows_in = ["".join(r) for r in grid]
    width = max((len(r) for r in rows_in), default=0)
    if not rows_in or width == 0:
        raise XcookError(f"layout {name!r}: empty grid", Kind.BAD_VALUE)
    out: list[str] = []
    cells: dict[str, list[tuple[int, int]]] = {}
    kinds: dict[str, str] = {}
    symbols: dict[str, str] = {}
    starts: dict[str, tuple[int, int]] = {}
    pots: dict[tuple[int, int], str] = {}
    for r, row in enumerate(rows_in):
        line = []
        for c, ch in enumerate(row.ljust(width, "X")):
            if ch == "P":
                pot = f"pot{len(pots) + 1}"
                if len(pots) >= len(_POT_SYMBOLS):
                    raise XcookError(f"layout {name!r}: more than {len(_POT_SYMBOLS)} pots", Kind.BAD_VALUE)
                pots[(r, c)] = pot
                sym = _POT_SYMBOLS[len(pots) - 1]
                cells[pot] = [(r, c)]
                kinds[pot], symbols[pot] = "pot", sym
                line.append(sym)
            elif ch in _STATIONS:
                station, kind = _STATIONS[ch]
                cells.setdefault(station, []).append((r, c))
                kinds[station], symbols[station] = kind, _SYMBOL[ch]
                line.append(_SYMBOL[ch])
            elif ch in "12":
                agent = f"p{int(ch) - 1}"
                starts[agent] = (r, c)
                line.append("a" if ch == "1" else "b")
            elif ch == " ":
                line.append(" ")
            else:
                raise XcookError(f"layout {name!r}: unknown Overcooked symbol {ch!r} at row {r}, column {c}",
                                 Kind.LAYOUT_UNKNOWN_SYMBOL)
        out.append("".join(line))
    return Kitchen(name=name, rows=out, station_cells=cells, station_kind=kinds, symbols=symbols,
                   starts=starts)


def _comment(text: str) -> str:
    """Text for a one-line comment: as is when plain, else quoted with every non-ASCII character escaped."""
    return text if re.fullmatch(r"[A-Za-z0-9_.-]+", text) else json.dumps(text)


def with_starts(k: Kitchen, starts: dict[str, tuple[int, int]]) -> Kitchen:
    """The kitchen with the players' start cells moved (grids without ``1``/``2`` take them from the
    first recorded state)."""
    rows = [list(r) for r in k.rows]
    for r, row in enumerate(rows):
        for c, ch in enumerate(row):
            if ch in "ab":
                rows[r][c] = " "
    for agent, (r, c) in starts.items():
        rows[r][c] = "a" if agent == "p0" else "b"
    return Kitchen(name=k.name, rows=["".join(r) for r in rows], station_cells=k.station_cells,
                   station_kind=k.station_kind, symbols=k.symbols, starts=dict(starts))


_PICK_PLACE = """\
  (:action pick
    :parameters (?a - agent ?o - object ?s - station)
    :location ?s
    :duration 0.45
    :precondition (and (at ?o ?s) (hand-empty ?a))
    :effect (and (holding ?a ?o) (not (at ?o ?s)) (not (hand-empty ?a))))

  (:action place
    :parameters (?a - agent ?o - object ?s - station)
    :location ?s
    :duration 0.45
    :precondition (holding ?a ?o)
    :effect (and (at ?o ?s) (hand-empty ?a) (not (holding ?a ?o))))

"""

_SCOOP = """\
  (:action scoop
    :parameters (?a - agent ?d - dish ?p - soup ?s - station)
    :location ?s
    :duration {scoop}
    :precondition (and (holding ?a ?d) (cooking ?p ?s))
    :effect (and (in-dish ?p ?d) (not (cooking ?p ?s))))

  (:action deliver
    :parameters (?a - agent ?d - dish ?p - soup)
    :location serving
    :duration 0.45
    :precondition (and (holding ?a ?d) (in-dish ?p ?d))
    :effect (and (delivered ?p) (hand-empty ?a) (not (holding ?a ?d))))

"""

_SERVE = """\
  ; sub-task: fetch a dish, scoop the soup, deliver it
  (:method dish-and-deliver
    :parameters (?p - soup ?s - station ?d - dish ?a - agent)
    :task (serve-soup ?p ?s ?d)
    :probability 0.8
    :ordered-subtasks (and (pick ?a ?d dish-dispenser) (scoop ?a ?d ?p ?s) (deliver ?a ?d ?p)))

  ; or the dish is passed over a counter first
  (:method relay-dish
    :parameters (?p - soup ?s - station ?d - dish)
    :task (serve-soup ?p ?s ?d)
    :probability 0.2
    :ordered-subtasks (and (dish-to-counter ?d) (serve-from-counter ?p ?s ?d)))

  (:method dish-onto-counter
    :parameters (?d - dish ?a - agent)
    :task (dish-to-counter ?d)
    :ordered-subtasks (and (pick ?a ?d dish-dispenser) (place ?a ?d counter)))

  (:method dish-off-counter
    :parameters (?p - soup ?s - station ?d - dish ?a - agent)
    :task (serve-from-counter ?p ?s ?d)
    :ordered-subtasks (and (pick ?a ?d counter) (scoop ?a ?d ?p ?s) (deliver ?a ?d ?p)))"""

def _ingredient_methods(x: str) -> str:
    """The sub-task of putting one ingredient ``x`` into a pot: fetched, or relayed over a counter."""
    return f"""\
  ; sub-task: fetch {'an' if x[0] in 'aeiou' else 'a'} {x} and put it into the pot
  (:method fetch-{x}
    :parameters (?o - {x} ?s - station ?a - agent)
    :task (add-{x} ?o ?s)
    :probability 0.8
    :ordered-subtasks (and (pick ?a ?o {x}-dispenser) (put-in-pot ?a ?o ?s)))

  ; or pass it over a counter (forced coordination)
  (:method relay-{x}
    :parameters (?o - {x} ?s - station)
    :task (add-{x} ?o ?s)
    :probability 0.2
    :ordered-subtasks (and ({x}-to-counter ?o) ({x}-from-counter ?o ?s)))

  (:method {x}-onto-counter
    :parameters (?o - {x} ?a - agent)
    :task ({x}-to-counter ?o)
    :ordered-subtasks (and (pick ?a ?o {x}-dispenser) (place ?a ?o counter)))

  (:method {x}-off-counter
    :parameters (?o - {x} ?s - station ?a - agent)
    :task ({x}-from-counter ?o ?s)
    :ordered-subtasks (and (pick ?a ?o counter) (put-in-pot ?a ?o ?s)))

"""


_DOMAIN_2019 = f"""\
(define (domain overcooked-onion-soup)
  (:requirements :typing :negative-preconditions :hierarchy :xcook)
  (:types ingredient container food - object
          onion - ingredient
          dish - container
          soup - food)
  (:predicates (at ?o - object ?s - station)
               (holding ?a - agent ?o - object)
               (hand-empty ?a - agent)
               (in-pot ?o - onion ?s - station)
               (cooking ?p - soup ?s - station)
               (in-dish ?p - soup ?d - dish)
               (delivered ?p - soup))

{_PICK_PLACE}  (:action put-in-pot
    :parameters (?a - agent ?o - onion ?s - station)
    :location ?s
    :duration 0.45
    :precondition (holding ?a ?o)
    :effect (and (in-pot ?o ?s) (hand-empty ?a) (not (holding ?a ?o))))

  ; 2019 rules: cooking starts by itself when the third onion is in
  (:action cook
    :parameters (?a - agent ?x ?y ?z - onion ?p - soup ?s - station)
    :location ?s
    :duration 0.15
    :precondition (and (in-pot ?x ?s) (in-pot ?y ?s) (in-pot ?z ?s))
    :effect (and (cooking ?p ?s) (not (in-pot ?x ?s)) (not (in-pot ?y ?s)) (not (in-pot ?z ?s))))

{_SCOOP.format(scoop="3.0")}  (:task make-soup :parameters (?p - soup ?s - station ?x ?y ?z - onion ?d - dish))
  (:task add-onion :parameters (?o - onion ?s - station))
  (:task start-cooking :parameters (?p - soup ?s - station ?x ?y ?z - onion))
  (:task serve-soup :parameters (?p - soup ?s - station ?d - dish))
  (:task onion-to-counter :parameters (?o - onion))
  (:task onion-from-counter :parameters (?o - onion ?s - station))
  (:task dish-to-counter :parameters (?d - dish))
  (:task serve-from-counter :parameters (?p - soup ?s - station ?d - dish))

  (:method onion-soup
    :parameters (?p - soup ?s - station ?x ?y ?z - onion ?d - dish)
    :task (make-soup ?p ?s ?x ?y ?z ?d)
    :subtasks (and (o1 (add-onion ?x ?s)) (o2 (add-onion ?y ?s)) (o3 (add-onion ?z ?s))
                   (c (start-cooking ?p ?s ?x ?y ?z)) (v (serve-soup ?p ?s ?d)))
    :ordering (and (< o1 c) (< o2 c) (< o3 c) (< c v)))

{_ingredient_methods("onion")}  (:method cook-at-three
    :parameters (?p - soup ?s - station ?x ?y ?z - onion ?a - agent)
    :task (start-cooking ?p ?s ?x ?y ?z)
    :ordered-subtasks (cook ?a ?x ?y ?z ?p ?s))

{_SERVE})
"""


def reachable_stations(k: Kitchen) -> dict[str, set[str]]:
    """Per player, the stations it can work at (from a floor cell next to them it can walk to)."""
    symbols = set(k.symbols.values())
    grid = read_grid(k.rows, symbols, {"a", "b"})
    out: dict[str, set[str]] = {}
    for agent, start in k.starts.items():
        floor = set(bfs(grid, [start]))
        out[agent] = {s for s, sym in k.symbols.items() if floor & set(grid.access_cells(sym))}
    return out


_DOMAIN_2020 = """\
(define (domain overcooked-2020)
  (:requirements :typing :negative-preconditions :hierarchy :xcook)
  (:types ingredient container food - object
          onion tomato - ingredient
          dish - container
          soup - food)
  (:predicates (at ?o - object ?s - station)
               (holding ?a - agent ?o - object)
               (hand-empty ?a - agent)
               (in-pot ?o - ingredient ?s - station)
               (filled ?s - station)
               (cooking ?p - soup ?s - station)
               (in-dish ?p - soup ?d - dish)
               (delivered ?p - soup))

{pick_place}  (:action put-in-pot
    :parameters (?a - agent ?o - ingredient ?s - station)
    :location ?s
    :duration 0.45
    :precondition (holding ?a ?o)
    :effect (and (in-pot ?o ?s) (filled ?s) (hand-empty ?a) (not (holding ?a ?o))))

  ; 2020 rules: a player starts the cooking (interacts with the pot, empty-handed)
  (:action start-cook
    :parameters (?a - agent ?p - soup ?s - station)
    :location ?s
    :duration 0.15
    :precondition (and (hand-empty ?a) (filled ?s))
    :effect (and (cooking ?p ?s) (not (filled ?s))))

  ; scooping waits for the soup: the mean cook time of the recipes cooked in the trials
{scoop}  (:task make-soup :parameters ({soup_params}))
{ingredient_tasks}  (:task start-cooking :parameters (?p - soup ?s - station))
  (:task serve-soup :parameters (?p - soup ?s - station ?d - dish))
  (:task dish-to-counter :parameters (?d - dish))
  (:task serve-from-counter :parameters (?p - soup ?s - station ?d - dish))

  ; the orders of the trials, one method each, equally likely (none gives a :probability)
{recipes}
{ingredient_methods}  (:method cook-by-hand
    :parameters (?p - soup ?s - station ?a - agent)
    :task (start-cooking ?p ?s)
    :ordered-subtasks (start-cook ?a ?p ?s))

{serve})
"""


def _recipe_method(recipe: tuple[str, ...], params: str, args: str) -> str:
    """One order: its ingredients into the pot (the soup's first onion parameters, then tomatoes),
    then start the cooking, then serve."""
    used: dict[str, int] = {}
    calls = []
    for n, x in enumerate(recipe):
        used[x] = used.get(x, 0) + 1
        calls.append(f"(i{n + 1} (add-{x} ?{x[0]}{used[x]} ?s))")
    order = " ".join(f"(< i{n + 1} c)" for n in range(len(recipe)))
    return f"""\
  (:method soup-{'-'.join(recipe)}
    :parameters ({params})
    :task (make-soup {args})
    :subtasks (and {' '.join(calls)}
                   (c (start-cooking ?p ?s)) (v (serve-soup ?p ?s ?d)))
    :ordering (and {order} (< c v)))
"""


def ingredients_of(orders: tuple[tuple[str, ...], ...]) -> dict[str, int]:
    """Ingredient -> the most of it one order takes (in INGREDIENTS order)."""
    return {x: n for x in INGREDIENTS if (n := max(o.count(x) for o in orders)) > 0}


def makeable(k: Kitchen, orders: tuple[tuple[str, ...], ...]) -> tuple[tuple[str, ...], ...]:
    """The orders whose ingredients the kitchen has a dispenser of."""
    return tuple(o for o in orders if all(f"{x}-dispenser" in k.station_cells for x in o))


def _domain(k: Kitchen, rules: Rules = RULES_2019) -> str:
    """The domain of ``rules``, without the direct methods no single player can carry out on this kitchen."""
    reach = reachable_stations(k).values()
    pots = set(k.pots)
    direct_dish = any({"dish-dispenser", "serving"} <= r and r & pots for r in reach)
    if rules.year == "2019":
        text, used = _DOMAIN_2019, ["onion"]
    else:
        have = ingredients_of(makeable(k, rules.orders))
        used = list(have)
        soup = _soup_params(have)
        args = " ".join(w for w in soup.split() if w.startswith("?"))
        text = _DOMAIN_2020.format(
            pick_place=_PICK_PLACE, scoop=_SCOOP.format(scoop=f"{rules.cook_ticks * TICK:.2f}"),
            soup_params=soup,
            ingredient_tasks="".join(f"  (:task add-{x} :parameters (?o - {x} ?s - station))\n"
                                     f"  (:task {x}-to-counter :parameters (?o - {x}))\n"
                                     f"  (:task {x}-from-counter :parameters (?o - {x} ?s - station))\n"
                                     for x in used),
            recipes="\n".join(_recipe_method(o, soup, args) for o in makeable(k, rules.orders)),
            ingredient_methods="".join(_ingredient_methods(x) for x in used), serve=_SERVE)
    for x in used:
        if not any(f"{x}-dispenser" in r and r & pots for r in reach):
            text = _drop_method(text, f"fetch-{x}")
            relay = f"    :task (add-{x} ?o ?s)\n    :probability 0.2\n"
            text = text.replace(relay, relay.replace("0.2", "1.0"), 1)
    if not direct_dish:
        text = _drop_method(text, "dish-and-deliver")
        text = text.replace(_RELAY_DISH_P, _RELAY_DISH_P.replace("0.2", "1.0"), 1)
    return text


def _soup_params(have: dict[str, int]) -> str:
    """make-soup's parameters: the soup, its pot, as many of each ingredient as an order takes, a dish."""
    ings = " ".join(" ".join(f"?{x[0]}{n + 1}" for n in range(m)) + f" - {x}" for x, m in have.items())
    return f"?p - soup ?s - station {ings} ?d - dish"


_RELAY_DISH_P = "    :task (serve-soup ?p ?s ?d)\n    :probability 0.2\n"


def _drop_method(text: str, name: str) -> str:
    start = text.index(f"  (:method {name}\n")
    end = text.index("\n\n", start)
    return text[:start] + text[end + 2:]


def spec_text(k: Kitchen, *, soups_per_pot: int = 1, source: str = "", problem: str | None = None,
              rules: Rules = RULES_2019) -> str:
    """The .xcook text of the soup task on kitchen ``k`` under ``rules`` (``problem``: the problem's
    name, ``overcooked-<layout name>`` by default, made a valid name)."""
    pots = k.pots
    orders = makeable(k, rules.orders) if rules.year == "2020" else rules.orders
    if not orders:
        raise XcookError(f"layout {k.name!r} has no dispenser of the ingredients of any of its orders "
                         f"({', '.join('+'.join(o) for o in rules.orders)})", Kind.BAD_VALUE)
    have = ingredients_of(orders)
    what = "an onion soup" if rules.year == "2019" else "a soup"
    for need in (*(f"{x}-dispenser" for x in have), "dish-dispenser", "serving"):
        if need not in k.station_cells:
            raise XcookError(f"layout {k.name!r} has no {need} ({what} needs one)", Kind.BAD_VALUE)
    if not pots:
        raise XcookError(f"layout {k.name!r} has no pot", Kind.BAD_VALUE)
    if set(k.starts) != {"p0", "p1"}:
        raise XcookError(f"layout {k.name!r}: the start cells of both players are needed", Kind.AGENT_START)
    soups = [(f"soup{i + 1}", pots[i % len(pots)]) for i in range(len(pots) * soups_per_pot)]
    n = len(soups)
    objects = [" ".join(f"{x}{i + 1}" for i in range(m * n)) + f" - {x}" for x, m in have.items()]
    dishes = " ".join(f"dish{i + 1}" for i in range(n))
    names = " ".join(s for s, _ in soups)
    rows = "\n           ".join(f'"{r}"' for r in k.rows)
    stations = " ".join(f"({k.symbols[s]} {s})" for s in sorted(k.station_cells, key=lambda s: k.symbols[s]))
    init = [f"(at {x}{i + 1} {x}-dispenser)" for x, m in have.items() for i in range(m * n)]
    init += [f"(at dish{i + 1} dish-dispenser)" for i in range(n)]
    init += ["(hand-empty p0)", "(hand-empty p1)"]
    htn = " ".join(
        f"(m{i + 1} (make-soup {s} {pot} "
        + " ".join(f"{x}{m * i + j + 1}" for x, m in have.items() for j in range(m)) + f" dish{i + 1}))"
        for i, (s, pot) in enumerate(soups)
    )
    goal = " ".join(f"(delivered {s})" for s, _ in soups)
    alias = LAYOUT_ALIASES.get(k.name)
    head = f"; Overcooked-AI layout {_comment(k.name)}" + (f" (later called {alias})" if alias else "")
    head += f"; generated by xcook import overcooked{' from ' + _comment(source) if source else ''}.\n"
    name = re.sub(r"[^A-Za-z0-9-]+", "-", problem or k.name).strip("-") or "layout"
    if rules.year == "2019":
        head += "; Onion soup, 2019 rules: three onions into a pot, cooking starts at three, a dish, deliver.\n\n"
        domain = "overcooked-onion-soup"
    else:
        head += ("; 2020 rules (read from the trials): onions and tomatoes, a pot takes 1-3, a player starts "
                 "the cooking, a dish, deliver.\n; The orders: " + ", ".join("+".join(o) for o in orders) + ".\n\n")
        domain = "overcooked-2020"
    objs = "\n            ".join([*objects, f"{dishes} - dish", f"{names} - soup"])
    problem = f"""
(define (problem overcooked-{name})
  (:domain {domain})
  (:objects {objs})
  (:agents (p0 :start a :speed 6.67)
           (p1 :start b :speed 6.67))
  (:layout {rows})
  (:stations {stations})
  (:init {' '.join(init)})
  (:htn :subtasks (and {htn}))
  (:goal (and {goal})))
"""
    return head + _domain(k, rules) + problem
