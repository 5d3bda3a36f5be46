"""The grid model: occupancy -> free mask, inflation, the 8-connected move rule.

Conventions: every array is indexed (row, col), row 0 first; a cell is a
(row, col) tuple of ints. "free" arrays are bool (H, W), True = traversable.
Moves are 8-connected with cost 1 (straight) or sqrt(2) (diagonal). Without
corner cutting (the default, the Moving AI rule) a diagonal move also needs
both orthogonal side cells free.
"""

from __future__ import annotations

import math

import numpy as np

from ehaco_ros.core.params import InputError

SQRT2 = math.sqrt(2.0)
# The 8 moves as (d_row, d_col), straight moves first. The kernels use the same order.
MOVES = ((-1, 0), (1, 0), (0, -1), (0, 1), (-1, -1), (-1, 1), (1, -1), (1, 1))

Cell = tuple[int, int]


def free_from_occupancy(
    values: np.ndarray, occupied_threshold: int = 65, allow_unknown: bool = False
) -> np.ndarray:
    """Free mask from OccupancyGrid-style values (-1 unknown, 0..100 occupancy in %).

    A cell is free when 0 <= v < occupied_threshold, or v < 0 (unknown) and
    allow_unknown. Values above 100 are treated as occupied.

    Parameters
    ----------
    values : array_like of int, shape (H, W)
        Occupancy values, indexed (row, col).
    occupied_threshold : int, optional
        Percent; a value >= this is an obstacle. Default 65.
    allow_unknown : bool, optional
        Unknown cells are free. Default False.

    Returns
    -------
    ndarray of bool, shape (H, W)
        True = free.
    """
    v = np.asarray(values)
    free = (v >= 0) & (v < occupied_threshold)
    if allow_unknown:
        free |= v < 0
    return free


def disc_offsets(radius_cells: float) -> np.ndarray:
    """The cell offsets of a disc.

    Parameters
    ----------
    radius_cells : float
        Radius in cells (a point on the circle is inside, within 1e-9).

    Returns
    -------
    ndarray of int, shape (k, 2)
        (d_row, d_col) offsets whose centre distance is <= radius_cells, (0, 0)
        included.
    """
    r = int(math.floor(radius_cells))
    d = np.arange(-r, r + 1)
    dr, dc = np.meshgrid(d, d, indexing="ij")
    keep = dr * dr + dc * dc <= radius_cells * radius_cells + 1e-9
    return np.stack([dr[keep], dc[keep]], axis=1)


def _inflate_offsets(blocked: np.ndarray, radius_cells: float) -> np.ndarray:
    """`inflate` by OR-ing one shifted copy per disc offset: fast for small discs."""
    blocked = np.asarray(blocked, dtype=bool)
    if radius_cells <= 0 or not blocked.any():
        return blocked.copy()
    h, w = blocked.shape
    out = blocked.copy()
    for dr, dc in disc_offsets(radius_cells):
        if dr == 0 and dc == 0:
            continue
        # out[r+dr, c+dc] |= blocked[r, c]
        rs, re_ = max(0, -dr), min(h, h - dr)
        cs, ce = max(0, -dc), min(w, w - dc)
        if rs >= re_ or cs >= ce:
            continue
        out[rs + dr : re_ + dr, cs + dc : ce + dc] |= blocked[rs:re_, cs:ce]
    return out


# The kernel's distance table has r^2 + 2 entries and its int16 column distances
# stop at r + 1: up to 4096 cells (a 16 MB table) it is used.
INFLATE_KERNEL_REACH = 4096.0


