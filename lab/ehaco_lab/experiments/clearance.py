"""Experiment 11: how far the node's final path keeps from obstacles, against cost_weight.

What is planned: the ROS node's request, without ROS. `Pipeline.plan_cells` with
`MaskOptions(robot_radius=ROBOT_RADIUS_M, inflation_radius=0.55, cost_scaling_factor=3.0,
occupied_threshold=65)` (the node's defaults), EH-ACO with the geodesic heuristic and the
node's colony defaults (`ColonyParams.geodesic()`: 10 ants, 50 iterations), `time_budget`
0 and a fixed seed, so every number is reproducible; for each cost_weight in `WEIGHTS` the
node's final path `resample(smooth_path(planned.free, path, planned.cost, w), 1.0)`.

Maps: `room` (a hand-made 5 m x 10 m room at 0.05 m/cell, a shelf and three pillars, two
fixed diagonal crossings that pass close to them), two seeded `mapgen.room_map`
layouts scaled to 0.05 m/cell (`rooms`, `offices`), and the bundled ROS maps of
config/maps. For every map but `room`, `PAIRS` start/goal pairs are drawn
with `numpy.random.default_rng(PAIR_SEED + map index)` from the largest connected region
of the robot_radius-inflated mask, kept if they are at least `PAIR_SEPARATION` of that
region's larger bounding-box side apart.

Metrics (functions below, reusable by the ROS tests; lengths in metres unless stated):

* clearance of a point: Euclidean distance to the nearest obstacle cell's *square*
  (obstacle = raw map cell occupied, value >= occupied_threshold, or unknown, value < 0;
  the map border itself is not an obstacle). `clearance`.
* the path is sampled every <= `SAMPLE_STEP_CELLS` cell of arc length, and the first
  and last `TRIM_M` m of arc length are left out (`path_samples`);
* "wide": a sample p counts where the free space at it is >= `WIDE_M` wide, i.e. some
  free disc of diameter `WIDE_M` inside the map contains p (`wide_space`: p is in the
  free space's morphological opening by that disc);
* reported per run: length / shortest (shortest = `oracle.optimal_cost` on the inflated
  planning mask: the 8-connected grid optimum, which an any-angle smoothed path may
  undercut, so ratios below 1 occur), min and mean clearance, the share of samples with
  clearance >= `TARGET_CLEARANCE_M`, the min clearance over the wide samples (the target
  metric), plan time (`ColonyResult.time_s`) and that time over the weight-0 plan's time
  of the same pair and seed.

The target (the project's costmap target, for weight 2, the node's default): min clearance
where wide >= `TARGET_CLEARANCE_M` and length <= `TARGET_LENGTH_RATIO` x shortest.

Diagnostics beside each run (they explain a missed target, they do not change it): the
*weighted optimum* (`optimal_path`: scipy Dijkstra on the planner's own weighted move
cost, smoothed and resampled like the node's path), so that a miss can be put on the
colony or on the cost model; at the sample that sets the min clearance where wide, its
narrowest free chord (`free_width`) and its distance to the start and the goal;
and the start's and goal's own clearance.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ehaco_lab.experiments import plots
from ehaco_lab.experiments.common import (
    BenchConfig,
    largest_component,
    progress,
    summary,
    write_csv,
    write_result,
)
from ehaco_ros.mapgrid import MapGrid
from ehaco_ros.pipeline import MaskOptions

ROOT = Path(__file__).resolve().parents[3]
ROS_MAPS = ROOT / "config" / "maps"

ROBOT_RADIUS_M = 0.1
# the node's inflation and threshold defaults (the pipeline's MaskOptions declares them)
INFLATION_RADIUS_M = MaskOptions.inflation_radius
COST_SCALING_FACTOR = MaskOptions.cost_scaling_factor
OCCUPIED_THRESHOLD = MaskOptions.occupied_threshold
WEIGHTS = (0.0, 1.0, 2.0, 5.0)
QUICK_WEIGHTS = (0.0, 2.0)
DEFAULT_WEIGHT = 2.0  # the node's cost_weight
PAIRS = 3  # start/goal pairs per map (the room has its own two)
PAIR_SEED = 11001
PAIR_SEPARATION = 0.4
SAMPLE_STEP_CELLS = 0.25
TRIM_M = 0.5
WIDE_M = 1.2
TARGET_CLEARANCE_M = 0.30
TARGET_LENGTH_RATIO = 1.15
ROOM_RESOLUTION = 0.05
WEIGHT_COLORS = {0.0: "tab:gray", 1.0: "tab:blue", 2.0: "tab:red", 5.0: "tab:green"}

Cell = tuple[int, int]

_HALF_DIAG = math.sqrt(0.5)  # centre-to-corner distance of a cell, in cells


# --------------------------------------------------------------------------- metrics


def obstacle_mask(values: np.ndarray, occupied_threshold: int = OCCUPIED_THRESHOLD) -> np.ndarray:
    """Bool (H, W) obstacle cells of OccupancyGrid values: occupied (>= occupied_threshold,
    percent) or unknown (< 0)."""
    from ehaco_ros.core.grid import free_from_occupancy

    return ~free_from_occupancy(values, occupied_threshold, allow_unknown=False)


class ObstacleIndex:
    """Nearest-obstacle queries on one map: a k-d tree over the centres of the obstacle
    cells that touch a non-obstacle cell (the nearest obstacle square of any outside
    point is one of them), built once and shared by `clearance` and `wide_space`.

    `obstacle` is bool (H, W), True = obstacle; `resolution` in metres per cell. Points
    are (row, col) cell coordinates, cell centres at integers, so cell (r, c) is the
    square [r - 0.5, r + 0.5] x [c - 0.5, c + 0.5].
    """

    def __init__(self, obstacle: np.ndarray, resolution: float) -> None:
        from scipy.spatial import cKDTree

        obs = np.asarray(obstacle, dtype=bool)
        self.obstacle = obs
        self.resolution = float(resolution)
        pad = np.pad(obs, 1, constant_values=True)  # off the map: no free neighbour there
        inner = pad[:-2, 1:-1] & pad[2:, 1:-1] & pad[1:-1, :-2] & pad[1:-1, 2:]
        self.centres = np.argwhere(obs & ~inner).astype(np.float64)
        self._tree = cKDTree(self.centres) if len(self.centres) else None
        self._discs: dict[float, Any] = {}

    def nearest(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(distance in cells, nearest obstacle point (k, 2) in cell coordinates) for each
        of the (k, 2) `points`: the exact Euclidean distance to the nearest obstacle cell's
        square (0 inside one); inf and nan points when the map has no obstacle."""
        p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        if self._tree is None or len(p) == 0:
            return np.full(len(p), np.inf), np.full((len(p), 2), np.nan)
        k = min(32, len(self.centres))
        d_c, idx = self._tree.query(p, k=k)
        d_c, idx = d_c.reshape(len(p), k), idx.reshape(len(p), k)
        # a square is at most half a diagonal nearer than its centre: every candidate
        # square is among the centres within (nearest centre + half diagonal)
        bound = d_c[:, 0] + _HALF_DIAG + 1e-9
        c = self.centres[idx]  # (k_pts, k, 2)
        o = np.clip(p[:, None, :], c - 0.5, c + 0.5)
        d = np.hypot(*(p[:, None, :] - o).transpose(2, 0, 1))
        j = np.argmin(d, axis=1)
        rows = np.arange(len(p))
        dist, near = d[rows, j], o[rows, j]
        # rare: more than k centres within the bound, look at all of them
        for i in np.flatnonzero((d_c[:, -1] <= bound) & (k < len(self.centres))):
            cand = np.asarray(self._tree.query_ball_point(p[i], bound[i]), dtype=np.int64)
            cc = self.centres[cand]
            oo = np.clip(p[i], cc - 0.5, cc + 0.5)
            dd = np.hypot(*(p[i] - oo).T)
            jj = int(np.argmin(dd))
            dist[i], near[i] = dd[jj], oo[jj]
        return dist, near

    def disc_centres(self, clearance_cells: float) -> Any:
        """A k-d tree of the cell centres (row, col) whose clearance (distance to the
        nearest obstacle square and to the map's edge) is >= `clearance_cells`, or None if
        there is none; cached per value. Bounds from scipy's distance transform (centre
        to nearest obstacle centre e: e - half diagonal <= clearance <= e - 0.5) decide
        most cells; the exact `nearest` decides the thin band between them."""
        if clearance_cells in self._discs:
            return self._discs[clearance_cells]
        from scipy.ndimage import distance_transform_edt
        from scipy.spatial import cKDTree

        obs = self.obstacle
        h, w = obs.shape
        e = distance_transform_edt(~obs) if obs.any() else np.full(obs.shape, np.inf)
        ok = e - _HALF_DIAG >= clearance_cells
        maybe = ~ok & (e - 0.5 >= clearance_cells)
        if maybe.any():
            ok[maybe] = self.nearest(np.argwhere(maybe))[0] >= clearance_cells
        r, c = np.ogrid[:h, :w]
        ok &= (
            np.minimum(np.minimum(r + 0.5, h - 0.5 - r), np.minimum(c + 0.5, w - 0.5 - c))
            >= clearance_cells
        )
        cells = np.argwhere(ok)
        tree = cKDTree(cells.astype(np.float64)) if len(cells) else None
        self._discs[clearance_cells] = tree
        return tree


