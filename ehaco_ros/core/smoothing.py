"""Any-angle smoothing of a cell path: conservative line of sight, greedy shortcuts, resampling.

Conventions (as the rest of the core): cells are (row, col), row 0 is the first
array row, and a point (r, c) in *cell coordinates* is the centre of cell
(r, c) when r and c are integers, so cell (r, c) covers [r - 0.5, r + 0.5] x
[c - 0.5, c + 0.5]. `free` is a bool (H, W) mask, True = traversable.

Line of sight is *supercover and conservative*: the segment between two cell
centres is clear only if every cell whose closed square it touches is free,
including the cells it merely grazes at a corner. A diagonal segment through a
grid corner therefore needs all four cells around that corner, the same rule as
the planner's "no corner cutting" move model, so a shortcut never squeezes
between two diagonally touching obstacles.

With a traversal cost (percent per cell, see moves.PaddedGrid) a segment costs the line
integral of 1 + cost_weight x c along it: its length inside each cell times
1 + cost_weight x c of that cell. A grid move runs half in each of its two cells, so
this is exactly the planner's move cost, and a shortcut is taken only if its integral
is no more than the cost of the grid path it replaces.

The smoothing's numba kernels live here, beside the Python that calls them.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from ehaco_ros.core.jit import JIT
from ehaco_ros.core.params import cost_per_percent

# Paths longer than this (cells) take `_smooth_indices`' test of clear boxes: on shorter
# ones, building its table costs more than walking the segments.
FAST_PATH_CELLS = 256


@nb.njit(**JIT)
def _los(free: np.ndarray, r0: int, c0: int, r1: int, c1: int) -> bool:
    """Exact supercover test between the centres of (r0, c0) and (r1, c1).

    Works in doubled integer coordinates, where centres are odd and cell edges
    even, so every comparison is exact: cell (r, c) is [2r, 2r+2] x [2c, 2c+2]
    and the segment runs from (2r0+1, 2c0+1) to (2r1+1, 2c1+1).
    """
    h, w = free.shape
    if not (0 <= r0 < h and 0 <= c0 < w and 0 <= r1 < h and 0 <= c1 < w):
        return False
    if r0 > r1:  # walk rows upward: dy >= 0
        r0, r1 = r1, r0
        c0, c1 = c1, c0
    y0 = 2 * r0 + 1
    x0 = 2 * c0 + 1
    dy = 2 * (r1 - r0)
    dx = 2 * (c1 - c0)
    if dy == 0:
        lo, hi = min(c0, c1), max(c0, c1)
        for c in range(lo, hi + 1):
            if not free[r0, c]:
                return False
        return True
    cmin, cmax = min(c0, c1), max(c0, c1)
    y_end = y0 + dy
    for r in range(r0, r1 + 1):
        ya = max(2 * r, y0)
        yb = min(2 * r + 2, y_end)
        # x(y) = (x0 * dy + (y - y0) * dx) / dy, kept as numerators over dy > 0.
        na = x0 * dy + (ya - y0) * dx
        nb_ = x0 * dy + (yb - y0) * dx
        nlo, nhi = min(na, nb_), max(na, nb_)
        # closed [2c, 2c+2] meets closed [nlo/dy, nhi/dy]  <=>  2c <= nhi/dy and 2c+2 >= nlo/dy
        c_lo = -((-(nlo - 2 * dy)) // (2 * dy))  # ceil((nlo - 2dy) / 2dy)
        c_hi = nhi // (2 * dy)  # floor(nhi / 2dy)
        c_lo = max(c_lo, cmin)
        c_hi = min(c_hi, cmax)
        for c in range(c_lo, c_hi + 1):
            if not free[r, c]:
                return False
    return True


@nb.njit(**JIT)
def _segment_cost(
    cost: np.ndarray, w100: float, r0: float, c0: float, r1: float, c1: float
) -> float:
    """Line integral of 1 + w100 x cost[cell] from (r0, c0) to (r1, c1) (cell
    coordinates; cell (r, c) covers [r - 0.5, r + 0.5] x [c - 0.5, c + 0.5])."""
    return _segment_walk(cost, w100, r0, c0, r1, c1)[0]


@nb.njit(inline="always", **JIT)
def _first_crossing(x0: float, dx: float) -> tuple:
    """Along x0 + t dx, the parameter t of the first cell boundary (at k + 0.5) crossed
    and the step in t between boundaries; (inf, inf) without motion on this axis."""
    if dx == 0.0:
        return math.inf, math.inf
    if dx > 0:
        return (math.floor(x0 + 0.5) + 0.5 - x0) / dx, 1.0 / dx
    return (math.ceil(x0 - 0.5) - 0.5 - x0) / dx, -1.0 / dx


@nb.njit(**JIT)
def _segment_walk(
    cost: np.ndarray, w100: float, r0: float, c0: float, r1: float, c1: float
) -> tuple:
    """(line integral of 1 + w100 x cost[cell], highest cost of a cell it runs through)
    from (r0, c0) to (r1, c1).

    The segment is cut where it crosses a cell boundary (rows and columns merged in
    order of the parameter t); each piece lies in the cell of its midpoint.
    """
    dr = r1 - r0
    dc = c1 - c0
    length = math.sqrt(dr * dr + dc * dc)
    if length == 0.0:
        return 0.0, 0
    tr, dtr = _first_crossing(r0, dr)
    tc, dtc = _first_crossing(c0, dc)
    total = 0.0
    top = 0
    t = 0.0
    while t < 1.0:
        nxt = min(tr, tc, 1.0)
        if nxt > t:
            tm = 0.5 * (t + nxt)
            r = int(math.floor(r0 + tm * dr + 0.5))
            c = int(math.floor(c0 + tm * dc + 0.5))
            total += (nxt - t) * length * (1.0 + w100 * np.float64(cost[r, c]))
            top = max(top, int(cost[r, c]))
        t = nxt
        if tr <= t:
            tr += dtr
        if tc <= t:
            tc += dtc
    return total, top


@nb.njit(inline="always", **JIT)
def _segment_of(cost: np.ndarray, w100: float, path: np.ndarray, i: int, j: int) -> tuple:
    """`_segment_walk` from cell path[i] to cell path[j], their coordinates as float64
    (exact): the segment kernels then compile once, for these and for `_polyline_cost`'s
    float points."""
    return _segment_walk(
        cost,
        w100,
        np.float64(path[i, 0]),
        np.float64(path[i, 1]),
        np.float64(path[j, 0]),
        np.float64(path[j, 1]),
    )


CLEAR_BLOCK = 16  # side of the blocks of `_clear_blocks`, cells


def _clear_blocks(
    free: np.ndarray, cost: np.ndarray, weighted: bool, r0: int, c0: int, r1: int, c1: int
) -> np.ndarray:
    """Summed-area table over CLEAR_BLOCK x CLEAR_BLOCK blocks of rows r0..r1, cols c0..c1:
    out[i + 1, j + 1] counts the blocks of [0..i] x [0..j] (block (0, 0) at (r0, c0)) that
    hold a cell that is blocked or, if `weighted`, has a traversal cost. (numpy, not a
    kernel: one pass over the box, and no compile at the node's start.)"""
    b = CLEAR_BLOCK
    bad = ~free[r0 : r1 + 1, c0 : c1 + 1]
    if weighted:
        bad = bad | (cost[r0 : r1 + 1, c0 : c1 + 1] != 0)
    h, w = bad.shape
    nbr, nbc = -(-h // b), -(-w // b)
    padded = np.zeros((nbr * b, nbc * b), dtype=bool)
    padded[:h, :w] = bad
    out = np.zeros((nbr + 1, nbc + 1), dtype=np.int32)
    out[1:, 1:] = padded.reshape(nbr, b, nbc, b).any(axis=(1, 3))
    return out.cumsum(axis=0, dtype=np.int32).cumsum(axis=1, dtype=np.int32)


@nb.njit(**JIT)
def _box_clear(sat: np.ndarray, r0: int, c0: int, ra: int, ca: int, rb: int, cb: int) -> bool:
    """Whether every cell of the box spanned by (ra, ca) and (rb, cb) lies in a block that
    `_clear_blocks` (origin (r0, c0)) counts as clear: free and, weighted, without cost."""
    b = CLEAR_BLOCK
    i0 = (min(ra, rb) - r0) // b
    i1 = (max(ra, rb) - r0) // b + 1
    j0 = (min(ca, cb) - c0) // b
    j1 = (max(ca, cb) - c0) // b + 1
    return sat[i1, j1] - sat[i0, j1] - sat[i1, j0] + sat[i0, j0] == 0


@nb.njit(**JIT)
def _smooth_indices(
    free: np.ndarray,
    path: np.ndarray,
    cost: np.ndarray,
    w100: float,
    sat: np.ndarray,
    r0: int,
    c0: int,
) -> np.ndarray:
    """Greedy string pulling: indices into `path` of the kept vertices.

    From the current anchor, extend to the next path cell while it is in line of
    sight and, with w100 = cost_weight / 100 > 0, while the segment (a) costs no more
    (its integral) than the path cells it replaces and (b) runs through no cell costlier
    than the costliest of them; otherwise the previous cell becomes the new anchor. A
    step that is itself not in line of sight (a corner-cut diagonal in the input) is
    kept as it is.

    (b) keeps the grid path's clearance: the 8-connected path is up to 8 % longer than
    a straight line, and without (b) that excess buys a straight shortcut that passes
    much closer to an obstacle corner at the same integral (measured on the Nav2
    warehouse map: 0.40 m kept by the grid path, 0.10 m by the shortcut).

    Both tests walk the segment, so a straight stretch of L cells costs O(L^2). With
    `sat`, a `_clear_blocks` table with its block (0, 0) at (r0, c0) that covers the
    path's bounding box (a (1, 1) array: none; `smooth_path` takes it for paths longer
    than FAST_PATH_CELLS), a segment whose
    bounding box lies in blocks without a blocked or (weighted) costly cell is decided
    without walking it: it is in line of sight (every cell it touches lies in that box),
    (b) holds, and its integral is its length, which the walk computes to a relative
    ~1e-12; so (a) holds whenever the path cells cost more than that length by a
    relative 1e-9. Only a segment that its path cells follow exactly (a straight run of
    one move) is walked still. The kept vertices are the same as without this test.
    """
    n = path.shape[0]
    keep = np.empty(n, dtype=np.int64)
    if n == 0:
        return keep[:0]
    weighted = w100 > 0.0
    fast = sat.shape[0] > 1
    pre = np.empty(n if weighted else 0, dtype=np.float64)  # cost of path[:i + 1]
    pre[:] = 0.0
    if weighted:
        for i in range(n - 1):
            pre[i + 1] = pre[i] + _segment_of(cost, w100, path, i, i + 1)[0]
    keep[0] = 0
    m = 1
    anchor = 0
    k = 1
    top, top_to = 0, -1  # the costliest cell of path[anchor..top_to]
    while k < n:
        ra, ca, rk, ck = path[anchor, 0], path[anchor, 1], path[k, 0], path[k, 1]
        if fast and _box_clear(sat, r0, c0, ra, ca, rk, ck):
            if not weighted or k == anchor + 1:
                k += 1
                continue
            dr = np.float64(rk - ra)
            dc = np.float64(ck - ca)
            if pre[k] - pre[anchor] > math.sqrt(dr * dr + dc * dc) * (1.0 + 1e-9):
                k += 1
                continue
        ok = _los(free, ra, ca, rk, ck)
        if ok and weighted and k > anchor + 1:
            if top_to < 0:
                top, top_to = int(cost[path[anchor, 0], path[anchor, 1]]), anchor
            while top_to < k:
                top_to += 1
                top = max(top, int(cost[path[top_to, 0], path[top_to, 1]]))
            seg, seg_top = _segment_of(cost, w100, path, anchor, k)
            ok = seg <= pre[k] - pre[anchor] and seg_top <= top
        if ok:
            k += 1
            continue
        if anchor == k - 1:  # the original step is not line-of-sight: keep it
            keep[m] = k
            m += 1
            anchor = k
            k += 1
        else:
            keep[m] = k - 1
            m += 1
            anchor = k - 1
        top_to = -1  # a new anchor: its running maximum starts again
    if keep[m - 1] != n - 1:
        keep[m] = n - 1
        m += 1
    return keep[:m]


def line_of_sight(free: np.ndarray, a: tuple[int, int], b: tuple[int, int]) -> bool:
    """True if the segment between the centres of cells a and b touches only free cells.

    Conservative supercover (see the module docstring): a cell the segment merely
    grazes at a corner counts.

    Parameters
    ----------
    free : ndarray of bool, shape (H, W)
        True = traversable, indexed (row, col).
    a, b : tuple of int
        (row, col) cells.

    Returns
    -------
    bool
        True if every cell the segment touches is free; False if either end is off
        the map or blocked.
    """
    f = np.ascontiguousarray(free, dtype=np.bool_)
    return bool(_los(f, int(a[0]), int(a[1]), int(b[0]), int(b[1])))


def _cost_args(cost: np.ndarray | None, cost_weight: float, shape: tuple) -> tuple:
    if cost is None or cost_weight <= 0:
        return np.zeros((1, 1), dtype=np.uint8), 0.0
    c = np.ascontiguousarray(cost, dtype=np.uint8)
    if c.shape != shape:
        raise ValueError(f"cost has shape {c.shape}, the mask {shape}")
    return c, cost_per_percent(cost_weight)


def smooth_path(
    free: np.ndarray,
    path: np.ndarray,
    cost: np.ndarray | None = None,
    cost_weight: float = 0.0,
    table: np.ndarray | None = None,
) -> np.ndarray:
    """Any-angle shortcut of a cell path: (k, 2) float64 vertices in cell coordinates.

    Keeps the first and last cell; every kept vertex is a cell of `path`, and
    every segment between consecutive vertices is in line of sight (except a
    step of the input that already was not). Never longer than `path`, since
    each segment replaces the sub-path between its ends. With a traversal `cost`
    (uint8 (H, W) percent) and `cost_weight` > 0, a segment is also taken only if its
    cost (`polyline_cost`) is at most that of the sub-path it replaces, so the
    smoothed path never costs more than `path` either.

    Parameters
    ----------
    free : ndarray of bool, shape (H, W)
        True = traversable, indexed (row, col).
    path : array_like of int, shape (n, 2)
        A grid path of (row, col) cells, start first.
    cost : ndarray of uint8, shape (H, W), optional
        Traversal cost in percent 0..99 per cell.
    cost_weight : float, optional
        The move-cost weight (a piece costs its length x (1 + cost_weight x c/100));
        0 (the default) smooths by length alone.
    table : ndarray of int32, optional
        `clear_table(free, cost, cost_weight)`, kept by a caller that smooths many
        paths on one map; without it a long path builds one over its bounding box. The
        result is the same either way.

    Returns
    -------
    ndarray of float64, shape (k, 2)
        The kept vertices, (row, col) cell coordinates (cell centres at integers),
        k <= n; a path of 2 cells or fewer comes back unchanged.

    Raises
    ------
    ValueError
        If `cost` (with `cost_weight` > 0) does not have the mask's shape.
    """
    p = np.ascontiguousarray(np.asarray(path, dtype=np.int64).reshape(-1, 2))
    if len(p) <= 2:
        return p.astype(np.float64)
    f = np.ascontiguousarray(free, dtype=np.bool_)
    c, w100 = _cost_args(cost, cost_weight, f.shape)
    sat, r0, c0 = _path_table(f, p, c, w100, table)
    return p[_smooth_indices(f, p, c, w100, sat, r0, c0)].astype(np.float64)


def clear_table(free: np.ndarray, cost: np.ndarray | None, cost_weight: float) -> np.ndarray:
    """The clear-block table of a whole map (`_clear_blocks` from cell (0, 0)), for
    `smooth_path`'s `table`: once per map and cost, 1/64 byte a cell, instead of once per
    path over its bounding box.

    Parameters
    ----------
    free : ndarray of bool, shape (H, W)
    cost : ndarray of uint8, shape (H, W), or None
    cost_weight : float
        As `smooth_path`'s (a table of weight 0 serves only weight-0 smoothing).

    Returns
    -------
    ndarray of int32
    """
    f = np.ascontiguousarray(free, dtype=np.bool_)
    c, w100 = _cost_args(cost, cost_weight, f.shape)
    h, w = f.shape
    return _clear_blocks(f, c, w100 > 0.0, 0, 0, h - 1, w - 1)


def _path_table(
    free: np.ndarray, path: np.ndarray, cost: np.ndarray, w100: float, table: np.ndarray | None
) -> tuple[np.ndarray, int, int]:
    """`_smooth_indices`' (sat, r0, c0) for `path`: none ((1, 1)) for a path of at most
    FAST_PATH_CELLS cells, else the map's `table` or the table of the path's bounding box."""
    if len(path) <= FAST_PATH_CELLS:
        return np.zeros((1, 1), dtype=np.int32), 0, 0
    if table is not None:
        return table, 0, 0
    lo, hi = path.min(axis=0), path.max(axis=0)
    return _clear_blocks(free, cost, w100 > 0.0, lo[0], lo[1], hi[0], hi[1]), int(lo[0]), int(lo[1])


def polyline_cost(points: np.ndarray, cost: np.ndarray | None, cost_weight: float) -> float:
    """The weighted cost of a polyline: the line integral of 1 + cost_weight x c.

    Parameters
    ----------
    points : array_like of float, shape (k, 2)
        (row, col) cell coordinates, cell centres at integers; they must lie on the
        map.
    cost : ndarray of uint8, shape (H, W), or None
        Traversal cost in percent per cell; c = cost / 100 of the cell under each
        piece of the polyline.
    cost_weight : float
        The weight; 0 gives the length.

    Returns
    -------
    float
        In cells; `polyline_length` when there is no cost or the weight is 0.
    """
    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    if cost is None or cost_weight <= 0:
        return polyline_length(p)
    c, w100 = _cost_args(cost, cost_weight, np.asarray(cost).shape)
    return float(_polyline_cost(c, w100, np.ascontiguousarray(p)))


@nb.njit(**JIT)
def _polyline_cost(cost: np.ndarray, w100: float, p: np.ndarray) -> float:
    total = 0.0
    for i in range(p.shape[0] - 1):
        total += _segment_cost(cost, w100, p[i, 0], p[i, 1], p[i + 1, 0], p[i + 1, 1])
    return total


def resample(points: np.ndarray, step_cells: float = 1.0) -> np.ndarray:
    """Points along a polyline spaced at most `step_cells` apart, vertices kept.

    Each segment is split into ceil(length / step) equal parts, so the corners
    survive (a straight line between two consecutive output points never cuts
    a corner of the input). Repeated vertices are dropped.

    Parameters
    ----------
    points : array_like of float, shape (k, 2)
        (row, col) cell coordinates.
    step_cells : float, optional
        The largest spacing, in cells, > 0. Default 1.

    Returns
    -------
    ndarray of float64, shape (m, 2)
        The first point, then the points of each segment up to its end.

    Raises
    ------
    ValueError
        If `step_cells` is not a positive finite number.
    """
    if not (step_cells > 0 and math.isfinite(step_cells)):
        raise ValueError(f"step_cells must be a positive finite number, got {step_cells!r}")
    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    if len(p) <= 1:
        return p.copy()
    out = [p[:1]]
    for a, b in zip(p[:-1], p[1:], strict=True):
        length = float(np.hypot(*(b - a)))
        if length == 0.0:
            continue
        n = max(1, math.ceil(length / step_cells - 1e-9))
        t = np.arange(1, n + 1, dtype=np.float64)[:, None] / n
        out.append(a + t * (b - a))
    return np.concatenate(out, axis=0)


def polyline_length(points: np.ndarray) -> float:
    """Euclidean length of a polyline.

    Parameters
    ----------
    points : array_like of float, shape (k, 2)
        (row, col) cell coordinates.

    Returns
    -------
    float
        In cells (0 for fewer than two points).
    """
    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    if len(p) < 2:
        return 0.0
    return float(np.hypot(*np.diff(p, axis=0).T).sum())


def warm() -> float:
    """Compile (or load from numba's cache) the smoothing's kernels on a tiny grid, with
    and without a traversal cost; returns seconds taken.

    Returns
    -------
    float
        Seconds taken.
    """
    import time

    t0 = time.perf_counter()
    free = np.ones((4, 4), dtype=np.bool_)
    free[1, 2] = False
    path = np.array([[0, 0], [1, 1], [2, 2], [3, 3], [3, 2]], dtype=np.int64)
    smooth_path(free, path)
    smooth_path(free, path, np.ones((4, 4), dtype=np.uint8), 1.0)
    polyline_cost(path.astype(np.float64), np.ones((4, 4), dtype=np.uint8), 1.0)
    line_of_sight(free, (0, 0), (3, 3))
    return time.perf_counter() - t0
