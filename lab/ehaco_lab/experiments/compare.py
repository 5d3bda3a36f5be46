"""Experiments 5 and 6: the four algorithms with Table 4's parameters.

Exp. 5 (Sect. 4.2, Fig. 9/10): a general, a room, a complex and a 1000x1000 map, start and
goal at opposite corners, time vs cost. Exp. 6: Liu et al. 2017's 20x20 map (optimum
30.3848) with Liu's metrics. Every algorithm is `params_for(alg, seed=s)`; cost is always
also given as a ratio to the Dijkstra optimum.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np

from ehaco_lab.experiments import plots
from ehaco_lab.experiments.common import (
    ALGORITHMS,
    COLORS,
    GEODESIC,
    LABELS,
    BenchConfig,
    algorithm_params,
    optimal_cost,
    params_dict,
    progress,
    run_plan,
    summary,
    write_csv,
    write_result,
)
from ehaco_lab.experiments.mapgen import MAPS, MapSpec, obstacle_map
from ehaco_ros.core import ColonyParams
from ehaco_ros.core.baselines import params_for

DATA = Path(__file__).resolve().parents[3] / "data"
LIU_MAP = DATA / "classic" / "liu2017_fig13.txt"
LIU_OPTIMUM = 30.3848  # Liu et al. 2017, Sect. 5 (= 12 + 13 sqrt 2)
# Liu et al. 2017 Table 1 (environment 1; 10 trials, 200 iterations, alpha 1.1, beta 12).
PAPER_LIU = {
    "Standard ACO": dict(x1=11, x2=23.2, l2=32.7747, x3=28.1, optimum_runs="3/10"),
    "ACO-PD": dict(x1=7.9, x2=11.6, l2=31.7505, x3=14.2, optimum_runs="6/10"),
    "ACO-PDG": dict(x1=2.6, x2=2.6, l2=30.3848, x3=2.6, optimum_runs="10/10"),
}
# The paper's Sect. 4.2 claims, checked against our numbers in the report.
PAPER_CLAIMS = {
    "general": "two-stage ACO and EH-ACO perform better than traditional ACO and ACO-PDG",
    "room": "two-stage ACO and EH-ACO perform better than traditional ACO and ACO-PDG",
    "complex": "EH-ACO finds shorter paths than two-stage ACO but is a little slower",
    "large": "EH-ACO beats two-stage ACO in both path cost and time",
}
UNBOUNDED = "ehaco-unbounded"
VARIANTS = (*ALGORITHMS, GEODESIC, UNBOUNDED)
QUICK_LARGE = MapSpec(
    "large",
    "(quick form) 200x200 obstacle map, fill 0.25, blocks up to 8, seed 5004",
    lambda: obstacle_map(200, 5004, max_block=8),
)


def variant_params(name: str, seed: int | None = None) -> ColonyParams:
    """Table 4 parameters for an algorithm, or for `ehaco-unbounded`: EH-ACO with the
    paper's unbounded backtracking (`step_budget_factor=0`) instead of the core's
    adaptive step budget; or `ehaco-geodesic` (`common.algorithm_params`). Every EH-ACO
    row except the geodesic one uses the paper's Euclidean d."""
    if name == UNBOUNDED:
        return algorithm_params("ehaco", seed=seed, step_budget_factor=0.0)
    return algorithm_params(name, seed=seed)


def _one_map(
    cfg: BenchConfig, spec: MapSpec, runs: int, variants: tuple[str, ...] = VARIANTS
) -> dict[str, Any]:
    free = spec.make()
    start, goal = (0, 0), (free.shape[0] - 1, free.shape[1] - 1)
    opt = optimal_cost(free, start, goal)
    algs: dict[str, Any] = {}
    example: dict[str, Any] = {}
    for alg in variants:
        costs, times, ttb, lost, hist = [], [], [], [], []
        for s in progress(range(cfg.seed, cfg.seed + runs), cfg, f"{spec.name} {alg}", runs):
            run = run_plan(free, start, goal, variant_params(alg, seed=s))
            r = run.result
            costs.append(r.cost)
            times.append(r.time_s)
            ttb.append(run.time_to_cost(r.cost)[1] if r.success else None)
            lost.append(r.lost_ants)
            hist.append(r.history)
            if s == cfg.seed:
                example[alg] = r.path
        ok = np.isfinite(costs)
        algs[alg] = dict(
            params=params_dict(variant_params(alg)),
            cost=costs,
            time=times,
            time_to_best=ttb,
            lost_ants=lost,
            success_rate=float(ok.mean()),
            ratio_stats=summary(np.asarray(costs) / opt),
            time_stats=summary(times),
            time_to_best_stats=summary([t for t in ttb if t is not None]),
            hit_optimum=int(np.sum(np.asarray(costs) <= opt + 1e-6)),
            history_median=np.median(np.vstack(hist), axis=0),
        )
    return dict(
        name=spec.name,
        description=spec.description,
        shape=free.shape,
        start=start,
        goal=goal,
        optimum=opt,
        algorithms=algs,
        _free=free,
        _example=example,
    )


