"""A free mask prepared once for planning: the kernels' padded layout, the legal-move
masks of the move rule and a small cache of geodesic distance fields.

Cells are (row, col). The padded layout (one blocked cell around the map, flattened
row-major) is described in core/kernels.py; `to_index` and `to_cells` convert.
Preparing costs a few bytes per cell and one pass over the map, so a caller that plans
many times on one map (the node, a moving robot re-planning to the same goal) prepares
it once and passes the `PreparedGrid` to `colony.plan` instead of the bool mask.
"""

from __future__ import annotations

import math
import threading
from collections import OrderedDict
from typing import NamedTuple

import numpy as np

from ehaco_ros.core import kernels as K
from ehaco_ros.core.grid import Cell
from ehaco_ros.core.params import InputError

# Geodesic fields kept per prepared grid (one per goal; 4 bytes per cell each).
FIELD_CACHE_SIZE = 2
# Grids larger than this (a 2000 x 2000 map, where a full field takes about half a second)
# compute band fields for a start (`kernels.geodesic_band`): exact on every cell that a
# path from the start costing at most (1 + BAND_SLACK) x the optimum + BAND_MARGIN can
# enter, a lower bound elsewhere. An absolute margin covers what the ants use: on
# 16 M-cell maps, 8 or 16 cells gave the same colony (ant steps and costs, 3 seeds x 10
# iterations) as the exact field on benchmarks/field.py's three maps, while with no
# margin the ants strayed over the band's edge (first iterations up to 1 % dearer); a
# slack of 0.5 % on top closed 2.7 % more of the open map's cells (8.1 % instead of
# 5.4 %) for the same colony.
BOUNDED_FIELD_CELLS = 4_000_000
# `take_array` names: a field's float64 scratch (kept for every later field once used) and
# the float32 array of a field's values
FIELD_SCRATCH = "field scratch"
FIELD_VALUES = "field values"
PHEROMONE = "pheromone"  # a plan's float64 pheromone (its result's, so taken once)
BAND_SLACK = 0.0
BAND_MARGIN = 16.0
# A band search that would close more than this share of the grid's cells gives up, and
# the exact field is swept instead (`kernels.geodesic_sweep`): a closed cell costs about
# 100 ns on a 16 M-cell map, a sweep of a row about 10 ns a cell, and such maps settle in
# 2-4 passes (benchmarks/field.py: the band closes 5 % of the open map, 53 % of the wall
# map, where the sweep takes a third of the band's time).
BAND_MAX_CLOSED_SHARE = 0.1
# Row sweeps after which `geodesic_sweep` gives up (a maze) and the band searches on with
# no limit, as many as this many passes over the grid's rows
SWEEP_MAX_PASSES = 6


_band_warm = threading.Event()


def warm_band() -> None:
    """Compile (or load from numba's cache) the band field's kernels on a tiny grid, once
    per process: a PreparedGrid that will compute band fields does it when it is
    prepared (on the node's map worker), so that no plan's time budget pays for it."""
    if _band_warm.is_set():
        return
    free_p = pad(np.ones((3, 3), dtype=bool))
    n, wp, stop = free_p.shape[0], 5, np.zeros(1, dtype=np.uint8)
    lmask = np.empty(n, dtype=np.uint8)
    K.legal_moves_into(free_p, wp, False, lmask)
    grid = K.Grid(free_p, lmask, wp, np.zeros(n, np.uint8), 0.0)
    for hw in (0.0, 0.01):
        out = np.empty(n, dtype=np.float32)
        g = grid._replace(hw=hw)
        K.geodesic_band(np.empty(n), out, g, 6, 18, stop, BAND_SLACK, BAND_MARGIN, n)
        K.geodesic_sweep(np.empty(n), g, 6, stop, n)
    _band_warm.set()


class Field(NamedTuple):
    """A geodesic field (`PreparedGrid.field`) and how much of it is exact.

    Every value is admissible and consistent: at most the exact cost d(c, goal), and
    d(c) <= cost of the move c -> c' + d(c') for every legal move, so eq (9)'s
    denominator stays >= its epsilon. Values are float32 (the exact float64 cost
    rounded to nearest), +inf on blocked cells and where the goal is unreachable.
    """

    values: np.ndarray  # float32 (n,) per padded cell: d(c, goal) or a lower bound of it
    exact: bool  # every value is the exact cost (a full field)
    exact_at_start: bool  # values[start] is the exact cost from the start: the optimum's
    # cost, so a plan whose best path costs that much (up to the float32 rounding of
    # values[start], a relative 2^-24) cannot improve. True whenever `exact`.


