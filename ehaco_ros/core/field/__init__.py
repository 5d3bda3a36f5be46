"""The geodesic field d(c, goal) of eq (9) and the plain heuristic fields of eq (8):
the exact bucket fill (`geodesic_fill`), the band (`geodesic_band`, exact where a walk
from the start can go) and the sweep (`geodesic_sweep`, exact everywhere), on the padded
layout of core/moves.py. Distances are in cells (weighted by the traversal cost).

The kernels live beside this module's Python: `fill` (the exact bucket fill and the
heuristic field), `band` and `sweep`. This module chooses between them and caches the
fields per goal.
"""

from __future__ import annotations

import math
import threading
import time
from collections import OrderedDict
from typing import NamedTuple, Protocol

import numpy as np

from ehaco_ros.core.field.band import geodesic_band
from ehaco_ros.core.field.fill import (
    bounded_values,
    geodesic_distances,
    geodesic_fill,
    heuristic_field,
)
from ehaco_ros.core.field.sweep import geodesic_sweep
from ehaco_ros.core.moves import PaddedGrid, heuristic, legal_moves_into, pad

__all__ = [
    "ArrayStore",
    "Field",
    "FieldCache",
    "geodesic_band",
    "geodesic_distances",
    "geodesic_fill",
    "geodesic_sweep",
    "heuristic_field",
    "warm",
]

# --- the field's Python: which kernel computes a field, and the cache of fields

# Geodesic fields kept per prepared grid (one per goal; 4 bytes per cell each).
FIELD_CACHE_SIZE = 2
# Grids larger than this (a 2000 x 2000 map, where a full field takes about half a second)
# compute band fields for a start (`geodesic_band`): exact on every cell that a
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
BAND_SLACK = 0.0
BAND_MARGIN = 16.0
# A band search that would close more than this share of the grid's cells gives up, and
# the exact field is swept instead (`geodesic_sweep`): a closed cell costs about
# 100 ns on a 16 M-cell map, a sweep of a row about 10 ns a cell, and such maps settle in
# 2-4 passes (benchmarks/field.py: the band closes 5 % of the open map, 53 % of the wall
# map, where the sweep takes a third of the band's time).
BAND_MAX_CLOSED_SHARE = 0.1
# ... a share counted as of at least this many cells: on a smaller grid (a 2000 x 2000
# map) the band gives up after 1 M cells (about 0.1 s of band search), not 10 % of its
# own: there a sweep of the whole grid often costs more than that. On obstacles.py's
# 4 M-cell maps (20 % obstacles, Nav2's costmap parameters; benchmarks/plan_profile.py
# --pairs 100) 8 of 100 bands gave up at 10 % (156-319 ms a plan); counted so, 6 of them
# complete at 10.5-22 % of the cells (46-184 ms a plan) and 2 still give up, for winding.
# A band that would close half such a grid (field.py's wall at --side 2000) now gives up
# later: medians 0.156 -> 0.196 s a plan. 16 M-cell grids keep 10 % of their own cells.
BAND_SHARE_MIN_CELLS = 10_000_000
# ... and sooner where the paths wind (`geodesic_band`'s max_rise): once it has closed
# BAND_RISE_FROM cells, when its bucket has risen above the octile distance by more than
# BAND_MAX_RISE x sqrt(cells closed). On 16 M-cell maps with start and goal in opposite
# corners (benchmarks/field.py) the rise per sqrt(closed) was 0.14 on the open map, 0.20
# on the wall map, 0.56 on the open-plan one and 0.73-2.1 on rooms, walls with gaps and
# the maze, all but the open map beyond the closed share above (46-92 % of the cells);
# on the 4 M-cell obstacle maps of benchmarks/obstacles.py (50 pairs > 3 m apart) at
# most 0.31 once 2^18 cells were closed. The maze's band then gives up after 0.03 s
# instead of 0.15-0.22 s.
BAND_MAX_RISE = 0.5
BAND_RISE_FROM = 1 << 18
# Row sweeps after which `geodesic_sweep` gives up and the field is filled exactly
# (`geodesic_fill`), as many as this many passes over the grid's rows
SWEEP_MAX_PASSES = 6
# ... or sooner, when its first pass each way reached less than this share of the cells
# with a legal move (a maze, rooms): the fill then costs less than the sweeps still to
# come (benchmarks/field.py). The sweeps test it while those passes run, too, on the rows
# swept so far, once they are SWEEP_MIN_ROWS_SHARE of the grid's rows: the first rows
# may hold only the goal's room (on benchmarks/field.py's open-plan map a test from 16
# rows on gives up, from 64 on lets the sweeps settle); from 500 rows on, the sweeps give
# up on the maze and the rooms in 0.025 s instead of 0.14 s (CPU, the whole two passes).
SWEEP_MIN_REACHED_SHARE = 0.5
SWEEP_MIN_ROWS_SHARE = 0.125
# The start of a cache entry's band that is a bounded fill's ball around the goal: exact
# on every cell that costs less than the entry's limit (after sweeps that do not settle)
BALL = -2