def _index(obstacle: np.ndarray | ObstacleIndex, resolution: float | None) -> ObstacleIndex:
    if isinstance(obstacle, ObstacleIndex):
        return obstacle
    if resolution is None:
        raise ValueError("resolution (m/cell) is needed with an obstacle mask")
    return ObstacleIndex(obstacle, resolution)


def clearance(
    points: np.ndarray, obstacle: np.ndarray | ObstacleIndex, resolution: float | None = None
) -> np.ndarray:
    """Clearance in metres of each (k, 2) point (row, col cell coordinates, centres at
    integers): the Euclidean distance to the nearest obstacle cell's square (`obstacle`
    bool (H, W), True = obstacle, or a prebuilt `ObstacleIndex`), x `resolution` (m/cell).
    0 for a point inside an obstacle square; inf if there is no obstacle.

    Example: at 0.05 m/cell, a point 3 cells from a wall cell (centre to centre) is
    2.5 cells = 0.125 m from the wall cell's square."""
    idx = _index(obstacle, resolution)
    d, _ = idx.nearest(points)
    return d * idx.resolution


def wide_space(
    points: np.ndarray,
    obstacle: np.ndarray | ObstacleIndex,
    resolution: float | None = None,
    width_m: float = WIDE_M,
) -> np.ndarray:
    """Bool (k,): is the free space at each point at least `width_m` metres wide?

    A point p counts iff some disc of diameter `width_m` that lies in free space (off
    every obstacle square, inside the map) contains p: p lies in the morphological
    opening of the free space by that disc. So a point in a corridor counts iff the
    corridor is >= `width_m` wide, wherever across it the point is, and a point between
    two corners closer than `width_m` does not count, whatever the direction.

    The disc centres are searched among the cell centres (`ObstacleIndex.disc_centres`);
    as clearance is 1-Lipschitz, a cell centre with clearance >= R - t within R + t of p
    (R = width_m / 2, t = half a cell's diagonal) exists whenever a true centre does. A
    space down to `width_m` - 2t wide may count (1.13 m at 0.05 m/cell): the test errs
    towards counting, which only makes the clearance target stricter."""
    idx = _index(obstacle, resolution)
    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    radius = 0.5 * width_m / idx.resolution
    tree = idx.disc_centres(radius - _HALF_DIAG)
    if tree is None or len(p) == 0:
        return np.zeros(len(p), dtype=bool)
    reach = radius + _HALF_DIAG + 1e-9
    return tree.query(p, distance_upper_bound=reach)[0] <= reach


