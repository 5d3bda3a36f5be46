"""Exp. 10: time and cost/optimum against the map size."""

from __future__ import annotations

from typing import Any

from ehaco_lab.experiments.common import LABELS, RECONSTRUCTION_NOTE
from ehaco_lab.experiments.report.page import GEODESIC_NOTE, Page, number, table


def section(d: dict[str, Any], page: Page) -> str:
    algs = d["algorithms"]
    s = [
        f"Square generated maps, sides {', '.join(str(x) for x in d['sides'])}; kinds: "
        + "; ".join(f"*{k}* `mapgen.{v}`" for k, v in d["kinds"].items())
        + ". Start/goal: the free cells nearest the opposite corners "
        "(`common.corner_cells`). Table 4 parameters (10 ants, 50 iterations) for "
        f"{', '.join(LABELS[a] for a in algs)}; {d['seeds_full']} seeds per point up to "
        f"side 1000, {d['seeds_huge']} above; every colony run capped with `time_budget` "
        f"= {d['time_budget_s']:g} s (a capped run reports its best path so far; the "
        "*capped* column counts them). *Dijkstra* is one scipy "
        "`csgraph.dijkstra` call computing the full single-source tree from the start on "
        "`ehaco_lab.oracle.grid_graph` (the same move graph); building that graph is "
        "timed separately (*graph build*) and not included. Times are wall-clock "
        f"seconds on a shared machine (medians over seeds). {GEODESIC_NOTE} "
        f"{RECONSTRUCTION_NOTE}"
    ]
    rows = []
    for p in d["points"]:
        cells = [p["kind"], p["side"], f"{p['cells']:,}", number(p["optimum"], 1)]
        cells += [number(p["graph_build_s"], 3), number(p["dijkstra_s"], 3)]
        capped: dict[str, int] = {}
        for alg in algs:
            a = p["algorithms"][alg]
            n_cap = sum(1 for r in a["stop_reason"] if r == "time_budget")
            if n_cap:
                capped[LABELS[alg]] = n_cap
            cells += [number(a["time_stats"]["median"], 3), number(a["ratio_stats"]["median"], 4)]
        cells.append(
            f"{sum(capped.values())}/{p['seeds'] * len(algs)}"
            + "".join(f" ({n} {lab})" for lab, n in capped.items())
        )
        rows.append(cells)
        for lab, n in capped.items():
            page.summary.append(
                f"Exp. 10 ({p['kind']} {p['side']}x{p['side']}, no paper claim): {n} of "
                f"{p['seeds']} {lab} runs stopped at the {d['time_budget_s']:g} s time "
                "budget; their time and cost/opt are the capped run's"
            )
    header = ["kind", "side", "cells", "optimum", "graph build [s]", "Dijkstra [s]"]
    for alg in algs:
        header += [f"{LABELS[alg]} time [s]", f"{LABELS[alg]} cost/opt"]
    header.append("capped runs")
    s.append(table(header, rows))
    s.append(page.fig("scaling.png"))
    return "\n\n".join(s)
