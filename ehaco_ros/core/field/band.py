"""The band field (`geodesic_band`): an A* from the goal towards the start, exact on
every cell a near-optimal path from the start can enter and a lower bound elsewhere, on
the padded layout of core/moves.py. Distances are in cells (weighted by the traversal
cost).

Its heuristic is the octile distance, read from no array: on 4 M-cell obstacle maps
(benchmarks/band_profile.py) landmark bounds closed 8-27 % fewer cells and cost more
per relaxation than they saved, a float32 scratch is not exact, and stopping once the
start is closed (no margin) left the plans' certificate to later iterations.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from ehaco_ros.core.field.fill import _bucket_ring, _cost_table
from ehaco_ros.core.jit import JIT, fill_inf, grow
from ehaco_ros.core.moves import DC, DR, SQRT2, STEP, PaddedGrid, offsets


@nb.njit(inline="always", **JIT)
def _octile(dr: int, dc: int) -> float:
    """The octile length of a (dr, dc) offset, as `heuristic(..., octile=True)`."""
    dr = abs(dr)
    dc = abs(dc)
    lo = min(dr, dc)
    return float(max(dr, dc) - lo) + SQRT2 * lo


@nb.njit(**JIT)
def geodesic_band(
    dist: np.ndarray,
    out: np.ndarray,
    grid: PaddedGrid,
    source: int,
    target: int,
    stop: np.ndarray,
    slack: float,
    margin: float,
    max_closed: int,
    clean: bool,
    max_rise: float = np.inf,
    rise_from: int = 0,
) -> tuple:
    """The exact cost to `source` (the goal) on every cell that a path from `target` (the
    start) costing at most (1 + slack) x the optimum + margin can enter, and an
    admissible, consistent lower bound elsewhere; float32 into `out` (+inf on blocked
    cells). `dist` (float64, one per cell) is scratch. Both arrays are the caller's.

    A* from `source` towards `target` with h(c) = octile(c, target), which is admissible
    and consistent (a move costs at least its length), over f = g + h in buckets one
    unit wide. Unlike Dijkstra's keys, f may not grow along a move (a straight move
    towards the target adds 1 to g and takes 1 from h), so a cell can improve another of
    its own bucket: the current bucket is a FIFO that such a cell joins again (a closed
    cell re-opens). Once a bucket is empty, every cell whose exact f is below its end is
    closed with its exact g: f never decreases along a shortest path from the source, so
    all of such a path was expanded in that bucket or before. A cell c on a path from the
    target of cost C has g(c) + h(c) <= g(c) + d(c, target) <= C, so it is closed once
    the buckets pass C. The search stops once `target` is closed at cost D and the
    buckets pass L > (1 + slack) D + margin; then every cell that is not closed has
    g >= L - h, and its value is max(L - h(c), octile(c, source)) (lowered by a relative
    1e-9 against the rounding of the float64 sums), a lower bound. That bound is
    consistent too, also across the edge of the closed region (a closed c has
    g(c) < L - h(c) <= L - h(c') + |move|), so eq (9)'s d(i,j) + d(j,T) - d(i,T) stays
    >= 0 (up to the float32 rounding) on every move. If the search runs out of cells
    first, every cell that is not closed is unreachable (+inf) and the field is exact.

    Closed cells store -g in `dist` (-0.0 for the source), so no per-cell state array
    is needed. `dist` needs no +inf fill if it is +inf on every cell (`clean`), as a
    search that completes leaves it: it resets the cells it wrote (the closed ones and
    those still queued), so a plan's band costs the cells it reaches and one pass that
    writes `out`. Returns (completed, limit, exhausted, closed): completed False if
    `stop[0]` was raised (checked every 65536 cells), limit = L (inf if exhausted),
    exhausted True if every value is exact, closed the number of cells with an exact
    value that the search closed. Once more than `max_closed` cells are closed the search
    gives up: (False, inf, False, -1), `out` not written (a caller that can compute the
    field otherwise does it then: `geodesic_sweep` costs less than closing a large share
    of a grid). It gives up as well where the paths wind: once it has closed `rise_from`
    cells or more, when its bucket has risen above the first (the octile distance
    between source and target) by more than `max_rise` x sqrt(cells closed), checked
    every 65536 closed cells. A search around a few obstacles widens as it rises; one
    whose paths wind rises like the radius of a ball around the source (benchmarks/
    field.py's maze, rooms and walls with gaps, start and goal in opposite corners: a
    rise of 0.7-2.5 x sqrt(closed), where the search would close 69-92 % of the cells;
    its open map 0.14 x, 4 M-cell obstacle maps at most 0.31 x once 2^18 cells are
    closed). Only a completed search leaves `dist` +inf on every cell.

    Parameters
    ----------
    dist : ndarray of float64, shape (n,)
        Scratch, one per padded cell; +inf everywhere on entry if `clean`.
    out : ndarray of float32, shape (n,)
        Receives the field per padded cell, in cells of length.
    grid : PaddedGrid
        The padded map (legal moves, traversal cost, hw).
    source : int
        Padded flat index of the source (the goal of a plan).
    target : int
        Padded flat index of the start of the plan.
    stop : ndarray of uint8, shape (1,)
        The stop flag (non-zero = stop).
    slack : float
        Relative slack of the band over the optimum (0 = paths of the optimal cost).
    margin : float
        Absolute margin of the band, in cells of length.
    max_closed : int
        The most cells the search may close before it gives up.
    clean : bool
        Whether `dist` is +inf on every cell already (no fill needed).
    max_rise : float, optional
        The most the bucket may rise above the first per sqrt(cells closed), in cells of
        length; default inf (no such test).
    rise_from : int, optional
        Cells closed before that test is made (default 0).

    Returns
    -------
    tuple of (bool, float, bool, int)
        (completed, limit, exhausted, closed) as described above.
    """
    lmask = grid.lmask
    cost = grid.cost
    hw = grid.hw
    wp = grid.wp
    n = lmask.shape[0]
    if not clean and not fill_inf(dist, stop):
        return False, np.inf, False, 0
    off = offsets(wp)
    # f grows by at most the move cost + 1 step of h per relaxation
    nr = _bucket_ring(hw, 2.0)
    ring_mask = nr - 1
    weighted = hw != 0.0
    tbl = _cost_table(hw)
    tr = target // wp
    tc = target % wp
    inv_wp = 1.0 / wp
    ring = [np.empty(1024, dtype=np.int64) for _ in range(nr)]
    size = np.empty(nr, dtype=np.int64)
    size[:] = 0
    dist[source] = 0.0
    bucket = int(_octile(source // wp - tr, source % wp - tc))
    first = bucket
    ring[bucket & ring_mask][0] = source
    size[bucket & ring_mask] = 1
    pending = 1
    done = 0
    closed = 0  # cells closed now (a closed cell that re-opens is no longer)
    # every cell as it closes (a re-closed one again): the output pass's exact values
    shut = np.empty(min(n, 1 << 16), dtype=np.int32)
    stop_at = np.inf
    while pending > 0:
        if bucket > stop_at:
            break
        b = bucket & ring_mask
        i = 0
        while i < size[b]:
            u = ring[b][i]
            i += 1
            du = dist[u]
            # Closed (-g; -0.0 for the source): a stale or a repeated entry. An open cell
            # popped here is always filed under this bucket: each change of its bucket
            # files it again, and no key falls below the current bucket.
            if math.copysign(1.0, du) < 0.0:
                continue
            dist[u] = -du
            done += 1
            closed += 1
            if done > max_closed:
                return False, np.inf, False, -1
            if done > shut.shape[0]:
                shut = grow(shut, done)
            shut[done - 1] = u
            if (done & 65535) == 0:
                if stop[0] != 0:
                    return False, np.inf, False, 0
                if done >= rise_from and bucket - first > max_rise * math.sqrt(done):
                    return False, np.inf, False, -1  # the paths wind
            ru = int(u * inv_wp)  # u // wp without a division (exact after the fix-up)
            cu_ = u - ru * wp
            if cu_ < 0:
                ru -= 1
                cu_ += wp
            elif cu_ >= wp:
                ru += 1
                cu_ -= wp
            bits = lmask[u]
            cu = np.int64(cost[u]) if weighted else 0
            for k in range(8):
                if (bits >> k) & 1 == 0:
                    continue
                v = u + off[k]
                nd = du + (tbl[k * 199 + cu + np.int64(cost[v])] if weighted else STEP[k])
                dv = dist[v]
                was_closed = math.copysign(1.0, dv) < 0.0
                if nd >= abs(dv):
                    continue
                if was_closed:
                    closed -= 1  # re-opened
                hv = _octile(ru + DR[k] - tr, cu_ + DC[k] - tc)
                t = int(nd + hv)
                dist[v] = nd
                if not was_closed and dv != np.inf and t == int(dv + hv):
                    continue  # already filed under this bucket and not expanded yet
                t &= ring_mask
                if size[t] == ring[t].shape[0]:
                    ring[t] = grow(ring[t], size[t] + 1)
                ring[t][size[t]] = v
                size[t] += 1
                pending += 1
        pending -= size[b]
        size[b] = 0
        bucket += 1
        if stop_at == np.inf and math.copysign(1.0, dist[target]) < 0.0:
            stop_at = -dist[target] * (1.0 + slack) + margin
    exhausted = pending == 0
    limit = np.inf if exhausted else float(bucket)
    sr = source // wp
    sc = source % wp
    free = grid.free
    diag = SQRT2 - 1.0
    # The bound is lowered by a relative 1e-9: the float64 sums of the exact values may
    # fall below the real costs by ~1e-12 (relative), and the bound must stay below them.
    shrink = 1.0 - 1e-9
    # One pass over the map that reads no search state, row by row over column tables,
    # which the compiler turns into vector code (a band of 284 cells on a 4 M-cell map:
    # 4.5 ms with the +inf fill, 12.6 ms as one pass reading dist): every free cell gets
    # the bound, blocked ones (and all of them when exhausted) inf; then the closed cells
    # (open cells have g >= 1) their exact -dist
    if exhausted:
        out[:] = np.inf
    else:
        col_t = np.abs(np.arange(wp) - tc).astype(np.float64)
        col_s = np.abs(np.arange(wp) - sc).astype(np.float64)
        inf32 = np.float32(np.inf)
        for r in range(n // wp):
            base = r * wp
            at = float(abs(r - tr))
            ag = float(abs(r - sr))
            row = out[base : base + wp]
            row_free = free[base : base + wp]
            for c in range(wp):
                bt = col_t[c]
                bs = col_s[c]
                lb = max(limit - max(at, bt) - diag * min(at, bt), max(ag, bs) + diag * min(ag, bs))
                row[c] = np.float32(lb * shrink) if row_free[c] != 0 else inf32
    for i in range(done):
        u = shut[i]
        if dist[u] <= 0.0:  # still closed
            out[u] = -dist[u]
    # +inf again on every cell the search wrote: each has an entry in a bucket not yet
    # processed, or is closed (every entry of a processed bucket closed its cell)
    for i in range(done):
        dist[shut[i]] = np.inf
    for t in range(nr):
        for i in range(size[t]):
            dist[ring[t][i]] = np.inf
    return True, limit, exhausted, closed
