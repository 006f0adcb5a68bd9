"""``report.md``: the study's results written like the paper's results paragraph (Sec. VI-C of
Gao et al.), with this study's numbers, then the comparison with the paper and the tables."""

from __future__ import annotations

from typing import Any

from xcook.study.analysis import SMALL
from xcook.study.results import LABELS
from xcook.study.stats import fmt_p

ORDINALS = {1: "first", 2: "second", 3: "third", 4: "fourth"}
PAPER = {"order1": {"F": 2.038, "df": (2, 24), "p": 0.152, "mind-control": 0.044, "mind-heuristic": 0.120},
         "order2": {"F": 0.425, "df": (2, 24), "p": 0.658}}


def _label(c: str) -> str:
    return f'"{LABELS.get(c, c)}"'


def _f(a: dict[str, Any]) -> str:
    if a["F"] is None:
        return f"F not defined: {a.get('note', 'no data')}"
    return f"F({a['df_between']}, {a['df_within']}) = {a['F']:.3f}, {fmt_p(a['p'])}"


def _significant(p: float | None, block: dict[str, Any]) -> bool:
    """Whether the report may call this test's difference significant: p < .05 and no caution."""
    return p is not None and p < 0.05 and not block.get("caution")


def _effect(block: dict[str, Any], what: str) -> str:
    """The ANOVA's sentence: "found a significant effect / no significant effect of the condition on
    WHAT (F...)"; with small groups (a caution) only the numbers, no claim."""
    a = block["anova"]
    if block.get("caution"):
        return (f"compared {what} across the conditions with a one-way ANOVA ({_f(a)}; with groups this small "
                "no conclusion is drawn)")
    if a["p"] is None:
        return f"could not test the effect of the condition on {what} ({_f(a)})"
    found = "a significant effect" if _significant(a["p"], block) else "no significant effect"
    return f"found {found} of the condition on {what} ({_f(a)})"


def _mean(block: dict[str, Any], c: str, unit: str = "s") -> str:
    g = block["groups"][c]
    if g["mean"] is None:
        why = block.get("not_applicable", {}).get(c)
        return f"not applicable ({why})" if why else "no data"
    sd = "" if g["sd"] is None else f", SD = {g['sd']:.1f}"
    return f"M = {g['mean']:.1f}{' ' + unit if unit else ''}{sd}"


def _pairs(block: dict[str, Any]) -> dict[tuple[str, str], dict[str, Any]]:
    out = {}
    for t in block["tukey"]:
        out[(t["a"], t["b"])] = t
        out[(t["b"], t["a"])] = {**t, "diff": None if t["diff"] is None else -t["diff"], "ci_low": None,
                                 "ci_high": None}
    return out


def _posthoc(block: dict[str, Any], focus: str, others: list[str], what: str) -> str:
    """The Tukey sentence: "faster" or "slower" only where the test is significant (and the groups are
    not small); otherwise the means and p, and that the difference was not significant."""
    pairs = _pairs(block)
    tests = [(c, t) for c in others if (t := pairs.get((focus, c))) is not None and t["diff"] is not None]
    if not tests:
        return ""
    if block.get("caution"):
        parts = [f"against {_label(c)} ({_mean(block, c)}) {fmt_p(t['p'])}" for c, t in tests]
        return (f" Tukey HSD tests, {_label(focus)} ({_mean(block, focus)}) " + "; ".join(parts)
                + " (with groups this small no conclusion is drawn).")
    parts = []
    for c, t in tests:
        if _significant(t["p"], block):
            faster = "faster" if t["diff"] < 0 else "slower"
            parts.append(f"significantly {faster} than under {_label(c)} ({_mean(block, c)}; {fmt_p(t['p'])})")
        else:
            parts.append(f"in a time not significantly different from that under {_label(c)} ({_mean(block, c)}; "
                         f"{fmt_p(t['p'])})")
    return (f" Post-hoc comparisons using the Tukey HSD tests showed that under {_label(focus)} "
            f"({_mean(block, focus)}) teams finished {what} " + ", and ".join(parts) + ".")


