"""Exp. 7: Moving AI and ROS maps against the optimum."""

from __future__ import annotations

from typing import Any

from ehaco_lab.experiments.common import ALGORITHMS, GEODESIC, LABELS, RECONSTRUCTION_NOTE
from ehaco_lab.experiments.report.page import GEODESIC_NOTE, Page, number, table

MOVINGAI_ROWS = (*ALGORITHMS, GEODESIC)


def section(d: dict[str, Any], page: Page) -> str:
    st = d["settings"]
    s = [
        f"Moving AI maps (`data/movingai`, see `data/ATTRIBUTION.md`): for each map, "
        f"{st['k_small']} scenario rows (maps <= 256 cells a side, {st['seeds_small']} "
        f"seeds each) or {st['k_large']} rows (larger maps, {st['seeds_large']} seeds "
        f"each), buckets spread from shortest to longest (rule in "
        f"`lab/ehaco_lab/experiments/movingai.py`); optimum = the .scen file's optimal length. "
        f"ROS maps (`config/maps`): {st['ros_pairs']} random start/goal pairs per map "
        f"(seed {st['ros_pair_seed']} + map index, largest component, no inflation), "
        f"optimum = Dijkstra. Table 4 parameters for every algorithm. Cost/opt "
        f"statistics are over solved runs only. {GEODESIC_NOTE} {RECONSTRUCTION_NOTE}"
    ]
    for key, title in (("movingai", "Moving AI, all maps"), ("ros", "ROS map_server maps")):
        rows = []
        for alg in MOVINGAI_ROWS:
            a = d[key]["overall"].get(alg)
            if a is None:
                continue
            page.summary.append(
                f"Exp. 7 ({title}, no paper claim): {LABELS[alg]} solved "
                f"{100 * a['success_rate']:.1f} % of {a['runs']} runs, cost/opt median "
                f"{number(a['ratio']['median'], 4)}, p95 {number(a['ratio']['p95'], 4)}, max "
                f"{number(a['ratio']['max'], 4)}, median time {number(a['time']['median'], 3)} s"
            )
            rows.append(
                [
                    LABELS[alg],
                    a["runs"],
                    f"{100 * a['success_rate']:.1f} %",
                    number(a["ratio"]["median"], 4),
                    number(a["ratio"]["p95"], 4),
                    number(a["ratio"]["max"], 4),
                    number(a["time"]["median"], 4),
                    number(a["time"]["p95"], 4),
                    number(a["time"]["max"], 3),
                ]
            )
        s.append(
            f"**{title}**\n\n"
            + table(
                [
                    "algorithm",
                    "runs",
                    "success",
                    "cost/opt median",
                    "p95",
                    "max",
                    "time median [s]",
                    "time p95 [s]",
                    "time max [s]",
                ],
                rows,
            )
        )
        rows = []
        for mname, per in d[key]["per_map"].items():
            cells = [mname]
            for alg in MOVINGAI_ROWS:
                a = per.get(alg)
                cells.append(
                    "–"
                    if a is None
                    else f"{100 * a['success_rate']:.0f} % / {number(a['ratio']['median'], 3)}"
                    f" / {number(a['time']['median'], 3)} s"
                )
            rows.append(cells)
        s.append(
            f"Per map ({title}): success / median cost/opt / median time\n\n"
            + table(["map", *(LABELS[a] for a in MOVINGAI_ROWS)], rows)
        )
    s.append(page.fig("movingai.png"))
    return "\n\n".join(s)