def free_width(
    point: np.ndarray,
    obstacle: np.ndarray | ObstacleIndex,
    resolution: float | None = None,
    directions: int = 180,
    max_m: float = 5.0,
    step_cells: float = 0.05,
) -> float:
    """Diagnostic, not part of the target: the narrowest free chord through one (row, col)
    point, in metres: over `directions` line directions, the length of the line through
    the point that stays in raw free space (in the map, off obstacle cells), each side
    capped at `max_m`."""
    idx = _index(obstacle, resolution)
    p = np.asarray(point, dtype=np.float64).reshape(2)
    a = np.linspace(0.0, math.pi, directions, endpoint=False)
    u = np.stack([np.cos(a), np.sin(a)], axis=1)  # (D, 2)
    t = np.arange(0.0, max_m / idx.resolution + step_cells, step_cells)
    h, w = idx.obstacle.shape
    total = np.zeros(directions)
    for sign in (1.0, -1.0):
        q = p[None, None, :] + sign * t[None, :, None] * u[:, None, :]  # (D, T, 2)
        c = np.floor(q + 0.5).astype(np.int64)
        ok = (c[..., 0] >= 0) & (c[..., 0] < h) & (c[..., 1] >= 0) & (c[..., 1] < w)
        ok &= ~idx.obstacle[np.clip(c[..., 0], 0, h - 1), np.clip(c[..., 1], 0, w - 1)]
        blocked = ~ok
        hit = blocked.any(axis=1)
        first = np.where(hit, blocked.argmax(axis=1), len(t) - 1)
        # the boundary lies between the last free sample and the first blocked one
        total += np.where(hit & (first > 0), t[first] - 0.5 * step_cells, t[first])
    return float(total.min() * idx.resolution)