def plot_compare(cfg: BenchConfig, maps: list[dict[str, Any]]) -> None:
    """compare_maps.png (Fig. 9 analogue: the maps with the first run's paths) and
    compare_scatter.png (Fig. 10 analogue: time against cost, every run)."""
    fig, axes = plots.new(1, 4, size=(4.2, 4.2))
    for ax, m in zip(axes[0], maps, strict=True):
        plots.draw_map(ax, m["_free"], m["start"], m["goal"])
        for alg in ("two-stage", "ehaco", GEODESIC):
            p = m["_example"].get(alg)
            if p is not None and len(p):
                plots.draw_path(ax, p, color=COLORS[alg], lw=1.3, label=LABELS[alg])
        ax.set_title(
            f"Map ({'abcd'[maps.index(m)]}) {m['name']} {m['shape'][0]}x{m['shape'][1]}",
            fontsize=10,
        )
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.01), ncol=2, fontsize=7)
    plots.save(fig, cfg.figures_dir / "compare_maps.png")
    fig, axes = plots.new(2, 2, size=(5.6, 4.4))
    for ax, m in zip(axes.flat, maps, strict=True):
        for alg in VARIANTS:
            a = m["algorithms"][alg]
            c = np.asarray(a["cost"], dtype=float) / m["optimum"]
            t = np.asarray(a["time"], dtype=float)
            ok = np.isfinite(c)
            n_fail = int((~ok).sum())
            lab = f"{LABELS[alg]} ({n_fail}/{len(c)} failed)" if n_fail else LABELS[alg]
            ax.scatter(t[ok], c[ok], s=12, alpha=0.6, color=COLORS[alg], label=lab)
        plots.logx(ax)
        ax.set_xlabel("time per run [s]")
        ax.set_ylabel("final cost / optimum")
        n = len(m["algorithms"]["ehaco"]["cost"])
        ax.set_title(f"Map ({'abcd'[maps.index(m)]}) {m['name']}: {n} runs", fontsize=10)
        ax.legend(fontsize=7)
    plots.save(fig, cfg.figures_dir / "compare_scatter.png")


def compare_rows(cfg: BenchConfig, maps: list[dict[str, Any]]) -> list[list[Any]]:
    """compare.csv's rows: one per run (map, algorithm, seed, cost, ratio, times, lost ants)."""
    rows = []
    for m in maps:
        for alg in VARIANTS:
            a = m["algorithms"][alg]
            for i, (c, t) in enumerate(zip(a["cost"], a["time"], strict=True)):
                rows.append(
                    [
                        m["name"],
                        alg,
                        cfg.seed + i,
                        c,
                        c / m["optimum"],
                        t,
                        a["time_to_best"][i],
                        a["lost_ants"][i],
                    ]
                )
    return rows


def exp_compare(cfg: BenchConfig) -> dict[str, Any]:
    """Exp. 5: four algorithms x four maps, `runs` seeded runs each (100; the 1000x1000 map
    uses `large_runs`, default 100 too unless --runs or the budget says otherwise)."""
    t0 = time.perf_counter()
    runs = cfg.n_runs(100, 3)
    large_runs = int(cfg.extra.get("large_runs", runs))
    specs = [
        MAPS["general"],
        MAPS["room"],
        MAPS["complex"],
        QUICK_LARGE if cfg.quick else MAPS["large"],
    ]
    unb_runs = int(cfg.extra.get("large_runs_unbounded", min(large_runs, 30)))
    maps = []
    for spec in specs:
        if spec.name == "large":
            m = _one_map(cfg, spec, large_runs, (*ALGORITHMS, GEODESIC))
            m["algorithms"].update(_one_map(cfg, spec, unb_runs, (UNBOUNDED,))["algorithms"])
        else:
            m = _one_map(cfg, spec, runs)
        maps.append(m)
    plot_compare(cfg, maps)
    write_csv(
        cfg,
        "compare",
        ["map", "algorithm", "seed", "cost", "cost_ratio", "time_s", "time_to_best_s", "lost_ants"],
        compare_rows(cfg, maps),
    )
    for m in maps:
        m.pop("_free")
        m.pop("_example")
    d = dict(
        maps=maps,
        runs=runs,
        large_runs=large_runs,
        large_runs_unbounded=unb_runs,
        claims=PAPER_CLAIMS,
        figures=["compare_maps.png", "compare_scatter.png"],
    )
    write_result(cfg, "compare", d, t0)
    return d


# --------------------------------------------------------------------------- Exp. 6


