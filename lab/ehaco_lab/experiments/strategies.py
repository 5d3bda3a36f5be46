"""Experiments 1-4: the paper's Sect. 4.1 ablations of the four EH-ACO strategies.

Where the paper names a parameter we use its value; the rest is one documented choice
applied to every ablation (docs/BASELINES.md, Sect. 3): eq (9) visibility with
epsilon 0.5 and Euclidean d, backtracking on, and the strategies not under test
(diffusion, merging, geometric shortcutting) off, so each experiment isolates its
strategy; backtracking is unbounded as in the paper (`step_budget_factor=0`).
Experiments 2 and 4 also report the same toggle inside the full EH-ACO (all other
strategies on). Start (0, 0) top-left, goal (N-1, N-1) bottom-right: the paper's
(1, N) -> (N, 1).
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from ehaco_lab.experiments import plots
from ehaco_lab.experiments.common import (
    BenchConfig,
    optimal_cost,
    params_dict,
    progress,
    run_plan,
    summary,
    write_csv,
    write_result,
)
from ehaco_lab.experiments.mapgen import MAPS
from ehaco_ros.core import ColonyParams

# Paper numbers (Gao et al. 2020).
PAPER_T2 = {  # Table 2: beta -> metric -> (original, improved, reduced %)
    1.0: dict(
        visited=(266, 147, 44.74), time=(2.918, 0.014, 99.52), cost=(319.292, 173.279, 45.73)
    ),
    5.0: dict(visited=(226, 82, 63.72), time=(0.178, 0.003, 98.31), cost=(271.175, 96.497, 64.42)),
}
PAPER_FIG7 = dict(off=41.2132, on=37.4588, reduced=9.12)  # Sect. 4.1.2 (caption: 37.4558)
PAPER_T3 = {25: (98, 100), 50: (62, 100), 100: (18, 100)}  # success % without / with
PAPER_FIG8 = dict(off=43.46, on=37.46, reduced=13.8)  # Sect. 4.1.4

# The ablation base: eq (9), backtracking, nothing else (see module docstring), and the
# paper's unbounded backtracking (no adaptive step budget; the natural 2 x free-cells cap).
ABLATION_BASE = dict(
    enhanced_visibility=True,
    backtracking=True,
    diffusion=False,
    merging=False,
    geometric=False,
    step_budget_factor=0.0,
)


def _corners(free: np.ndarray) -> tuple[tuple[int, int], tuple[int, int]]:
    return (0, 0), (free.shape[0] - 1, free.shape[1] - 1)


# --------------------------------------------------------------------------- Exp. 1


def visibility_runs(
    cfg: BenchConfig,
    runs: int,
    betas: tuple[float, ...] = (1.0, 5.0),
    epsilons: tuple[float, ...] = (0.5,),
    heuristics: tuple[str, ...] = ("euclidean",),
    desc: str = "visibility",
) -> dict[str, Any]:
    """Table 2's protocol: one ant, stop at the first arrival, eq (8) vs eq (9), alpha 1.
    Returns per (beta, heuristic, visibility[, epsilon]) the per-run metrics."""
    free = MAPS["obstacle50"].make()
    start, goal = _corners(free)
    opt = optimal_cost(free, start, goal)
    cases: list[dict[str, Any]] = []
    for beta in betas:
        for heur in heuristics:
            variants = [("original", None)] + [("improved", e) for e in epsilons]
            for vis, eps in variants:
                p = ColonyParams(
                    alpha=1.0,
                    beta=beta,
                    ants=1,
                    iterations=10_000,
                    epsilon=eps or 0.5,
                    heuristic=heur,
                    stop_at_first_success=True,
                    **dict(ABLATION_BASE, enhanced_visibility=(vis == "improved")),
                )
                rec = dict(visited=[], time=[], cost=[], ratio=[], steps=[], iterations=[])
                seeds = range(cfg.seed, cfg.seed + runs)
                for s in progress(seeds, cfg, f"{desc} b={beta:g} {heur} {vis} e={eps}", runs):
                    r = run_plan(free, start, goal, p.replace(seed=s)).result
                    rec["visited"].append(r.visited_cells)
                    rec["time"].append(r.time_s)
                    rec["cost"].append(r.cost)
                    rec["ratio"].append(r.cost / opt)
                    rec["steps"].append(r.ant_steps)
                    rec["iterations"].append(r.iterations)
                cases.append(
                    dict(
                        beta=beta,
                        heuristic=heur,
                        visibility=vis,
                        epsilon=eps,
                        params=params_dict(p),
                        runs=rec,
                        stats={k: summary(v) for k, v in rec.items()},
                    )
                )
    return dict(
        map=MAPS["obstacle50"].description,
        start=start,
        goal=goal,
        optimum=opt,
        cases=cases,
        free=free,
    )


def exp_visibility(cfg: BenchConfig) -> dict[str, Any]:
    """Exp. 1 (Sect. 4.1.1, Table 2)."""
    t0 = time.perf_counter()
    runs = cfg.n_runs(100, 10)
    d = visibility_runs(cfg, runs)
    free = d.pop("free")
    rows = []
    for c in d["cases"]:
        for i in range(runs):
            rows.append(
                [c["beta"], c["visibility"], cfg.seed + i]
                + [c["runs"][k][i] for k in ("visited", "time", "cost", "ratio", "steps")]
            )
    write_csv(
        cfg,
        "visibility",
        ["beta", "visibility", "seed", "visited", "time_s", "cost", "cost_ratio", "ant_steps"],
        rows,
    )
    # Fig. 6 analogue: the first run's path, original vs improved, for each beta.
    fig, axes = plots.new(1, 2)
    for ax, beta in zip(axes[0], (1.0, 5.0), strict=True):
        plots.draw_map(ax, free, d["start"], d["goal"])
        for vis, style in (("original", "-"), ("improved", "--")):
            p = ColonyParams(
                alpha=1.0,
                beta=beta,
                ants=1,
                iterations=10_000,
                epsilon=0.5,
                stop_at_first_success=True,
                seed=cfg.seed,
                **dict(ABLATION_BASE, enhanced_visibility=(vis == "improved")),
            )
            r = run_plan(free, d["start"], d["goal"], p).result
            plots.draw_path(
                ax,
                r.path,
                ls=style,
                lw=1.8,
                label=f"{vis}, eq ({8 if vis == 'original' else 9}), cost {r.cost:.1f}",
            )
        ax.set_title(f"beta = {beta:g}: first arrival of one ant (seed {cfg.seed})")
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.01), ncol=2, fontsize=8)
    plots.save(fig, cfg.figures_dir / "visibility_paths.png")
    d["figures"] = ["visibility_paths.png"]
    d["n_runs"] = runs
    d["paper"] = {str(k): v for k, v in PAPER_T2.items()}
    write_result(cfg, "visibility", d, t0)
    return d


# --------------------------------------------------------------------------- Exp. 2 and 4


def _toggle_runs(
    cfg: BenchConfig,
    name: str,
    free: np.ndarray,
    base: dict[str, Any],
    switch: str,
    runs: int,
    variants: dict[str, dict[str, Any]],
) -> dict[str, Any]:
    start, goal = _corners(free)
    opt = optimal_cost(free, start, goal)
    out: dict[str, Any] = {}
    for vname, extra in variants.items():
        for state in (False, True):
            key = f"{vname}/{'on' if state else 'off'}"
            p = ColonyParams(**dict(base, **extra, **{switch: state}))
            costs, times, hist, first = [], [], [], []
            for s in progress(range(cfg.seed, cfg.seed + runs), cfg, f"{name} {key}", runs):
                run = run_plan(free, start, goal, p.replace(seed=s))
                costs.append(run.result.cost)
                times.append(run.result.time_s)
                hist.append(run.result.history)
                first.append(run.result.first_success_iteration)
            out[key] = dict(
                params=params_dict(p),
                cost=costs,
                ratio=[c / opt for c in costs],
                time=times,
                history=np.vstack(hist),
                first_success=first,
                cost_stats=summary(costs),
                ratio_stats=summary([c / opt for c in costs]),
                time_stats=summary(times),
                hit_optimum=int(np.sum(np.asarray(costs) <= opt + 1e-6)),
            )
    return dict(start=start, goal=goal, optimum=opt, results=out)


def exp_diffusion(cfg: BenchConfig) -> dict[str, Any]:
    """Exp. 2 (Sect. 4.1.2, Fig. 7): diffusion off vs on, 25x25, alpha 10, beta 5, 10 ants,
    100 iterations. Figures: the pheromone field after the run, with the final path."""
    t0 = time.perf_counter()
    runs = cfg.n_runs(100, 4)
    free = MAPS["obstacle25"].make()
    base = dict(ABLATION_BASE, alpha=10.0, beta=5.0, ants=10, iterations=100, epsilon=0.5)
    variants = {"isolated": {}, "full EH-ACO": dict(merging=True, geometric=True)}
    d = _toggle_runs(cfg, "diffusion", free, base, "diffusion", runs, variants)
    fig, axes = plots.new(1, 2, size=(5.4, 4.6))
    for ax, state in zip(axes[0], (False, True), strict=True):
        p = ColonyParams(**dict(base, diffusion=state, seed=cfg.seed))
        r = run_plan(free, d["start"], d["goal"], p).result
        ph = r.pheromone / max(float(r.pheromone.max()), 1e-300)
        plots.draw_map(
            ax,
            free,
            d["start"],
            d["goal"],
            field=ph,
            cmap="YlOrRd",
            colorbar_label="pheromone / max",
        )
        plots.draw_path(ax, r.path, color="tab:blue", lw=2)
        ax.set_title(
            f"diffusion {'on' if state else 'off'}: cost {r.cost:.4f} "
            f"(x{r.cost / d['optimum']:.3f} opt)\n(seed {cfg.seed})",
            fontsize=10,
        )
    plots.save(fig, cfg.figures_dir / "diffusion_pheromone.png")
    _convergence_figure(cfg, d, "diffusion", "diffusion_convergence.png")
    d.update(
        map=MAPS["obstacle25"].description,
        n_runs=runs,
        paper=PAPER_FIG7,
        figures=["diffusion_pheromone.png", "diffusion_convergence.png"],
    )
    _toggle_csv(cfg, "diffusion", d)
    write_result(cfg, "diffusion", d, t0)
    return d


def exp_merging(cfg: BenchConfig) -> dict[str, Any]:
    """Exp. 4 (Sect. 4.1.4, Fig. 8): merging off vs on, 25x25, alpha 10, beta 2, 10 ants,
    50 iterations. Figures: the final paths and the convergence curves."""
    t0 = time.perf_counter()
    runs = cfg.n_runs(100, 4)
    free = MAPS["obstacle25"].make()
    base = dict(ABLATION_BASE, alpha=10.0, beta=2.0, ants=10, iterations=50, epsilon=0.5)
    variants = {"isolated": {}, "full EH-ACO": dict(diffusion=True, geometric=True)}
    d = _toggle_runs(cfg, "merging", free, base, "merging", runs, variants)
    fig, axes = plots.new(1, 1, size=(5.6, 5.2))
    ax = axes[0, 0]
    plots.draw_map(ax, free, d["start"], d["goal"])
    for state, style, color in ((False, "-", "tab:red"), (True, "--", "tab:blue")):
        p = ColonyParams(**dict(base, merging=state, seed=cfg.seed))
        r = run_plan(free, d["start"], d["goal"], p).result
        plots.draw_path(
            ax,
            r.path,
            ls=style,
            color=color,
            lw=2,
            label=f"merging {'on' if state else 'off'}: {r.cost:.2f}",
        )
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.01), ncol=2, fontsize=9)
    ax.set_title(f"final path (seed {cfg.seed}), optimum {d['optimum']:.2f}", fontsize=10)
    plots.save(fig, cfg.figures_dir / "merging_paths.png")
    _convergence_figure(cfg, d, "merging", "merging_convergence.png")
    d.update(
        map=MAPS["obstacle25"].description,
        n_runs=runs,
        paper=PAPER_FIG8,
        figures=["merging_paths.png", "merging_convergence.png"],
    )
    _toggle_csv(cfg, "merging", d)
    write_result(cfg, "merging", d, t0)
    return d


def _toggle_csv(cfg: BenchConfig, name: str, d: dict[str, Any]) -> None:
    rows = []
    for key, r in d["results"].items():
        for i, (c, t) in enumerate(zip(r["cost"], r["time"], strict=True)):
            rows.append([key, cfg.seed + i, c, c / d["optimum"], t])
    write_csv(cfg, name, ["variant", "seed", "cost", "cost_ratio", "time_s"], rows)
    for r in d["results"].values():
        r["history"] = {  # keep the curves compact in JSON: median and quartiles per iteration
            "median": np.median(r["history"], axis=0),
            "q25": np.percentile(r["history"], 25, axis=0),
            "q75": np.percentile(r["history"], 75, axis=0),
            "run0": r["history"][0],
        }


def _convergence_figure(cfg: BenchConfig, d: dict[str, Any], switch: str, fname: str) -> None:
    fig, axes = plots.new(1, 2, size=(5.2, 4.0))
    for ax, vname in zip(axes[0], ("isolated", "full EH-ACO"), strict=True):
        for state, color in (("off", "tab:red"), ("on", "tab:blue")):
            h = d["results"][f"{vname}/{state}"]["history"]
            h = np.where(np.isfinite(h), h, np.nan) / d["optimum"]
            x = np.arange(1, h.shape[1] + 1)
            with np.errstate(all="ignore"):
                med = np.nanmedian(h, axis=0)
                lo, hi = np.nanpercentile(h, 25, axis=0), np.nanpercentile(h, 75, axis=0)
            ax.plot(x, med, color=color, label=f"{switch} {state} (median)")
            ax.fill_between(x, lo, hi, color=color, alpha=0.2, label="25-75 %")
            ax.plot(
                x, h[0], color=color, lw=0.8, ls=":", label=f"{switch} {state}, seed {cfg.seed}"
            )
        ax.axhline(1.0, color="k", lw=0.8)
        ax.set_xlabel("iteration")
        ax.set_ylabel("best cost / optimum")
        ax.set_title(f"{vname} ({d['results'][vname + '/on']['cost_stats']['n']} runs)")
        ax.legend(fontsize=7)
    plots.save(fig, cfg.figures_dir / fname)


# --------------------------------------------------------------------------- Exp. 3


def exp_backtracking(cfg: BenchConfig) -> dict[str, Any]:
    """Exp. 3 (Sect. 4.1.3, Table 3): success rate eq (14) of 50 ants in one iteration,
    alpha 50, beta 1, without and with backtracking, on 25^2, 50^2 and 100^2 maps drawn by
    the generator of Exp. 2's map."""
    t0 = time.perf_counter()
    runs = cfg.n_runs(100, 4)
    maps = {25: "obstacle25", 50: "obstacle50_t3", 100: "obstacle100_t3"}
    out: dict[str, Any] = {}
    rows = []
    fig, axes = plots.new(1, 4, size=(4.0, 3.8))
    for ax, (size, key) in zip(axes[0][:3], maps.items(), strict=True):
        free = MAPS[key].make()
        start, goal = _corners(free)
        plots.draw_map(ax, free, start, goal)
        ax.set_title(f"{size}x{size}", fontsize=10)
        res: dict[str, Any] = dict(map=MAPS[key].description)
        for state in (False, True):
            p = ColonyParams(
                **dict(
                    ABLATION_BASE,
                    alpha=50.0,
                    beta=1.0,
                    ants=50,
                    iterations=1,
                    epsilon=0.5,
                    backtracking=state,
                )
            )
            rates, lost = [], []
            seeds = range(cfg.seed, cfg.seed + runs)
            for s in progress(seeds, cfg, f"backtracking {size} {state}", runs):
                r = run_plan(free, start, goal, p.replace(seed=s)).result
                rates.append(100.0 * r.successful_ants / 50)
                lost.append(r.lost_ants)
                rows.append([size, state, s, r.successful_ants, r.lost_ants, r.time_s])
            res["on" if state else "off"] = dict(
                params=params_dict(p), rate=summary(rates), rates=rates
            )
        out[str(size)] = res
    ax = axes[0][3]
    x = np.arange(3)
    off = [out[str(s)]["off"]["rate"]["mean"] for s in maps]
    on = [out[str(s)]["on"]["rate"]["mean"] for s in maps]
    ax.bar(x - 0.2, off, 0.4, label="no backtracking", color="tab:red")
    ax.bar(x + 0.2, on, 0.4, label="backtracking", color="tab:blue")
    ax.plot(x - 0.2, [PAPER_T3[s][0] for s in maps], "k_", ms=18, mew=2, label="paper")
    ax.plot(x + 0.2, [PAPER_T3[s][1] for s in maps], "k_", ms=18, mew=2)
    ax.set_xticks(x, [f"{s}^2" for s in maps])
    ax.set_ylabel("success rate, eq (14) [%]")
    ax.set_ylim(0, 105)
    ax.legend(fontsize=8)
    ax.set_title(f"mean of {runs} runs", fontsize=10)
    plots.save(fig, cfg.figures_dir / "backtracking_success.png")
    write_csv(
        cfg,
        "backtracking",
        ["size", "backtracking", "seed", "successful_ants", "lost_ants", "time_s"],
        rows,
    )
    d = dict(
        results=out,
        n_runs=runs,
        paper={str(k): v for k, v in PAPER_T3.items()},
        figures=["backtracking_success.png"],
    )
    write_result(cfg, "backtracking", d, t0)
    return d
