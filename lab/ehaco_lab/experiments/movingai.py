"""Experiment 7: every algorithm on the bundled Moving AI maps (against the .scen optimum)
and on the bundled ROS map_server maps (random start/goal pairs, Dijkstra optimum).

Row selection (fixed, so full runs fit the budget): the distinct buckets of a .scen file
are sorted and `k` of them taken evenly spaced from the shortest to the longest
(`np.linspace`), and in each the first row in file order. Maps whose larger side is at
most 256 cells get `k_small` rows and `seeds_small` seeds per row, larger ones `k_large`
rows and `seeds_large` seeds. ROS maps: `ros_pairs` start/goal pairs drawn uniformly from
the largest connected free component (unknown cells blocked, no inflation) with
`numpy.random.default_rng(7001 + map index)` (the index is fixed per map in `ROS_MAP_INDEX`,
so adding a map does not change the pairs of the others), kept if the two cells are at least a third
of the smaller side of the component's bounding box apart.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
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
    dijkstra_field,
    largest_component,
    progress,
    run_plan,
    summary,
    write_csv,
    write_result,
)
from ehaco_ros.core import ColonyParams

ROOT = Path(__file__).resolve().parents[3]
MOVINGAI = ROOT / "data" / "movingai"
ROS_MAPS = ROOT / "config" / "maps"
ROS_PAIR_SEED = 7001
# The ROS maps of config/maps and their pair-seed index (depot..willow: their order in the
# runs before the warehouse map was added; warehouse: Nav2's 1674x1006 warehouse map).
ROS_MAP_INDEX = {
    "depot": 0,
    "tb3_sandbox": 1,
    "turtlebot3_world": 2,
    "willow-2010-02-18-0.10": 3,
    "warehouse": 4,
}
# The rows of the tables: the paper's four algorithms, then EH-ACO with the geodesic d.
VARIANTS = (*ALGORITHMS, GEODESIC)


@dataclass(frozen=True)
class Problem:
    """One start/goal query: `optimum` from the .scen file or from Dijkstra."""

    source: str  # "movingai" or "ros"
    map_name: str
    map_path: str
    ident: str  # scen row number or pair number
    bucket: int
    start: tuple[int, int]
    goal: tuple[int, int]
    optimum: float
    large: bool


def scen_for(map_path: Path) -> Path | None:
    for cand in (
        map_path.with_name(map_path.name + ".scen"),
        map_path.with_name(map_path.stem + "-random-1.scen"),
    ):
        if cand.exists():
            return cand
    return None


def select_rows(rows: list, k: int) -> list[tuple[int, Any]]:
    """(file row index, row) for `k` buckets evenly spread over the file's buckets."""
    buckets = sorted({r.bucket for r in rows})
    picks = sorted({buckets[int(round(i))] for i in np.linspace(0, len(buckets) - 1, k)})
    out = []
    for b in picks:
        i = next(i for i, r in enumerate(rows) if r.bucket == b)
        out.append((i, rows[i]))
    return out


def movingai_problems(
    k_small: int, k_large: int, only_small: bool = False, names: tuple[str, ...] | None = None
) -> list[Problem]:
    from ehaco_ros.maps import read_scen

    probs = []
    for mp in sorted(MOVINGAI.glob("*/*.map")):
        if names is not None and mp.stem not in names:
            continue
        sc = scen_for(mp)
        if sc is None:
            continue
        rows = read_scen(sc)
        large = max(rows[0].width, rows[0].height) > 256
        if large and only_small:
            continue
        for i, r in select_rows(rows, k_large if large else k_small):
            probs.append(
                Problem(
                    "movingai",
                    mp.stem,
                    str(mp.relative_to(ROOT)),
                    f"row {i + 2}",
                    r.bucket,
                    r.start_cell,
                    r.goal_cell,
                    r.optimal_length,
                    large,
                )
            )
    return probs


