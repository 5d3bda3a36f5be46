#!/usr/bin/env python3
"""The geodesic field on 16 M-cell maps: the field alone and whole plans at the node's
defaults, against scipy's Dijkstra on the same weighted graph, in one run.

    .venv/bin/python benchmarks/field.py                  # 4000 x 4000: open, open-plan, wall
    .venv/bin/python benchmarks/field.py --maps open --seeds 1 --repeats 1
    .venv/bin/python benchmarks/field.py --side 2000      # 4 M cells (padded: a band field too)
    .venv/bin/python benchmarks/field.py --margins        # + the band margins' colonies
    .venv/bin/python benchmarks/field.py --no-rise-test   # other band give-up rules

Maps (side x side cells at 0.05 m, the node's mask and traversal cost: robot_radius
0.1 m, Nav2's inflation 0.55 m and cost_scaling_factor 3, cost_weight 2); start (5, 5),
goal (side - 6, side - 6), the far corner (`--start ROW COL` another start, e.g. the
middle of the map, where a bounded field closes fewer cells):

* open: free, with side^2 / 40000 random rectangles of 4..59 cells (seed 7);
* open-plan: walls 2 cells (0.1 m) thick every 50 cells (2.5 m) both ways, a door of
  20 cells (1 m) in the middle of every wall between two crossings;
* wall: `benchmarks/limits.py`'s map, a wall across the middle row with a gap in its last
  tenth.

Per map, each timing the median of `--repeats` runs (wall clock; CPU seconds of the
calling thread in brackets, which other processes' load skews less):

1. the reference: `scipy.sparse.csgraph.dijkstra(directed=False, indices=goal)` on
   `ehaco_lab.oracle.grid_graph` of the same mask and cost (in a child process, whose
   peak memory would hide ours), its call time, and the optimum d(start);
2. the field from a cold cache, each checked against scipy's distances (max |error| on
   the cells it claims exact, and values <= the exact ones everywhere): `HEAD full` and
   `HEAD bounded` are the code before this change (`field.geodesic_distances` into a
   numba-allocated array, the legal moves numba-allocated too, then a float32 copy;
   bounded = what maps of > 4 M cells computed: 1.5 x d(start) + 64); `exact` is
   `PreparedGrid.field(goal)` (`field.geodesic_fill`), `band` is
   `PreparedGrid.field(goal, start=...)` with the band search never giving up
   (`field.geodesic_band`), `sweep` the same with the band giving up at once
   (`field.geodesic_sweep`, exact everywhere), `default` what a plan on a map of > 4 M
   cells computes: the band, given up for the sweeps once it has closed
   `field.BAND_MAX_CLOSED_SHARE` of the cells or once its paths wind (its bucket risen
   `field.BAND_MAX_RISE` x sqrt(cells closed) above the octile distance, from
   `field.BAND_RISE_FROM` cells closed on); `coarse 2x` is option (c), a prototype only in
   this script: an exact field on a 2 x 2 downsampled grid (a block is free if any of
   its cells is, costs the minimum of its free cells, corner cutting allowed, one move
   per block crossed) repeated over each block, admissible and consistent. Printed: the
   share of cells that are exact, and the peak memory it added (VmHWM after resetting it
   through /proc/self/clear_refs, minus the resident memory before);
3. whole plans: `Pipeline.plan_cells` at the node's defaults
   (`settings.NODE_COLONY_DEFAULTS`: geodesic, cost_weight 2, time_budget 2, stop_at_optimum
   and merge_neighbours, seed s),
   `MaskOptions(robot_radius=0.1)`, `deadline=t0 + 2.0` with t0 taken just before the
   call, the field not cached), seeds 1..`--seeds`, with the field of HEAD (bounded),
   the plan's own (`default`) and of option (c): seconds from the request to the first path
   (the colony's callback) and to the outcome, the outcome, the stop reason and the
   iterations, cost / optimum, and length / octile distance of the grid path and of the
   smoothed path the node publishes (`smoothing.smooth_path`), next to the length of an
   optimal path (steepest descent on scipy's distances), and how long the smoothing took
   (the node smooths every path it publishes, in the planning thread); per plan, the
   seconds (wall and CPU) of each field kernel it called, in order (the band search: the
   cells it closed or that it gave up; the sweeps: settled or gave up; the exact fill),
   and the rest of the plan (the colony and its result) with the ants' steps (forward
   and back, all ants) and the ants lost.

With `--no-reference` (only with `--plans-only`), no scipy reference: no optimum and no
optimal length (cost / optimum printed as nan), a few seconds per map instead of 30-60.

With `--margins`, first: band fields for (slack, margin) = (0, 0), (0, 8), (0, 16),
(0, 32), (0.005, 16) next to the exact field, the share of cells each search closed, and
`--seeds` colonies of 10 iterations without a time budget on each (the first iteration's
best and the final cost / optimum; whether the ants walked exactly as on the exact
field), which is how field.BAND_SLACK and BAND_MARGIN were chosen.

Figures of a run: benchmarks/README.md (`field.py`).

Targets: a far goal's plan ends in Success within 1.2 s of the request (2 s budget); on
the open-plan map the path's length is at most 1.10 x the octile distance. Printed as
PASS or MISS; nothing is asserted. The colony runs until its budget or its 50
iterations unless it stops itself, so the outcome's time also depends on the colony.
"""

