"""The truth audit of explanations: each statement an explanation makes, checked against what was true
in the simulation when it was said (the simulated human's real error, belief and pursuit; the robot's
action). ``benchmarks/audit_explanations.py`` prints its tables; tests hold it at zero faults.

Text checks (any version of xcook; ``text_faults``): a sentence said twice, a bare "I am waiting.",
raw notation (an atom, a name with its number, a hyphenated spec name: agents' names excepted), a
belief claimed of a human whose error is not that belief. Statement checks (``audit_episode``): "I am
waiting" while the speaker acts;
"you may think F" of a human who never believed F; what tells the human nothing new (the goal it
already pursues, no other step); the cause, where the explanation names one, against the real one; and
whether what it says answers the real cause (the named cause, or either of the two it answers when the
evidence singles out neither).
"""

from __future__ import annotations

import re
from collections import Counter
from dataclasses import dataclass, field, replace
from typing import Literal

from xcook.compiler import ir
from xcook.runtime.episode import Episode, EpisodeConfig, ExplanationRecord
from xcook.runtime.humans import CAUSE, ErrorKind, HumanTraits, SimulatedHuman
from xcook.runtime.mind import default_planner
from xcook.runtime.params import Params

ATOM = re.compile(r"\([a-z][\w-]*(?: [\w?-]+)+\)")
NUMBERED = re.compile(r"\b[a-z]+[-_]?\d+\b")
HYPHENATED = re.compile(r"\b[a-z]+-[a-z]+\b")
BELIEF = re.compile(r"you may think|you seem to believe", re.I)
COSTLY = 2.0  # seconds misled: an error worth explaining
Level = Literal[1, 2, 3]


def sentences(text: str) -> list[str]:
    return [s.strip() for s in re.split(r"(?<=[.!?])\s+", text) if s.strip()]


def text_faults(text: str, error: str, names: frozenset[str] = frozenset()) -> list[str]:
    """What is wrong with an explanation's text (``error``: the human's real belief error; ``names``:
    the agents' names, which are how the kitchen calls them, "arm1" included)."""
    out = []
    said = sentences(text)
    if len(said) != len(set(said)):
        out.append("repeated")
    if "I am waiting." in said:
        out.append("bare wait")
    if ATOM.search(text) or any(m.group() not in names for r in (NUMBERED, HYPHENATED) for m in r.finditer(text)):
        out.append("raw")
    if BELIEF.search(text) and error != "fluent":
        out.append("false belief")
    return out


@dataclass
class Audit:
    """Counts over episodes: faults by kind, explanations, causes named right, who was told."""

    counts: Counter[str] = field(default_factory=Counter)


def audit_episode(aog: ir.AoG, condition: str, seed: int, traits: HumanTraits, level: Level, audit: Audit) -> None:
    """Run one episode and check every explanation it gives as it is given."""
    error = traits.error
    ep = Episode(aog, EpisodeConfig(condition=condition, seed=seed, params=Params(level=level), traits=traits),
                 default_planner(seed=seed))
    wrong = {h: dict(x.belief.fluents) for h, x in ep.humans.items() if hasattr(x, "belief")}
    names = frozenset(a.name for a in aog.agents)
    seen, told_while_erring = 0, False
    c = audit.counts
    while not ep.done():
        doing = {h: _doing(x) for h, x in ep.humans.items() if isinstance(x, SimulatedHuman)}  # before it is told
        ep.tick()
        for rec in ep.explanations[seen:]:
            _check(ep, rec, error, condition, wrong.get(rec.receiver, {}), doing.get(rec.receiver), names, c)
            told_while_erring |= bool(rec.human_erring)
        seen = len(ep.explanations)
    summary = ep.summary()
    if error == "none":
        c[f"right-belief episodes {condition}"] += 1
        c[f"right-belief told {condition}"] += len(summary.explanations)
    elif summary.misled_time >= COSTLY:
        c[f"costly episodes {condition}"] += 1
        c[f"costly caught {condition}"] += told_while_erring


def _doing(human: SimulatedHuman) -> tuple[str | None, str | None]:
    """What the human pursues, and the step it would take next, by its own belief."""
    sid = human.intention()
    return sid, human.next_action(sid, human.belief) if sid is not None else None


def _check(ep: Episode, rec: ExplanationRecord, error: str, condition: str, wrong: dict[str, bool],
           doing: tuple[str | None, str | None] | None, names: frozenset[str], c: Counter[str]) -> None:
    """One explanation against the truth (``doing``: what the human pursued and would do next before it)."""
    data = rec.data
    truth, its_step = doing or (None, None)
    c["explanations"] += 1
    c[f"explanations {condition}"] += 1
    faults = text_faults(rec.text, error, names)
    if "I am waiting" in rec.text and ep.world.running_action(str(data.get("speaker") or "")) is not None:
        faults.append("waiting")
    cause = data.get("cause")
    if isinstance(cause, dict) and cause.get("claimed") and "false belief" not in faults:
        if wrong.get(str(cause.get("fluent"))) is not (not cause.get("truth")):  # it never believed it that way
            faults.append("false belief")
    c.update(faults)
    c["faulty"] += bool(faults)
    goal = data.get("human_subtask")
    if condition == "mind" and goal is not None and truth == goal and data.get("human_action") in (None, its_step):
        c["nothing new"] += 1
    if rec.human_erring and error in CAUSE and isinstance(cause, dict):
        real = CAUSE[error]
        c[f"warranted {real}"] += 1
        said = [cause.get("kind")] + ([] if cause.get("named") else list(cause.get("rivals") or []))
        c[f"answered {real}"] += real in said
        if cause.get("named"):
            c[f"named {real}"] += 1
            c[f"cause right {real}"] += cause.get("kind") == real


def audit(aogs: list[ir.AoG], population: list[HumanTraits], errors: tuple[ErrorKind, ...], level: Level = 3,
          conditions: tuple[str, ...] = ("mind", "heuristic")) -> Audit:
    """The audit over every AoG, error, condition and participant (participant i runs with seed i)."""
    out = Audit()
    for aog in aogs:
        for error in errors:
            for condition in conditions:
                for i, traits in enumerate(population):
                    audit_episode(aog, condition, i, replace(traits, error=error), level, out)
    return out