_warm = threading.Event()


def warm() -> float:
    """Compile (or load from numba's cache) the field's kernels on a tiny grid, with and
    without a traversal cost, once per process; returns seconds taken. A FieldCache of a
    grid that will compute band fields calls it when it is made (on the node's map
    worker), so that no plan's time budget pays for the band and the sweep.

    Returns
    -------
    float
        Seconds taken (0 or so after the first call).
    """
    t0 = time.perf_counter()
    if _warm.is_set():
        return time.perf_counter() - t0
    free_p = pad(np.ones((3, 3), dtype=bool))
    n, wp, stop = free_p.shape[0], 5, np.zeros(1, dtype=np.uint8)
    lmask = np.empty(n, dtype=np.uint8)
    legal_moves_into(free_p, wp, False, lmask)
    grid = PaddedGrid(free_p, lmask, wp, np.zeros(n, np.uint8), 0.0)
    for hw in (0.0, 0.01):
        out = np.empty(n, dtype=np.float32)
        g = grid._replace(hw=hw)
        dist = np.empty(n)
        geodesic_fill(dist, g, 6, stop, -1, 1.0, 0.0)
        bounded_values(dist, out, g, 6, 1.0)
        geodesic_band(
            np.empty(n), out, g, 6, 18, stop, BAND_SLACK, BAND_MARGIN, n, False, BAND_MAX_RISE, 1
        )
        geodesic_sweep(np.empty(n), g, 6, stop, n, SWEEP_MIN_REACHED_SHARE, 1)
    heuristic_field(n, wp, 6, True)
    _warm.set()
    return time.perf_counter() - t0


