#!/usr/bin/env python3
"""Can a cost-minimising planner meet the clearance target, and under which cost settings?

    .venv/bin/python benchmarks/clearance_sweep.py                 # 24 settings, ~3 min
    .venv/bin/python benchmarks/clearance_sweep.py --weights 2 --inflation 0.55 --scaling 3

On the 23 start/goal pairs of `python -m ehaco_lab clearance` (Exp. 11: the same maps, pairs and
metrics, `ehaco_lab.experiments.clearance`), for every setting of cost_weight x
inflation_radius x cost_scaling_factor (robot_radius 0.1 m) it plans no colony. It takes
the *weighted optimum*: scipy's Dijkstra on the planner's own weighted move cost
(`experiments.clearance.optimal_path`), smoothed and resampled as the node's path is. That is
the path any planner that minimises this cost converges to, the colony included (in
Exp. 11 the colony's path is within 1 % of its cost). The setting meets the target on a
pair when that path keeps >= 0.30 m where the space is >= 1.2 m wide (the first and last
0.5 m left out) and is <= 1.15 x the shortest path.

Reference in the same run, for each pair: the *constrained shortest path*, the
shortest 8-connected path on the planning mask that avoids every cell that may hold a
point the target forbids (a corner or the centre in wide space, the centre nearer than
0.30 m + half a cell diagonal to an obstacle; outside 0.5 m of the start and goal),
smoothed the same way. It has no cost model at all. Where it meets the target, the
target can be met on that pair and a miss is the cost model's; where it misses, no
path was found that meets it (which does not prove that none exists: the band it
avoids is half a diagonal wider than the target's).

Printed: per setting, how many pairs meet the target and which miss, with their min
clearance where wide and length ratio; the constrained reference per pair. Nothing is
asserted.
"""

from __future__ import annotations

import argparse
import datetime
import itertools
import math
import os
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[3]


