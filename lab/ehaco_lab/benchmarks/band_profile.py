#!/usr/bin/env python3
"""The band search at its limit, against pyastar2d's C++ A*, on obstacles.py's maps.

    .venv/bin/python benchmarks/band_profile.py                 # 3 seeds, 30 pairs in all
    .venv/bin/python benchmarks/band_profile.py --seeds 1 --pairs 10 --no-plans

Per seed, obstacles.py's map (`--size` x `--size` at 0.05 m, 20 % square and round
obstacles) and its pairs (> `--min-dist` m apart), with the node's mask and traversal
cost at Nav2's global costmap parameters (robot_radius 0.22, inflation_radius 0.7,
cost_scaling_factor 3) and cost_weight 2. Per pair, each option of the band field (from
the goal towards the start, as a plan computes it) runs back to back with the others,
the best of `--repeats` runs timed; its scratch is +inf on entry (as a plan finds it):

* `band`: `field.geodesic_band` at the node's BAND_SLACK and BAND_MARGIN;
* `band, margin M` for each of `--margins`: the same kernel with BAND_MARGIN = M;
  margin 0 is the search stopping at the start: once the bucket of the start is done
  (a cell closed in an unfinished bucket may still improve);
* `band, float32 scratch`: the same kernel on a float32 scratch (the state per cell
  halved); printed with how far its values on the closed cells are from `band`'s;
* `lab kernel`: `band_kernels.band_variant` without landmarks: the same search and
  output pass over a 2-D int32 ring (the queue's entries halved, in one array);
* `ALT k`: the lab kernel with k landmark fields (exact fields from cells at the
  map's corners and edge middles, computed per map and not timed: printed apart,
  with their memory; a cell's k values side by side), h = max(octile,
  |d(l, c) - d(l, start)|); its output pass reads them only where they can raise the
  bound (within the octile ellipse of the limit);
* `exact h`: the lab kernel with the exact field from the start as its one landmark:
  the tightest admissible heuristic there is, so the fewest cells any heuristic
  closes at this margin (the field from the start costs a full fill, not timed);
* `pyastar2d`: `astar_path` on obstacles.py's weights (1 + 2 x cost / 100, +inf where
  blocked), with its flatten; its pops counted by `band_kernels.astar_pops` (its loop
  re-written), whose path cost must equal the one of pyastar2d's path (checked);
  `pyastar2d, one move` the same call to a neighbour of the start: its cost per call
  (the flatten's copy of the weights, its own per-cell arrays); `band's output pass`
  the band's pass over the map alone (`band_kernels._write_field`, the same loop).

Printed per option: cells closed (distinct; pops and pushes of the queue where counted)
per pair, ns per closed cell (the kernel's whole call: its output pass over the map
too), ms per call, and whether each pair's value at the start equals `band`'s (the
optimum). Then, unless `--no-plans`, whole plans (`Pipeline.plan_world` at the node's
defaults, as plan_profile.py runs them) with the node's band field and with each of
`--plan-options` put in its place: ms per plan (average, median), the average cost of
the paths (cells of length, the colony's cost) and the plans' mean iterations.
Nothing is asserted; the machine's load average is printed before and after.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import statistics
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

import numpy as np


def parse_args(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--size", type=int, default=2000, help="map side, cells")
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3], help="map seeds")
    ap.add_argument("--pairs", type=int, default=30, help="pairs in all")
    ap.add_argument("--min-dist", type=float, default=3.0, help="start-goal distance, m")
    ap.add_argument("--repeats", type=int, default=2, help="runs per option and pair (best)")
    ap.add_argument("--landmarks", type=int, nargs="*", default=[2, 4, 8], help="ALT rows")
    ap.add_argument("--margins", type=float, nargs="*", default=[0, 8], help="margin rows")
    ap.add_argument("--no-plans", action="store_true", help="skip the whole plans")
    ap.add_argument(
        "--plan-options",
        nargs="*",
        default=["band, margin 0", "band, margin 8", "ALT 8"],
        help="options of the kernel table also run as whole plans",
    )
    return ap.parse_args(argv)


class Map:
    """One seed's map: the prepared grid, its weighted view, the pairs, pyastar2d's weights."""

    def __init__(self, seed: int, n: int, args, folder: Path) -> None:
        from ehaco_lab.benchmarks.core import generate_obstacle_map
        from ehaco_lab.benchmarks.obstacles import settings, write_map
        from ehaco_lab.testing import dds
        from ehaco_ros.core.prepared import PreparedGrid
        from ehaco_ros.pipeline import Pipeline

        free0, _attempts = generate_obstacle_map(args.size, seed, 0.2)
        self.yaml = write_map(free0, 0.05, folder, f"obstacles_{seed}")
        _values, self.settings = settings([], 1)
        s = self.settings
        self.map, _mask, self.pairs = dds.map_queries(
            self.yaml, n, seed, s.robot_radius, args.min_dist, s.occupied_threshold
        )
        pipe = Pipeline(self.map)
        _key, _raw, free = pipe.masks(s.mask_options())
        cost = pipe.traversal_cost(s.mask_options())
        self.prepared = PreparedGrid(free, s.colony.allow_corner_cutting, cost)
        self.grid = self.prepared.weighted(s.colony.cost_weight)
        w = (1.0 + s.colony.cost_weight * cost.astype(np.float32) / 100.0).astype(np.float32)
        w[~free] = np.inf
        self.weights = w
        self._landmarks: dict[int, np.ndarray] = {}
        self.landmark_s: dict[int, float] = {}

    def landmarks(self, k: int) -> np.ndarray:
        """(n, k) float32 exact fields from free cells nearest the corners, then the edge
        middles (0 where a landmark does not reach); computed once per k."""
        from ehaco_ros.core.field import geodesic_fill

        if k not in self._landmarks:
            t0 = time.perf_counter()
            h, w = self.prepared.shape
            spots = [(0, 0), (h, w), (0, w), (h, 0), (0, w // 2), (h, w // 2), (h // 2, 0)]
            spots += [(h // 2, w)]
            cells = np.argwhere(self.prepared.free)
            lm = np.empty((self.prepared.cells, k), dtype=np.float32)
            d = np.empty(self.prepared.cells)
            for i, (r, c) in enumerate(spots[:k]):
                rr, cc = cells[np.argmin(np.abs(cells[:, 0] - r) + np.abs(cells[:, 1] - c))]
                geodesic_fill(
                    d, self.grid, self.prepared.index((int(rr), int(cc))), _never(), -1, 1.0, 0.0
                )
                d[~np.isfinite(d)] = 0.0
                lm[:, i] = d
            self._landmarks[k] = lm
            self.landmark_s[k] = time.perf_counter() - t0
        return self._landmarks[k]

    def exact_from(self, start) -> np.ndarray:
        """(n, 1) float32: the exact field from `start` (the tightest heuristic)."""
        from ehaco_ros.core.field import geodesic_fill

        d = np.empty(self.prepared.cells)
        geodesic_fill(d, self.grid, self.prepared.index(start), _never(), -1, 1.0, 0.0)
        d[~np.isfinite(d)] = 0.0
        return d.astype(np.float32)[:, None]


def _never() -> np.ndarray:
    return np.zeros(1, dtype=np.uint8)


def kernel_options(m: Map, args) -> dict:
    """name -> prepare(pair) -> run(d32, d64, out) -> (closed, pops, pushes, value at
    the start); `prepare` does what is not timed (landmark fields, the exact field)."""
    from ehaco_lab.benchmarks.band_kernels import _write_field, band_variant
    from ehaco_ros.core.field import BAND_MARGIN, BAND_SLACK, geodesic_band

    g, pg = m.grid, m.prepared
    n = pg.cells

    def band(margin, f32=False):
        def prepare(pair):
            s, t = pg.index(pair[1]), pg.index(pair[0])

            def run(d32, d64, out):
                d = d32 if f32 else d64
                r = geodesic_band(d, out, g, s, t, _never(), BAND_SLACK, margin, n, True)
                return r[3], -1, -1, float(out[t])

            return run

        return prepare

    def lab(landmarks):
        def prepare(pair):
            s, t = pg.index(pair[1]), pg.index(pair[0])
            lm = landmarks(pair)
            lt = lm[t].astype(np.float64)

            def run(d32, d64, out):
                r = band_variant(d64, out, g, s, t, BAND_SLACK, BAND_MARGIN, lm, lt)
                return r[2], r[3], r[4], float(out[t])

            return run

        return prepare

    def output_pass(pair):
        s, t = pg.index(pair[1]), pg.index(pair[0])
        d = np.full(n, np.inf)
        limit = geodesic_band(
            d, np.empty(n, np.float32), g, s, t, _never(), BAND_SLACK, BAND_MARGIN, n, True
        )[1]

        def run(d32, d64, out):
            _write_field(out, g, s, t, limit, empty, np.zeros(0))
            return -1, -1, -1, np.nan

        return run

    def astar(one_move):
        import pyastar2d

        def prepare(pair):
            goal = pair[1]
            if one_move:  # a free neighbour of the start: pyastar2d's cost per call
                (r, c), (h, w) = pair[0], m.weights.shape
                goal = next(
                    (r + dr, c + dc)
                    for dr, dc in (
                        (0, 1),
                        (1, 0),
                        (0, -1),
                        (-1, 0),
                        (1, 1),
                        (-1, -1),
                        (1, -1),
                        (-1, 1),
                    )
                    if 0 <= r + dr < h
                    and 0 <= c + dc < w
                    and np.isfinite(m.weights[r + dr, c + dc])
                )

            def run(d32, d64, out):
                pyastar2d.astar_path(m.weights, pair[0], goal, allow_diagonal=True)
                return -1, -1, -1, np.nan

            return run

        return prepare

    empty = np.zeros((n, 0), dtype=np.float32)
    opts = {
        "band": band(BAND_MARGIN),
        **{f"band, margin {mm:g}": band(mm) for mm in args.margins},
        "band, float32 scratch": band(BAND_MARGIN, True),
        "lab kernel": lab(lambda p: empty),
    }
    for k in args.landmarks:
        opts[f"ALT {k}"] = lab(lambda p, k=k: m.landmarks(k))
    opts["exact h"] = lab(lambda p: m.exact_from(p[0]))
    opts["band's output pass"] = output_pass
    opts["pyastar2d"] = astar(False)
    opts["pyastar2d, one move"] = astar(True)
    return opts


def astar_count(m: Map, pair) -> tuple[int, int, bool]:
    """The replica's (pops, distinct cells) of pyastar2d on `pair`, and whether its path
    cost equals that of pyastar2d's path (the same graph)."""
    import pyastar2d

    from ehaco_lab.benchmarks.band_kernels import astar_pops

    (sr, sc), (gr, gc) = pair
    path = pyastar2d.astar_path(m.weights, (sr, sc), (gr, gc), allow_diagonal=True)
    h, w = m.weights.shape
    pops, distinct, cost = astar_pops(m.weights.ravel(), h, w, sr * w + sc, gr * w + gc)
    theirs = float(np.sum(m.weights[path[1:, 0], path[1:, 1]], dtype=np.float32))
    return pops, distinct, abs(theirs - cost) <= 1e-3 * max(1.0, cost)


