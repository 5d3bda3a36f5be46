"""Exp. 6: Liu et al. 2017's 20x20 map and its metrics x1, x2, x3, l2."""

from __future__ import annotations

from typing import Any

from ehaco_lab.experiments.common import ALGORITHMS, LABELS, RECONSTRUCTION_NOTE
from ehaco_lab.experiments.report.page import Page, number, table, verdict


def section(d: dict[str, Any], page: Page) -> str:
    opt = d["optimum"]
    s = [
        f"`{d['map']}` (Liu et al. 2017 Fig. 13), start {tuple(d['start'])}, goal "
        f"{tuple(d['goal'])}; Dijkstra optimum {opt:.4f} (Liu: {d['paper_optimum']}). "
        f"Table 4 parameters, 50 iterations, {d['runs']} seeded runs. Liu's metrics "
        f"(1-based iterations): x1 = first iteration with the optimum, x2 = iteration "
        f"from which every iteration finds it, x3 = iteration of convergence, l2 = "
        f"converged length. {RECONSTRUCTION_NOTE}"
    ]
    rows = []
    ib = any(a.get("iteration_best_available") for a in d["algorithms"].values())
    for alg in ALGORITHMS:
        a = d["algorithms"][alg]
        rows.append(
            [
                LABELS[alg],
                number(a["x1"]["mean"], 2),
                number(a["x2"]["mean"], 2),
                number(a["x3"]["mean"], 2),
                number(a["l2"]["mean"], 4),
                number(a["l2"]["mean"] / opt if a["l2"]["mean"] else None, 4),
                f"{a['optimum_runs']}/{d['runs']}",
                f"{a['success_runs']}/{d['runs']}",
                number(a["time"]["median"], 4),
            ]
        )
    for name, p in d["paper"].items():
        rows.append(
            [
                f"*Liu: {name}*",
                p["x1"],
                p["x2"],
                p["x3"],
                number(p["l2"], 4),
                number(p["l2"] / opt, 4),
                p["optimum_runs"],
                "–",
                "–",
            ]
        )
    s.append(
        table(
            [
                "algorithm",
                "x1 (mean)",
                "x2 (mean)",
                "x3 (mean)",
                "l2 (mean)",
                "l2 / opt",
                "runs reaching the optimum",
                "runs with a path",
                "time median [s]",
            ],
            rows,
        )
    )
    if not ib:
        s.append(
            "x2 is not reported: it needs each iteration's own best path, and the core "
            "reports only the best-so-far (`ColonyResult.history`); with an elitist "
            "best-so-far x2 = x1 by construction. Here x3 is the iteration of the "
            "last improvement and l2 the final best-so-far. x1 is averaged over the "
            "runs that reach the optimum. Liu's rows use Liu's own settings "
            "(alpha 1.1, beta 12, rho 0.5, 200 iterations, 10 trials), ours Table 4's "
            "(alpha 2.1, beta 12, rho 0.1, 50 iterations)."
        )
    pdg = d["algorithms"]["aco-pdg"]
    line = (
        f"Liu: ACO-PDG reaches the optimum in 10/10 runs; ours {pdg['optimum_runs']}/"
        f"{d['runs']} -> {verdict(pdg['optimum_runs'] >= 0.9 * d['runs'])} (>= 90 %)"
    )
    page.summary.append(f"Exp. 6 (Liu 2017 Table 1) {line}")
    s.append(
        f"- {line}.\n"
        f"- Liu: standard ACO in 3/10; ours {d['algorithms']['aco']['optimum_runs']}/"
        f"{d['runs']} (Table 4's beta 12 with eq (8) makes traditional ACO strongly "
        f"goal-directed on this small map)."
    )
    s.append(page.fig("liu.png"))
    return "\n\n".join(s)