def _order_paragraph(block: dict[str, Any], conds: list[str], figure: str) -> str:
    k = block["order"]
    which = ORDINALS.get(k, f"#{k}")
    a = block["anova"]
    lead = f"As shown in Figure [{figure}]({figure}.png), we" if k == 1 else f"For the {which} order, we"
    text = f"{lead} {_effect(block, f'the completion time of the {which} order')}."
    focus = "mind" if "mind" in conds else conds[-1]
    others = [c for c in conds if c != focus]
    posthoc = _posthoc(block, focus, others, f"the {which} order") if others else ""
    if posthoc:
        text += posthoc
    elif a.get("note") or block.get("tukey_note"):
        text += f" ({block.get('tukey_note') or a.get('note')}.)"
    excluded = {c: n for c, n in block["excluded"].items() if n}
    if excluded:
        text += (" Left out because they did not deliver this order: "
                 + ", ".join(f"{n} under {_label(c)}" for c, n in excluded.items()) + ".")
    return text


def _verdict(stats: dict[str, Any]) -> list[str]:
    conds = stats["conditions"]
    if not {"control", "heuristic", "mind"} <= set(conds) or len(stats["orders"]) < 2:
        return ["The comparison with the paper needs the control, heuristic and mind conditions and two orders."]
    o1, o2 = stats["orders"][0], stats["orders"][1]
    means = {c: o1["groups"][c]["mean"] for c in conds}
    pairs = _pairs(o1)
    mc, mh = pairs.get(("mind", "control")), pairs.get(("mind", "heuristic"))
    fastest = min((c for c in means if means[c] is not None), key=lambda c: means[c], default=None)
    rows = [
        "| | paper (27 participants) | this study |",
        "|---|---|---|",
        f"| order 1 ANOVA | F(2, 24) = 2.038, p = .152 | {_f(o1['anova'])} |",
        f"| order 1 Tukey mind vs control | p = .044 (mind faster) | "
        f"{fmt_p(mc['p']) if mc else 'n/a'}{_dir(mc, o1)} |",
        f"| order 1 Tukey mind vs heuristic | p = .120 (mind faster) | "
        f"{fmt_p(mh['p']) if mh else 'n/a'}{_dir(mh, o1)} |",
        f"| order 2 ANOVA | F(2, 24) = 0.425, p = .658 | {_f(o2['anova'])} |",
    ]
    who = "The simulation" if stats["design"].get("source") == "simulation" else "This study"
    if o1.get("caution") or o2.get("caution"):
        return rows + ["", f"{who} has too few participants to compare with the paper's pattern "
                       f"({o1.get('caution') or o2.get('caution')})."]
    first = fastest == "mind" and mc is not None and _significant(mc["p"], o1) and mc["diff"] < 0
    second = not _significant(o2["anova"]["p"], o2)
    verdict = (f"{who} reproduces the paper's pattern: on the first order mind modeling has the lowest mean "
               "time and is significantly faster than control, and the second order shows no significant effect."
               if first and second else
               f"{who} does not reproduce the paper's pattern: "
               + "; ".join(x for x in [
                   None if fastest == "mind" else f"the lowest mean first-order time is under {_label(fastest or '?')}",
                   None if fastest != "mind" or first else "mind modeling has the lowest mean first-order time but "
                   "is not significantly faster than control",
                   None if second else "the second order differs significantly",
               ] if x) + ".")
    return rows + ["", verdict]


def _dir(t: dict[str, Any] | None, block: dict[str, Any]) -> str:
    """The direction of a paired test: "mind faster" only where it is significant."""
    if t is None or t["diff"] is None:
        return ""
    if _significant(t["p"], block):
        return f" (mind {'faster' if t['diff'] < 0 else 'slower'} by {abs(t['diff']):.1f} s)"
    return f" (mean difference {t['diff']:+.1f} s{'' if block.get('caution') else ', not significant'})"