def inflate(blocked: np.ndarray, radius_cells: float) -> np.ndarray:
    """Dilate a bool blocked mask by a disc of `radius_cells` (cell centres within the radius).

    A robot of radius r (in cells) whose centre is on a free cell of the result
    keeps at least r from every blocked cell centre. Small discs OR shifted
    copies; a disc of >= 16 cells (e.g. a 0.1 mm resolution map, or a large
    robot_radius) is computed exactly from the squared distance to the nearest
    blocked cell. Up to `INFLATE_KERNEL_REACH` cells that is the inflation cost's
    squared distance transform (`moves.distance_lookup`, O(H * W) whatever the
    radius, 3 bytes a cell: 0.11 s for r = 500 on 2000 x 2000 cells, where the
    column-offset loop took 7.6 s, docs/RELIABILITY.md); beyond, a vertical distance per column,
    then the minimum over the column offsets dc of V^2 + dc^2, in
    O(min(R, H, W) * H * W). The radius is clamped to the map diagonal first (a
    longer one reaches no further cell).

    Parameters
    ----------
    blocked : array_like of bool, shape (H, W)
        True = obstacle, indexed (row, col).
    radius_cells : float
        Radius in cells (map units / resolution); <= 0 returns a copy.

    Returns
    -------
    ndarray of bool, shape (H, W)
        True for every cell whose centre is within the radius of a blocked cell's
        centre, the blocked cells included.
    """
    blocked = np.asarray(blocked, dtype=bool)
    h, w = blocked.shape
    r = min(float(radius_cells), math.hypot(h, w))
    if r < 16.0 or not blocked.any():
        return _inflate_offsets(blocked, r)
    if r <= INFLATE_KERNEL_REACH:
        from ehaco_ros.core.moves import distance_lookup

        r2 = int(math.floor(r * r + 1e-9))  # the disc test: dr^2 + dc^2 <= r^2 + 1e-9
        within = np.ones(r2 + 2, dtype=np.uint8)  # the inflation cost's table type
        within[r2 + 1] = 0
        return distance_lookup(blocked.view(np.uint8), r2, within).view(bool)
    b = blocked.T if w > h else blocked  # the offset loop runs over the shorter axis
    hh, ww = b.shape
    big = hh + ww + 1  # "no blocked cell in this column": big^2 > H^2 + W^2 >= r^2
    dtype = np.int32 if 2 * big * big < 2**31 - 1 else np.int64  # V^2 + dc^2 must fit
    v = np.empty((hh, ww), dtype=dtype)  # |d_row| to the nearest blocked cell in the column
    v[0] = np.where(b[0], 0, big)
    for i in range(1, hh):
        v[i] = np.where(b[i], 0, np.minimum(v[i - 1] + 1, big))
    for i in range(hh - 2, -1, -1):
        np.minimum(v[i], v[i + 1] + 1, out=v[i])
    v2 = v * v
    d2 = v2.copy()  # min over the disc's offsets of d_row^2 + d_col^2 to a blocked cell
    limit = r * r + 1e-9  # the core's disc test: dr^2 + dc^2 <= r^2 + 1e-9
    for dc in range(1, min(int(math.floor(r)), ww - 1) + 1):
        if dc * dc > limit:
            break
        np.minimum(d2[:, dc:], v2[:, :-dc] + dc * dc, out=d2[:, dc:])
        np.minimum(d2[:, :-dc], v2[:, dc:] + dc * dc, out=d2[:, :-dc])
    out = d2 <= limit
    return out.T.copy() if w > h else out


# costmap_2d's inflation values (nav2_costmap_2d/cost_values.hpp) and its translation to
# OccupancyGrid percent when the costmap is published (Costmap2DPublisher).
_INSCRIBED_INFLATED_OBSTACLE = 253