def path_samples(
    points: np.ndarray,
    resolution: float,
    step_cells: float = SAMPLE_STEP_CELLS,
    trim_m: float = TRIM_M,
) -> np.ndarray:
    """(m, 2) points along a polyline of (row, col) cell coordinates, evenly spaced by arc
    length at most `step_cells` cells apart, without the first and last `trim_m` metres of
    arc length (empty when the path is no longer than 2 x trim_m)."""
    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    if len(p) < 2:
        return p[:0].copy()
    seg = np.hypot(*np.diff(p, axis=0).T)
    keep = np.concatenate([[True], seg > 0])
    p, seg = p[keep], seg[seg > 0]
    if len(p) < 2:
        return p[:0].copy()
    s = np.concatenate([[0.0], np.cumsum(seg)])
    total = float(s[-1])
    n = max(1, math.ceil(total / step_cells - 1e-9))
    st = np.linspace(0.0, total, n + 1)
    trim = trim_m / resolution
    st = st[(st >= trim - 1e-9) & (st <= total - trim + 1e-9)]
    return np.stack([np.interp(st, s, p[:, 0]), np.interp(st, s, p[:, 1])], axis=1)


def path_clearance(
    points: np.ndarray,
    obstacle: np.ndarray | ObstacleIndex,
    resolution: float | None = None,
    trim_m: float = TRIM_M,
    width_m: float = WIDE_M,
    target_m: float = TARGET_CLEARANCE_M,
) -> dict[str, Any]:
    """Clearance statistics (metres) of a path of (row, col) cell coordinates: over the
    `path_samples` (every <= 0.25 cell, first/last `trim_m` m left out) `min`, `mean`,
    `share_ok` (fraction with clearance >= `target_m`), `min_wide` (min over the samples
    where `wide_space` holds, None if none does), `share_wide` (fraction of samples that
    are wide), `n` samples, and `worst_wide` (the (row, col) of the min_wide sample)."""
    idx = _index(obstacle, resolution)
    pts = path_samples(points, idx.resolution, trim_m=trim_m)
    if len(pts) == 0:
        return dict(
            n=0, min=None, mean=None, share_ok=None, min_wide=None, share_wide=None, worst_wide=None
        )
    c = clearance(pts, idx)
    wide = wide_space(pts, idx, width_m=width_m)
    j = int(np.argmin(np.where(wide, c, np.inf))) if wide.any() else None
    return dict(
        n=int(len(pts)),
        min=float(c.min()),
        mean=float(c.mean()),
        share_ok=float(np.mean(c >= target_m - 1e-9)),
        min_wide=float(c[j]) if j is not None else None,
        share_wide=float(wide.mean()),
        worst_wide=[float(pts[j, 0]), float(pts[j, 1])] if j is not None else None,
    )


# --------------------------------------------------------------------------- maps


def _grid(occ: np.ndarray, resolution: float) -> MapGrid:
    """An int8 OccupancyGrid array (row 0 = origin row) -> MapGrid with origin (0, 0)."""
    return MapGrid(
        np.ascontiguousarray(occ, dtype=np.int8), float(resolution), 0.0, 0.0, 0.0, "map"
    )


