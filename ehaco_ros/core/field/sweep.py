"""The swept exact field (`geodesic_sweep`): row sweeps down and up the padded grid until
no value changes, the same values as `geodesic_fill`, on the padded layout of
core/moves.py. Distances are in cells (weighted by the traversal cost).

Each sweep of a row relaxes its cells from the row before and along the row both
ways (`_sweep_row`), so one pass down and one up settle every cell whose cheapest
path, read from the source, turns back on its rows at most once; each further turn
takes another pass. A row is swept again, in one direction, only if the row it
reads from changed since its last sweep in that direction. What the passes compute
is the least fixed point of d(v) = min over legal moves u -> v of d(u) + move_cost:
each candidate is the same float64 sum (from `_cost_table`) that the bucket search
adds, and that equation, whose move costs are >= 1, has one solution, so the values
are `geodesic_fill`'s exactly.

Rows read and write contiguous memory, so a sweep of a 16 M-cell map costs about a
sixth of what the bucket search does per cell; open and warehouse-like maps settle in
2-4 passes. A map whose paths wind (a maze) needs many: after `max_rows` row sweeps
without converging the search gives up (converged False, `dist` holds upper bounds).
It gives up as well if the first pass each way reached less than `min_share` of the
cells with a legal move: a map whose rooms or corridors most paths leave and re-enter
rows through (benchmarks/field.py: after those two passes, a maze reached 5 % and a
map of rooms 19 % of their free cells, maps that settle in 3-4 passes 98.8-100 %). It
need not wait for the end of the second pass: once the rows swept so far are
`min_rows` or more, it gives up as soon as the cells reached are less than
`min_share` of the cells with a legal move in those rows (a maze's first rows tell
what its others will; a map's first rows may hold only the source's room, which is
why the test waits for `min_rows`).
"""

from __future__ import annotations

import numba as nb
import numpy as np

from ehaco_ros.core.field.fill import _cost_table
from ehaco_ros.core.jit import JIT, fill_inf
from ehaco_ros.core.moves import STEP, PaddedGrid


@nb.njit(**JIT)
def _along_row(dist: np.ndarray, grid: PaddedGrid, tbl: np.ndarray, base: int) -> tuple:
    """The cells of the row that starts at padded index `base` relaxed along it:
    east-ward (each from its west neighbour, move 2), then west-ward (from its east
    neighbour, move 3). Returns (whether a cell was lowered, how many were reached for
    the first time), as `_sweep_row`."""
    lmask = grid.lmask
    cost = grid.cost
    wp = grid.wp
    weighted = grid.hw != 0.0
    lowered = False
    reached = 0
    for k in (2, 3):
        step = 1 if k == 2 else -1  # east-ward: from the west, c = 1 .. wp - 2
        v = base + (1 if k == 2 else wp - 2)
        prev = dist[v - step]  # the border: blocked, +inf
        for _ in range(wp - 2):
            dv = dist[v]
            if (lmask[v] >> k) & 1:
                nd = prev + (
                    tbl[k * 199 + np.int64(cost[v - step]) + np.int64(cost[v])] if weighted else 1.0
                )
                if nd < dv:
                    if dv == np.inf:
                        reached += 1
                    dist[v] = nd
                    dv = nd
                    lowered = True
            prev = dv
            v += step
    return lowered, reached


@nb.njit(**JIT)
def _sweep_row(
    dist: np.ndarray, grid: PaddedGrid, tbl: np.ndarray, r: int, down: bool, force: bool
) -> tuple:
    """One row of `geodesic_sweep`: each cell of row r relaxed from the three cells of the
    row it is swept from (r - 1 going down, r + 1 going up); then, if a cell was lowered
    (or with `force`), along the row east-ward and west-ward. Returns (whether a cell of
    the row was lowered, how many cells of it were reached for the first time: +inf
    before, the cells of the row with a legal move). Move costs are `_cost_table`'s
    (STEP[k] unweighted), the values the bucket searches add, so that the sums are
    theirs."""
    lmask = grid.lmask
    cost = grid.cost
    wp = grid.wp
    weighted = grid.hw != 0.0
    base = r * wp
    # moves from the cell to the other row: N, NW, NE going down; S, SW, SE going up
    if down:
        ka, kb, kc, off = 0, 4, 5, -wp
    else:
        ka, kb, kc, off = 1, 6, 7, wp
    # (The move costs are read from the table in place: a helper taking the arrays, even
    # inlined, made numba count references in the loop, 10 x slower.)
    lowered = False
    inf = np.inf
    reached = 0
    movable = 0
    for c in range(1, wp - 1):
        v = base + c
        bits = lmask[v]
        if bits == 0:
            continue
        movable += 1
        u = v + off
        cv = np.int64(cost[v]) if weighted else 0
        if weighted:
            a = dist[u] + tbl[ka * 199 + cv + np.int64(cost[u])] if (bits >> ka) & 1 else inf
            b = (
                dist[u - 1] + tbl[kb * 199 + cv + np.int64(cost[u - 1])]
                if (bits >> kb) & 1
                else inf
            )
            e = (
                dist[u + 1] + tbl[kc * 199 + cv + np.int64(cost[u + 1])]
                if (bits >> kc) & 1
                else inf
            )
        else:
            a = dist[u] + STEP[ka] if (bits >> ka) & 1 else inf
            b = dist[u - 1] + STEP[kb] if (bits >> kb) & 1 else inf
            e = dist[u + 1] + STEP[kc] if (bits >> kc) & 1 else inf
        m = min(a, b, e)
        dv = dist[v]
        if m < dv:
            if dv == inf:
                reached += 1
            dist[v] = m
            lowered = True
    if not (lowered or force):
        return False, 0, movable
    along, more = _along_row(dist, grid, tbl, base)
    return lowered or along, reached + more, movable