class Field(NamedTuple):
    """A geodesic field (`FieldCache.field`, `PreparedGrid.field`) and how much of it is exact.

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


class ArrayStore(Protocol):
    """Where a field's per-cell arrays come from and go back to (the planner's
    `workspace.Workspace`), with what each holds (`holds`: +inf on every cell for a
    scratch that a band search left clean, None if not known)."""

    def take_array(self, name: str, dtype: type) -> np.ndarray:
        """The array kept under `name`, once, or a new one (contents undefined).

        Parameters
        ----------
        name : str
            The array's name (FIELD_SCRATCH, FIELD_VALUES).
        dtype : type
            Its dtype (np.float64 for the scratch, np.float32 for the values).

        Returns
        -------
        ndarray, shape (n,)
            One entry per padded cell.
        """
        ...

    def take_filled(self, name: str, dtype: type) -> tuple[np.ndarray, float | None]:
        """`take_array`, and the value the array holds on every free cell.

        Parameters
        ----------
        name : str
            The array's name.
        dtype : type
            Its dtype.

        Returns
        -------
        tuple of (ndarray, float or None)
            The array (one entry per padded cell) and the value it holds on every free
            cell (+inf for a clean scratch), None if not known.
        """
        ...

    def keep_array(
        self, name: str, array: np.ndarray, replace: bool = True, holds: float | None = None
    ) -> None:
        """Give an array back for the next `take_array(name, ...)`.

        Parameters
        ----------
        name : str
            The array's name.
        array : ndarray, shape (n,)
            One entry per padded cell.
        replace : bool, optional
            Replace an array kept under `name` (default True); if False, keep it only if
            none is kept there.
        holds : float or None, optional
            The value it holds on every free cell, None (default) if not known.
        """
        ...


class FieldCache:
    """The geodesic fields of one prepared grid, per (goal, weight): the choice between
    the exact fill, the band and the sweep (`field`), and at most FIELD_CACHE_SIZE fields
    kept. Thread-safe. A grid of more than BOUNDED_FIELD_CELLS cells (`cells`) compiles
    the field's kernels when its cache is made (`warm`).

    Without `start`, or on grids of at most BOUNDED_FIELD_CELLS cells, `field` is
    exact everywhere (`geodesic_fill`, a bucket Dijkstra). On larger grids,
    with `start` given, it is a band field (`geodesic_band`, A* from the goal
    towards the start): exact at the start and on every cell of every path from the
    start costing at most (1 + BAND_SLACK) x the optimum + BAND_MARGIN (every cell an
    ant on a near-optimal path reads), a lower bound elsewhere; `exact` is False then
    (True if the search reached every cell it could, e.g. an unreachable start) and
    `exact_at_start` True. A cached band field serves a later start only if that
    start's band lies within it (a robot moving along its path); otherwise the field
    is computed again for the new start. A band search that would close more than
    BAND_MAX_CLOSED_SHARE of the cells (of BAND_SHARE_MIN_CELLS on a smaller grid), or
    whose paths wind (once it has closed BAND_RISE_FROM cells, its bucket rose above
    the octile distance by more than BAND_MAX_RISE x sqrt(cells closed)), stops, and
    the exact field is swept instead (`geodesic_sweep`; the same values as
    `geodesic_fill`), unless the sweeps
    would not settle soon (their first pass each way reached less than
    SWEEP_MIN_REACHED_SHARE of the cells with a legal move, also on the first
    SWEEP_MIN_ROWS_SHARE of the rows, or SWEEP_MAX_PASSES passes did not settle): then
    the field is filled (`geodesic_fill`) as far as the band's bound, (1 + BAND_SLACK)
    x the start's cost + BAND_MARGIN (`bounded_values`: exact on every cell that costs
    less, which holds every cell of such a path from the start, a lower bound
    elsewhere; `exact` False, unless the fill ran out of cells first). A later start
    is served by such a field if its own bound lies below the fill's limit.
    """

    def __init__(self, cells: int) -> None:
        if cells > BOUNDED_FIELD_CELLS:
            warm()
        self.computations = 0  # geodesic fields computed (not served from the cache)
        # (goal, hw) -> (values, start of a band field, -1 or BALL, its limit, exact
        # everywhere, cells the band's search or the bounded fill closed (-1 for a full
        # field))
        self.entries: OrderedDict[tuple[int, float], tuple] = OrderedDict()
        self._lock = threading.Lock()

    def field(
        self,
        grid: PaddedGrid,
        goal: int,
        stop: np.ndarray | None,
        start: int | None,
        arrays: ArrayStore,
    ) -> Field | None:
        """The geodesic field of `goal` (a padded index) on `grid` (the kernels' view of a
        prepared grid, weighted or not: `PreparedGrid.weighted`): d(c, goal), the
        cheapest cost from every padded cell c to the goal under the grid's move rule,
        eq (8)/(9)'s d read geodesically; a `Field`. Cached per (goal, grid.hw); None if
        `stop[0]` was raised before the field was complete (nothing is cached then).
        `arrays` lends the per-cell arrays the field is computed in (`ArrayStore`).

        Parameters
        ----------
        grid : PaddedGrid
            The kernels' view of the prepared grid (weighted or not).
        goal : int
            Padded flat index of the goal.
        stop : ndarray of uint8, shape (1,), or None
            The stop flag (non-zero = stop); None = never stopped.
        start : int or None
            Padded flat index of the start, for a band field on a large grid; None = exact.
        arrays : ArrayStore
            Lends the float64 scratch and the float32 values (a `Workspace`).

        Returns
        -------
        Field or None
            The field (float32 values per padded cell, in cells of length), or None if stopped.
        """
        band = start is not None and grid.lmask.shape[0] > BOUNDED_FIELD_CELLS
        key = (goal, grid.hw)
        with self._lock:
            hit = self.entries.get(key)
            if hit is not None:
                served = _serve(hit, start if band else None, grid.wp)
                if served is not None:
                    self.entries.move_to_end(key)
                    return served
        flag = stop if stop is not None else np.zeros(1, dtype=np.uint8)
        dist, holds = arrays.take_filled(FIELD_SCRATCH, np.float64)
        values = arrays.take_array(FIELD_VALUES, np.float32)
        clean = False  # whether dist is left +inf on every cell (by a band search)
        try:
            if band:
                complete, entry, clean = _band_or_sweep(
                    dist, values, grid, goal, start, flag, holds == math.inf
                )
            else:
                complete, _ = geodesic_fill(dist, grid, goal, flag, -1, 1.0, 0.0)
                entry = _exact_entry(dist, values) if complete else None
        finally:
            # scratch: kept for the next field
            arrays.keep_array(FIELD_SCRATCH, dist, False, math.inf if clean else None)
        if not complete:
            arrays.keep_array(FIELD_VALUES, values, replace=False)  # unused: serves the next
            return None
        with self._lock:
            self.computations += 1
            self.entries[key] = entry
            while len(self.entries) > FIELD_CACHE_SIZE:
                self.entries.popitem(last=False)
        return Field(values, entry[3], True)


def _band_or_sweep(
    dist: np.ndarray,
    values: np.ndarray,
    grid: PaddedGrid,
    goal: int,
    start: int,
    flag: np.ndarray,
    clean: bool,
) -> tuple[bool, tuple, bool]:
    """(completed, cache entry, whether `dist` is left +inf on every cell) of `field`'s
    band field, or, where the band would close too much of the grid, of the exact field
    swept, or, where the sweeps would not settle soon, of the fill as far as the band's
    bound (the entry None if not completed); `clean`: `dist` is +inf on every cell now."""
    n = grid.lmask.shape[0]
    most = int(BAND_MAX_CLOSED_SHARE * max(n, BAND_SHARE_MIN_CELLS))
    complete, limit, exact, closed = geodesic_band(
        dist,
        values,
        grid,
        goal,
        start,
        flag,
        BAND_SLACK,
        BAND_MARGIN,
        most,
        clean,
        BAND_MAX_RISE,
        BAND_RISE_FROM,
    )
    if closed < 0:  # gave up
        rows = n // grid.wp
        complete, settled, _swept = geodesic_sweep(
            dist,
            grid,
            goal,
            flag,
            SWEEP_MAX_PASSES * rows,
            SWEEP_MIN_REACHED_SHARE,
            int(SWEEP_MIN_ROWS_SHARE * rows),
        )
        if complete and not settled:  # a maze, rooms: the fill, as far as the band's bound
            complete, limit = geodesic_fill(
                dist, grid, goal, flag, start, 1.0 + BAND_SLACK, BAND_MARGIN
            )
            if complete and limit < math.inf:
                closed = bounded_values(dist, values, grid, goal, limit)
                return True, (values, BALL, limit, False, closed), False
        return complete, (_exact_entry(dist, values) if complete else None), False
    left_clean = complete and closed >= 0
    return complete, (values, start, limit, bool(exact), int(closed)), left_clean


def _serve(entry: tuple, start: int | None, wp: int) -> Field | None:
    """The cached `entry` as the field for `start` (None: an exact field is asked
    for), or None if it does not serve it."""
    values, band_start, limit, exact, _closed = entry
    if exact:
        return Field(values, True, True)
    if start is None:
        return None
    # start's band, costs up to (1 + slack) d(start) + margin, lies within the cached
    # one: a cell c on such a path has d(c) + octile(c, band_start) <= that cost +
    # octile(start, band_start) (triangle inequality), d(c) <= that cost for a bounded
    # fill's ball; allow for values' rounding
    d = float(values[start]) * (1.0 + 1e-6)
    if band_start == BALL:  # exact on every cell that costs less than the limit
        reach = 0.0
    else:
        reach = heuristic(start // wp, start % wp, band_start // wp, band_start % wp, True)
    if (1.0 + BAND_SLACK) * d + BAND_MARGIN + reach + 1e-3 < limit:
        return Field(values, False, True)
    return None


def _exact_entry(dist: np.ndarray, values: np.ndarray) -> tuple:
    """The cache entry of an exact field: `dist` (float64) rounded into `values` to the
    nearest float32, as astype does."""
    values[:] = dist
    return (values, -1, math.inf, True, -1)