def run_kernels(m: Map, args, rows: dict) -> list[float]:
    """Each option on each pair, back to back, the options in an order rotated per
    pair and repeat (the first after another's pass over the map finds colder caches);
    best of --repeats. rows[name] gets (seconds, closed, pops, pushes, same value at the
    start as `band`, the float32 scratch's largest deviation). Returns the optimum /
    the octile distance per pair."""
    from ehaco_ros.core.moves import heuristic

    opts = kernel_options(m, args)
    names = list(opts)
    n = m.prepared.cells
    d64 = np.full(n, np.inf)
    d32 = np.full(n, np.inf, dtype=np.float32)
    out, ref = np.empty(n, dtype=np.float32), np.empty(n, dtype=np.float32)
    ratios: list[float] = []
    for prepare in opts.values():  # compile / load, and each landmark set once
        prepare(m.pairs[0])(d32, d64, out)
    for i, pair in enumerate(m.pairs):
        runs = {name: opts[name](pair) for name in names}
        base = runs["band"](d32, d64, ref)[3]
        (sr, sc), (gr, gc) = pair
        ratios.append(base / heuristic(sr, sc, gr, gc, True))
        best: dict[str, float] = defaultdict(lambda: np.inf)
        got: dict[str, tuple] = {}
        dev = 0.0
        for rep in range(args.repeats):
            k = (i + rep) % len(names)
            for name in names[k:] + names[:k]:
                t0 = time.perf_counter()
                got[name] = runs[name](d32, d64, out)
                best[name] = min(best[name], time.perf_counter() - t0)
                if name == "band, float32 scratch":
                    dev = _deviation(ref, out, m, pair)
        pops, distinct, agree = astar_count(m, pair)
        got["pyastar2d"] = (distinct, pops, -1, agree)
        for name in names:
            closed, pops, pushes, at_start = got[name]
            d = dev if name == "band, float32 scratch" else 0.0
            same = at_start if name == "pyastar2d" else at_start == base
            rows[name].append((best[name], closed, pops, pushes, same, d))
    return ratios


