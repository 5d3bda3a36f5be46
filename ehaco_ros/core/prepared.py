"""A free mask prepared once for planning: the kernels' padded layout, the legal-move
masks of the move rule, the traversal cost and its cache of geodesic fields
(`field.FieldCache`: the choice between the fill, the band and the sweep). The working
arrays its plans hand on are not kept here: they live in a `workspace.Workspace` owned
by whoever plans (the pipeline keeps one beside each prepared grid) and passed down.

Cells are (row, col). The padded layout (one blocked cell around the map, flattened
row-major) is described in core/moves.py; `to_index` and `to_cells` convert.
Preparing costs a few bytes per cell and one pass over the map, so a caller that plans
many times on one map (the node, a moving robot re-planning to the same goal) prepares
it once and passes the `PreparedGrid` to `colony.plan` instead of the bool mask.
"""

from __future__ import annotations

import math

import numpy as np

from ehaco_ros.core.field import Field, FieldCache, geodesic_distances
from ehaco_ros.core.grid import Cell
from ehaco_ros.core.moves import PaddedGrid, bfs_steps, legal_moves_into, pad
from ehaco_ros.core.params import InputError, cost_per_percent
from ehaco_ros.core.workspace import Workspace

PHEROMONE = "pheromone"  # a plan's float64 pheromone (given back reset, `colony._pheromone`)


def as_free(free: np.ndarray) -> np.ndarray:
    """`free` as a bool array, or InputError.

    Parameters
    ----------
    free : ndarray of bool, shape (H, W)
        True = traversable, indexed (row, col).

    Returns
    -------
    ndarray of bool, shape (H, W)
        `free` as np.asarray gives it (an array is not copied).

    Raises
    ------
    InputError
        If it is not a 2-D bool array.
    """
    f = np.asarray(free)
    if f.dtype != bool:
        raise InputError(f"free mask must be a bool array, got dtype {f.dtype}")
    if f.ndim != 2:
        raise InputError(f"free mask must be 2-D, got shape {f.shape}")
    return f


def to_index(cell: Cell, w: int) -> int:
    """(row, col) -> padded flat index on a map of width w.

    Parameters
    ----------
    cell : tuple of int
        (row, col) cell on the map.
    w : int
        The map's width W in cells (not padded).

    Returns
    -------
    int
        (row + 1) * (w + 2) + col + 1.
    """
    return (int(cell[0]) + 1) * (w + 2) + (int(cell[1]) + 1)


