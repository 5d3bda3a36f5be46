"""Experiment 8: pheromone reuse when re-planning (the paper's Sect. 5 "further work").

Protocol, per algorithm and seed s, on Exp. 5's complex map (100x100):
1. plan the original problem (corner to corner) with seed s: its final pheromone is P;
2. change the problem: (a) "obstacle": a 3x3 block on the middle cell of the Dijkstra
   optimal path (a small map change across the best route), or (b) "goal": the goal moves to
   the free cell nearest to (goal_row - 5, goal_col - 5) (a nearby new goal);
3. plan the changed problem cold (tau0 everywhere) and warm (`initial_pheromone=P`), both
   with seed s + 1_000_000 so they draw the same random streams.
The target is the cold run's final cost; we report how many iterations and how much time
each run needs to reach it (the cold run reaches it at its last improvement), and how often
the warm run reaches it at all within the same 50 iterations.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from ehaco_lab.experiments import plots
from ehaco_lab.experiments.common import (
    ALGORITHMS,
    COLORS,
    LABELS,
    BenchConfig,
    dijkstra_field,
    optimal_cost,
    progress,
    run_plan,
    summary,
    write_csv,
    write_result,
)
from ehaco_lab.experiments.mapgen import MAPS
from ehaco_ros.core import nearest_free, reachable
from ehaco_ros.core.baselines import params_for

GOAL_SHIFT = (-5, -5)
BLOCK = 3


def optimal_path(free: np.ndarray, start: tuple[int, int], goal: tuple[int, int]) -> list:
    """One Dijkstra-optimal path, walked back from the goal along decreasing distance."""
    d = dijkstra_field(free, start)
    path = [goal]
    h, w = free.shape
    cur = goal
    while cur != start:
        best = None
        for dr in (-1, 0, 1):
            for dc in (-1, 0, 1):
                r, c = cur[0] + dr, cur[1] + dc
                if (dr or dc) and 0 <= r < h and 0 <= c < w and free[r, c]:
                    step = 2**0.5 if dr and dc else 1.0
                    if dr and dc and not (free[cur[0] + dr, cur[1]] and free[cur[0], cur[1] + dc]):
                        continue
                    if abs(d[r, c] + step - d[cur]) < 1e-9:
                        best = (r, c)
        cur = best
        path.append(cur)
    return path[::-1]


def scenarios(free: np.ndarray) -> dict[str, dict[str, Any]]:
    start, goal = (0, 0), (free.shape[0] - 1, free.shape[1] - 1)
    path = optimal_path(free, start, goal)
    out: dict[str, dict[str, Any]] = {}
    # (a) a 3x3 block across the optimal route, moved along the path until the map stays
    # connected and start/goal stay free
    for k in range(len(path) // 2, len(path) - 2):
        r, c = path[k]
        f2 = free.copy()
        f2[max(0, r - 1) : r + 2, max(0, c - 1) : c + 2] = False
        if f2[start] and f2[goal] and reachable(f2, start)[goal]:
            out["obstacle"] = dict(free=f2, start=start, goal=goal, block_centre=(r, c))
            break
    g2 = nearest_free(
        reachable(free, start), (goal[0] + GOAL_SHIFT[0], goal[1] + GOAL_SHIFT[1]), 10
    )
    out["goal"] = dict(free=free, start=start, goal=g2)
    return out


REUSE_KEYS = ("cold_iters", "cold_time", "warm_iters", "warm_time", "cold_cost", "warm_cost")


def reuse_summary(rec: dict[str, list], runs: int, opt: float) -> dict[str, Any]:
    """One algorithm's runs on one change: how often and how fast warm reached cold's cost."""
    solved = [i for i, c in enumerate(rec["cold_cost"]) if np.isfinite(c)]
    return dict(
        runs=runs,
        cold_solved=len(solved),
        warm_reached=int(sum(1 for i in solved if rec["warm_iters"][i] is not None)),
        cold_iters=summary(v for v in rec["cold_iters"] if v is not None),
        warm_iters=summary(v for v in rec["warm_iters"] if v is not None),
        cold_time=summary(v for v in rec["cold_time"] if v is not None),
        warm_time=summary(v for v in rec["warm_time"] if v is not None),
        cold_ratio=summary(np.asarray(rec["cold_cost"], float) / opt),
        warm_ratio=summary(np.asarray(rec["warm_cost"], float) / opt),
        warm_better=int(
            sum(1 for i in range(runs) if rec["warm_cost"][i] < rec["cold_cost"][i] - 1e-9)
        ),
        warm_worse=int(
            sum(1 for i in range(runs) if rec["warm_cost"][i] > rec["cold_cost"][i] + 1e-9)
        ),
    )


def reuse_runs(
    cfg: BenchConfig,
    free: np.ndarray,
    sname: str,
    sc: dict[str, Any],
    alg: str,
    runs: int,
    opt: float,
    rows: list,
) -> tuple[dict[str, Any], dict[str, list]]:
    """`runs` seeded runs of `alg` on change `sname`: the original plan, then cold and warm
    plans on the changed problem. Appends the CSV rows; returns the summary and the
    cold / warm convergence curves (best cost / optimum per iteration)."""
    start, goal = (0, 0), (free.shape[0] - 1, free.shape[1] - 1)
    rec: dict[str, list] = {k: [] for k in REUSE_KEYS}
    ch, wh = [], []
    for s in progress(range(cfg.seed, cfg.seed + runs), cfg, f"reuse {sname} {alg}", runs):
        base = run_plan(free, start, goal, params_for(alg, seed=s)).result
        p2 = params_for(alg, seed=s + 1_000_000)
        cold = run_plan(sc["free"], sc["start"], sc["goal"], p2)
        warm = run_plan(sc["free"], sc["start"], sc["goal"], p2, initial_pheromone=base.pheromone)
        target = cold.result.cost
        ci, ct = cold.time_to_cost(target) if np.isfinite(target) else (None, None)
        wi, wt = warm.time_to_cost(target) if np.isfinite(target) else (None, None)
        for k, v in zip(
            REUSE_KEYS, (ci, ct, wi, wt, cold.result.cost, warm.result.cost), strict=True
        ):
            rec[k].append(v)
        ch.append(cold.result.history / opt)
        wh.append(warm.result.history / opt)
        rows.append([sname, alg, s, ci, ct, wi, wt, cold.result.cost, warm.result.cost])
    return reuse_summary(rec, runs, opt), dict(cold=ch, warm=wh)


def plot_reuse(
    cfg: BenchConfig, free: np.ndarray, scen: dict[str, dict[str, Any]], curves: dict, runs: int
) -> None:
    """reuse.png: the map with both changes, then per change the median convergence of
    every algorithm, cold and warm."""
    start, goal = (0, 0), (free.shape[0] - 1, free.shape[1] - 1)
    fig, axes = plots.new(1, len(scen) + 1, size=(4.8, 4.2))
    plots.draw_map(axes[0, 0], free, start, goal)
    if "obstacle" in scen:
        r, c = scen["obstacle"]["block_centre"]
        axes[0, 0].add_patch(
            plots.plt.Rectangle(
                (c - 1.5, r - 1.5), 3, 3, color="red", alpha=0.8, label="(a) new 3x3 block"
            )
        )
    g2 = scen["goal"]["goal"]
    axes[0, 0].plot(g2[1], g2[0], "*", color="orange", ms=12, mec="k", label="(b) new goal")
    axes[0, 0].legend(loc="upper center", bbox_to_anchor=(0.5, -0.01), ncol=2, fontsize=7)
    axes[0, 0].set_title("complex map and the two changes", fontsize=10)
    for ax, sname in zip(axes[0, 1:], scen, strict=True):
        for alg in ALGORITHMS:
            for kind, ls in (("cold", "-"), ("warm", "--")):
                h = np.vstack(curves[f"{sname}/{alg}"][kind])
                h = np.where(np.isfinite(h), h, np.nan)
                if np.all(np.isnan(h)):
                    continue
                with np.errstate(all="ignore"):
                    med = np.nanmedian(h, axis=0)
                ax.plot(
                    np.arange(1, len(med) + 1),
                    med,
                    ls=ls,
                    color=COLORS[alg],
                    label=f"{LABELS[alg]} {kind}",
                )
        ax.axhline(1.0, color="k", lw=0.8)
        ax.set_xlabel("iteration")
        ax.set_ylabel("median best cost / optimum")
        ax.set_title(f"({'ab'[list(scen).index(sname)]}) {sname}: {runs} runs", fontsize=10)
        ax.legend(fontsize=7)
    plots.save(fig, cfg.figures_dir / "reuse.png")


def exp_reuse(cfg: BenchConfig) -> dict[str, Any]:
    """Exp. 8."""
    t0 = time.perf_counter()
    runs = cfg.n_runs(50, 3)
    free = MAPS["complex"].make()
    scen = scenarios(free)
    res: dict[str, Any] = {}
    rows: list = []
    curves: dict[str, dict[str, list]] = {}
    for sname, sc in scen.items():
        opt = optimal_cost(sc["free"], sc["start"], sc["goal"])
        res[sname] = dict(
            optimum=opt, goal=sc["goal"], block_centre=sc.get("block_centre"), algorithms={}
        )
        for alg in ALGORITHMS:
            algorithm, curves[f"{sname}/{alg}"] = reuse_runs(
                cfg, free, sname, sc, alg, runs, opt, rows
            )
            res[sname]["algorithms"][alg] = algorithm
    write_csv(
        cfg,
        "reuse",
        [
            "scenario",
            "algorithm",
            "seed",
            "cold_iters",
            "cold_time_s",
            "warm_iters",
            "warm_time_s",
            "cold_cost",
            "warm_cost",
        ],
        rows,
    )
    plot_reuse(cfg, free, scen, curves, runs)
    d = dict(
        map=MAPS["complex"].description,
        runs=runs,
        scenarios=res,
        goal_shift=GOAL_SHIFT,
        figures=["reuse.png"],
    )
    write_result(cfg, "reuse", d, t0)
    return d