def room_grid(resolution: float = ROOM_RESOLUTION) -> MapGrid:
    """The target's reference situation: a 10 m x 5 m room (x 0..10, y 0..5 inside its walls) with a
    2 m x 0.5 m shelf (x 4..6, y 1.5..2) and three 0.3 m pillars at (2.5, 3.0),
    (7.5, 2.0) and (5.0, 3.8); one-cell walls outside the 10 m x 5 m. Every gap between
    obstacles is >= 1 m wide. A cell is occupied when its centre is inside a shape."""
    n_x, n_y = round(10.0 / resolution), round(5.0 / resolution)
    occ = np.zeros((n_y + 2, n_x + 2), dtype=np.int8)
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = 100
    # world x of column c's centre: (c + 0.5) * res - res (the wall column is x < 0)
    xs = (np.arange(n_x + 2) - 0.5) * resolution
    ys = (np.arange(n_y + 2) - 0.5) * resolution
    boxes = [(4.0, 6.0, 1.5, 2.0)] + [
        (x - 0.15, x + 0.15, y - 0.15, y + 0.15) for x, y in ((2.5, 3.0), (7.5, 2.0), (5.0, 3.8))
    ]
    for x0, x1, y0, y1 in boxes:
        occ[np.ix_((ys > y0) & (ys < y1), (xs > x0) & (xs < x1))] = 100
    return MapGrid(occ, float(resolution), -resolution, -resolution, 0.0, "map")


# room crossings (x, y) in metres: both diagonals pass within ~0.15 m of the shelf
# corner and close by the pillars when the path is the shortest one
ROOM_PAIRS = (((1.0, 1.0), (9.0, 4.0)), ((1.0, 4.0), (9.0, 1.0)))


def generated_grid(name: str) -> MapGrid:
    """The seeded room/office layouts: `mapgen.room_map` at 0.05 m/cell inside a one-cell
    wall. `rooms`: 200 x 200 cells (10 m), 59-cell (2.95 m) rooms, 20-cell (1.0 m) doors,
    seed 11101; `offices`: 160 x 240 (8 m x 12 m), 39-cell (1.95 m) rooms, 18-cell doors,
    a fifth of the walls open, seed 11102 (the generator makes it square: 240 x 240
    cut to 160 rows)."""
    from ehaco_lab.experiments.mapgen import room_map

    if name == "rooms":
        free = room_map(200, 11101, room=59, door=20)
    elif name == "offices":
        free = room_map(240, 11102, room=39, door=18, open_walls=0.2)[:160]
    else:
        raise KeyError(name)
    occ = np.pad(np.where(free, 0, 100), 1, constant_values=100)
    return _grid(occ, ROOM_RESOLUTION)


# map name -> (pair-seed index, how to build it); ROS maps by file stem
GENERATED = ("rooms", "offices")
ROS_NAMES = ("turtlebot3_world", "tb3_sandbox", "depot", "warehouse", "willow-2010-02-18-0.10")
MAP_INDEX = {"room": 0, "rooms": 1, "offices": 2, **{n: 3 + i for i, n in enumerate(ROS_NAMES)}}


def load_grid(name: str) -> MapGrid:
    """The MapGrid of one of the experiment's maps (MAP_INDEX)."""
    if name == "room":
        return room_grid()
    if name in GENERATED:
        return generated_grid(name)
    from ehaco_ros.maps import load_map

    return load_map(ROS_MAPS / f"{name}.yaml", occupied_threshold=OCCUPIED_THRESHOLD).grid


def far_pairs(
    free: np.ndarray, n: int, seed: int, separation: float = PAIR_SEPARATION
) -> list[tuple[Cell, Cell]]:
    """`n` seeded start/goal cells in the largest connected region of `free` (the inflated
    planning mask), at least `separation` x the larger side of that region's bounding box
    apart (Euclidean, centres)."""
    comp = largest_component(free)
    cells = np.argwhere(comp)
    ext = cells.max(axis=0) - cells.min(axis=0) + 1
    min_sep = separation * float(max(ext))
    rng = np.random.default_rng(seed)
    out: list[tuple[Cell, Cell]] = []
    for _ in range(200_000):
        if len(out) >= n:
            break
        a, b = cells[rng.integers(len(cells))], cells[rng.integers(len(cells))]
        if np.hypot(*(a - b)) >= min_sep:
            out.append(((int(a[0]), int(a[1])), (int(b[0]), int(b[1]))))
    return out


# --------------------------------------------------------------------------- the runs


