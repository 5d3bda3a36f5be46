"""Experiment 10: how time and cost/optimum grow with the map size.

Square generated maps of side 125, 250, 500, 1000, 2000 and 4096 cells (quick form: 64 and
128), two kinds: `obstacle` (`mapgen.obstacle_map(side, 10000 + side)`, fill 0.25, blocks
up to side // 8) and `trap` (`mapgen.complex_map(side, 20000 + side)`, U traps facing the
start over obstacles filling 0.2). Start and goal at opposite corners
(`common.corner_cells`). Per side and kind: EH-ACO (paper, Euclidean d), EH-ACO (geodesic),
Two-stage ACO* (all Table 4 parameters, seeds seed..seed+k-1) and scipy's Dijkstra: one
full single-source tree from the start (`scipy.sparse.csgraph.dijkstra`, `indices=start`,
no early exit) on `ehaco_lab.oracle.grid_graph`, whose construction is timed separately
and not included in the Dijkstra time. The Dijkstra tree also gives the optimum.

Budget: `SEEDS_FULL` seeds per point up to side 1000, `SEEDS_HUGE` above; every colony
run has `time_budget` = `TIME_BUDGET_S` seconds (the best path found by then is reported,
`stop_reason` "time_budget"), so one run never takes much more than a minute.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from ehaco_lab.experiments import plots
from ehaco_lab.experiments.common import (
    COLORS,
    GEODESIC,
    LABELS,
    BenchConfig,
    algorithm_params,
    corner_cells,
    progress,
    run_plan,
    summary,
    write_csv,
    write_result,
)
from ehaco_lab.experiments.mapgen import complex_map, obstacle_map

SIDES = (125, 250, 500, 1000, 2000, 4096)
QUICK_SIDES = (64, 128)
KINDS = {
    "obstacle": (lambda n: obstacle_map(n, 10000 + n), "obstacle_map(side, 10000 + side)"),
    "trap": (lambda n: complex_map(n, 20000 + n), "complex_map(side, 20000 + side)"),
}
ALGS = ("ehaco", GEODESIC, "two-stage")
DIJKSTRA = "dijkstra"
SEEDS_FULL = 3
SEEDS_HUGE = 1  # sides > 1000
TIME_BUDGET_S = 60.0
SCALING_LABELS = {**LABELS, DIJKSTRA: "Dijkstra (scipy, full tree)"}
SCALING_COLORS = {**COLORS, DIJKSTRA: "black"}


def dijkstra_timed(free: np.ndarray, start: tuple[int, int]) -> tuple[np.ndarray, float, float]:
    """(distance field, graph build seconds, Dijkstra seconds): a full single-source tree."""
    from scipy.sparse.csgraph import dijkstra

    from ehaco_lab.oracle import grid_graph

    h, w = free.shape
    t0 = time.perf_counter()
    graph = grid_graph(free)
    t1 = time.perf_counter()
    dist = dijkstra(graph, directed=False, indices=start[0] * w + start[1])
    t2 = time.perf_counter()
    del graph
    return dist.reshape(h, w), t1 - t0, t2 - t1


def _point(cfg: BenchConfig, kind: str, side: int, seeds: int) -> dict[str, Any]:
    make, _ = KINDS[kind]
    t0 = time.perf_counter()
    free = make(side)
    gen_s = time.perf_counter() - t0
    start, goal = corner_cells(free)
    dist, build_s, dij_s = dijkstra_timed(free, start)
    opt = float(dist[goal])
    del dist
    algs: dict[str, Any] = {}
    for alg in ALGS:
        costs, times, stops = [], [], []
        for s in progress(range(cfg.seed, cfg.seed + seeds), cfg, f"{kind} {side} {alg}", seeds):
            r = run_plan(
                free, start, goal, algorithm_params(alg, seed=s, time_budget=TIME_BUDGET_S)
            )
            r = r.result
            costs.append(r.cost)
            times.append(r.time_s)
            stops.append(r.stop_reason)
        ratios = np.asarray(costs, dtype=float) / opt
        algs[alg] = dict(
            cost=costs,
            ratio=ratios,
            time=times,
            stop_reason=stops,
            success_rate=float(np.isfinite(ratios).mean()),
            ratio_stats=summary(ratios),
            time_stats=summary(times),
        )
    return dict(
        kind=kind,
        side=side,
        cells=side * side,
        free_cells=int(free.sum()),
        start=start,
        goal=goal,
        optimum=opt,
        mapgen_s=gen_s,
        graph_build_s=build_s,
        dijkstra_s=dij_s,
        seeds=seeds,
        algorithms=algs,
    )


def exp_scaling(cfg: BenchConfig) -> dict[str, Any]:
    """Exp. 10: time and cost/optimum vs map side, obstacle and trap maps."""
    t0 = time.perf_counter()
    sides = QUICK_SIDES if cfg.quick else SIDES
    seeds_full, seeds_huge = cfg.n_runs(SEEDS_FULL, 1), cfg.n_runs(SEEDS_HUGE, 1)
    points = []
    for side in sides:
        seeds = seeds_full if side <= 1000 else seeds_huge
        for kind in KINDS:
            points.append(_point(cfg, kind, side, seeds))
    rows = []
    for p in points:
        rows.append(
            [
                p["kind"],
                p["side"],
                p["cells"],
                DIJKSTRA,
                "",
                p["optimum"],
                1.0,
                p["dijkstra_s"],
                p["graph_build_s"],
                "",
            ]
        )
        for alg, a in p["algorithms"].items():
            for i, (c, t) in enumerate(zip(a["cost"], a["time"], strict=True)):
                rows.append(
                    [
                        p["kind"],
                        p["side"],
                        p["cells"],
                        alg,
                        cfg.seed + i,
                        c,
                        c / p["optimum"],
                        t,
                        "",
                        a["stop_reason"][i],
                    ]
                )
    write_csv(
        cfg,
        "scaling",
        [
            "kind",
            "side",
            "cells",
            "algorithm",
            "seed",
            "cost",
            "cost_ratio",
            "time_s",
            "graph_build_s",
            "stop_reason",
        ],
        rows,
    )
    _figure(cfg, points)
    d = dict(
        sides=list(sides),
        kinds={k: v[1] for k, v in KINDS.items()},
        algorithms=list(ALGS),
        seeds_full=seeds_full,
        seeds_huge=seeds_huge,
        time_budget_s=TIME_BUDGET_S,
        points=points,
        figures=["scaling.png"],
    )
    write_result(cfg, "scaling", d, t0)
    return d


def _figure(cfg: BenchConfig, points: list[dict[str, Any]]) -> None:
    fig, axes = plots.new(1, len(KINDS), size=(5.2, 4.4))
    for ax, kind in zip(axes[0], KINDS, strict=True):
        ps = [p for p in points if p["kind"] == kind]
        cells = [p["cells"] for p in ps]
        for alg in (*ALGS, DIJKSTRA):
            if alg == DIJKSTRA:
                t = [p["dijkstra_s"] for p in ps]
            else:
                t = [p["algorithms"][alg]["time_stats"]["median"] for p in ps]
            ax.plot(cells, t, "o-", color=SCALING_COLORS[alg], label=SCALING_LABELS[alg])
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("cells (side^2)")
        ax.set_ylabel("time per run [s] (median over seeds)")
        ax.set_title(f"{kind} maps, start/goal at opposite corners", fontsize=10)
        ax.grid(True, which="major", alpha=0.3)
        ax.legend(fontsize=7)
    plots.save(fig, cfg.figures_dir / "scaling.png")
