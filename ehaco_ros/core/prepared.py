"""A free mask prepared once for planning: the kernels' padded layout, the legal-move
masks of the move rule and a small cache of geodesic distance fields.

Cells are (row, col). The padded layout (one blocked cell around the map, flattened
row-major) is described in core/kernels.py; `to_index` and `to_cells` convert.
Preparing costs a few bytes per cell and one pass over the map, so a caller that plans
many times on one map (the node, a moving robot re-planning to the same goal) prepares
it once and passes the `PreparedGrid` to `colony.plan` instead of the bool mask.
"""

from __future__ import annotations

import threading
from collections import OrderedDict

import numpy as np

from ehaco_ros.core import kernels as K
from ehaco_ros.core.grid import Cell
from ehaco_ros.core.params import InputError

# Geodesic fields kept per prepared grid (one per goal; 4 bytes per cell each).
FIELD_CACHE_SIZE = 2
# Grids larger than this (a 2000 x 2000 map, where a full field takes about half a second)
# compute bounded geodesic fields: to BOUND_FACTOR x d(start) + BOUND_MARGIN cells from the
# goal.
BOUNDED_FIELD_CELLS = 4_000_000
BOUND_FACTOR = 1.5
BOUND_MARGIN = 64.0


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
        # a numpy copy: numpy backs large arrays with huge pages, numba does not (the
        # kernels' random reads of a large map then miss the TLB far less often)
        self.lmask = np.empty(self.free_p.shape[0], dtype=np.uint8)
        self.lmask[:] = K.legal_moves(self.free_p, self.wp, self.allow_corner_cutting)
        self.free_count = int(np.count_nonzero(self.free))
        self.cost: np.ndarray | None = None  # (H, W) uint8 view of cost_p
        self.cost_p = np.empty(0, dtype=np.uint8)
        if cost is not None:
            cp = np.zeros((h + 2, w + 2), dtype=np.uint8)
            cp[1:-1, 1:-1] = check_cost(cost, self.shape)
            self.cost_p = cp.ravel()
            self.cost = cp[1:-1, 1:-1]
        self.grid = K.Grid(self.free_p, self.lmask, int(self.wp), np.empty(0, np.uint8), 0.0)
        self.field_computations = 0  # geodesic fields computed (not served from the cache)
        self._fields: OrderedDict[tuple[int, float], tuple[np.ndarray, float]] = OrderedDict()
        self._lock = threading.Lock()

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
        self, goal: int, stop: np.ndarray | None = None, start: int | None = None,
        cost_weight: float = 0.0,
    ) -> np.ndarray | None:  # fmt: skip
        """d(c, goal) for every padded cell c: the exact shortest-path cost in cells
        under this grid's move rule (float32, +inf where unreachable), eq (8)/(9)'s d
        read geodesically; with a `cost_weight` > 0 it is the cheapest weighted cost
        (`weighted`). `goal` is a padded index. Cached per (goal, weight); None if
        `stop[0]` was raised before the field was complete (nothing is cached then).

        On grids of more than BOUNDED_FIELD_CELLS cells, with `start` given, the field is
        bounded: computed outward from the goal only to BOUND_FACTOR x d(start) +
        BOUND_MARGIN cells, +inf beyond (cells no near-shortest path enters). A cached
        bounded field serves a later start only if that start lies within its bound.
        """
        bounded = start is not None and self.cells > BOUNDED_FIELD_CELLS
        grid = self.weighted(cost_weight)
        key = (goal, grid.hw)
        with self._lock:
            hit = self._fields.get(key)
            if hit is not None:
                f, limit = hit
                if not bounded or f[start] * BOUND_FACTOR + BOUND_MARGIN <= limit:
                    self._fields.move_to_end(key)
                    return f
        flag = stop if stop is not None else np.zeros(1, dtype=np.uint8)
        until = start if bounded else -1
        # a numpy allocation, not a numba one: numpy backs large arrays with huge pages
        dist = np.empty(self.cells, dtype=np.float64)
        complete, limit = K.geodesic_fill(dist, grid, goal, flag, until, BOUND_FACTOR, BOUND_MARGIN)
        if not complete:
            return None
        field = dist.astype(np.float32)
        del dist
        with self._lock:
            self.field_computations += 1
            self._fields[key] = (field, limit)
            while len(self._fields) > FIELD_CACHE_SIZE:
                self._fields.popitem(last=False)
        return field


def geodesic_distances(
    free: np.ndarray, goal: Cell, allow_corner_cutting: bool = False,
    cost: np.ndarray | None = None, cost_weight: float = 0.0,
) -> np.ndarray:  # fmt: skip
    """(H, W) float64: the exact shortest-path cost in cells from every cell to `goal`
    over legal 8-connected moves (lengths 1 and sqrt 2, weighted by the traversal
    `cost` in percent with `cost_weight` as in `PreparedGrid`), +inf where unreachable."""
    g = PreparedGrid(free, allow_corner_cutting, cost)
    h, w = g.shape
    dist, _, _ = K.geodesic_distances(
        g.weighted(cost_weight), g.index(goal), np.zeros(1, dtype=np.uint8), -1, 1.0, 0.0
    )
    return dist.reshape(h + 2, w + 2)[1:-1, 1:-1].copy()