@nb.njit(**JIT)
def geodesic_sweep(
    dist: np.ndarray,
    grid: PaddedGrid,
    source: int,
    stop: np.ndarray,
    max_rows: int,
    min_share: float = 0.0,
    min_rows: int = 0,
) -> tuple:
    """`geodesic_fill`'s exact field (the same float64 values) into `dist`, by sweeping
    the rows down and up in turn until a pass lowers no cell; (completed, converged,
    rows swept). completed is False if `stop[0]` was raised (checked every 64 row sweeps).

    Parameters
    ----------
    dist : ndarray of float64, shape (n,)
        Written here: the cost from `source` per padded cell, in cells of length.
    grid : PaddedGrid
        The padded map (legal moves, traversal cost, hw).
    source : int
        Padded flat index of the source (the goal of a plan).
    stop : ndarray of uint8, shape (1,)
        The stop flag (non-zero = stop).
    max_rows : int
        The most row sweeps before the search gives up.
    min_share : float, optional
        The least share of the cells with a legal move that the first pass each way
        must reach (default 0: no such test), of all of them once the two passes are
        over, and, while they run, of those in the rows swept so far once these are
        `min_rows` or more.
    min_rows : int, optional
        Rows swept before that test is made during the first two passes (default 0:
        from the first row on).

    Returns
    -------
    tuple of (bool, bool, int)
        (completed, converged, rows swept).
    """
    lmask = grid.lmask
    wp = grid.wp
    n = lmask.shape[0]
    rows = n // wp
    if not fill_inf(dist, stop):
        return False, False, 0
    tbl = _cost_table(grid.hw)
    dist[source] = 0.0
    # Row sweeps are counted (the tick); per row the ticks of `_one_pass`'s `at`.
    # counts: [0] the tick, [1] cells reached (+inf no more), [2] rows swept, [3] their
    # cells with a legal move
    counts = np.zeros(4, dtype=np.int64)
    sr = source // wp
    _, counts[1], counts[3] = _sweep_row(dist, grid, tbl, sr, True, True)  # along the row
    counts[1] += 1  # the source
    counts[2] = 1
    at = np.full((3, rows), -1, dtype=np.int64)
    at[0, sr] = 0
    quiet = 0  # passes in a row that lowered no cell: two (one each way) is the fixed point
    passes = 0
    while quiet < 2:
        if passes == 2 and min_share > 0.0 and counts[1] < min_share * np.count_nonzero(lmask):
            return True, False, counts[0]
        passes += 1
        test_rows = min_rows if passes <= 2 and min_share > 0.0 else rows + 1
        state = _one_pass(
            dist, grid, tbl, at, passes % 2 == 1, counts, stop, max_rows, sr, min_share, test_rows
        )
        if state < 0:
            return state == -1, False, counts[0]
        quiet = 0 if state == 1 else quiet + 1
    return True, True, counts[0]


@nb.njit(**JIT)
def _one_pass(
    dist: np.ndarray,
    grid: PaddedGrid,
    tbl: np.ndarray,
    at: np.ndarray,
    down: bool,
    counts: np.ndarray,
    stop: np.ndarray,
    max_rows: int,
    sr: int,
    min_share: float,
    min_rows: int,
) -> int:
    """One pass of `geodesic_sweep` down (or up) the rows: 1 if it lowered a cell, 0 if
    not, -1 if it gave up (more than `max_rows` row sweeps in all, or, once `min_rows`
    rows were swept, fewer cells reached than `min_share` of their cells with a legal
    move), -2 if `stop[0]` was raised. `at[0]` holds per row the tick of its last change,
    `at[1]` of its last sweep down (reading row r - 1) and `at[2]` up (reading row
    r + 1); a sweep reads a row before it only if that row changed since: otherwise it
    would lower nothing. `counts` as `geodesic_sweep` keeps them."""
    rows = at.shape[1]
    if down:
        r, end, step, k = 1, rows - 1, 1, 1
    else:
        r, end, step, k = rows - 2, 0, -1, 2
    lowered_any = False
    while r != end:
        if at[0, r - step] > at[k, r]:
            counts[0] += 1
            tick = counts[0]
            if (tick & 63) == 0 and stop[0] != 0:
                return -2
            if tick > max_rows:
                return -1
            first = r != sr and at[1, r] < 0 and at[2, r] < 0
            at[k, r] = tick
            lowered, new, cells = _sweep_row(dist, grid, tbl, r, down, False)
            counts[1] += new
            if first:
                counts[2] += 1
                counts[3] += cells
                if counts[2] >= min_rows and counts[1] < min_share * counts[3]:
                    return -1
            if lowered:
                at[0, r] = tick
                lowered_any = True
        r += step
    return 1 if lowered_any else 0