def ros_problems(pairs: int, names: tuple[str, ...] | None = None) -> list[Problem]:
    from ehaco_ros.maps import load_map

    probs = []
    for stem, idx in ROS_MAP_INDEX.items():
        yp = ROS_MAPS / f"{stem}.yaml"
        if names is not None and stem not in names:
            continue
        free = load_map(yp).free
        comp = largest_component(free)
        cells = np.argwhere(comp)
        rng = np.random.default_rng(ROS_PAIR_SEED + idx)
        ext = cells.max(axis=0) - cells.min(axis=0) + 1
        min_sep = float(min(ext)) / 3.0
        n = 0
        for _draw in range(100_000):
            if n >= pairs:
                break
            a, b = cells[rng.integers(len(cells))], cells[rng.integers(len(cells))]
            if np.hypot(*(a - b)) < min_sep:
                continue
            s, g = (int(a[0]), int(a[1])), (int(b[0]), int(b[1]))
            opt = float(dijkstra_field(free, s)[g])
            probs.append(
                Problem(
                    "ros",
                    yp.stem,
                    str(yp.relative_to(ROOT)),
                    f"pair {n}",
                    int(opt // 4),
                    s,
                    g,
                    opt,
                    max(free.shape) > 256,
                )
            )
            n += 1
    return probs


def load_free(p: Problem) -> np.ndarray:
    from ehaco_ros.maps import load_map

    return load_map(ROOT / p.map_path).free


def run_suite(
    cfg: BenchConfig,
    problems: list[Problem],
    variants: dict[str, Callable[[int], ColonyParams]],
    seeds_small: int,
    seeds_large: int,
    desc: str,
) -> list[dict[str, Any]]:
    """Run every variant on every problem; one record per (problem, variant, seed)."""
    recs: list[dict[str, Any]] = []
    cache: dict[str, np.ndarray] = {}
    total = sum((seeds_large if p.large else seeds_small) for p in problems) * len(variants)
    bar = progress(iter(range(total)), cfg, desc, total)
    for p in problems:
        if p.map_path not in cache:
            cache.clear()
            cache[p.map_path] = load_free(p)
        free = cache[p.map_path]
        for vname, make in variants.items():
            for s in range(cfg.seed, cfg.seed + (seeds_large if p.large else seeds_small)):
                r = run_plan(free, p.start, p.goal, make(s)).result
                recs.append(
                    dict(
                        source=p.source,
                        map=p.map_name,
                        problem=p.ident,
                        bucket=p.bucket,
                        optimum=p.optimum,
                        variant=vname,
                        seed=s,
                        success=bool(r.success),
                        cost=r.cost,
                        ratio=r.cost / p.optimum if p.optimum > 0 else 1.0,
                        time=r.time_s,
                        lost=r.lost_ants,
                        large=p.large,
                    )
                )
                next(bar, None)
    return recs


def aggregate(recs: list[dict[str, Any]], key: str = "variant") -> dict[str, Any]:
    """Success rate, cost/optimum (median, p95, max over successes), time, per `key`."""
    out: dict[str, Any] = {}
    for v in dict.fromkeys(r[key] for r in recs):
        rs = [r for r in recs if r[key] == v]
        out[v] = dict(
            runs=len(rs),
            success_rate=float(np.mean([r["success"] for r in rs])),
            ratio=summary(r["ratio"] for r in rs if r["success"]),
            time=summary(r["time"] for r in rs),
            # 1e-4: the .scen optima are printed with 2 to 8 decimals
            optimal_runs=int(sum(1 for r in rs if r["success"] and r["ratio"] <= 1 + 1e-4)),
        )
    return out


def per_map(recs: list[dict[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for m in dict.fromkeys(r["map"] for r in recs):
        out[m] = aggregate([r for r in recs if r["map"] == m])
    return out


def exp_movingai(cfg: BenchConfig) -> dict[str, Any]:
    """Exp. 7."""
    t0 = time.perf_counter()
    if cfg.quick:
        k_small, k_large, s_small, s_large, ros_pairs = 2, 0, 1, 0, 1
        names = ("maze-32-32-2", "random-32-32-10", "room-32-32-4")
        ros_names: tuple[str, ...] | None = ("tb3_sandbox",)
    else:
        k_small = int(cfg.extra.get("k_small", 10))
        k_large = int(cfg.extra.get("k_large", 4))
        s_small = cfg.runs if cfg.runs is not None else 3
        s_large = int(cfg.extra.get("seeds_large", 2))
        ros_pairs = int(cfg.extra.get("ros_pairs", 5))
        names, ros_names = None, None
    probs = movingai_problems(k_small, max(k_large, 1), names=names)
    if k_large == 0:
        probs = [p for p in probs if not p.large]
    variants = {alg: (lambda s, a=alg: algorithm_params(a, seed=s)) for alg in VARIANTS}
    recs = run_suite(cfg, probs, variants, s_small, s_large, "movingai")
    rprobs = ros_problems(ros_pairs, ros_names)
    rrecs = run_suite(cfg, rprobs, variants, s_small, max(s_large, 1), "ros maps")
    write_csv(cfg, "movingai", list(recs[0].keys()), [list(r.values()) for r in recs + rrecs])
    d = dict(
        settings=dict(
            k_small=k_small,
            k_large=k_large,
            seeds_small=s_small,
            seeds_large=s_large,
            ros_pairs=ros_pairs,
            ros_pair_seed=ROS_PAIR_SEED,
        ),
        problems=[p.__dict__ for p in probs + rprobs],
        movingai=dict(overall=aggregate(recs), per_map=per_map(recs)),
        ros=dict(overall=aggregate(rrecs), per_map=per_map(rrecs)),
        figures=["movingai.png"],
    )
    _figure(cfg, recs, rrecs)
    write_result(cfg, "movingai", d, t0)
    return d


def _figure(cfg: BenchConfig, recs: list[dict], rrecs: list[dict]) -> None:
    fig, axes = plots.new(1, 3, size=(5.2, 4.4))
    for ax, rs, title in ((axes[0, 0], recs, "Moving AI"), (axes[0, 1], rrecs, "ROS maps")):
        for alg in VARIANTS:
            ok = [r for r in rs if r["variant"] == alg and r["success"]]
            ax.scatter(
                [r["optimum"] for r in ok],
                [r["ratio"] for r in ok],
                s=12,
                alpha=0.6,
                color=COLORS[alg],
                label=f"{LABELS[alg]} ({len(ok)}/{sum(r['variant'] == alg for r in rs)} solved)",
            )
        plots.logx(ax)
        ax.set_xlabel("optimal length [cells]")
        ax.set_ylabel("cost / optimum (solved runs)")
        ax.set_title(title, fontsize=10)
        ax.legend(fontsize=7)
    ax = axes[0, 2]
    x = np.arange(len(VARIANTS))
    for off, rs, lab, hatch in ((-0.2, recs, "Moving AI", ""), (0.2, rrecs, "ROS", "//")):
        rates = [
            100 * np.mean([r["success"] for r in rs if r["variant"] == a] or [0]) for a in VARIANTS
        ]
        ax.bar(
            x + off,
            rates,
            0.4,
            color=[COLORS[a] for a in VARIANTS],
            hatch=hatch,
            edgecolor="k",
            label=lab,
        )
    ax.set_xticks(x, [LABELS[a] for a in VARIANTS], rotation=15, fontsize=8)
    ax.set_ylabel("success rate [%]")
    ax.legend(fontsize=8)
    plots.save(fig, cfg.figures_dir / "movingai.png")
