"""Exp. 5 (Sect. 4.2, Table 4, Fig. 10): the four algorithms on four maps, and the paper's
claims about them."""

from __future__ import annotations

import math
from typing import Any

from ehaco_lab.experiments.common import ALGORITHMS, GEODESIC, LABELS, RECONSTRUCTION_NOTE
from ehaco_lab.experiments.report.page import GEODESIC_NOTE, Page, number, table, verdict

UNBOUNDED = "ehaco-unbounded"


def claim_row(name: str, claim: str, algs: dict[str, Any], eh: str = "ehaco") -> list[str]:
    """One row of Exp. 5's claims table: the paper's claim, our numbers and the verdict,
    with `eh` standing for EH-ACO (the default or the unbounded-backtracking variant).

    "Better" means solving clearly more runs (> 5 points), else a lower median cost/opt.
    """

    def med(alg: str, key: str = "ratio_stats") -> float:
        v = algs[alg][key]["median"]
        return math.inf if v is None else v

    def better(a: str, b: str) -> bool:
        sa, sb = algs[a]["success_rate"], algs[b]["success_rate"]
        if abs(sa - sb) > 0.05:
            return sa > sb
        return med(a) < med(b)

    shown = (
        ("aco", "aco-pdg", "two-stage", eh) if name in ("general", "room") else ("two-stage", eh)
    )
    nums = "; ".join(
        f"{LABELS[a]} {100 * algs[a]['success_rate']:.0f} % solved, "
        f"x{number(algs[a]['ratio_stats']['median'])}, "
        f"{number(algs[a]['time_stats']['median'], 3)} s"
        for a in shown
    )
    label = name if eh == "ehaco" else f"{name} ({LABELS[eh]})"
    t_ratio = med(eh, "time_stats") / med("two-stage", "time_stats")
    if name == "complex":
        c_ok = med(eh) < med("two-stage")
        slow = f"slower: {verdict(t_ratio > 1)} ({t_ratio:.1f} x"
        slow += ", more than 'a little')" if t_ratio > 2 else ")"
        return [label, claim, nums, f"cost: {verdict(c_ok)}; {slow}"]
    if name == "large":
        c_ok = med(eh) < med("two-stage")
        return [
            label,
            claim,
            nums,
            f"cost: {verdict(c_ok)}; time: {verdict(t_ratio < 1)} ({t_ratio:.1f} x)",
        ]
    ok = all(better(a, b) for a in ("two-stage", eh) for b in ("aco", "aco-pdg"))
    return [label, claim, nums, verdict(ok)]


def section(d: dict[str, Any], page: Page) -> str:
    claims = claim_rows(d)
    page.summary += [f"Exp. 5 (Fig. 10), map {r[0]}: {r[1]} -> {r[3]}" for r in claims]
    s = [
        f"Table 4 parameters (10 ants, 50 iterations; alpha/beta per column; epsilon 0.5 "
        f"for EH-ACO), start top-left, goal bottom-right, {d['runs']} seeded runs per "
        f"algorithm ({d['large_runs']} on the large map). *time* is the whole run "
        f"(50 iterations, preprocessing included); *time to best* is when the final "
        f"path was first found. *EH-ACO* uses the core's adaptive step budget (an ant "
        f"that walks more than 4 x the mean walk of the arrived ants counts as lost); "
        f"*EH-ACO, unbounded backtracking* is the paper's algorithm without that budget "
        f"({d.get('large_runs_unbounded', '–')} runs on the large map). "
        f"{GEODESIC_NOTE} {RECONSTRUCTION_NOTE}"
    ]
    for m in d["maps"]:
        rows = []
        for alg in (a for a in (*ALGORITHMS, GEODESIC, UNBOUNDED) if a in m["algorithms"]):
            a = m["algorithms"][alg]
            rows.append(
                [
                    LABELS[alg],
                    f"{100 * a['success_rate']:.0f} %",
                    number(a["ratio_stats"]["median"]),
                    number(a["ratio_stats"]["p95"]),
                    number(a["ratio_stats"]["max"]),
                    f"{a['hit_optimum']}/{len(a['cost'])}",
                    number(a["time_stats"]["median"], 4),
                    number(a["time_to_best_stats"]["median"], 4),
                    number(sum(a["lost_ants"]) / len(a["lost_ants"]), 1),
                ]
            )
        s.append(
            f"**Map ({'abcd'[d['maps'].index(m)]}) {m['name']}**: {m['description']}; "
            f"optimum {m['optimum']:.4f}.\n\n"
            + table(
                [
                    "algorithm",
                    "success",
                    "cost/opt median",
                    "p95",
                    "max",
                    "runs at optimum",
                    "time median [s]",
                    "time to best [s]",
                    "lost ants / run (of 500)",
                ],
                rows,
            )
        )
    s.append(
        "**The paper's claims (Sect. 4.2, Fig. 10) against our numbers:**\n\n"
        + table(["map", "paper's claim", "our numbers", "verdict"], claims)
    )
    s.append(page.fig("compare_maps.png"))
    s.append(page.fig("compare_scatter.png"))
    return "\n\n".join(s)


def claim_rows(d: dict[str, Any]) -> list[list[str]]:
    rows = []
    for m in d["maps"]:
        for eh in ("ehaco", UNBOUNDED):
            if eh in m["algorithms"]:
                rows.append(claim_row(m["name"], d["claims"][m["name"]], m["algorithms"], eh))
    return rows
