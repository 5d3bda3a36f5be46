"""The exact geodesic field of eq (9) by a bucket Dijkstra (`geodesic_fill`), its
allocating form (`geodesic_distances`), the plain heuristic field of eq (8)
(`heuristic_field`) and the bucket queue's tables that the band and the sweep share, on
the padded layout of core/moves.py. Distances are in cells (weighted by the traversal
cost).
"""

from __future__ import annotations

import numba as nb
import numpy as np

from ehaco_ros.core.jit import JIT, copy_into, fill_inf
from ehaco_ros.core.moves import SQRT2, STEP, PaddedGrid, heuristic, offsets


@nb.njit(**JIT)
def heuristic_field(n: int, wp: int, goal: int, octile: bool) -> np.ndarray:
    """d(c, goal) (`heuristic`) for every padded cell c, as eq (8)/(9) read it.

    Parameters
    ----------
    n : int
        Number of padded cells, (H + 2) * (W + 2).
    wp : int
        Padded width W + 2, in cells.
    goal : int
        Padded flat index of the goal.
    octile : bool
        Octile distance if True, else Euclidean.

    Returns
    -------
    ndarray of float64, shape (n,)
        The distance to the goal per padded cell, in cells.
    """
    out = np.empty(n, dtype=np.float64)
    gr = goal // wp
    gc = goal % wp
    for r in range(n // wp):
        base = r * wp
        for c in range(wp):
            out[base + c] = heuristic(r, c, gr, gc, octile)
    return out


@nb.njit(**JIT)
def _bucket_ring(hw: float, spread: float) -> int:
    """Buckets in the ring of a bucket queue whose keys grow by at most `spread` x the
    costliest move (sqrt 2 x (1 + 198 hw): costs are <= 99 %) per relaxation, + 2, rounded
    up to a power of two (so that the bucket of a key is a mask, not a division)."""
    need = int(spread * SQRT2 * (1.0 + 198.0 * hw)) + 2
    nr = 4
    while nr < need:
        nr *= 2
    return nr


@nb.njit(**JIT)
def _cost_table(hw: float) -> np.ndarray:
    """move_cost for every move k and cost sum t = cu + cv (exactly its value: the sum of
    two integers is exact) at k * 199 + t, read instead of computed in the inner loops;
    empty without a traversal cost."""
    weighted = hw != 0.0
    tbl = np.empty(8 * 199 if weighted else 0, dtype=np.float64)
    for k in range(8):
        for t in range(199 if weighted else 0):
            tbl[k * 199 + t] = STEP[k] * (1.0 + hw * np.float64(t))
    return tbl


@nb.njit(**JIT)
def _regrow(ring: np.ndarray, cap: int, size: np.ndarray, need: int) -> tuple:
    """`geodesic_fill`'s ring of buckets (bucket t at ring[t * cap :], size[t] entries)
    copied into one whose buckets hold at least `need` entries each; (ring, its cap)."""
    nr = size.shape[0]
    new_cap = cap
    while new_cap < need:
        new_cap *= 2
    out = np.empty(nr * new_cap, dtype=ring.dtype)
    for t in range(nr):
        # a loop, not a slice assignment: that compiles numba's shape-mismatch message
        copy_into(out, t * new_cap, ring, t * cap, size[t])
    return out, new_cap


@nb.njit(**JIT)
def geodesic_fill(
    dist: np.ndarray,
    grid: PaddedGrid,
    source: int,
    stop: np.ndarray,
    until: int,
    factor: float,
    margin: float,
) -> tuple:
    """`geodesic_distances` into `dist` (float64, one per padded cell, written here), so
    that the caller allocates it: a numpy allocation of this size is backed by huge pages
    (numpy asks for them), a numba one is not, and with 4 kB pages the search front of a
    16 M-cell map misses the TLB on almost every cell. Returns (completed, limit) as
    `geodesic_distances` does.

    Parameters
    ----------
    dist : ndarray of float64, shape (n,)
        One per padded cell, written here: the cost from `source` in cells of length.
    grid : PaddedGrid
        The padded map (legal moves, traversal cost, hw).
    source : int
        Padded flat index of the source (the goal of a plan).
    stop : ndarray of uint8, shape (1,)
        The stop flag (non-zero = stop).
    until : int
        Padded flat index of the cell that bounds the search, or -1 (unbounded).
    factor, margin : float
        The bound: factor * d(until) + margin, in cells of length.

    Returns
    -------
    tuple of (bool, float)
        completed (False if stopped) and the limit (inf if every value is exact).
    """
    lmask = grid.lmask
    cost = grid.cost
    hw = grid.hw
    limit = np.inf
    if not fill_inf(dist, stop):
        return False, limit
    off = offsets(grid.wp)
    nr = _bucket_ring(hw, 1.0)
    ring_mask = nr - 1
    weighted = hw != 0.0
    tbl = _cost_table(hw)
    # The buckets lie in one array, bucket t at ring[t * cap :]: a list of arrays costs
    # reference counting on every access (rooms and maze of benchmarks/field.py: 25 and 20 %
    # of the fill). Before a bucket is expanded every bucket is given room for 8 entries
    # per cell of it (a cell files at most 8 others, none in its own bucket: a move costs
    # >= 1), so that the ring grows between buckets only. (int32: the padded index of a
    # cell, as the band keeps it.)
    cap = np.int64(1024)  # not a literal: one specialisation of _regrow
    ring = np.empty(nr * cap, dtype=np.int32)
    size = np.empty(nr, dtype=np.int64)
    size[:] = 0
    dist[source] = 0.0
    ring[0] = source
    size[0] = 1
    bucket = 0
    pending = 1
    done = 0
    while pending > 0:
        if bucket > limit:
            # Cells not yet final are beyond the bound: their tentative distances are not
            # exact, so they become unknown. (An entry may be stale, its cell final in an
            # earlier bucket: that cell keeps its distance.)
            for t in range(nr):
                for i in range(size[t]):
                    v = ring[t * cap + i]
                    if dist[v] >= bucket:
                        dist[v] = np.inf
            return True, float(bucket)
        b = bucket & ring_mask
        todo = size[b]
        fullest = np.int64(0)  # a loop, not size.max(): that compiles three more kernels
        for t in range(nr):
            fullest = max(fullest, size[t])
        if 8 * todo + fullest > cap:
            ring, cap = _regrow(ring, cap, size, 8 * todo + fullest)
        first = b * cap
        for i in range(todo):
            u = np.int64(ring[first + i])
            du = dist[u]
            if int(du) != bucket:
                continue  # a stale entry: u improved into an earlier bucket
            done += 1
            if (done & 65535) == 0 and stop[0] != 0:
                return False, limit
            if u == until:
                limit = factor * du + margin
            bits = lmask[u]
            cu = np.int64(cost[u]) if weighted else 0
            for k in range(8):
                if (bits >> k) & 1 == 0:
                    continue
                v = u + off[k]
                nd = du + (tbl[k * 199 + cu + np.int64(cost[v])] if weighted else STEP[k])
                dv = dist[v]
                if nd < dv:
                    dist[v] = nd
                    t = int(nd)
                    if dv != np.inf and t == int(dv):
                        # v stays in the bucket it is filed under: that entry reads the
                        # lower distance when the bucket comes, a second would expand v twice
                        continue
                    t &= ring_mask
                    ring[t * cap + size[t]] = v
                    size[t] += 1
                    pending += 1
        pending -= size[b]
        size[b] = 0
        bucket += 1
    return True, np.inf


@nb.njit(**JIT)
def bounded_values(
    dist: np.ndarray, out: np.ndarray, grid: PaddedGrid, source: int, limit: float
) -> int:
    """The field of a bounded `geodesic_fill` (stopped at `limit`): float32 into `out`,
    `dist`'s exact value where it has one, and elsewhere on free cells the lower bound
    max(limit, octile(c, source)), lowered by a relative 1e-9 as the band's bound is
    (every such cell costs `limit` or more, and at least its octile distance: a move
    costs at least its length); +inf on blocked cells. Admissible and consistent: a
    cell with an exact value d(c) < limit next to one without has d(c) + move cost >=
    the cost of that one >= limit, and both bounds grow by at most a move's length per
    move. Returns the number of cells with the exact value.

    Parameters
    ----------
    dist : ndarray of float64, shape (n,)
        The bounded fill's distances (+inf where it has none).
    out : ndarray of float32, shape (n,)
        Receives the field per padded cell, in cells of length.
    grid : PaddedGrid
        The padded map (its free mask).
    source : int
        Padded flat index of the fill's source (the goal of a plan).
    limit : float
        The fill's limit, in cells of length.

    Returns
    -------
    int
        The cells with the exact value.
    """
    wp = grid.wp
    free = grid.free
    sr = source // wp
    col = np.abs(np.arange(wp) - source % wp).astype(np.float64)
    shrink = 1.0 - 1e-9
    exact = 0
    for r in range(dist.shape[0] // wp):
        base = r * wp
        ag = float(abs(r - sr))
        for c in range(wp):
            v = base + c
            d = dist[v]
            if d < np.inf:
                out[v] = np.float32(d)
                exact += 1
            elif free[v] != 0:
                lo = min(ag, col[c])
                lb = max(limit, max(ag, col[c]) - lo + SQRT2 * lo)
                out[v] = np.float32(lb * shrink)
            else:
                out[v] = np.float32(np.inf)
    return exact


@nb.njit(**JIT)
def geodesic_distances(
    grid: PaddedGrid, source: int, stop: np.ndarray, until: int, factor: float, margin: float
) -> tuple:
    """Exact shortest-path cost from `source` to every cell over the legal moves of
    `grid` (`move_cost`: lengths 1 and sqrt 2, weighted by the traversal cost when
    grid.hw > 0), +inf where unreachable; float64 (n,).

    Dinitz's bucket variant of Dijkstra: with buckets one unit wide (no move costs less
    than 1), no cell of a bucket can improve another of the same bucket, so each bucket
    is final once reached and needs no ordering inside. A move reaches at most
    sqrt 2 x (1 + 198 hw) units further, so a ring of that many buckets + 2 suffices (3
    without cost; rounded up to a power of two). Move costs are symmetric, so this is
    also the cost from every cell to `source`.

    With `until` >= 0 the search is bounded: once cell `until` is final at distance d, it
    stops past factor * d + margin, and every cell further away stays +inf (tentative
    distances included). Returns (dist, completed, limit): completed is False if
    `stop[0]` was raised (checked every 65536 cells); limit is where a bounded search
    stopped, an integer L > factor * d + margin: every cell whose cost is below L has its
    exact value, every other one is +inf and costs L or more; limit is inf if the search
    ran out of cells first (every value exact: +inf is unreachable).
    (`geodesic_fill` is the same search into an array the caller allocates.)

    Parameters
    ----------
    grid : PaddedGrid
        The padded map (legal moves, traversal cost, hw).
    source : int
        Padded flat index of the source (the goal of a plan).
    stop : ndarray of uint8, shape (1,)
        The stop flag (non-zero = stop).
    until : int
        Padded flat index of the cell that bounds the search, or -1 (unbounded).
    factor, margin : float
        The bound: factor * d(until) + margin, in cells of length.

    Returns
    -------
    tuple of (ndarray of float64, bool, float)
        (dist, completed, limit) as described above.
    """
    dist = np.empty(grid.lmask.shape[0], dtype=np.float64)
    complete, limit = geodesic_fill(dist, grid, source, stop, until, factor, margin)
    return dist, complete, limit