def parse_args(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--weights", type=float, nargs="+", default=[2.0, 5.0, 10.0])
    ap.add_argument(
        "--inflation", type=float, nargs="+", default=[0.55, 1.0], help="inflation_radius values, m"
    )
    ap.add_argument(
        "--scaling",
        type=float,
        nargs="+",
        default=[1.0, 3.0, 6.0, 10.0],
        help="cost_scaling_factor values, 1/m",
    )
    ap.add_argument(
        "--maps", nargs="+", default=None, help="maps of Exp. 11 (default: all of them)"
    )
    return ap.parse_args(argv)


def forbidden_bands(grid, free, index) -> dict:
    """The cells a path that keeps the target avoids, two ways, as bool masks. "centre": the
    centre is in wide space and nearer than the target, the target's own band read at cell
    centres. "safe": some corner or the centre is in wide space and the centre is nearer
    than the target + half a diagonal, so that every point of every cell left keeps the
    target: a path on them is a witness that the target can be met."""
    import numpy as np

    from ehaco_lab.experiments import clearance as C

    cells = np.argwhere(free)
    pts = cells.astype(np.float64)
    near = C.clearance(pts, index)
    wide = C.wide_space(pts, index)
    bands = {"centre": wide & (near < C.TARGET_CLEARANCE_M - 1e-9)}
    for corner in ((-0.5, -0.5), (-0.5, 0.5), (0.5, -0.5), (0.5, 0.5)):
        wide |= C.wide_space(pts + np.asarray(corner), index)
    margin = C.TARGET_CLEARANCE_M + math.sqrt(0.5) * grid.resolution
    bands["safe"] = wide & (near < margin - 1e-9)
    forbidden = {}
    for kind, band in bands.items():
        forbidden[kind] = np.zeros(free.shape, dtype=bool)
        forbidden[kind][tuple(cells[band].T)] = True
    return forbidden


def sweep_map(name: str, settings: list, met: dict, reference: list) -> None:
    """Every pair of map `name`: the weighted optimum under each setting (appended to
    met[setting]) and the two constrained shortest paths (appended to `reference`)."""
    from ehaco_lab.experiments import clearance as C
    from ehaco_lab.oracle import optimal_cost
    from ehaco_ros.core.smoothing import polyline_length, resample, smooth_path
    from ehaco_ros.pipeline import MaskOptions, Pipeline, disc_mask

    grid = C.load_grid(name)
    pipe = Pipeline(grid)
    _key, _raw, free = pipe.masks(C.mask_options())
    index = C.ObstacleIndex(C.obstacle_mask(grid.values, C.OCCUPIED_THRESHOLD), grid.resolution)
    forbidden = forbidden_bands(grid, free, index)
    # one traversal cost per (inflation_radius, cost_scaling_factor): the pipeline
    # keeps only its last one, and the pairs would otherwise recompute it
    costs = {
        (infl, scale): pipe.traversal_cost(
            MaskOptions(
                robot_radius=C.ROBOT_RADIUS_M,
                inflation_radius=infl,
                cost_scaling_factor=scale,
                occupied_threshold=C.OCCUPIED_THRESHOLD,
            )
        )
        for infl, scale in dict.fromkeys((i, k) for _w, i, k in settings)
    }
    trim = C.TRIM_M / grid.resolution

    def measure(mask, path, cost, w, shortest):
        """(min clearance where wide, length / shortest, target met) of the path as
        the node publishes it, smoothed on `mask`."""
        pts = resample(smooth_path(mask, path, cost, w), 1.0)
        m = C.path_clearance(pts, index)
        ratio = polyline_length(pts) / shortest
        wide = m["min_wide"]
        ok = wide is not None and wide >= C.TARGET_CLEARANCE_M - 1e-9
        return wide, ratio, ok and ratio <= C.TARGET_LENGTH_RATIO + 1e-9

    for i, (s, g) in enumerate(C.experiment_pairs(name, grid, free)):
        label = f"{name} {i}"
        shortest = optimal_cost(free, s, g)
        ends = disc_mask(free.shape, s, trim) | disc_mask(free.shape, g, trim)
        row = [label]
        for kind in ("centre", "safe"):
            allowed = free & ~(forbidden[kind] & ~ends)
            ref = C.optimal_path(allowed, s, g, None, 0.0)
            found = len(ref) > 0
            row.append(
                measure(allowed, ref, None, 0.0, shortest) if found else (None, math.inf, False)
            )
        reference.append(row)
        for st in settings:
            w, infl, scale = st
            cost = costs[(infl, scale)]
            path = C.optimal_path(free, s, g, cost, w)
            met[st].append((label, *measure(free, path, cost, w, shortest)))


def _wide_text(wide) -> str:
    return "none wide" if wide is None else f"{wide:.3f} m"


def print_results(met: dict, reference: list) -> None:
    """Per setting, the pairs where the weighted optimum meets the target; then the
    constrained shortest paths, which tell whether any path can."""
    print("\nweighted optimum per setting (cost_weight, inflation_radius m, cost_scaling_factor):")
    for st, rows in met.items():
        n = sum(r[3] for r in rows)
        print(
            f"  w {st[0]:g}, inflation {st[1]:g}, scaling {st[2]:g}: target met on {n}/{len(rows)}"
        )
        for label, wide, ratio, ok in rows:
            if not ok:
                print(
                    f"      miss {label}: min where wide {_wide_text(wide)}, length {ratio:.3f} x"
                )
    best = max(sum(r[3] for r in rows) for rows in met.values())
    print(f"  best setting: {best}/{len(reference)}")
    print("\nreference, constrained shortest paths (no cost model), min where wide / length:")
    print(f"  {'pair':28s} {'centre band':>26s} {'safe band (witness)':>26s}")
    for label, *kinds in reference:
        cols = [f"{_wide_text(w)} {r:6.3f} x {'ok' if ok else '--'}" for w, r, ok in kinds]
        print(f"  {label:28s} {cols[0]:>26s} {cols[1]:>26s}")
    for j, kind in enumerate(("centre band", "safe band"), start=1):
        print(f"  {kind}: target met on {sum(r[j][2] for r in reference)}/{len(reference)}")
    either = sum(r[1][2] or r[2][2] for r in reference)
    print(f"  a path meets the target on {either}/{len(reference)} pairs")


def main(argv=None) -> int:
    args = parse_args(argv)
    sys.path.insert(0, str(REPO))
    from ehaco_lab.experiments import clearance as C

    names = args.maps or list(C.MAP_INDEX)
    unknown = [n for n in names if n not in C.MAP_INDEX]
    if unknown:
        print(
            f"clearance_sweep: unknown map {', '.join(unknown)}; the maps are "
            f"{', '.join(C.MAP_INDEX)}",
            file=sys.stderr,
        )
        return 2
    settings = list(itertools.product(args.weights, args.inflation, args.scaling))
    print(
        f"clearance_sweep: {datetime.datetime.now().isoformat(timespec='seconds')}, "
        f"{os.cpu_count()} CPUs; {len(settings)} settings; target: >= "
        f"{C.TARGET_CLEARANCE_M} m where >= {C.WIDE_M} m wide, length <= "
        f"{C.TARGET_LENGTH_RATIO} x shortest"
    )
    t_start = time.perf_counter()
    met: dict = {s: [] for s in settings}
    reference: list = []
    for name in names:
        sweep_map(name, settings, met, reference)
    print_results(met, reference)
    print(f"\ndone in {time.perf_counter() - t_start:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