def liu_metrics(
    history: np.ndarray, optimum: float, iteration_best: np.ndarray | None = None
) -> dict[str, float | None]:
    """Liu et al. 2017's metrics for one run, 1-based iterations.

    x1: first iteration whose best reaches the optimum. l2: the converged length.
    With the per-iteration best (`iteration_best`): x2 is the iteration from which every
    iteration finds the optimum, x3 the iteration from which the iteration best no longer
    changes, l2 its final value. With only the best-so-far `history` (what the core
    reports), x3 is the iteration of the last improvement, l2 the final best, and x2 is
    undefined (it equals x1 by construction for an elitist best-so-far), so it is None.
    """
    tol = 1e-6
    h = np.asarray(history, dtype=float)
    hit = np.flatnonzero(h <= optimum + tol)
    x1 = int(hit[0]) + 1 if len(hit) else None
    if iteration_best is not None:
        ib = np.asarray(iteration_best, dtype=float)
        good = ib <= optimum + tol
        x2 = None
        if good[-1]:
            bad = np.flatnonzero(~good)
            x2 = int(bad[-1]) + 2 if len(bad) else 1
        change = np.flatnonzero(np.abs(np.diff(ib)) > tol)
        x3 = int(change[-1]) + 2 if len(change) else 1
        return dict(x1=x1, x2=x2, x3=x3, l2=float(ib[-1]) if np.isfinite(ib[-1]) else None)
    fin = float(h[-1]) if len(h) and np.isfinite(h[-1]) else None
    x3 = None
    if fin is not None:
        x3 = int(np.flatnonzero(h <= fin + tol)[0]) + 1
    return dict(x1=x1, x2=None, x3=x3, l2=fin)


def exp_liu(cfg: BenchConfig) -> dict[str, Any]:
    """Exp. 6: Liu 2017's environment 1, all four algorithms, Table 4 parameters."""
    from ehaco_ros.maps import read_text_grid

    t0 = time.perf_counter()
    runs = cfg.n_runs(100, 4)
    free = read_text_grid(LIU_MAP)
    start, goal = (0, 0), (19, 19)
    opt = optimal_cost(free, start, goal)
    algs: dict[str, Any] = {}
    rows = []
    for alg in ALGORITHMS:
        per = []
        for s in progress(range(cfg.seed, cfg.seed + runs), cfg, f"liu {alg}", runs):
            r = run_plan(free, start, goal, params_for(alg, seed=s)).result
            m = liu_metrics(r.history, opt, getattr(r, "iteration_best", None))
            m.update(cost=r.cost, time=r.time_s, lost=r.lost_ants)
            per.append(m)
            rows.append([alg, s, m["x1"], m["x2"], m["x3"], m["l2"], r.cost, r.time_s])
        algs[alg] = dict(
            params=params_dict(params_for(alg)),
            x1=summary(m["x1"] for m in per if m["x1"] is not None),
            x2=summary(m["x2"] for m in per if m["x2"] is not None),
            x3=summary(m["x3"] for m in per if m["x3"] is not None),
            l2=summary(m["l2"] for m in per if m["l2"] is not None),
            ratio=summary(m["cost"] / opt for m in per),
            time=summary(m["time"] for m in per),
            optimum_runs=int(sum(1 for m in per if m["x1"] is not None)),
            success_runs=int(sum(1 for m in per if np.isfinite(m["cost"]))),
            iteration_best_available=per[0]["x2"] is not None
            or any(m["x2"] is not None for m in per),
        )
    write_csv(cfg, "liu", ["algorithm", "seed", "x1", "x2", "x3", "l2", "cost", "time_s"], rows)
    fig, axes = plots.new(1, 2, size=(5.0, 4.4))
    plots.draw_map(axes[0, 0], free, start, goal)
    r = run_plan(free, start, goal, params_for("ehaco", seed=cfg.seed)).result
    plots.draw_path(axes[0, 0], r.path, color="tab:blue", lw=2, label=f"EH-ACO {r.cost:.4f}")
    axes[0, 0].legend(loc="upper center", bbox_to_anchor=(0.5, -0.01), ncol=2, fontsize=8)
    axes[0, 0].set_title(f"Liu 2017 Fig. 13 map, optimum {opt:.4f}", fontsize=10)
    ax = axes[0, 1]
    x = np.arange(len(ALGORITHMS))
    ax.bar(
        x,
        [algs[a]["optimum_runs"] / runs * 100 for a in ALGORITHMS],
        color=[COLORS[a] for a in ALGORITHMS],
    )
    ax.set_xticks(x, [LABELS[a] for a in ALGORITHMS], rotation=15, fontsize=8)
    ax.set_ylabel("runs reaching the optimum [%]")
    ax.set_title(f"{runs} runs, Table 4 parameters, 50 iterations", fontsize=10)
    plots.save(fig, cfg.figures_dir / "liu.png")
    d = dict(
        map=str(LIU_MAP.relative_to(DATA.parent)),
        start=start,
        goal=goal,
        optimum=opt,
        paper_optimum=LIU_OPTIMUM,
        algorithms=algs,
        runs=runs,
        paper=PAPER_LIU,
        figures=["liu.png"],
    )
    write_result(cfg, "liu", d, t0)
    return d
