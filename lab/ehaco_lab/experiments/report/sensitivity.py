"""Exp. 9: sensitivity to epsilon and the metric."""

from __future__ import annotations

from typing import Any

from ehaco_lab.experiments.report.page import Page, number, table


def section(d: dict[str, Any], page: Page) -> str:
    v = d["visibility"]
    s = [
        f"(a) Exp. 1's protocol ({v['map']}, one ant, first arrival), {d['runs']} runs "
        f"per row, means. eq (8) has no epsilon."
    ]
    rows = []
    for c in v["cases"]:
        rows.append(
            [
                f"{c['beta']:g}",
                c["heuristic"],
                "eq 8" if c["visibility"] == "original" else f"eq 9, eps={c['epsilon']:g}",
                number(c["stats"]["visited"]["mean"], 1),
                number(c["stats"]["ratio"]["mean"], 3),
                number(c["stats"]["time"]["mean"], 5),
            ]
        )
    s.append(table(["beta", "metric", "visibility", "visited grids", "cost/opt", "time [s]"], rows))
    m = d["movingai"]
    s.append(
        f"(b) Full EH-ACO (Table 4) on the Moving AI maps <= 256 cells a side, "
        f"{m['problems']} scenario rows x {m['seeds']} seeds per variant."
    )
    rows = []
    for name, a in m["overall"].items():
        rows.append(
            [
                name,
                a["runs"],
                f"{100 * a['success_rate']:.1f} %",
                number(a["ratio"]["median"], 4),
                number(a["ratio"]["p95"], 4),
                number(a["ratio"]["max"], 4),
                f"{a['optimal_runs']}/{a['runs']}",
                number(a["time"]["median"], 4),
            ]
        )
    s.append(
        table(
            [
                "metric / epsilon",
                "runs",
                "success",
                "cost/opt median",
                "p95",
                "max",
                "runs at optimum",
                "time median [s]",
            ],
            rows,
        )
    )
    s.append(page.fig("sensitivity.png"))
    return "\n\n".join(s)
