#!/usr/bin/env python3
"""Where a node-default plan's time goes, in-process, on obstacles.py's maps.

    .venv/bin/python benchmarks/plan_profile.py                  # 3 seeds, 30 pairs in all
    .venv/bin/python benchmarks/plan_profile.py --seeds 1 --pairs 10 --size 1000

Per seed, obstacles.py's map (`--size` x `--size` at `--resolution` m, 20 % square and
round obstacles) and its pairs (the same draw, > `--min-dist` m apart), planned with the
node's pipeline as the node's make_plan worker does: `Pipeline.prepare` first (the map
worker's per-map work), then per pair `Pipeline.plan_world` at the node's shipped
defaults with Nav2's global costmap parameters (robot_radius 0.22, inflation_radius 0.7,
cost_scaling_factor 3), a `CancelToken`, the deadline of the time budget, smoothing and
`callback_last` False. No ROS: the plan alone, as the outcome's `time_s` counts it, less
the message.

Each stage is timed by wrapping the function that does it (the wrappers add about a
microsecond a call). Printed per stage: its share of the plan, the average and median
milliseconds per plan and, from a second pass of the same pairs under tracemalloc (not
timed), the most memory it held at once above what it started with, over the plans, in
MB and in bytes per map cell (a per-cell array shows as 1, 4 or 8 bytes per cell; the
kernels' own allocations are counted too). The band's kernel is listed with the cells
it closed, so its cost per closed cell shows; its +inf fill of the map's scratch (on
the first band field of a grid only) and its output pass are inside it.
"""

from __future__ import annotations

import argparse
import functools
import os
import shutil
import statistics
import sys
import tempfile
import time
import tracemalloc
from collections import defaultdict
from pathlib import Path

import numpy as np


def parse_args(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--size", type=int, default=2000, help="map side, cells")
    ap.add_argument("--resolution", type=float, default=0.05, help="m per cell")
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3], help="map seeds")
    ap.add_argument("--pairs", type=int, default=30, help="plans in all")
    ap.add_argument("--min-dist", type=float, default=3.0, help="start-goal distance, m")
    ap.add_argument("--colony-seed", type=int, default=1, help="the planner's seed")
    ap.add_argument("--no-alloc", action="store_true", help="skip the tracemalloc pass")
    from ehaco_lab.benchmarks.field import add_band_rule_options

    add_band_rule_options(ap)
    return ap.parse_args(argv)


class Stages:
    """Timed wrappers around named functions; per plan, seconds and peak bytes per stage."""

    def __init__(self) -> None:
        self.seconds: dict[str, list[float]] = defaultdict(list)
        self.peak: dict[str, int] = defaultdict(int)
        self.closed: list[int] = []  # per band search: cells closed, -1 where it gave up
        self.plan_closed: list[list[int]] = []  # per kept plan: its band searches' counts
        self._plan_closed: list[int] = []
        self.order: list[str] = []
        self._now: dict[str, float] = defaultdict(float)
        self._alloc = False
        self._undo: list[tuple[object, str, object]] = []

    def wrap(self, owner: object, name: str, label: str) -> None:
        fn = getattr(owner, name)
        self.order.append(label)

        @functools.wraps(fn)
        def timed(*a, **kw):
            if self._alloc:
                tracemalloc.reset_peak()
                base = tracemalloc.get_traced_memory()[0]
            t = time.perf_counter()
            try:
                return fn(*a, **kw)
            finally:
                self._now[label] += time.perf_counter() - t
                if self._alloc:
                    grown = tracemalloc.get_traced_memory()[1] - base
                    self.peak[label] = max(self.peak[label], grown)

        self._undo.append((owner, name, fn))
        setattr(owner, name, timed)

    def end_plan(self, keep: bool) -> None:
        if keep:
            for label in self.order:
                self.seconds[label].append(self._now.get(label, 0.0))
            self.plan_closed.append(self._plan_closed)
        self._now.clear()
        self._plan_closed = []

    def undo(self) -> None:
        for owner, name, fn in reversed(self._undo):
            setattr(owner, name, fn)


