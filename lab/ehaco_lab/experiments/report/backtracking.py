"""Exp. 3 (Sect. 4.1.3, Table 3): the success rate with and without backtracking."""

from __future__ import annotations

from typing import Any

from ehaco_lab.experiments.report.page import Page, number, table, verdict


def section(d: dict[str, Any], page: Page) -> str:
    s = [
        f"Success rate, eq (14), of 50 ants in one iteration; alpha 50, beta 1, eq (9) "
        f"with epsilon 0.5; maps from Exp. 2's generator at three sizes; mean "
        f"(sd) over {d['n_runs']} seeded runs."
    ]
    rows = []
    lines = []
    for size, r in d["results"].items():
        pp = d["paper"][size]
        off, on = r["off"]["rate"], r["on"]["rate"]
        rows.append(
            [
                f"{size}x{size}",
                r["map"],
                f"{pp[0]} %",
                f"{number(off['mean'], 1)} % ({number(off['sd'], 1)})",
                f"{pp[1]} %",
                f"{number(on['mean'], 1)} % ({number(on['sd'], 1)})",
            ]
        )
        lines.append(
            f"- {size}x{size}: with backtracking {number(on['mean'], 1)} % (paper 100 %) "
            f"-> {verdict(on['mean'] >= 99.999)}; without {number(off['mean'], 1)} % "
            f"(paper {pp[0]} %) -> {verdict(abs(off['mean'] - pp[0]) <= 10)} "
            f"(test: within 10 points)"
        )
    s.append(
        table(
            [
                "map",
                "our map",
                "paper no backtracking",
                "ours no backtracking",
                "paper backtracking",
                "ours backtracking",
            ],
            rows,
        )
    )
    s.append("\n".join(lines))
    page.summary += [f"Exp. 3 (Table 3) {ln[2:]}" for ln in lines]
    s.append(
        "The level of the no-backtracking rate depends entirely on the map (how many "
        "concave traps a goal-directed ant meets); the paper's maps are not published, "
        "so only the trend (falling with map size, 100 % with backtracking) is "
        "comparable."
    )
    s.append(page.fig("backtracking_success.png"))
    return "\n\n".join(s)