def experiment_pairs(
    name: str, grid: MapGrid, free: np.ndarray, n: int = PAIRS
) -> list[tuple[Cell, Cell]]:
    """The experiment's start/goal cells on one map: the room's fixed `ROOM_PAIRS`, or
    `n` seeded `far_pairs` of `free` (the inflated planning mask) elsewhere."""
    if name == "room":
        return [(grid.world_to_cell(*s), grid.world_to_cell(*g)) for s, g in ROOM_PAIRS][:n]
    return far_pairs(free, n, PAIR_SEED + MAP_INDEX[name])


def mask_options() -> Any:
    return MaskOptions(
        robot_radius=ROBOT_RADIUS_M,
        inflation_radius=INFLATION_RADIUS_M,
        cost_scaling_factor=COST_SCALING_FACTOR,
        occupied_threshold=OCCUPIED_THRESHOLD,
    )


def optimal_path(
    free: np.ndarray, start: Cell, goal: Cell, cost: np.ndarray | None, weight: float
) -> np.ndarray:
    """Reference: a cheapest start -> goal cell path under the planner's own move cost
    (`oracle.grid_graph`, length x (1 + weight x mean c)), by scipy's Dijkstra; (0, 2)
    when unreachable."""
    from scipy.sparse.csgraph import dijkstra

    from ehaco_lab.oracle import grid_graph

    h, w = free.shape
    src, dst = start[0] * w + start[1], goal[0] * w + goal[1]
    graph = grid_graph(free, False, cost, weight)
    dist, pred = dijkstra(graph, directed=False, indices=src, return_predecessors=True)
    if not np.isfinite(dist[dst]):
        return np.zeros((0, 2), dtype=np.int64)
    out = [dst]
    while out[-1] != src:
        out.append(int(pred[out[-1]]))
    flat = np.asarray(out[::-1], dtype=np.int64)
    return np.stack([flat // w, flat % w], axis=1)


def final_path(planned: Any, weight: float) -> np.ndarray:
    """The node's published path: the smoothed plan resampled at 1 cell."""
    from ehaco_ros.core.smoothing import resample, smooth_path

    return resample(smooth_path(planned.free, planned.result.path, planned.cost, weight), 1.0)


@dataclass
class MapRuns:
    name: str
    grid: MapGrid
    free: np.ndarray  # the inflated planning mask
    raw_free: np.ndarray
    pairs: list[tuple[Cell, Cell]]
    paths: dict[tuple[int, float], np.ndarray]  # (pair, weight) -> final path (first seed)


def _run_map(
    cfg: BenchConfig,
    name: str,
    weights: tuple[float, ...],
    n_pairs: int,
    seeds: list[int],
    rows: list[dict[str, Any]],
) -> MapRuns:
    from ehaco_lab.oracle import optimal_cost
    from ehaco_ros.core import ColonyParams
    from ehaco_ros.core.smoothing import polyline_cost, polyline_length, resample, smooth_path
    from ehaco_ros.pipeline import Pipeline

    grid = load_grid(name)
    pipe = Pipeline(grid)
    opts = mask_options()
    _key, raw, free = pipe.masks(opts)
    res = grid.resolution
    pairs = experiment_pairs(name, grid, free, n_pairs)
    index = ObstacleIndex(obstacle_mask(grid.values, OCCUPIED_THRESHOLD), res)
    runs = MapRuns(name, grid, free, raw, pairs, {})
    todo = [(i, s, w) for i in range(len(pairs)) for s in seeds for w in weights]
    base_time: dict[tuple[int, int], float] = {}
    shortest: dict[int, float] = {}
    reference: dict[tuple[int, float], tuple[dict[str, Any], float, float]] = {}
    for i, seed, w in progress(todo, cfg, f"clearance {name}", len(todo)):
        start, goal = pairs[i]
        if i not in shortest:
            shortest[i] = optimal_cost(free, start, goal)
        params = ColonyParams.geodesic(cost_weight=w, seed=seed, time_budget=0.0)
        planned = pipe.plan_cells(start, goal, params, opts, goal_tolerance=0.0)
        r = planned.result
        pts = final_path(planned, w)
        if seed == seeds[0]:
            runs.paths[(i, w)] = pts
        m = path_clearance(pts, index)
        length = polyline_length(pts)
        if w == 0.0:
            base_time[(i, seed)] = r.time_s
        t0 = base_time.get((i, seed))
        worst = m["worst_wide"]
        worst_xy = grid.cells_to_world(np.asarray([worst]))[0].tolist() if worst else None
        if (i, w) not in reference:
            cost = planned.cost if w > 0 else None
            ref = optimal_path(planned.free, start, goal, cost, w)
            ref_pts = resample(smooth_path(planned.free, ref, cost, w), 1.0)
            reference[(i, w)] = (
                path_clearance(ref_pts, index),
                polyline_length(ref_pts),
                polyline_cost(ref_pts, cost, w),
            )
        ref_m, ref_len, ref_cost = reference[(i, w)]
        ends = clearance(np.asarray([start, goal], dtype=np.float64), index)
        if worst:
            wp = np.asarray(worst)
            worst_diag = dict(
                worst_free_width_m=free_width(wp, index),
                worst_from_start_m=float(np.hypot(*(wp - start))) * res,
                worst_from_goal_m=float(np.hypot(*(wp - goal))) * res,
            )
        else:
            worst_diag = dict(
                worst_free_width_m=None, worst_from_start_m=None, worst_from_goal_m=None
            )
        rows.append(
            dict(
                map=name,
                pair=i,
                start=list(start),
                goal=list(goal),
                weight=w,
                seed=seed,
                shortest_cells=shortest[i],
                shortest_m=shortest[i] * res,
                length_m=length * res,
                length_ratio=length / shortest[i],
                grid_length_ratio=r.length / shortest[i],
                weighted_cost_m=polyline_cost(pts, planned.cost, w) * res,
                min_clearance_m=m["min"],
                mean_clearance_m=m["mean"],
                share_ge_target=m["share_ok"],
                min_clearance_wide_m=m["min_wide"],
                share_wide=m["share_wide"],
                samples=m["n"],
                worst_wide_xy=worst_xy,
                **worst_diag,
                start_clearance_m=float(ends[0]),
                goal_clearance_m=float(ends[1]),
                optimum_length_ratio=ref_len / shortest[i],
                optimum_weighted_cost_m=ref_cost * res,
                optimum_min_clearance_m=ref_m["min"],
                optimum_min_clearance_wide_m=ref_m["min_wide"],
                time_s=r.time_s,
                time_ratio=(r.time_s / t0) if t0 else None,
                stop_reason=r.stop_reason,
            )
        )
    return runs


def aggregate(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """One summary per (map, weight) over its pairs and seeds: length ratio (median,
    max), min clearance and min clearance where wide (min over runs), mean clearance and
    share >= target (means over runs), the same for the weighted-optimum reference path,
    time and time ratio (medians), and whether the target holds on every run."""
    out = []
    for name in dict.fromkeys(r["map"] for r in rows):
        for w in dict.fromkeys(r["weight"] for r in rows if r["map"] == name):
            rs = [r for r in rows if r["map"] == name and r["weight"] == w]
            wide = [r["min_clearance_wide_m"] for r in rs if r["min_clearance_wide_m"] is not None]
            lr = [r["length_ratio"] for r in rs]
            ow = [r["optimum_min_clearance_wide_m"] for r in rs]
            ow = [x for x in ow if x is not None]
            mins = [r["min_clearance_m"] for r in rs if r["min_clearance_m"] is not None]
            out.append(
                dict(
                    map=name,
                    weight=w,
                    runs=len(rs),
                    length_ratio=summary(lr),
                    min_clearance_m=min(mins) if mins else None,
                    min_clearance_wide_m=min(wide) if wide else None,
                    mean_clearance_m=summary(r["mean_clearance_m"] for r in rs)["mean"],
                    share_ge_target=summary(r["share_ge_target"] for r in rs)["mean"],
                    share_wide=summary(r["share_wide"] for r in rs)["mean"],
                    optimum_length_ratio=summary(r["optimum_length_ratio"] for r in rs),
                    optimum_min_clearance_wide_m=min(ow) if ow else None,
                    time_s=summary(r["time_s"] for r in rs),
                    time_ratio=summary(r["time_ratio"] for r in rs if r["time_ratio"]),
                    target_met=bool(
                        wide
                        and min(wide) >= TARGET_CLEARANCE_M - 1e-9
                        and max(lr) <= TARGET_LENGTH_RATIO + 1e-9
                    ),
                )
            )
    return out


def exp_clearance(cfg: BenchConfig) -> dict[str, Any]:
    """Exp. 11: clearance of the node's final path vs cost_weight."""
    t0 = time.perf_counter()
    if cfg.quick:
        names: tuple[str, ...] = ("room", "turtlebot3_world")
        weights, n_pairs = QUICK_WEIGHTS, 1
    else:
        names = tuple(MAP_INDEX)
        weights, n_pairs = WEIGHTS, PAIRS
    seeds = list(range(cfg.seed, cfg.seed + cfg.n_runs(1, 1)))
    rows: list[dict[str, Any]] = []
    figures = []
    pairs = {}
    for name in names:
        runs = _run_map(
            cfg,
            name,
            weights,
            len(ROOM_PAIRS) if name == "room" and not cfg.quick else n_pairs,
            seeds,
            rows,
        )
        pairs[name] = [[list(s), list(g)] for s, g in runs.pairs]
        fig_name = f"clearance_{name}.png"
        _figure(cfg, runs, weights, fig_name)
        figures.append(fig_name)
    write_csv(cfg, "clearance", list(rows[0].keys()), [list(r.values()) for r in rows])
    d = dict(
        settings=dict(
            robot_radius_m=ROBOT_RADIUS_M,
            inflation_radius_m=INFLATION_RADIUS_M,
            cost_scaling_factor=COST_SCALING_FACTOR,
            occupied_threshold=OCCUPIED_THRESHOLD,
            weights=list(weights),
            pairs_per_map=n_pairs,
            pair_seed=PAIR_SEED,
            pair_separation=PAIR_SEPARATION,
            seeds=seeds,
            sample_step_cells=SAMPLE_STEP_CELLS,
            trim_m=TRIM_M,
            wide_m=WIDE_M,
            target_clearance_m=TARGET_CLEARANCE_M,
            target_length_ratio=TARGET_LENGTH_RATIO,
            default_weight=DEFAULT_WEIGHT,
        ),
        maps=list(names),
        pairs=pairs,
        rows=rows,
        summary=aggregate(rows),
        figures=figures,
    )
    write_result(cfg, "clearance", d, t0)
    return d


def _figure(cfg: BenchConfig, runs: MapRuns, weights: tuple[float, ...], name: str) -> None:
    from matplotlib.colors import ListedColormap

    n = max(1, len(runs.pairs))
    fig, axes = plots.new(1, n, size=(4.6, 4.2) if runs.name != "room" else (6.5, 3.6))
    v = runs.grid.values
    # 0 free, 1 inside the robot-radius inflation, 2 unknown, 3 occupied
    img = np.where(runs.free, 0, 1)
    img = np.where(v < 0, 2, img)
    img = np.where(v >= OCCUPIED_THRESHOLD, 3, img)
    cmap = ListedColormap(["white", "#d9d9d9", "#a6a6a6", "black"])
    rows_, cols_ = np.nonzero(largest_component(runs.free))
    pad = 10
    r0, r1 = max(0, rows_.min() - pad), min(v.shape[0], rows_.max() + pad)
    c0, c1 = max(0, cols_.min() - pad), min(v.shape[1], cols_.max() + pad)
    for i, ax in enumerate(axes[0]):
        ax.imshow(img, cmap=cmap, vmin=0, vmax=3, interpolation="nearest", origin="lower")
        if i < len(runs.pairs):
            (s, g) = runs.pairs[i]
            for w in weights:
                p = runs.paths.get((i, w))
                if p is not None and len(p):
                    ax.plot(
                        p[:, 1],
                        p[:, 0],
                        "-",
                        lw=1.3,
                        color=WEIGHT_COLORS.get(w, "k"),
                        label=f"cost_weight {w:g}",
                    )
            ax.plot(s[1], s[0], "o", color="red", ms=5, mec="k", zorder=5)
            ax.plot(g[1], g[0], "o", color="lime", ms=5, mec="k", zorder=5)
            ax.set_title(f"{runs.name}, pair {i}", fontsize=9)
        ax.set_xlim(c0 - 0.5, c1 - 0.5)
        ax.set_ylim(r0 - 0.5, r1 - 0.5)
        ax.set_xticks([])
        ax.set_yticks([])
    axes[0][0].legend(fontsize=7, loc="best")
    plots.save(fig, cfg.figures_dir / name)
