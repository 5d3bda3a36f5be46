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
It gives up as well if the first pass each way reached fewer than `min_reached`
cells: a map whose rooms or corridors most paths leave and re-enter rows through
(benchmarks/field.py: after those two passes, a maze reached 5 % and a map of rooms
19 % of their free cells, maps that settle in 3-4 passes 98.8-100 %).
"""

from __future__ import annotations

import numba as nb
import numpy as np

from ehaco_ros.core.field.fill import _cost_table
from ehaco_ros.core.jit import JIT, fill_inf
from ehaco_ros.core.moves import STEP, Grid


@nb.njit(**JIT)
def _sweep_row(
    dist: np.ndarray, grid: Grid, tbl: np.ndarray, r: int, down: bool, force: bool
) -> bool:
    """One row of `geodesic_sweep`: each cell of row r relaxed from the three cells of the
    row it is swept from (r - 1 going down, r + 1 going up); then, if a cell was lowered
    (or with `force`), along the row east-ward and west-ward. Returns whether a cell of
    the row was lowered. Move costs are `_cost_table`'s (STEP[k] unweighted), the values
    the bucket searches add, so that the sums are theirs."""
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
    for c in range(1, wp - 1):
        v = base + c
        bits = lmask[v]
        if bits == 0:
            continue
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
        if m < dist[v]:
            dist[v] = m
            lowered = True
    if not (lowered or force):
        return False
    # along the row: east-ward (from the west neighbour, move 2), then west-ward (move 3)
    prev = dist[base]  # the border: blocked, +inf
    for c in range(1, wp - 1):
        v = base + c
        dv = dist[v]
        if (lmask[v] >> 2) & 1:
            nd = prev + (
                tbl[2 * 199 + np.int64(cost[v - 1]) + np.int64(cost[v])] if weighted else 1.0
            )
            if nd < dv:
                dist[v] = nd
                dv = nd
                lowered = True
        prev = dv
    prev = dist[base + wp - 1]
    for c in range(wp - 2, 0, -1):
        v = base + c
        dv = dist[v]
        if (lmask[v] >> 3) & 1:
            nd = prev + (
                tbl[3 * 199 + np.int64(cost[v + 1]) + np.int64(cost[v])] if weighted else 1.0
            )
            if nd < dv:
                dist[v] = nd
                dv = nd
                lowered = True
        prev = dv
    return lowered


@nb.njit(**JIT)
def geodesic_sweep(
    dist: np.ndarray,
    grid: Grid,
    source: int,
    stop: np.ndarray,
    max_rows: int,
    min_reached: int = 0,
) -> tuple:
    """`geodesic_fill`'s exact field (the same float64 values) into `dist`, by sweeping
    the rows down and up in turn until a pass lowers no cell; (completed, converged,
    rows swept). completed is False if `stop[0]` was raised (checked every 64 row sweeps).

    Parameters
    ----------
    dist : ndarray of float64, shape (n,)
        Written here: the cost from `source` per padded cell, in cells of length.
    grid : Grid
        The padded map (legal moves, traversal cost, hw).
    source : int
        Padded flat index of the source (the goal of a plan).
    stop : ndarray of uint8, shape (1,)
        The stop flag (non-zero = stop).
    max_rows : int
        The most row sweeps before the search gives up.
    min_reached : int, optional
        The fewest cells the first pass each way must reach (default 0: no such test).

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
    # Row sweeps are counted (tick); per row, the tick of its last change and of its last
    # sweep down (reading row r - 1) and up (reading row r + 1). A sweep reads a row
    # before it only if that row changed since: otherwise it would lower nothing.
    changed_at = np.full(rows, -1, dtype=np.int64)
    down_at = np.full(rows, -1, dtype=np.int64)
    up_at = np.full(rows, -1, dtype=np.int64)
    sr = source // wp
    _sweep_row(dist, grid, tbl, sr, True, True)  # along the source's row, both ways
    changed_at[sr] = 0
    tick = 0
    quiet = 0  # passes in a row that lowered no cell: two (one each way) is the fixed point
    down = True
    passes = 0
    while quiet < 2:
        if passes == 2 and min_reached > 0 and np.count_nonzero(dist < np.inf) < min_reached:
            return True, False, tick
        passes += 1
        lowered_any = False
        if down:
            r, end, step, at = 1, rows - 1, 1, down_at
        else:
            r, end, step, at = rows - 2, 0, -1, up_at
        while r != end:
            if changed_at[r - step] > at[r]:
                tick += 1
                if (tick & 63) == 0 and stop[0] != 0:
                    return False, False, tick
                if tick > max_rows:
                    return True, False, tick
                at[r] = tick
                if _sweep_row(dist, grid, tbl, r, down, False):
                    changed_at[r] = tick
                    lowered_any = True
            r += step
        quiet = 0 if lowered_any else quiet + 1
        down = not down
    return True, True, tick