def _table(stats: dict[str, Any], name: str, block: dict[str, Any]) -> list[str]:
    conds = stats["conditions"]
    unit = block.get("unit", "")
    title = block.get("label", name) + (f" ({unit})" if unit else "")
    if block.get("proxy_of"):
        title += f" - a proxy of {block['proxy_of']}"
    rows = [f"**{title}**: {_f(block['anova'])}", "",
            "| condition | n | mean | SD |", "|---|---|---|---|"]
    for c in conds:
        g = block["groups"][c]
        rows.append(f"| {LABELS.get(c, c)} | {g['n']} | {_num(g['mean'])} | {_num(g['sd'])} |")
    rows += [""] + [f"Not applicable under {_label(c)}: {why}." for c, why in block.get("not_applicable", {}).items()]
    if block.get("caution"):
        rows += [f"Caution: {block['caution']}."]
    if block["tukey"]:
        rows += ["", "| Tukey HSD | mean difference | 95% CI | p |", "|---|---|---|---|"]
        for t in block["tukey"]:
            rows.append(f"| {t['a']} - {t['b']} | {_num(t['diff'])} | [{_num(t['ci_low'])}, {_num(t['ci_high'])}] "
                        f"| {fmt_p(t['p']).removeprefix('p ').removeprefix('= ')} |")
    return rows + [""]


def _num(x: float | None) -> str:
    return "n/a" if x is None else f"{x:.3g}" if abs(x) < 1 else f"{x:.1f}"


def _smallest(stats: dict[str, Any]) -> int | None:
    """The size of the smallest condition with participants when it is below :data:`SMALL`."""
    sizes = [n for n in stats["participants"].values() if n]
    return min(sizes) if len(sizes) >= 2 and min(sizes) < SMALL else None


def _why(stats: dict[str, Any]) -> list[str]:
    rows = ["| condition | belief errors | explanations per participant (by order) | retained | while erring "
            "| mean time misled (s) |", "|---|---|---|---|---|---|"]
    for c in stats["conditions"]:
        w = stats["why"][c]
        errs = ", ".join(f"{k} {v}" for k, v in w["belief_errors"].items())
        per = " / ".join(_num(x) for x in w["explanations_per_participant"])
        rows.append(f"| {LABELS.get(c, c)} | {errs} | {per} | {_num(w['share_retained'])} | "
                    f"{_num(w['share_while_erring'])} | {_num(w['mean_erring_time'])} |")
    return rows


DESIGN_TEXT = {
    "blocked": "blocked assignment: every condition draws the same mix of belief errors (participant i of "
               "each condition has the i-th error of one sequence that holds every error in proportion to the "
               "population), each participant its own other traits and episode seed",
    "matched": "matched: participant i is the same simulated person (traits and episode seed) in every "
               "condition, a counterfactual design only a simulation can run (the tests below are the "
               "between-subject ones, conservative for matched data)",
    "random": "random assignment: each condition draws its own participants, belief errors included, as a "
              "between-subject study recruits them",
}