def to_cells(idx: np.ndarray, w: int) -> np.ndarray:
    """Padded flat indices -> (n, 2) int64 (row, col).

    Parameters
    ----------
    idx : ndarray of int, shape (n,)
        Padded flat indices.
    w : int
        The map's width W in cells (not padded).

    Returns
    -------
    ndarray of int64, shape (n, 2)
        (row, col) per index.
    """
    idx = np.asarray(idx, dtype=np.int64)
    wp = w + 2
    return np.stack([idx // wp - 1, idx % wp - 1], axis=1)


MAX_COST = 99  # percent: a traversal cost c = p / 100 stays below 1 (100 is lethal)


def check_cost(cost: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """`cost` as uint8 (H, W) traversal costs in percent (integers 0..99), or InputError.

    Parameters
    ----------
    cost : ndarray of int, shape (H, W)
        Traversal cost per cell in percent, indexed (row, col).
    shape : tuple of int
        The map's (H, W).

    Returns
    -------
    ndarray of uint8, shape (H, W)
        The costs (no copy if already uint8).

    Raises
    ------
    InputError
        On another shape, a non-integer dtype or a value outside 0..99.
    """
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
    length x (1 + w x the mean c of a move's two cells) per move (see `moves.PaddedGrid`);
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
        legal_moves_into(self.free_p, self.wp, self.allow_corner_cutting, self.lmask)
        self.free_count = int(np.count_nonzero(self.free))
        self.cost: np.ndarray | None = None  # (H, W) uint8 view of cost_p
        self.cost_p = np.empty(0, dtype=np.uint8)
        if cost is not None:
            cp = np.zeros((h + 2, w + 2), dtype=np.uint8)
            cp[1:-1, 1:-1] = check_cost(cost, self.shape)
            self.cost_p = cp.ravel()
            self.cost = cp[1:-1, 1:-1]
        self.grid = PaddedGrid(self.free_p, self.lmask, int(self.wp), np.empty(0, np.uint8), 0.0)
        self.fields = FieldCache(self.cells)  # geodesic fields per (goal, weight)

    def weighted(self, cost_weight: float) -> PaddedGrid:
        """The kernels' view of this grid for plans with `cost_weight` (the unweighted
        `grid` when the weight is 0 or there is no traversal cost).

        Parameters
        ----------
        cost_weight : float
            The move-cost weight w >= 0 (`ColonyParams.cost_weight`).

        Returns
        -------
        PaddedGrid
            The padded layout with the traversal cost (percent, uint8) and hw, or the
            unweighted `grid`.
        """
        if cost_weight == 0.0 or self.cost is None:
            return self.grid
        # the mean of the move's two cells: hw x (p_u + p_v), half the per-cell scaling
        return self.grid._replace(cost=self.cost_p, hw=cost_per_percent(cost_weight) / 2.0)

    @property
    def cells(self) -> int:
        """Cells of the padded layout (the length of every per-cell kernel array)."""
        return int(self.free_p.shape[0])

    def index(self, cell: Cell) -> int:
        """The padded flat index of a (row, col) cell of this grid (`to_index`).

        Parameters
        ----------
        cell : tuple of int
            (row, col) cell on the map.

        Returns
        -------
        int
            (row + 1) * (W + 2) + col + 1.
        """
        return to_index(cell, self.shape[1])

    def geodesic_field(
        self,
        goal: int,
        stop: np.ndarray | None = None,
        start: int | None = None,
        cost_weight: float = 0.0,
        workspace: Workspace | None = None,
    ) -> np.ndarray | None:
        """`field(...).values` (None if the field was stopped): d(c, goal) per padded cell,
        float32, exact or, on large grids away from near-optimal paths from `start`, a
        lower bound (see `field`).

        Parameters
        ----------
        goal : int
            Padded flat index of the goal.
        stop : ndarray of uint8, shape (1,), or None, optional
            The stop flag (non-zero = stop); None (default) = never stopped.
        start : int or None, optional
            Padded flat index of the plan's start, for a band field on a large grid; None
            (default) = the exact field.
        cost_weight : float, optional
            The move-cost weight w >= 0 (`ColonyParams.cost_weight`); default 0 (lengths).
        workspace : Workspace or None, optional
            Lends the field's arrays (see `field`); None (default): new ones.

        Returns
        -------
        ndarray of float32, shape (cells,), or None
            The cost to the goal per padded cell, in cells of length; +inf where blocked or
            unreachable.
        """
        f = self.field(goal, stop, start, cost_weight, workspace)
        return None if f is None else f.values

    def field(
        self,
        goal: int,
        stop: np.ndarray | None = None,
        start: int | None = None,
        cost_weight: float = 0.0,
        workspace: Workspace | None = None,
    ) -> Field | None:
        """The geodesic field of `goal` (a padded index) on this grid, exact or a band
        field for `start`, from this grid's cache (`FieldCache.field`), computed in the
        arrays `workspace` lends (its float64 scratch goes back to it for the next field).

        Parameters
        ----------
        goal : int
            Padded flat index of the goal.
        stop : ndarray of uint8, shape (1,), or None, optional
            The stop flag (non-zero = stop); None (default) = never stopped.
        start : int or None, optional
            Padded flat index of the plan's start, for a band field on a large grid; None
            (default) = the exact field.
        cost_weight : float, optional
            The move-cost weight w >= 0 (`ColonyParams.cost_weight`); default 0 (lengths).
        workspace : Workspace or None, optional
            The planner's working arrays for this grid (`Workspace.serves` it); None
            (default): new arrays for this call (a caller that computes one field).

        Returns
        -------
        Field or None
            The field, or None if `stop` was raised first.
        """
        arrays = workspace_for(self, workspace)
        return self.fields.field(self.weighted(cost_weight), goal, stop, start, arrays)


def workspace_for(grid: PreparedGrid, workspace: Workspace | None) -> Workspace:
    """The working arrays a call on `grid` uses: `workspace`, checked to serve it, or a new
    one for a caller that passes none (it plans once).

    Parameters
    ----------
    grid : PreparedGrid
        The grid the call runs on.
    workspace : Workspace or None
        The caller's (`Workspace(grid.free_p)`, kept between its plans), or None.

    Returns
    -------
    Workspace
        `workspace`, or a new empty one.

    Raises
    ------
    InputError
        If `workspace` was made for another grid (its arrays have another grid's size and
        free cells).
    """
    if workspace is None:
        return Workspace(grid.free_p)
    if not workspace.serves(grid.free_p):
        raise InputError(
            "the workspace was made for another grid: keep one Workspace(grid.free_p) per "
            "PreparedGrid"
        )
    return workspace


def distance_map(
    free: np.ndarray,
    goal: Cell,
    allow_corner_cutting: bool = False,
    cost: np.ndarray | None = None,
    cost_weight: float = 0.0,
) -> np.ndarray:
    """(H, W) float64: the exact shortest-path cost in cells from every cell to `goal`
    over legal 8-connected moves (lengths 1 and sqrt 2, weighted by the traversal
    `cost` in percent with `cost_weight` as in `PreparedGrid`), +inf where unreachable.

    Parameters
    ----------
    free : ndarray of bool, shape (H, W)
        True = traversable, indexed (row, col).
    goal : tuple of int
        (row, col) cell.
    allow_corner_cutting : bool, optional
        The move rule. Default False (the Moving AI rule).
    cost : ndarray of int, shape (H, W), optional
        Traversal cost per cell in percent 0..99; None (default) = none.
    cost_weight : float, optional
        The move-cost weight w >= 0; default 0 (lengths).

    Returns
    -------
    ndarray of float64, shape (H, W)
        The cost to `goal` per (row, col) cell, in cells of length.
    """
    g = PreparedGrid(free, allow_corner_cutting, cost)
    h, w = g.shape
    dist, _, _ = geodesic_distances(
        g.weighted(cost_weight), g.index(goal), np.zeros(1, dtype=np.uint8), -1, 1.0, 0.0
    )
    return dist.reshape(h + 2, w + 2)[1:-1, 1:-1].copy()


def reachable(free: np.ndarray, start: Cell, allow_corner_cutting: bool = False) -> np.ndarray:
    """The cells reachable from a start by legal moves.

    Parameters
    ----------
    free : ndarray of bool, shape (H, W)
        True = traversable, indexed (row, col).
    start : tuple of int
        (row, col) cell.
    allow_corner_cutting : bool, optional
        The move rule. Default False (the Moving AI rule).

    Returns
    -------
    ndarray of bool, shape (H, W)
        True for every cell a path from `start` can reach, `start` included; all False
        if `start` is off the map or blocked.
    """
    f = as_free(free)
    h, w = f.shape
    if not (0 <= start[0] < h and 0 <= start[1] < w) or not f[start]:
        return np.zeros_like(f)
    d = bfs_steps(pad(f), w + 2, to_index(start, w), allow_corner_cutting)
    return (d.reshape(h + 2, w + 2)[1:-1, 1:-1] >= 0).copy()


def nearest_free(mask: np.ndarray, cell: Cell, radius_cells: float) -> Cell | None:
    """The True cell of a mask nearest to a cell, within a radius.

    Parameters
    ----------
    mask : ndarray of bool, shape (H, W)
        Candidate cells, indexed (row, col) (e.g. `reachable(...)`).
    cell : tuple of int
        (row, col); may lie outside the mask.
    radius_cells : float
        The largest Euclidean centre distance, in cells.

    Returns
    -------
    tuple of int or None
        The nearest True (row, col) cell (ties go to the lowest (row, col)), or None if
        none is within the radius.
    """
    h, w = mask.shape
    r = int(math.floor(max(radius_cells, 0.0)))
    r0, r1 = max(0, cell[0] - r), min(h, cell[0] + r + 1)
    c0, c1 = max(0, cell[1] - r), min(w, cell[1] + r + 1)
    if r0 >= r1 or c0 >= c1:
        return None
    rows, cols = np.nonzero(mask[r0:r1, c0:c1])
    if len(rows) == 0:
        return None
    rows = rows + r0
    cols = cols + c0
    d2 = (rows - cell[0]) ** 2 + (cols - cell[1]) ** 2
    ok = d2 <= radius_cells * radius_cells + 1e-9
    if not ok.any():
        return None
    i = np.flatnonzero(ok)[np.argmin(d2[ok])]
    return int(rows[i]), int(cols[i])
