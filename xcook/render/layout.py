"""The kitchen grid as DOT (an HTML table): counters, floor, stations by name (with their capacity,
how many processes run there at once, when the spec limits it), agents' start cells."""

from __future__ import annotations

from xcook.compiler import ir
from xcook.render.dot import html_escape

COLOURS = {"counter": "#8d6e63", "floor": "#fafafa", "station": "#ffd54f", "start": "#81c784"}


def layout_dot(aog: ir.AoG) -> str:
    rows = aog.layout.rows
    station_at = {tuple(c): s for s in aog.layout.stations for c in s.cells}
    start_at = {tuple(a.start): a for a in aog.agents}
    cells = []
    for r, row in enumerate(rows):
        tds = []
        for c, ch in enumerate(row):
            lines: list[str] = []
            if (r, c) in station_at:
                st = station_at[(r, c)]
                lines, colour = [st.name], COLOURS["station"]
                if st.capacity is not None:
                    lines.append(f"(capacity {st.capacity})")
            elif (r, c) in start_at:
                lines, colour = [start_at[(r, c)].name], COLOURS["start"]
            elif ch in "X#":
                colour = COLOURS["counter"]
            else:
                colour = COLOURS["floor"]
            body = f'<font point-size="8">{"<br/>".join(map(html_escape, lines))}</font>' if lines else " "
            tds.append(f'<td width="48" height="48" fixedsize="true" bgcolor="{colour}">{body}</td>')
        cells.append("<tr>" + "".join(tds) + "</tr>")
    table = '<table border="0" cellborder="1" cellspacing="0">' + "".join(cells) + "</table>"
    return ("digraph layout {\n  graph [fontname=\"Helvetica\", label=\"" + html_escape(aog.name)
            + "\", labelloc=t];\n  node [shape=plaintext, fontname=\"Helvetica\"];\n"
            f"  kitchen [label=<{table}>];\n}}\n")