def as_free(free: np.ndarray) -> np.ndarray:
    """`free` as a bool array, or InputError."""
    f = np.asarray(free)
    if f.dtype != bool:
        raise InputError(f"free mask must be a bool array, got dtype {f.dtype}")
    if f.ndim != 2:
        raise InputError(f"free mask must be 2-D, got shape {f.shape}")
    return f


def pad(free: np.ndarray) -> np.ndarray:
    """The kernels' layout: a blocked border of one cell, flattened row-major as uint8."""
    h, w = free.shape
    p = np.zeros((h + 2, w + 2), dtype=np.uint8)
    p[1:-1, 1:-1] = free
    return p.ravel()


def to_index(cell: Cell, w: int) -> int:
    """(row, col) -> padded flat index on a map of width w."""
    return (int(cell[0]) + 1) * (w + 2) + (int(cell[1]) + 1)


def to_cells(idx: np.ndarray, w: int) -> np.ndarray:
    """Padded flat indices -> (n, 2) int64 (row, col)."""
    idx = np.asarray(idx, dtype=np.int64)
    wp = w + 2
    return np.stack([idx // wp - 1, idx % wp - 1], axis=1)


MAX_COST = 99  # percent: a traversal cost c = p / 100 stays below 1 (100 is lethal)


def check_cost(cost: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """`cost` as uint8 (H, W) traversal costs in percent (integers 0..99), or InputError."""
    c = np.asarray(cost)
    if c.shape != shape:
        raise InputError(f"traversal cost has shape {c.shape}, the map is {shape}")
    if c.dtype.kind not in "iu":
        raise InputError(f"traversal cost must be integer percent 0..99, got dtype {c.dtype}")
    if c.size and (int(c.min()) < 0 or int(c.max()) > MAX_COST):
        raise InputError(f"traversal cost must be integer percent 0..{MAX_COST} on every cell")
    return c.astype(np.uint8, copy=False)


class PreparedGrid:
    """A bool (H, W) free mask (True = traversable) with what every plan on it needs.

    `allow_corner_cutting` fixes the move rule (see core/grid.py). `cost` (H, W),
    optional, is each cell's traversal cost in percent, integers 0..99 (the
    OccupancyGrid scale; c = cost / 100 in [0, 1)): a plan with cost_weight w > 0 pays
    length x (1 + w x the mean c of a move's two cells) per move (see `kernels.Grid`);
    without it, or with w = 0, a move costs its length. The arrays must
    not be changed afterwards; prepare a new grid for a new map. Thread-safe: plans on
    one prepared grid may run concurrently.
    """

    def __init__(
        self, free: np.ndarray, allow_corner_cutting: bool = False, cost: np.ndarray | None = None
    ) -> None:
        self.free = as_free(free)
        self.shape = self.free.shape
        h, w = self.shape
        self.allow_corner_cutting = bool(allow_corner_cutting)
        self.wp = w + 2
        self.free_p = pad(self.free)
        # a numpy array: numpy backs large arrays with huge pages, numba does not (the
        # kernels' random reads of a large map then miss the TLB far less often)
        self.lmask = np.empty(self.free_p.shape[0], dtype=np.uint8)
        K.legal_moves_into(self.free_p, self.wp, self.allow_corner_cutting, self.lmask)
        self.free_count = int(np.count_nonzero(self.free))
        self.cost: np.ndarray | None = None  # (H, W) uint8 view of cost_p
        self.cost_p = np.empty(0, dtype=np.uint8)
        if cost is not None:
            cp = np.zeros((h + 2, w + 2), dtype=np.uint8)
            cp[1:-1, 1:-1] = check_cost(cost, self.shape)
            self.cost_p = cp.ravel()
            self.cost = cp[1:-1, 1:-1]
        self.grid = K.Grid(self.free_p, self.lmask, int(self.wp), np.empty(0, np.uint8), 0.0)
        if self.cells > BOUNDED_FIELD_CELLS:
            warm_band()
        self.field_computations = 0  # geodesic fields computed (not served from the cache)
        # (goal, hw) -> (values, start of a band field or -1, its limit, exact everywhere,
        # cells the band's search closed (-1 for a full field))
        self._fields: OrderedDict[tuple[int, float], tuple] = OrderedDict()
        self._spare: tuple[tuple, object] | None = None  # one plan's working arrays
        # Per-cell arrays written ahead of the plans that take them (`keep_array`)
        self._arrays: dict[str, np.ndarray] = {}
        self._lock = threading.Lock()

    def take_spare(self, key: tuple) -> object | None:
        """The working arrays a finished plan left with `keep_spare(key, ...)`, once (None
        if there are none for this key, or another plan has them)."""
        with self._lock:
            if self._spare is None or self._spare[0] != key:
                return None
            spare, self._spare = self._spare[1], None
            return spare

    def keep_spare(self, key: tuple, arrays: object) -> None:
        """Keep one plan's working arrays for the next plan on this grid (one set: a
        second plan at the same time makes its own; memory.planning_bytes counts both)."""
        with self._lock:
            self._spare = (key, arrays)

    def keep_array(self, name: str, array: np.ndarray, replace: bool = True) -> None:
        """Keep one per-cell array under `name` for the next `take_array(name, ...)`
        (with `replace` False only if none is kept there)."""
        with self._lock:
            if replace or name not in self._arrays:
                self._arrays[name] = array

    def take_array(self, name: str, dtype: type) -> np.ndarray:
        """The array kept under `name`, once; a new one (`cells` of `dtype`, contents
        undefined) if there is none or another plan took it.

        The arrays that `prepare_arrays` writes ahead are worth it because the first
        write of fresh memory is what costs: numpy backs large arrays with huge pages,
        and on a 16 M-cell map faulting in the 320 MB of a first plan's field and
        pheromone took 0.2-0.5 s of that plan.
        """
        with self._lock:
            a = self._arrays.pop(name, None)
        # a numpy allocation, not a numba one: numpy backs large arrays with huge pages
        return a if a is not None else np.empty(self.cells, dtype=dtype)

    def prepare_arrays(self, names: dict[str, type]) -> None:
        """Allocate and write now one array per name (name -> dtype), each for the next
        `take_array` of that name. Called where a map is prepared (the node's map
        worker)."""
        for name, dtype in names.items():
            a = np.empty(self.cells, dtype=dtype)
            a.fill(0)
            self.keep_array(name, a)

    def weighted(self, cost_weight: float) -> K.Grid:
        """The kernels' view of this grid for plans with `cost_weight` (the unweighted
        `grid` when the weight is 0 or there is no traversal cost)."""
        if cost_weight == 0.0 or self.cost is None:
            return self.grid
        return self.grid._replace(cost=self.cost_p, hw=float(cost_weight) / 200.0)

    @property
    def cells(self) -> int:
        """Cells of the padded layout (the length of every per-cell kernel array)."""
        return int(self.free_p.shape[0])

    def index(self, cell: Cell) -> int:
        return to_index(cell, self.shape[1])

    def geodesic_field(
        self,
        goal: int,
        stop: np.ndarray | None = None,
        start: int | None = None,
        cost_weight: float = 0.0,
    ) -> np.ndarray | None:
        """`field(...).values` (None if the field was stopped): d(c, goal) per padded cell,
        float32, exact or, on large grids away from near-optimal paths from `start`, a
        lower bound (see `field`)."""
        f = self.field(goal, stop, start, cost_weight)
        return None if f is None else f.values

    def field(
        self,
        goal: int,
        stop: np.ndarray | None = None,
        start: int | None = None,
        cost_weight: float = 0.0,
    ) -> Field | None:
        """The geodesic field of `goal` (a padded index): d(c, goal), the cheapest cost
        from every padded cell c to the goal under this grid's move rule, lengths weighted
        by the traversal cost with a `cost_weight` > 0 (`weighted`), eq (8)/(9)'s d read
        geodesically; a `Field`. Cached per (goal, weight); None if `stop[0]` was raised
        before the field was complete (nothing is cached then).

        Without `start`, or on grids of at most BOUNDED_FIELD_CELLS cells, the field is
        exact everywhere (`kernels.geodesic_fill`, a bucket Dijkstra). On larger grids,
        with `start` given, it is a band field (`kernels.geodesic_band`, A* from the goal
        towards the start): exact at the start and on every cell of every path from the
        start costing at most (1 + BAND_SLACK) x the optimum + BAND_MARGIN (every cell an
        ant on a near-optimal path reads), a lower bound elsewhere; `exact` is False then
        (True if the search reached every cell it could, e.g. an unreachable start) and
        `exact_at_start` True. A cached band field serves a later start only if that
        start's band lies within it (a robot moving along its path); otherwise the field
        is computed again for the new start. A band search that would close more than
        BAND_MAX_CLOSED_SHARE of the cells stops, and the exact field is swept instead
        (`kernels.geodesic_sweep`; the same values as `geodesic_fill`), unless the sweeps
        do not settle within SWEEP_MAX_PASSES passes: then the band is searched in full.
        """
        band = start is not None and self.cells > BOUNDED_FIELD_CELLS
        grid = self.weighted(cost_weight)
        key = (goal, grid.hw)
        with self._lock:
            hit = self._fields.get(key)
            if hit is not None:
                served = self._serve(hit, start if band else None)
                if served is not None:
                    self._fields.move_to_end(key)
                    return served
        flag = stop if stop is not None else np.zeros(1, dtype=np.uint8)
        dist = self.take_array(FIELD_SCRATCH, np.float64)
        values = self.take_array(FIELD_VALUES, np.float32)
        try:
            if band:
                complete, entry = self._band_or_sweep(dist, values, grid, goal, start, flag)
            else:
                complete, _ = K.geodesic_fill(dist, grid, goal, flag, -1, 1.0, 0.0)
                entry = _exact_entry(dist, values) if complete else None
        finally:
            self.keep_array(FIELD_SCRATCH, dist, replace=False)  # scratch: kept for the next
        if not complete:
            self.keep_array(FIELD_VALUES, values, replace=False)  # unused: serves the next
            return None
        with self._lock:
            self.field_computations += 1
            self._fields[key] = entry
            while len(self._fields) > FIELD_CACHE_SIZE:
                self._fields.popitem(last=False)
        return Field(values, entry[3], True)

    def _band_or_sweep(
        self,
        dist: np.ndarray,
        values: np.ndarray,
        grid: K.Grid,
        goal: int,
        start: int,
        flag: np.ndarray,
    ) -> tuple[bool, tuple]:
        """(completed, cache entry) of `field`'s band field, or of the swept exact field
        where the band would close too much of the grid."""
        n = self.cells
        most = int(BAND_MAX_CLOSED_SHARE * n)
        complete, limit, exact, closed = K.geodesic_band(
            dist, values, grid, goal, start, flag, BAND_SLACK, BAND_MARGIN, most
        )
        if closed < 0:  # gave up
            rows = n // self.wp
            complete, settled, _swept = K.geodesic_sweep(
                dist, grid, goal, flag, SWEEP_MAX_PASSES * rows
            )
            if complete and settled:
                return True, _exact_entry(dist, values)
            if complete:  # a maze: the band after all, with no limit on what it closes
                complete, limit, exact, closed = K.geodesic_band(
                    dist, values, grid, goal, start, flag, BAND_SLACK, BAND_MARGIN, n * 8
                )
        return complete, (values, start, limit, bool(exact), int(closed))

    def _serve(self, entry: tuple, start: int | None) -> Field | None:
        """The cached `entry` as the field for `start` (None: an exact field is asked
        for), or None if it does not serve it."""
        values, band_start, limit, exact, _closed = entry
        if exact:
            return Field(values, True, True)
        if start is None:
            return None
        # start's band, costs up to (1 + slack) d(start) + margin, lies within the cached
        # one: a cell c on such a path has d(c) + octile(c, band_start) <= that cost +
        # octile(start, band_start) (triangle inequality); allow for values' rounding
        d = float(values[start]) * (1.0 + 1e-6)
        wp = self.wp
        reach = K.heuristic(start // wp, start % wp, band_start // wp, band_start % wp, True)
        if (1.0 + BAND_SLACK) * d + BAND_MARGIN + reach + 1e-3 < limit:
            return Field(values, False, True)
        return None


def _exact_entry(dist: np.ndarray, values: np.ndarray) -> tuple:
    """The cache entry of an exact field: `dist` (float64) rounded into `values` to the
    nearest float32, as astype does."""
    values[:] = dist
    return (values, -1, math.inf, True, -1)


def geodesic_distances(
    free: np.ndarray,
    goal: Cell,
    allow_corner_cutting: bool = False,
    cost: np.ndarray | None = None,
    cost_weight: float = 0.0,
) -> np.ndarray:
    """(H, W) float64: the exact shortest-path cost in cells from every cell to `goal`
    over legal 8-connected moves (lengths 1 and sqrt 2, weighted by the traversal
    `cost` in percent with `cost_weight` as in `PreparedGrid`), +inf where unreachable."""
    g = PreparedGrid(free, allow_corner_cutting, cost)
    h, w = g.shape
    dist, _, _ = K.geodesic_distances(
        g.weighted(cost_weight), g.index(goal), np.zeros(1, dtype=np.uint8), -1, 1.0, 0.0
    )
    return dist.reshape(h + 2, w + 2)[1:-1, 1:-1].copy()