def _deviation(ref: np.ndarray, out: np.ndarray, m: Map, pair) -> float:
    """The largest relative difference between two band fields on the cells of the first
    that hold less than its limit's bound would (the exact ones: at most the optimum)."""
    t = m.prepared.index(pair[0])
    inner = np.isfinite(ref) & (ref <= ref[t])
    return float(
        np.max(np.abs(out[inner].astype(np.float64) - ref[inner]) / np.maximum(ref[inner], 1.0))
    )


def _mean(rs: list, i: int) -> float:
    """The mean of field i over the rows, nan where not counted (< 0)."""
    return statistics.mean(r[i] for r in rs) if rs[0][i] >= 0 else math.nan


def kernel_table(rows: dict, cells: int) -> None:
    base = statistics.mean(r[0] for r in rows["band"])
    print(
        f"{'option':<26} {'closed':>9} {'pops':>9} {'pushes':>9} {'ns/closed':>9} {'ms':>7} "
        f"{'x band':>6}  value at start"
    )
    for name, rs in rows.items():
        sec = statistics.mean(r[0] for r in rs)
        closed, pops, pushes = _mean(rs, 1), _mean(rs, 2), _mean(rs, 3)
        if name == "pyastar2d":
            what = f"its path cost = its replica's on {sum(r[4] for r in rs)}/{len(rs)}"
        elif math.isnan(closed):
            what = ""
        else:
            what = f"= band's on {sum(r[4] for r in rs)}/{len(rs)}"
        if name == "band, float32 scratch":
            what += f"; values {max(r[5] for r in rs):.1e} from band's (relative)"
        print(
            f"{name:<26} {closed:>9,.0f} {pops:>9,.0f} {pushes:>9,.0f} {sec / closed * 1e9:>9.0f} "
            f"{sec * 1e3:>7.2f} {sec / base:>6.2f}  {what}"
        )
    print(f"(closed: distinct cells; pyastar2d's from its replica's count; map {cells:,} cells)")


