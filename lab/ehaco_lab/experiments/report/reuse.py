"""Exp. 8: warm against cold pheromone when re-planning."""

from __future__ import annotations

from typing import Any

from ehaco_lab.experiments.common import ALGORITHMS, LABELS
from ehaco_lab.experiments.report.page import Page, number, table


def section(d: dict[str, Any], page: Page) -> str:
    s = [
        f"{d['map']}. Change (a): a 3x3 block on the middle of the optimal path; "
        f"(b): goal moved by {tuple(d['goal_shift'])} to the nearest free cell. Cold = "
        f"tau0 everywhere; warm = the original run's final pheromone. Target = the cold "
        f"run's final cost. {d['runs']} seeded runs; Table 4 parameters. Iterations "
        f"and times are medians over the runs that reach the target."
    ]
    rows = []
    for sname, sc in d["scenarios"].items():
        a = sc["algorithms"]["ehaco"]
        page.summary.append(
            f"Exp. 8 ({sname} change, no paper claim): warm EH-ACO reached the cold run's "
            f"final cost in {a['warm_reached']}/{a['cold_solved']} runs, median "
            f"{number(a['warm_iters']['median'], 1)} iterations vs "
            f"{number(a['cold_iters']['median'], 1)} cold"
        )
        for alg in ALGORITHMS:
            a = sc["algorithms"][alg]
            rows.append(
                [
                    sname,
                    LABELS[alg],
                    f"{a['cold_solved']}/{a['runs']}",
                    number(a["cold_iters"]["median"], 1),
                    number(a["warm_iters"]["median"], 1),
                    f"{a['warm_reached']}/{a['cold_solved']}",
                    number(a["cold_time"]["median"], 4),
                    number(a["warm_time"]["median"], 4),
                    number(a["cold_ratio"]["median"], 4),
                    number(a["warm_ratio"]["median"], 4),
                    f"{a['warm_better']}/{a['warm_worse']}",
                ]
            )
    s.append(
        table(
            [
                "change",
                "algorithm",
                "cold solved",
                "cold iters to final",
                "warm iters to cold final",
                "warm reached it",
                "cold time [s]",
                "warm time [s]",
                "cold cost/opt",
                "warm cost/opt",
                "warm better / worse",
            ],
            rows,
        )
    )
    s.append("The paper makes no claim here (it lists pheromone reuse as further work).")
    s.append(page.fig("reuse.png"))
    return "\n\n".join(s)
