"""Exp. 1 (Sect. 4.1.1, Table 2): eq (8) against eq (9), the paper's reductions beside ours."""

from __future__ import annotations

from typing import Any

from ehaco_lab.experiments.report.page import Page, lookup, number, reduction, table, verdict


def section(d: dict[str, Any], page: Page) -> str:
    s = [
        f"{d['map']}, start {tuple(d['start'])}, goal {tuple(d['goal'])}, optimum "
        f"{d['optimum']:.4f}. One ant, alpha 1, epsilon 0.5 (Euclidean d), backtracking on, "
        f"no diffusion/merging/shortcut, stop at the first arrival; {d['n_runs']} seeded "
        "runs per cell, means. *Distance cost* is the arriving ant's path (dead-end "
        "branches removed by backtracking), as the paper's numbers imply (cost ~ 1.2 x "
        "visited grids)."
    ]
    rows = []
    verdicts = []
    for beta in (1.0, 5.0):
        cs = {c["visibility"]: c for c in d["cases"] if c["beta"] == beta}
        pp = d["paper"][str(beta)]
        for key, label, nd in (
            ("visited", "visited grids", 1),
            ("time", "time [s]", 4),
            ("cost", "distance cost", 2),
            ("ratio", "cost / optimum", 3),
        ):
            o = lookup(cs, "original", "stats", key, "mean")
            i = lookup(cs, "improved", "stats", key, "mean")
            ours = reduction(o, i)
            paper = pp.get(key)
            rows.append(
                [
                    f"beta={beta:g}",
                    label,
                    number(paper[0], nd) if paper else "–",
                    number(paper[1], nd) if paper else "–",
                    number(paper[2], 2, True) if paper else "–",
                    number(o, nd),
                    number(i, nd),
                    number(ours, 2, True),
                ]
            )
            if paper and ours is not None and key != "time":
                verdicts.append(
                    f"beta={beta:g}, {label}: paper -{paper[2]:.1f} %, ours "
                    f"{'-' if ours >= 0 else '+'}{abs(ours):.1f} % -> "
                    f"{verdict(ours > 0)} in direction; "
                    f"{'within' if abs(ours - paper[2]) <= 10 else 'not within'} 10 "
                    f"points of the paper's reduction"
                )
    s.append(
        table(
            [
                "beta",
                "metric",
                "paper original",
                "paper improved",
                "paper reduced",
                "ours original (eq 8)",
                "ours improved (eq 9)",
                "ours reduced",
            ],
            rows,
        )
    )
    s.append(
        "Times are not comparable with the paper's (single-threaded MATLAB on an "
        "i5 2.3 GHz vs compiled numba here); only the reduction is."
    )
    s.append("\n".join(f"- {v}" for v in verdicts))
    page.summary += [f"Exp. 1 (Table 2), {v}" for v in verdicts]
    s.append(page.fig("visibility_paths.png"))
    return "\n\n".join(s)