def _by_error(stats: dict[str, Any]) -> list[str]:
    """Per order, per belief error: each condition's mean time (n), and what the error gains under
    each condition against control (control's mean minus the condition's: positive = quicker)."""
    tables = stats.get("by_error") or {}
    conds = stats["conditions"]
    if not tables or all(set(t) <= {"unknown"} for t in tables.values()):
        return []
    rows = ["## By belief error", "",
            "Mean completion time (s) of the participants with each belief error, with their number; the gain "
            "of a condition is control's mean minus its own (positive: quicker than control). These are "
            "differences of means, not tests.", ""]
    others = [c for c in conds if c != "control"] if "control" in conds else []
    for order, table in tables.items():
        head = ["belief error", *[LABELS.get(c, c) for c in conds], *[f"{LABELS.get(c, c)} gains" for c in others]]
        rows += [f"**{ORDINALS.get(int(order.removeprefix('order')), order)} order**", "",
                 "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        for error, cells in table.items():
            means = [f"{_num(cells[c]['mean'])} ({cells[c]['n']})" for c in conds]
            base = cells.get("control", {}).get("mean")
            gains = [_num(None if base is None or cells[c]["mean"] is None else base - cells[c]["mean"])
                     for c in others]
            rows.append("| " + " | ".join([error, *means, *gains]) + " |")
        rows.append("")
    return rows


def _checks(checks: Any) -> list[str]:
    """What became of the participants who failed the survey's attention or manipulation check."""
    if not isinstance(checks, dict):
        return []
    n = len(checks["participants"])
    if checks["excluded"]:
        return [f"Excluded: {n} participant(s) whose survey failed the attention or manipulation check "
                f"(`study analyze --exclude-failed-checks`, the default){': ' if n else '.'}"
                + ", ".join(checks["participants"][:20]) + ("." if n else ""), ""]
    return ["Participants whose survey failed the attention or manipulation check are kept "
            "(`--no-exclude-failed-checks`).", ""]


def render(stats: dict[str, Any], figures: dict[str, str]) -> str:
    """The report; ``figures`` maps a figure's role to its file stem."""
    conds = stats["conditions"]
    d = stats["design"]
    n = ", ".join(f"{stats['participants'][c]} {_label(c)}" for c in conds)
    lines = [f"# Study report: {d.get('spec') or d.get('logs') or 'study'}", ""]
    source = ("simulated participants" if d.get("source") == "simulation" else "recorded participants (logs)")
    lines += [f"{sum(stats['participants'].values())} {source}: {n}." + (
        f" Study seed {d['seed']}." if d.get("seed") is not None else "")
        + (f" Design: {DESIGN_TEXT[d['assignment']]}." if d.get("assignment") in DESIGN_TEXT else ""), ""]
    lines += _checks(d.get("failed_checks"))
    lines += ["## Results", ""]
    small = _smallest(stats)
    if small is not None:
        lines += [f"**Caution: the smallest condition has {small} participant(s), fewer than {SMALL}.** Tests on "
                  "groups this small say little: this report gives their numbers and draws no conclusion from "
                  "them.", ""]
    lines += [f"![completion time per condition and order]({figures['completion']}.png)", ""]
    for block in stats["orders"]:
        lines += [_order_paragraph(block, conds, figures["completion"]), ""]
    for b in [b for b in stats["measures"].values() if b.get("proxy_of")]:
        lines += [f"Proxy of {b['proxy_of']} ({b['label']}; a counterpart of the questionnaire measured on the "
                  f"episodes, not a perception): we {_effect(b, 'it')}; "
                  + "; ".join(f"{LABELS.get(c, c)}: {_mean(b, c, '')}" for c in conds) + "."]
        lines.append("")
    for b in [b for b in stats["measures"].values() if b.get("questionnaire")]:
        lines += [f"Questionnaire, \"{b['label']}\": we {_effect(b, 'the answers')}; "
                  + "; ".join(f"{LABELS.get(c, c)}: {_mean(b, c, '')}" for c in conds) + ".", ""]
    lines += ["## Compared with the paper", ""] + _verdict(stats) + [""]
    if any(stats["why"][c]["belief_errors"] for c in conds):
        lines += ["## What drives the times", "", f"![explanations over time]({figures['explanations']}.png)", ""]
        lines += _why(stats) + [""]
    lines += _by_error(stats)
    lines += ["## Tables", ""]
    for block in stats["orders"]:
        lines += _table(stats, f"order{block['order']}_time", block)
    for name, b in stats["measures"].items():
        lines += _table(stats, name, b)
    return "\n".join(lines).rstrip() + "\n"