def install(stages: Stages) -> None:
    """Wrap the stages of `Pipeline.plan_cells` and `colony.plan` (module globals and
    methods, which the callers look up at each call)."""
    from ehaco_ros.core import colony, field, variants, walkers, workspace
    from ehaco_ros.pipeline import planning

    table = (
        (planning.Pipeline, "plan_world", "whole plan (plan_world)"),
        (planning.Pipeline, "_planned", "  masks, cost, table lookup (_planned)"),
        (planning.Pipeline, "prepared", "  prepared grid, workspace lookup"),
        (planning, "plan", "  colony.plan"),
        (colony, "_grid_for", "    grid, workspace (_grid_for)"),
        (colony, "check_endpoints", "    check_endpoints"),
        (colony, "_initial_field", "    warm start (_initial_field)"),
        (variants, "rules_for", "    rules_for"),
        (colony, "_visibility_field", "    field (_visibility_field)"),
        (workspace.Workspace, "take_array", "      take_array (field arrays)"),
        (field, "geodesic_band", "      geodesic_band kernel"),
        (field, "geodesic_sweep", "      geodesic_sweep kernel"),
        (field, "geodesic_fill", "      geodesic_fill kernel"),
        (colony, "_initial_tau", "    initial pheromone (_initial_tau)"),
        (colony, "lower_bound", "    lower_bound"),
        (colony._Run, "__init__", "    run setup (_Run.__init__)"),
        (colony, "take_scratch", "      take_scratch"),
        (colony._Run, "loop", "    iterations (_Run.loop)"),
        (walkers.Walks, "visited", "    visited count (Walks.visited)"),
        (colony, "_pheromone", "    pheromone output (_pheromone)"),
        (colony, "_result", "    result (_result)"),
        (planning, "route", "  route (smoothing)"),
        (planning.Pipeline, "_outcome", "  outcome"),
    )
    for owner, name, label in table:
        stages.wrap(owner, name, label)
    band = field.geodesic_band

    def counting(*a, **kw):
        out = band(*a, **kw)
        stages.closed.append(int(out[3]))
        stages._plan_closed.append(int(out[3]))
        return out

    field.geodesic_band = counting
    stages._undo.append((field, "geodesic_band", band))


def plan_pair(pipe, grid, s, pair) -> tuple[float, object]:
    """One make_plan as the node's worker runs it: `pipe.plan_world` from pair[0] to
    pair[1] ((row, col) cells of `grid`, the map) at the settings `s`, with a
    CancelToken and the time budget's deadline; (seconds, the PipelineResult or None if it
    raised a PlanningError, printed)."""
    from ehaco_ros.core import CancelToken
    from ehaco_ros.core.stops import budget_deadline
    from ehaco_ros.pipeline import PlanningError

    (sr, sc), (gr, gc) = pair
    start = grid.cells_to_world(np.array([[sr, sc]]))[0]
    goal = grid.cells_to_world(np.array([[gr, gc]]))[0]
    t0 = time.perf_counter()
    planned = None
    try:
        planned = pipe.plan_world(
            (float(start[0]), float(start[1])),
            (float(goal[0]), float(goal[1])),
            s.colony,
            s.mask_options(),
            s.goal_tolerance,
            cancel=CancelToken(),
            deadline=budget_deadline(s.colony.time_budget, t0),
            smooth=s.smoothing,
            callback_last=False,
        )
    except PlanningError as e:
        print(f"  {pair}: {type(e).__name__}: {e}")
    return time.perf_counter() - t0, planned


def run_seed(seed: int, n: int, args, folder: Path, stages: Stages) -> list[float]:
    """Plan the pairs of `seed` twice (timed, then under tracemalloc); the plans' seconds."""
    from ehaco_lab.benchmarks.core import generate_obstacle_map
    from ehaco_lab.benchmarks.obstacles import settings, write_map
    from ehaco_lab.testing import dds
    from ehaco_ros.pipeline import Pipeline

    free, _attempts = generate_obstacle_map(args.size, seed, 0.2)
    yaml_path = write_map(free, args.resolution, folder, f"obstacles_{seed}")
    _values, s = settings([], args.colony_seed)
    grid, _mask, pairs = dds.map_queries(
        yaml_path, n, seed, s.robot_radius, args.min_dist, s.occupied_threshold
    )
    pipe = Pipeline(grid)
    t = time.perf_counter()
    pipe.prepare(
        s.mask_options(), s.colony.allow_corner_cutting, s.colony.cost_weight > 0, s.colony
    )
    print(
        f"seed {seed}: {args.size}^2, {n} pairs; Pipeline.prepare {time.perf_counter() - t:.2f} s"
    )

    def one(pair) -> float:
        return plan_pair(pipe, grid, s, pair)[0]

    one(pairs[0])  # the map's first plan (its arrays written ahead or not): not counted
    stages.end_plan(False)
    times = []
    for p in pairs:
        times.append(one(p))
        stages.end_plan(True)
    if not args.no_alloc:
        stages._alloc = True
        tracemalloc.start()
        try:
            for p in pairs:
                one(p)
                stages.end_plan(False)
        finally:
            tracemalloc.stop()
            stages._alloc = False
    return times, grid.shape[0] * grid.shape[1]


