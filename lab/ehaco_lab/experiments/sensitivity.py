"""Experiment 9: sensitivity of EH-ACO to epsilon (eq 9) and to the metric of d(., target)
(Euclidean vs octile), on Exp. 1's protocol and on Exp. 7's Moving AI maps.

(a) Exp. 1 (one ant, first arrival, alpha 1, beta 1 and 5): eq (8) and eq (9) for every
    epsilon in EPSILONS, each with both metrics.
(b) Exp. 7 (the Moving AI maps up to 256 cells a side, their selected rows): full EH-ACO
    (Table 4) for every epsilon in EPSILONS_MAPS and both metrics.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from ehaco_lab.experiments import plots
from ehaco_lab.experiments.common import BenchConfig, write_csv, write_result
from ehaco_lab.experiments.movingai import aggregate, movingai_problems, run_suite
from ehaco_lab.experiments.strategies import visibility_runs
from ehaco_ros.core.baselines import params_for

EPSILONS = (0.05, 0.1, 0.25, 0.5, 1.0, 2.0)
EPSILONS_MAPS = (0.1, 0.5, 2.0)
METRICS = ("euclidean", "octile")


def exp_sensitivity(cfg: BenchConfig) -> dict[str, Any]:
    """Exp. 9."""
    t0 = time.perf_counter()
    runs = cfg.n_runs(100, 3)
    eps = (0.1, 0.5) if cfg.quick else EPSILONS
    vis = visibility_runs(cfg, runs, epsilons=eps, heuristics=METRICS, desc="sens/vis")
    vis.pop("free")
    for c in vis["cases"]:
        c.pop("runs")
    # (b) Moving AI
    eps_m = (0.5,) if cfg.quick else EPSILONS_MAPS
    names = ("maze-32-32-2", "room-32-32-4") if cfg.quick else None
    k = 1 if cfg.quick else int(cfg.extra.get("k_small", 5))
    seeds = 1 if cfg.quick else int(cfg.extra.get("seeds_small", 2))
    probs = movingai_problems(k, 0, only_small=True, names=names)
    variants = {
        f"{m}/eps={e:g}": (lambda s, e=e, m=m: params_for("ehaco", seed=s, epsilon=e, heuristic=m))
        for m in METRICS
        for e in eps_m
    }
    recs = run_suite(cfg, probs, variants, seeds, seeds, "sens/movingai")
    write_csv(cfg, "sensitivity_movingai", list(recs[0].keys()), [list(r.values()) for r in recs])
    agg = aggregate(recs)
    # figure: (a) mean visited and cost ratio vs epsilon; (b) median/p95 ratio per variant
    fig, axes = plots.new(1, 3, size=(4.8, 4.0))
    for beta, ls in ((1.0, "-"), (5.0, "--")):
        for m, color in zip(METRICS, ("tab:blue", "tab:purple"), strict=True):
            cs = [c for c in vis["cases"] if c["beta"] == beta and c["heuristic"] == m]
            imp = [c for c in cs if c["visibility"] == "improved"]
            orig = [c for c in cs if c["visibility"] == "original"][0]
            x = [c["epsilon"] for c in imp]
            for ax, key in ((axes[0, 0], "visited"), (axes[0, 1], "ratio")):
                ax.plot(
                    x,
                    [c["stats"][key]["mean"] for c in imp],
                    ls=ls,
                    marker="o",
                    color=color,
                    label=f"eq 9, {m}, beta {beta:g}",
                )
                ax.axhline(orig["stats"][key]["mean"], ls=ls, color=color, lw=0.7, alpha=0.6)
    for ax, lab in (
        (axes[0, 0], "visited grids (mean)"),
        (axes[0, 1], "distance cost / optimum (mean)"),
    ):
        plots.logx(ax)
        ax.set_xlabel("epsilon")
        ax.set_ylabel(lab)
        ax.legend(fontsize=6)
        ax.set_title("Exp. 1 protocol (thin lines: eq 8)", fontsize=9)
    ax = axes[0, 2]
    names_v = list(agg)
    x = np.arange(len(names_v))
    ax.bar(x - 0.2, [agg[v]["ratio"]["median"] or np.nan for v in names_v], 0.4, label="median")
    ax.bar(x + 0.2, [agg[v]["ratio"]["p95"] or np.nan for v in names_v], 0.4, label="p95")
    ax.set_ylim(0.98, max([agg[v]["ratio"]["p95"] or 1.0 for v in names_v]) * 1.01 + 0.01)
    ax.set_xticks(x, names_v, rotation=30, fontsize=7)
    ax.set_ylabel("cost / optimum")
    ax.set_title("EH-ACO on Moving AI maps <= 256", fontsize=9)
    ax.legend(fontsize=7)
    plots.save(fig, cfg.figures_dir / "sensitivity.png")
    d = dict(
        visibility=vis,
        epsilons=eps,
        movingai=dict(overall=aggregate(recs), problems=len(probs), seeds=seeds, epsilons=eps_m),
        runs=runs,
        figures=["sensitivity.png"],
    )
    write_result(cfg, "sensitivity", d, t0)
    return d