def _alt_band(m: Map, k: int):
    """`geodesic_band`'s signature over the lab kernel with k landmarks (giving up, as
    `geodesic_band` does, once it has closed more than max_closed cells: here after the
    search, whose scratch is left +inf either way; without its test of the rise, whose
    arguments it takes and ignores)."""
    from ehaco_lab.benchmarks.band_kernels import band_variant

    def band(dist, out, grid, source, target, stop, slack, margin, max_closed, clean, *_rise):
        if not clean:
            dist[:] = np.inf
        lm = m.landmarks(k)
        r = band_variant(
            dist, out, grid, source, target, slack, margin, lm, lm[target].astype(np.float64)
        )
        if r[2] > max_closed:
            return False, np.inf, False, -1
        return True, r[0], r[1], r[2]

    return band


@contextlib.contextmanager
def _option(m: Map, option: str):
    """The field module with `option`'s band in place of the node's, for a plan."""
    from ehaco_ros.core import field

    saved = field.geodesic_band, field.BAND_MARGIN
    if option.startswith("band, margin "):
        field.BAND_MARGIN = float(option.split()[-1])
    elif option.startswith("ALT "):
        field.geodesic_band = _alt_band(m, int(option.split()[1]))
    elif option != "band":
        raise ValueError(f"no whole-plan form for option {option!r}")
    try:
        yield
    finally:
        field.geodesic_band, field.BAND_MARGIN = saved