def report(stages: Stages, times: list[float], cells: int, alloc: bool) -> None:
    total = statistics.mean(times)
    print(
        f"plans: {len(times)}; avg {total * 1e3:.1f} ms, median "
        f"{statistics.median(times) * 1e3:.1f} ms, max {max(times) * 1e3:.1f} ms"
    )
    head = f"{'stage':<44} {'share':>6} {'avg ms':>8} {'median':>8}"
    print(head + ("  largest allocation in a plan" if alloc else ""))
    for label in stages.order:
        sec = stages.seconds[label]
        if not sec or max(sec) == 0.0:
            continue
        avg = statistics.mean(sec)
        med = statistics.median(sec)
        line = f"{label:<44} {avg / total:>6.1%} {avg * 1e3:>8.2f} {med * 1e3:>8.2f}"
        if alloc:
            b = stages.peak.get(label, 0)
            line += f"  {b / 1e6:>8.2f} MB ({b / cells:.2f} B per map cell)"
        print(line)
    if stages.closed:
        band = statistics.mean(stages.seconds["      geodesic_band kernel"])
        closed = statistics.mean(stages.closed)
        print(
            f"band: {closed:,.0f} cells closed per plan on average ({closed / cells:.2%} of "
            f"the map), {band / closed * 1e9:.0f} ns per closed cell, the kernel's map "
            "passes included"
        )
        print(_band_outcomes(stages.plan_closed, times, cells))


def _band_outcomes(plan_closed: list[list[int]], times: list[float], cells: int) -> str:
    """One line: the plans whose band gave up (then swept or filled) and those whose band
    completed past BAND_MAX_CLOSED_SHARE of the map, with their plans' times."""
    from ehaco_ros.core import field

    share = field.BAND_MAX_CLOSED_SHARE

    def span(ms: list[float]) -> str:
        return f"{min(ms):.0f}-{max(ms):.0f} ms a plan" if ms else "none"

    gave = [t * 1e3 for c, t in zip(plan_closed, times, strict=True) if -1 in c]
    past = [
        (max(c) / cells, t * 1e3)
        for c, t in zip(plan_closed, times, strict=True)
        if c and -1 not in c and max(c) > share * cells
    ]
    line = f"bands: gave up in {len(gave)} of {len(times)} plans ({span(gave)})"
    line += f", completed past {share:.0%} of the map in {len(past)}"
    if past:
        lo, hi = min(p for p, _ in past), max(p for p, _ in past)
        line += f" ({lo:.1%}-{hi:.1%} closed; {span([t for _, t in past])})"
    return line


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    from ehaco_lab.benchmarks.field import apply_band_rule_options

    rules = apply_band_rule_options(args)
    print(f"plan_profile: load average {os.getloadavg()[0]:.2f}; {os.cpu_count()} CPUs; {rules}")
    stages = Stages()
    install(stages)
    folder = Path(tempfile.mkdtemp(prefix="ehaco-profile-"))
    times: list[float] = []
    cells = 0
    try:
        k = len(args.seeds)
        for i, seed in enumerate(args.seeds):
            n = args.pairs // k + (1 if i < args.pairs % k else 0)
            t, cells = run_seed(seed, n, args, folder, stages)
            times += t
    finally:
        stages.undo()
        shutil.rmtree(folder, ignore_errors=True)
    report(stages, times, cells, not args.no_alloc)
    print(f"load average after: {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