def _percent_of_costmap_value(cost: np.ndarray) -> np.ndarray:
    """costmap_2d values 0..252 -> OccupancyGrid percent: 0 -> 0, else 1 + 97 (v - 1) / 251."""
    v = cost.astype(np.int64)
    return np.where(v > 0, 1 + (97 * (v - 1)) // 251, 0).astype(np.uint8)


def inflation_cost(
    blocked: np.ndarray,
    resolution: float,
    inscribed_radius: float,
    inflation_radius: float,
    cost_scaling_factor: float,
) -> np.ndarray:
    """Nav2's inflation layer as traversal cost, uint8 (H, W) percent 0..99.

    d is a cell's centre distance to the nearest `blocked` cell centre, in the map's
    unit (cells x `resolution`). As costmap_2d's InflationLayer: d <= inscribed_radius
    is inscribed (99 %, the published value of 253), inscribed_radius < d <=
    inflation_radius costs floor(252 e^(-cost_scaling_factor (d - inscribed_radius)))
    translated to percent as a published costmap does (1 + 97 (v - 1) / 251), and
    farther cells cost 0; blocked cells themselves get 0 (they are not traversable).
    So a trinary map inflated here and Nav2's published costmap of it give the same
    costs.

    Parameters
    ----------
    blocked : array_like of bool, shape (H, W)
        The obstacles to inflate, indexed (row, col).
    resolution : float
        Map units per cell (m/cell).
    inscribed_radius : float
        Map units (the robot radius).
    inflation_radius : float
        Map units; no cost beyond it.
    cost_scaling_factor : float
        1 / map unit.

    Returns
    -------
    ndarray of uint8, shape (H, W)
        Traversal cost in percent 0..99.
    """
    from ehaco_ros.core.moves import distance_lookup

    blocked = np.asarray(blocked, dtype=bool)
    h, w = blocked.shape
    reach = inflation_radius / resolution * (1.0 + 1e-6)  # float32 resolutions, see pipeline
    reach = min(reach, float(math.hypot(h, w)))  # a longer radius reaches no further cell
    if reach < 1.0 or not blocked.any():  # no cell centre is within reach of an obstacle
        return np.zeros(blocked.shape, dtype=np.uint8)
    # every squared cell distance within reach: not only the floor(reach)^2 square, also
    # the d2 up to reach^2 (18.3 cells at 0.55 m on a 0.03 m map: d2 up to 334, not 324)
    r2 = int(math.floor(reach * reach + 1e-9))
    # the cost of every squared distance d2 = 0 .. r2 the kernel can find, and 0 beyond
    d2 = np.arange(r2 + 2, dtype=np.float64)
    d = np.sqrt(d2) * resolution
    value = np.floor(
        (_INSCRIBED_INFLATED_OBSTACLE - 1) * np.exp(-cost_scaling_factor * (d - inscribed_radius))
    )
    table = _percent_of_costmap_value(np.clip(value, 0, _INSCRIBED_INFLATED_OBSTACLE - 1))
    table[d <= inscribed_radius * (1.0 + 1e-6)] = 99
    table[r2 + 1] = 0  # farther than inflation_radius: no cost
    table[0] = 0  # blocked cells are not traversable: no cost of their own
    return distance_lookup(blocked.view(np.uint8), r2, table)


def costmap_cost(values: np.ndarray, occupied_threshold: int) -> np.ndarray:
    """The traversal cost a costmap carries itself.

    Parameters
    ----------
    values : array_like of int, shape (H, W)
        OccupancyGrid values, indexed (row, col).
    occupied_threshold : int
        Percent; values >= this are obstacles.

    Returns
    -------
    ndarray of uint8, shape (H, W)
        Percent: the values 1..occupied_threshold - 1 (a Nav2 costmap's inflation),
        capped at 99; 0 for free, unknown and obstacle cells.
    """
    v = np.asarray(values)  # int8 on a message's grid: no wider temporaries on big maps
    keep = (v > 0) & (v < occupied_threshold)
    return np.where(keep, np.minimum(v, 99), 0).astype(np.uint8)


def in_bounds(shape: tuple[int, int], cell: Cell) -> bool:
    """Whether a (row, col) cell lies in a grid of `shape` (H, W).

    Parameters
    ----------
    shape : tuple of int
        The grid's (H, W), in cells.
    cell : tuple of int
        (row, col).

    Returns
    -------
    bool
        True if 0 <= row < H and 0 <= col < W.
    """
    return 0 <= cell[0] < shape[0] and 0 <= cell[1] < shape[1]


def is_legal_move(free: np.ndarray, a: Cell, b: Cell, allow_corner_cutting: bool = False) -> bool:
    """Whether one move from a to b is legal.

    Parameters
    ----------
    free : ndarray of bool, shape (H, W)
        True = traversable, indexed (row, col).
    a, b : tuple of int
        (row, col) cells.
    allow_corner_cutting : bool, optional
        Allow a diagonal move past a blocked side cell. Default False (the Moving AI
        rule: both orthogonal side cells must be free).

    Returns
    -------
    bool
        True if b is one 8-connected move from a, both on the map and free, under the
        corner rule.
    """
    dr, dc = b[0] - a[0], b[1] - a[1]
    if max(abs(dr), abs(dc)) != 1:
        return False
    if not (in_bounds(free.shape, a) and in_bounds(free.shape, b)):
        return False
    if not (free[a] and free[b]):
        return False
    if dr != 0 and dc != 0 and not allow_corner_cutting:
        return bool(free[a[0] + dr, a[1]] and free[a[0], a[1] + dc])
    return True


def cell_path_length(path: np.ndarray) -> float:
    """Length of a cell path (eq 7): 1 per straight move, sqrt(2) per diagonal move.

    Parameters
    ----------
    path : array_like of int, shape (n, 2)
        (row, col) cells, each step one 8-connected move (not checked).

    Returns
    -------
    float
        In cells (0 for fewer than two cells).
    """
    p = np.asarray(path, dtype=np.int64).reshape(-1, 2)
    if len(p) < 2:
        return 0.0
    d = np.abs(np.diff(p, axis=0))
    diag = np.count_nonzero((d[:, 0] == 1) & (d[:, 1] == 1))
    return float((len(d) - diag) + diag * SQRT2)


def path_problem(
    free: np.ndarray,
    path: np.ndarray,
    start: Cell,
    goal: Cell,
    allow_corner_cutting: bool = False,
) -> str | None:
    """What is wrong with a cell path, if anything.

    Parameters
    ----------
    free : ndarray of bool, shape (H, W)
        True = traversable, indexed (row, col).
    path : array_like of int, shape (n, 2)
        (row, col) cells.
    start, goal : tuple of int
        (row, col) cells the path must start and end at.
    allow_corner_cutting : bool, optional
        The move rule (see `is_legal_move`). Default False.

    Returns
    -------
    str or None
        None if `path` is a valid start -> goal path of free cells and legal moves,
        else the first problem (e.g. "step 3 (2, 2)->(3, 3) is not a legal move").
    """
    p = np.asarray(path, dtype=np.int64).reshape(-1, 2)
    if len(p) == 0:
        return "empty path"
    if tuple(p[0]) != tuple(start):
        return f"path starts at {tuple(p[0])}, not the start {tuple(start)}"
    if tuple(p[-1]) != tuple(goal):
        return f"path ends at {tuple(p[-1])}, not the goal {tuple(goal)}"
    for i in range(len(p)):
        if not in_bounds(free.shape, (int(p[i, 0]), int(p[i, 1]))) or not free[p[i, 0], p[i, 1]]:
            return f"path cell {i} {tuple(p[i])} is not free"
    for i in range(len(p) - 1):
        a, b = (int(p[i, 0]), int(p[i, 1])), (int(p[i + 1, 0]), int(p[i + 1, 1]))
        if not is_legal_move(free, a, b, allow_corner_cutting):
            return f"step {i} {a}->{b} is not a legal move"
    return None


def check_endpoints(free: np.ndarray, start: Cell, goal: Cell) -> None:
    """Check a map and a query before planning.

    Parameters
    ----------
    free : ndarray of bool, shape (H, W)
        True = traversable, indexed (row, col).
    start, goal : tuple of int
        (row, col) cells.

    Raises
    ------
    InputError
        One line: the map is not a non-empty 2-D grid, or the start or the goal is not
        a (row, col) pair, is off the map or is in an obstacle.
    """
    if free.ndim != 2 or free.shape[0] < 1 or free.shape[1] < 1:
        raise InputError(f"map must be a non-empty 2-D grid, got shape {free.shape}")
    for name, cell in (("start", start), ("goal", goal)):
        if len(cell) != 2:
            raise InputError(f"{name} must be a (row, col) cell, got {cell!r}")
        if not in_bounds(free.shape, cell):
            raise InputError(
                f"{name} (row {cell[0]}, col {cell[1]}) is outside the "
                f"{free.shape[0]}x{free.shape[1]} map"
            )
        if not free[cell]:
            raise InputError(f"{name} (row {cell[0]}, col {cell[1]}) is in an obstacle")