def run_plans(m: Map, options: list[str], rows: dict) -> None:
    """Every pair as a whole plan (plan_profile.py's way) with the band field of each
    option ("band": the node's), one pipeline (and field cache) per option, the
    options in an order rotated per pair; rows[option] gets (seconds, cost,
    iterations, cost / the node's band's cost)."""
    from ehaco_lab.benchmarks.plan_profile import plan_pair
    from ehaco_ros.pipeline import Pipeline

    s = m.settings
    pipes = {}
    for option in options:
        with _option(m, option):
            pipes[option] = Pipeline(m.map)
            pipes[option].prepare(s.mask_options(), s.colony.allow_corner_cutting, True, s.colony)
    for i, pair in enumerate([m.pairs[0], *m.pairs]):
        got = {}
        k = i % len(options)
        for option in options[k:] + options[:k]:
            with _option(m, option):
                got[option] = plan_pair(pipes[option], m.map, s, pair)
        if i == 0 or any(p is None for _sec, p in got.values()):
            continue  # a map's first plan is not counted (plan_profile.py)
        base = got["band"][1].result.cost
        for option, (sec, planned) in got.items():
            res = planned.result
            rows[option].append((sec, res.cost, res.iterations, res.cost / base))


def plan_table(rows: dict) -> None:
    base = statistics.mean(r[0] for r in rows["band"])
    print(
        f"{'whole plans with':<26} {'plans':>5} {'avg ms':>7} {'median':>7} {'x band':>6} "
        f"{'cost avg':>9} {'dearer':>6} {'iterations':>10}"
    )
    for name, rs in rows.items():
        sec = [r[0] for r in rs]
        dearer = sum(r[3] > 1.0 + 1e-9 for r in rs)
        print(
            f"{name:<26} {len(rs):>5} {statistics.mean(sec) * 1e3:>7.1f} "
            f"{statistics.median(sec) * 1e3:>7.1f} {statistics.mean(sec) / base:>6.2f} "
            f"{statistics.mean(r[1] for r in rs):>9.2f} {dearer:>6} "
            f"{statistics.mean(r[2] for r in rs):>10.1f}"
        )
    print("(cost: the colony's, cells of length; dearer: paths dearer than the node's band's)")


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    print(f"band_profile: load average {os.getloadavg()[0]:.2f}; {os.cpu_count()} CPUs")
    kernels: dict[str, list] = defaultdict(list)
    plans: dict[str, list] = defaultdict(list)
    cells = 0
    ratios: list[float] = []
    with tempfile.TemporaryDirectory(prefix="ehaco-band-") as folder:
        k = len(args.seeds)
        for i, seed in enumerate(args.seeds):
            n = args.pairs // k + (1 if i < args.pairs % k else 0)
            m = Map(seed, n, args, Path(folder))
            cells = m.prepared.cells
            ratios += run_kernels(m, args, kernels)
            lms = ", ".join(
                f"{j}: {m.landmark_s[j]:.1f} s, {m.landmarks(j).nbytes / 1e6:.0f} MB"
                for j in sorted(m.landmark_s)
            )
            print(
                f"seed {seed}: {len(m.pairs)} pairs; landmark fields (per map, not timed "
                f"above) {lms}"
            )
            if not args.no_plans:
                for option in ["band", *args.plan_options]:
                    plans.setdefault(option, [])  # the table's order
                run_plans(m, ["band", *args.plan_options], plans)
    kernel_table(kernels, cells)
    print(
        f"optimum / octile distance of the pairs: avg {statistics.mean(ratios):.3f}, "
        f"max {max(ratios):.3f}"
    )
    if plans:
        plan_table(plans)
    print(f"load average after: {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