from __future__ import annotations

import argparse
import contextlib
import datetime
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
import types
from collections.abc import Callable
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[3]
RESOLUTION = 0.05
BUDGET_S = 2.0
TARGET_FIRST_S = 1.2
TARGET_LENGTH = 1.10
MAPS = ("open", "open-plan", "wall")  # the default; `--maps` also takes gaps, maze, rooms


# --------------------------------------------------------------------------- maps


def open_map(side: int, seed: int = 7) -> np.ndarray:
    """Occupancy (int8, 0 / 100): free with side^2 / 40000 random 4..59-cell rectangles."""
    rng = np.random.default_rng(seed)
    occ = np.zeros((side, side), dtype=np.int8)
    for _ in range(side * side // 40000):
        r, c = rng.integers(0, side, 2)
        h, w = rng.integers(4, 60, 2)
        occ[r : r + h, c : c + w] = 100
    occ[:40, :40] = 0
    occ[-40:, -40:] = 0
    return occ


def open_plan_map(side: int, period: int = 50, thick: int = 2, door: int = 20) -> np.ndarray:
    """Walls every `period` cells both ways, a `door` in the middle of every segment."""
    occ = np.zeros((side, side), dtype=np.int8)
    for k in range(period, side, period):
        occ[k : k + thick, :] = 100
        occ[:, k : k + thick] = 100
    for k in range(period, side, period):
        for s in range(0, side, period):
            a = s + (period - door) // 2 + thick // 2
            occ[k : k + thick, a : a + door] = 0
            occ[a : a + door, k : k + thick] = 0
    return occ


def wall_map(side: int) -> np.ndarray:
    """benchmarks/limits.py's map (`testing.dds.large_map_msg`)."""
    occ = np.zeros((side, side), dtype=np.int8)
    occ[side // 2, : side - side // 10] = 100
    return occ


def gaps_map(side: int, period: int = 50, gap: int = 3, every: int = 7) -> np.ndarray:
    """A 1-cell wall every `period` cells (2.5 m) across the map, with a `gap`-cell hole
    every `every` cells: 3 cells (0.15 m) is the narrowest hole the node's default robot
    (radius 0.1 m) passes; narrower holes are closed by its inflation."""
    occ = np.zeros((side, side), dtype=np.int8)
    cols = (np.arange(side) % every) >= gap
    occ[period:side:period, :] = np.where(cols, 100, 0).astype(np.int8)
    return occ


def _cell_maze(n: int, rng: np.random.Generator, extra: float) -> tuple[np.ndarray, np.ndarray]:
    """A spanning tree of an n x n grid of cells (randomised depth-first search), plus
    each other neighbour link with probability `extra`: (down, right) open links."""
    down, right = np.zeros((n, n), bool), np.zeros((n, n), bool)
    seen = np.zeros((n, n), bool)
    stack = [(0, 0)]
    seen[0, 0] = True
    while stack:
        r, c = stack[-1]
        nbrs = [
            (r + dr, c + dc)
            for dr, dc in ((1, 0), (-1, 0), (0, 1), (0, -1))
            if 0 <= r + dr < n and 0 <= c + dc < n and not seen[r + dr, c + dc]
        ]
        if not nbrs:
            stack.pop()
            continue
        nr, nc = nbrs[rng.integers(len(nbrs))]
        if nr != r:
            down[min(r, nr), c] = True
        else:
            right[r, min(c, nc)] = True
        seen[nr, nc] = True
        stack.append((nr, nc))
    down |= rng.random((n, n)) < extra
    right |= rng.random((n, n)) < extra
    return down, right


def _walled_cells(side: int, period: int, thick: int, door: int, extra: float, seed: int):
    """Square cells of `period` map cells walled by `thick`-cell walls, a `door`-cell
    opening (at a random place along the wall) where `_cell_maze` links two cells."""
    rng = np.random.default_rng(seed)
    n = side // period
    down, right = _cell_maze(n, rng, extra)
    occ = np.zeros((side, side), dtype=np.int8)
    for k in range(period, n * period, period):
        occ[k : k + thick, : n * period] = 100
        occ[: n * period, k : k + thick] = 100
    span = period - thick - door
    for r in range(n):
        for c in range(n):
            top, left = r * period + thick, c * period + thick
            if down[r, c] and r + 1 < n:
                a = left + int(rng.integers(span + 1))
                occ[(r + 1) * period : (r + 1) * period + thick, a : a + door] = 0
            if right[r, c] and c + 1 < n:
                a = top + int(rng.integers(span + 1))
                occ[a : a + door, (c + 1) * period : (c + 1) * period + thick] = 0
    return occ


def maze_map(side: int) -> np.ndarray:
    """A perfect maze: corridors 1 m wide (20 cells) between 0.1 m walls, one way between
    any two places (seed 3)."""
    return _walled_cells(side, period=22, thick=2, door=20, extra=0.0, seed=3)


def rooms_map(side: int) -> np.ndarray:
    """Rooms of 5 m (100 cells) behind 0.1 m walls, a 1 m door wherever a spanning tree
    links two rooms and on 30 % of the other walls (seed 5)."""
    return _walled_cells(side, period=100, thick=2, door=20, extra=0.3, seed=5)


BUILD = {
    "open": open_map,
    "open-plan": open_plan_map,
    "wall": wall_map,
    "gaps": gaps_map,
    "maze": maze_map,
    "rooms": rooms_map,
}


def octile(a: tuple[int, int], b: tuple[int, int]) -> float:
    dr, dc = abs(a[0] - b[0]), abs(a[1] - b[1])
    return max(dr, dc) - min(dr, dc) + math.sqrt(2.0) * min(dr, dc)


# --------------------------------------------------------------------------- measuring


def status_kb(key: str) -> int:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith(key + ":"):
            return int(line.split()[1])
    return 0


def peak_added_mb(fn: Callable[[], object]) -> tuple[object, float]:
    """fn() and the peak memory it added: VmHWM, reset first, minus VmRSS before (MiB)."""
    with contextlib.suppress(OSError):
        Path("/proc/self/clear_refs").write_text("5")
    before = status_kb("VmRSS")
    out = fn()
    return out, (status_kb("VmHWM") - before) / 1024


def timed(fn: Callable[[], object], repeats: int) -> tuple[float, float, object]:
    """(median wall s, median thread CPU s, the last result) of `repeats` calls."""
    walls, cpus, out = [], [], None
    for _ in range(repeats):
        out = None  # the last result goes first: two large fields need not coexist
        t, c = time.perf_counter(), time.thread_time()
        out = fn()
        cpus.append(time.thread_time() - c)
        walls.append(time.perf_counter() - t)
    return statistics.median(walls), statistics.median(cpus), out


_SCIPY_CHILD = """
import sys, time
import numpy as np
from scipy.sparse.csgraph import dijkstra
sys.path.insert(0, sys.argv[1])
from ehaco_lab.oracle import grid_graph
d = sys.argv[2]
free, cost = np.load(d + "/free.npy"), np.load(d + "/cost.npy")
goal, repeats = int(sys.argv[3]), int(sys.argv[4])
t = time.perf_counter()
g = grid_graph(free, False, cost, 2.0)
build = time.perf_counter() - t
calls = []
for _ in range(repeats):
    t = time.perf_counter()
    dist = dijkstra(g, directed=False, indices=goal)
    calls.append(time.perf_counter() - t)
np.save(d + "/dist.npy", dist.reshape(free.shape))
print(build, *calls)
"""


def scipy_reference(free: np.ndarray, cost: np.ndarray, goal: tuple[int, int], repeats: int):
    """(H, W) float64 distances to `goal`, graph build seconds, dijkstra call seconds."""
    with tempfile.TemporaryDirectory() as d:
        np.save(d + "/free.npy", free)
        np.save(d + "/cost.npy", cost)
        flat = goal[0] * free.shape[1] + goal[1]
        out = subprocess.run(
            [sys.executable, "-c", _SCIPY_CHILD, str(REPO / "lab"), d, str(flat), str(repeats)],
            check=True,
            capture_output=True,
            text=True,
        ).stdout.split()
        dist = np.load(d + "/dist.npy")
    return dist, float(out[0]), [float(x) for x in out[1:]]


def descent_length(exact: np.ndarray, free: np.ndarray, cost: np.ndarray, start, goal) -> float:
    """The length of an optimal path: steepest descent on the exact distances."""
    hw = 2.0 / 200.0
    h, w = free.shape
    u, length = start, 0.0
    while u != goal:
        best = None
        for dr in (-1, 0, 1):
            for dc in (-1, 0, 1):
                r, c = u[0] + dr, u[1] + dc
                if (dr or dc) and 0 <= r < h and 0 <= c < w and free[r, c]:
                    if dr and dc and not (free[u[0] + dr, u[1]] and free[u[0], u[1] + dc]):
                        continue
                    step = math.sqrt(2.0) if dr and dc else 1.0
                    mc = step * (1.0 + hw * (float(cost[u]) + float(cost[r, c])))
                    if best is None or mc + exact[r, c] < best[0]:
                        best = (mc + exact[r, c], (r, c), step)
        length += best[2]
        u = best[1]
    return length


# --------------------------------------------------------------------------- fields


def head_field(
    prepared, goal: int, start: int | None, weight: float, legacy_lmask, stop=None
) -> object:
    """The field as HEAD computed it: `field.geodesic_distances` (a numba-allocated
    float64 array, numba-allocated legal moves), bounded on grids of > 4 M cells to
    1.5 x d(start) + 64, then a float32 copy."""
    from ehaco_ros.core.field import BOUNDED_FIELD_CELLS, Field, geodesic_distances

    g = prepared.weighted(weight)._replace(lmask=legacy_lmask)
    until = start if start is not None and prepared.cells > BOUNDED_FIELD_CELLS else -1
    flag = stop if stop is not None else np.zeros(1, np.uint8)
    dist, complete, _ = geodesic_distances(g, goal, flag, until, 1.5, 64.0)
    if not complete:
        return None
    values = dist.astype(np.float32)
    return Field(values, until < 0, True)


def coarse_field(prepared, goal_cell: tuple[int, int], weight: float, f: int = 2):
    """Option (c): an admissible, consistent field from a grid downsampled f x f."""
    from ehaco_ros.core.field import Field
    from ehaco_ros.core.prepared import PreparedGrid

    free, cost = prepared.free, prepared.cost
    h, w = free.shape
    hc, wc = -(-h // f), -(-w // f)
    fp = np.zeros((hc * f, wc * f), dtype=bool)
    fp[:h, :w] = free
    cfree = fp.reshape(hc, f, wc, f).any(axis=(1, 3))
    cp = np.full((hc * f, wc * f), 255, dtype=np.uint8)
    cp[:h, :w] = np.where(free, cost, 255)
    ccost = cp.reshape(hc, f, wc, f).min(axis=(1, 3))
    ccost[~cfree] = 0
    coarse = PreparedGrid(cfree, True, ccost)
    cg = coarse.index((goal_cell[0] // f, goal_cell[1] // f))
    cv = coarse.field(cg, None, None, weight).values.reshape(hc + 2, wc + 2)[1:-1, 1:-1]
    up = np.repeat(np.repeat(cv, f, axis=0), f, axis=1)[:h, :w]
    values = np.full((h + 2, w + 2), np.inf, dtype=np.float32)
    values[1:-1, 1:-1] = np.where(free, up, np.inf)
    return Field(values.ravel(), False, False)


def field_check(values: np.ndarray, exact32: np.ndarray, free: np.ndarray) -> tuple:
    """(share of the reachable free cells with the exact value, all values <= exact)."""
    h, w = free.shape
    v = values.reshape(h + 2, w + 2)[1:-1, 1:-1]
    fin = free & np.isfinite(exact32)
    same = fin & (v == exact32)
    admissible = bool(np.all(v[fin] <= exact32[fin]))
    return same.sum() / max(1, fin.sum()), admissible


def band_share(prepared, free: np.ndarray, exact32: np.ndarray) -> float:
    """The share of the reachable free cells that the cached band field's search closed
    (exact by construction)."""
    entry = next(iter(prepared.fields.entries.values()), None)
    if entry is None or entry[4] < 0:
        return math.nan
    return entry[4] / max(1, int((free & np.isfinite(exact32)).sum()))


# --------------------------------------------------------------------------- plans


# the field's kernels as `field._band_or_sweep` calls them, and the label of each stage
STAGES = (("geodesic_band", "band"), ("geodesic_sweep", "sweep"), ("geodesic_fill", "fill"))


@contextlib.contextmanager
def stage_times():
    """Times of the field's kernels called inside the block, in call order, as (label,
    wall s, CPU s of the thread that ran it, how it ended) tuples: the band search
    (closed cells, or "gave up"), the sweeps ("settled" or "gave up"), the exact fill.
    (The CPU seconds are what another process's load skews less.)"""
    from ehaco_ros.core import field as F

    kept = {name: getattr(F, name) for name, _ in STAGES}
    calls: list[tuple[str, float, float, str]] = []

    def wrap(name: str, label: str):
        kernel = kept[name]

        def timed_kernel(*args):
            t, c = time.perf_counter(), time.thread_time()
            out = kernel(*args)
            took, cpu = time.perf_counter() - t, time.thread_time() - c
            if label == "band":
                ended = "gave up" if out[3] < 0 else f"closed {out[3]}"
            elif label == "sweep":
                ended = "settled" if out[1] else "gave up"
            else:
                ended = "done" if out[0] else "stopped"
            calls.append((label, took, cpu, ended))
            return out

        return timed_kernel

    for name, label in STAGES:
        setattr(F, name, wrap(name, label))
    try:
        yield calls
    finally:
        for name, kernel in kept.items():
            setattr(F, name, kernel)


def one_plan(pipeline, prepared, start, goal, seed: int, field_fn, opts) -> dict:
    """A node-default plan with `field_fn` in place of the prepared grid's field."""
    from ehaco_ros.core import smoothing
    from ehaco_ros.core.stops import budget_deadline
    from ehaco_ros.pipeline import PlanningError
    from ehaco_ros.settings import node_colony

    prepared.fields.entries.clear()
    if field_fn is not None:
        prepared.field = types.MethodType(field_fn, prepared)
    params = node_colony(time_budget=BUDGET_S, seed=seed)
    first: list[float] = []

    def cb(_planned, _it, path, _cost) -> None:
        if path is not None and not first:
            first.append(time.perf_counter())

    with stage_times() as stages:
        t0 = time.perf_counter()
        try:
            planned = pipeline.plan_cells(
                start, goal, params, opts, deadline=budget_deadline(BUDGET_S, t0), callback=cb
            )
            outcome = "Success"
        except PlanningError as e:
            planned, outcome = e.planned, type(e).__name__
        took = time.perf_counter() - t0
    if field_fn is not None:
        del prepared.field
    r = planned.result if planned is not None else None
    row = dict(
        outcome=outcome,
        took=took,
        first=(first[0] - t0) if first else math.nan,
        reason=r.stop_reason if r else "-",
        iterations=r.iterations if r else 0,
        cost=r.cost if r else math.inf,
        length=r.length if r else math.inf,
        smooth=math.inf,
        smooth_s=math.nan,
        stages=stages,
        steps=r.ant_steps if r else 0,
        lost=r.lost_ants if r else 0,
    )
    if r is not None and r.success:
        t = time.perf_counter()
        pts = smoothing.smooth_path(planned.free, r.path, planned.cost, 2.0)
        row["smooth_s"] = time.perf_counter() - t
        row["smooth"] = smoothing.polyline_length(pts)
    return row


def med(rows: list[dict], key: str) -> float:
    vals = [r[key] for r in rows if math.isfinite(r[key])]
    return statistics.median(vals) if vals else math.nan


def margins(prepared, workspace, start, goal, opt: float, seeds: int) -> None:
    """--margins: band fields for several (slack, margin) pairs against the exact field,
    each for `seeds` colonies of 10 iterations without a time budget (the prepared
    grid's cache holding that field; the plans and fields in the pipeline's
    `workspace`): the share of cells the search closed, its CPU seconds, the first
    iteration's best cost and the final cost / optimum, and whether the colony's ant
    steps equal those on the exact field (the same walks)."""
    from ehaco_ros.core import ColonyParams, plan
    from ehaco_ros.core.field import geodesic_band

    g, s = prepared.index(goal), prepared.index(start)
    kg = prepared.weighted(2.0)
    prepared.fields.entries.clear()
    exact = prepared.field(g, None, None, 2.0, workspace).values
    reachable = int(np.isfinite(exact).sum())
    variants = {"exact": (exact, 1.0, 0.0)}
    for slack, margin in ((0.0, 0.0), (0.0, 8.0), (0.0, 16.0), (0.0, 32.0), (0.005, 16.0)):
        dist = np.empty(prepared.cells)
        out = np.empty(prepared.cells, dtype=np.float32)
        c = time.thread_time()
        _, _, _, closed = geodesic_band(
            dist, out, kg, g, s, np.zeros(1, np.uint8), slack, margin, prepared.cells, False
        )
        variants[f"slack {slack:g}, margin {margin:g}"] = (
            out,
            closed / reachable,
            time.thread_time() - c,
        )
        del dist
    steps_exact = None
    for label, (values, share, cpu) in variants.items():
        prepared.fields.entries.clear()
        prepared.fields.entries[(g, kg.hw)] = (values, -1, math.inf, True, -1)  # served as is
        firsts, finals, steps = [], [], []
        for seed in range(1, seeds + 1):
            p = ColonyParams.geodesic(cost_weight=2.0, time_budget=0.0, iterations=10, seed=seed)
            r = plan(prepared, start, goal, p, workspace=workspace)
            firsts.append(round(float(r.history[0]) / opt, 4))
            finals.append(round(r.cost / opt, 4))
            steps.append(r.ant_steps)
        steps_exact = steps if steps_exact is None else steps_exact
        print(
            f"   margins: {label:22s} closed {share:6.1%} in {cpu:.3f} s CPU; first iteration "
            f"/ optimum {firsts}, after 10 {finals}; same walks as on the exact field: "
            f"{steps == steps_exact}"
        )
    prepared.fields.entries.clear()


# --------------------------------------------------------------------------- main


def bench_map(name: str, side: int, args: argparse.Namespace) -> dict:
    """Every measurement on one map; returns its summary row."""
    from ehaco_ros.core import field as F
    from ehaco_ros.core.moves import legal_moves
    from ehaco_ros.mapgrid import MapGrid
    from ehaco_ros.pipeline import MaskOptions, Pipeline
    from ehaco_ros.settings import node_colony

    start, goal = tuple(args.start), (side - 6, side - 6)
    opts = MaskOptions(robot_radius=0.1)
    pipeline = Pipeline(MapGrid(BUILD[name](side), RESOLUTION, 0.0, 0.0, 0.0, "map"))
    t = time.perf_counter()
    pipeline.prepare(opts, False, weighted=True, colony=node_colony())  # as the node does
    prep_s = time.perf_counter() - t
    key, _raw, free = pipeline.masks(opts)
    key, cost = pipeline._with_cost(key, opts)
    prepared, workspace = pipeline.prepared(key, free, False, cost)
    gi, si = prepared.index(goal), prepared.index(start)
    print(
        f"\n== {name} {side} x {side} ({side * side / 1e6:.0f} M cells, "
        f"{free.mean():.1%} free after inflation); start {start}, goal {goal}; "
        f"per-map preparation {prep_s:.2f} s (on the node's map worker)"
    )
    oct_d = octile(start, goal)
    if args.no_reference:
        ref_s = opt = math.nan
        print("   reference: none (--no-reference)")
    else:
        exact, build_s, calls = scipy_reference(free, cost, goal, args.ref_repeats)
        ref_s = statistics.median(calls)
        opt = float(exact[start])
        best_len = descent_length(exact, free, cost, start, goal)
        exact32 = exact.astype(np.float32)
        del exact
        print(
            f"   reference: scipy dijkstra {ref_s:.2f} s per call (median of {len(calls)}; "
            f"graph build {build_s:.1f} s); optimum {opt:.2f} = {opt / oct_d:.3f} x the "
            f"octile distance {oct_d:.1f}; an optimal path's length = "
            f"{best_len / oct_d:.3f} x octile"
        )

    if args.margins:
        margins(prepared, workspace, start, goal, opt, args.seeds)
    if args.plans_only:
        plans = plan_rows(pipeline, prepared, start, goal, {"default": None}, opt, oct_d, args)
        return {"map": name, "ref": ref_s, **plans}
    legacy = legal_moves(prepared.free_p, prepared.wp, False)  # numba-allocated

    def exact_now() -> object:
        prepared.fields.entries.clear()
        return prepared.field(gi, None, None, 2.0, workspace)

    def for_start(share: float | None) -> Callable[[], object]:
        """A plan's field for the start: the band search giving up at `share` of the
        cells (None: the shipped BAND_MAX_CLOSED_SHARE and rise test; otherwise no rise
        test)."""

        def run() -> object:
            prepared.fields.entries.clear()
            kept = F.BAND_MAX_CLOSED_SHARE, F.BAND_MAX_RISE
            if share is not None:
                F.BAND_MAX_CLOSED_SHARE, F.BAND_MAX_RISE = share, math.inf
            try:
                return prepared.field(gi, None, si, 2.0, workspace)
            finally:
                F.BAND_MAX_CLOSED_SHARE, F.BAND_MAX_RISE = kept

        return run

    variants: dict[str, Callable[[], object]] = {
        "HEAD full": lambda: head_field(prepared, gi, None, 2.0, legacy),
        "HEAD bounded": lambda: head_field(prepared, gi, si, 2.0, legacy),
        "exact": exact_now,
        "band": for_start(8.0),
        "sweep": for_start(0.0),
        "default": for_start(None),
    }
    if not args.no_coarse:
        variants["coarse 2x"] = lambda: coarse_field(prepared, goal, 2.0)
    row: dict = dict(map=name, ref=ref_s)
    for label, fn in variants.items():
        wall, cpu, f = timed(fn, args.repeats)
        f = None
        prepared.fields.entries.clear()  # no field of an earlier run in the resident memory
        f, mem = peak_added_mb(fn)
        share, admissible = field_check(f.values, exact32, free)
        searched = band_share(prepared, free, exact32) if label in ("band", "default") else math.nan
        v = f.values.reshape(side + 2, side + 2)[1:-1, 1:-1]
        at_start = "exact" if v[start] == exact32[start] else f"{v[start] / opt:.3f} x opt"
        band = f" (the search closed {searched:.1%})" if math.isfinite(searched) else ""
        print(
            f"   field {label:12s} {wall:6.3f} s ({cpu:.3f} s CPU) = {wall / ref_s:.2f} x "
            f"dijkstra; equal to the exact value on {share:6.1%} of the free cells{band}, "
            f"at the start {at_start}; values <= exact everywhere: {admissible}; exact "
            f"flag {f.exact}, exact_at_start {f.exact_at_start}; peak +{mem:.0f} MiB"
        )
        row[label] = wall
        f = None
        prepared.fields.entries.clear()

    def head_plan_field(self, g, stop=None, s=None, w=0.0, _workspace=None):
        return head_field(self, g, s, w, legacy, stop)

    def coarse_plan_field(self, g, stop=None, s=None, w=0.0, _workspace=None):
        return coarse_field(self, goal, w)

    plans = {"HEAD bounded": head_plan_field, "default": None}
    if not args.no_coarse:
        plans["coarse 2x"] = coarse_plan_field
    return {**row, **plan_rows(pipeline, prepared, start, goal, plans, opt, oct_d, args)}


def plan_rows(pipeline, prepared, start, goal, plans: dict, opt: float, oct_d: float, args):
    """Whole plans with each field of `plans` (label -> field function, None: the plan's
    own), seeds 1..`--seeds`, printed; their summary entries."""
    from ehaco_ros.pipeline import MaskOptions

    opts = MaskOptions(robot_radius=0.1)
    row: dict = {}
    for label, field_fn in plans.items():
        rows = [
            one_plan(pipeline, prepared, start, goal, s, field_fn, opts)
            for s in range(1, args.seeds + 1)
        ]
        ok = [r for r in rows if r["outcome"] == "Success"]
        took = med(rows, "took")
        passed = len(ok) == len(rows) and max(r["took"] for r in rows) <= TARGET_FIRST_S
        print(
            f"   plan with the {label} field, seeds 1..{args.seeds}: outcomes "
            f"{[r['outcome'] for r in rows]} ({[r['reason'] for r in rows]}, iterations "
            f"{[r['iterations'] for r in rows]})"
        )
        for s, r in enumerate(rows, 1):
            if r["stages"]:
                parts = [
                    f"{name} {sec:.3f} s ({cpu:.3f} s CPU; {ended})"
                    for name, sec, cpu, ended in r["stages"]
                ]
                rest = r["took"] - sum(stage[1] for stage in r["stages"])
                print(
                    f"      seed {s}: {', then '.join(parts)}; the rest {rest:.3f} s (ants' "
                    f"steps {r['steps']}, lost {r['lost']})"
                )
        print(
            f"      request -> first path {[round(r['first'], 3) for r in rows]} s, "
            f"-> outcome {[round(r['took'], 3) for r in rows]} s (median {took:.3f}; "
            f"Success <= {TARGET_FIRST_S} s: {'PASS' if passed else 'MISS'})"
        )
        if ok:
            smooth = med(ok, "smooth") / oct_d
            print(
                f"      cost / optimum {[round(r['cost'] / opt, 4) for r in ok]}; length "
                f"/ octile: grid path {[round(r['length'] / oct_d, 3) for r in ok]}, "
                f"smoothed {[round(r['smooth'] / oct_d, 3) for r in ok]} (median "
                f"{smooth:.3f}; <= {TARGET_LENGTH}: "
                f"{'PASS' if smooth <= TARGET_LENGTH else 'MISS'}); smoothing the path "
                f"(after the plan, as the node does) {med(ok, 'smooth_s'):.3f} s"
            )
        cost_ratio = med(ok, "cost") / opt if ok else math.nan
        row[f"plan {label}"] = (took, med(rows, "first"), cost_ratio)
    return row


def add_band_rule_options(ap: argparse.ArgumentParser) -> None:
    """--band-share-min-cells and --no-rise-test: plan with other band give-up rules."""
    ap.add_argument(
        "--band-share-min-cells",
        type=int,
        default=None,
        help="field.BAND_SHARE_MIN_CELLS for this run (0: the band gives up at a tenth "
        "of any grid's own cells, the rule before it); default: the shipped value",
    )
    ap.add_argument(
        "--no-rise-test",
        action="store_true",
        help="the band never gives up for winding (field.BAND_MAX_RISE = inf)",
    )


def apply_band_rule_options(args: argparse.Namespace) -> str:
    """Set the band give-up rules of `add_band_rule_options` for this process; one line
    naming the rules in force."""
    from ehaco_ros.core import field

    if args.band_share_min_cells is not None:
        field.BAND_SHARE_MIN_CELLS = args.band_share_min_cells
    if args.no_rise_test:
        field.BAND_MAX_RISE = math.inf
    rise = (
        "off"
        if math.isinf(field.BAND_MAX_RISE)
        else f"{field.BAND_MAX_RISE:g} x sqrt(closed) from {field.BAND_RISE_FROM:,} closed"
    )
    return (
        f"band gives up past {field.BAND_MAX_CLOSED_SHARE:.0%} of at least "
        f"{field.BAND_SHARE_MIN_CELLS:,} cells; rise test {rise}"
    )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--side", type=int, default=4000)
    ap.add_argument("--maps", nargs="+", default=list(MAPS), choices=list(BUILD))
    ap.add_argument(
        "--plans-only", action="store_true", help="only the reference and the default plans"
    )
    ap.add_argument("--repeats", type=int, default=3, help="runs per field timing")
    ap.add_argument("--seeds", type=int, default=3, help="plans per field variant")
    ap.add_argument("--ref-repeats", type=int, default=1, help="scipy dijkstra calls")
    ap.add_argument(
        "--no-reference", action="store_true", help="no scipy reference (with --plans-only)"
    )
    ap.add_argument("--no-coarse", action="store_true", help="skip option (c)")
    ap.add_argument(
        "--start", type=int, nargs=2, default=[5, 5], metavar=("ROW", "COL"), help="start cell"
    )
    ap.add_argument(
        "--margins", action="store_true", help="also compare band margins (colonies, no budget)"
    )
    add_band_rule_options(ap)
    args = ap.parse_args(argv)
    if args.no_reference and not args.plans_only:
        ap.error("--no-reference needs --plans-only (the fields are checked against scipy)")

    import numba
    import scipy

    from ehaco_lab.experiments.common import cpu_model
    from ehaco_ros.core.colony import warm
    from ehaco_ros.core.field import BOUNDED_FIELD_CELLS

    commit = subprocess.run(
        ["git", "-C", str(REPO), "rev-parse", "--short", "HEAD"], capture_output=True, text=True
    ).stdout.strip()
    print(
        f"field: {datetime.datetime.now().isoformat(timespec='seconds')}, {cpu_model()}, "
        f"{os.cpu_count()} CPUs; numpy {np.__version__}, numba {numba.__version__}, "
        f"scipy {scipy.__version__}; commit {commit}"
    )
    shown = argv if argv is not None else sys.argv[1:]
    print("command: python benchmarks/field.py " + " ".join(shown))
    print("load average at start: " + " ".join(f"{x:.2f}" for x in os.getloadavg()))
    print(apply_band_rule_options(args))
    warm()
    summary = [bench_map(name, args.side, args) for name in args.maps]
    print(
        f"\n== summary (medians, s; grids of > {BOUNDED_FIELD_CELLS / 1e6:.0f} M cells "
        f"plan on the band field, or the swept one)"
    )
    for row in summary:
        fields = ", ".join(
            f"{k} {row[k]:.3f}" for k in row if k not in ("map", "ref") and not k.startswith("plan")
        )
        plans = "; ".join(
            f"{k}: first path {v[1]:.3f}, outcome {v[0]:.3f}, cost/opt {v[2]:.4f}"
            for k, v in row.items()
            if k.startswith("plan")
        )
        print(f"   {row['map']}: dijkstra {row['ref']:.2f}; field {fields}; {plans}")
    print("load average at end: " + " ".join(f"{x:.2f}" for x in os.getloadavg()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
