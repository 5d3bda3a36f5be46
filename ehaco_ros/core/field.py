"""The geodesic field d(c, goal) of eq (9) and the plain heuristic fields of eq (8):
the exact bucket fill (`geodesic_fill`), the band (`geodesic_band`, exact where a walk
from the start can go) and the sweep (`geodesic_sweep`, exact everywhere), on the padded
layout of core/moves.py. Distances are in cells (weighted by the traversal cost).
"""

from __future__ import annotations

import math
import threading
import time
from collections import OrderedDict
from typing import NamedTuple, Protocol

import numba as nb
import numpy as np

from ehaco_ros.core.jit import JIT, fill_inf, grow
from ehaco_ros.core.moves import (
    DC,
    DR,
    SQRT2,
    STEP,
    Grid,
    heuristic,
    legal_moves_into,
    offsets,
    pad,
)


@nb.njit(**JIT)
def heuristic_field(n: int, wp: int, goal: int, octile: bool) -> np.ndarray:
    """d(c, goal) (`heuristic`) for every padded cell c, as eq (8)/(9) read it."""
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
def geodesic_fill(
    dist: np.ndarray,
    grid: Grid,
    source: int,
    stop: np.ndarray,
    until: int,
    factor: float,
    margin: float,
) -> tuple:
    """`geodesic_distances` into `dist` (float64, one per padded cell, written here), so
    that the caller allocates it: a numpy allocation of this size is backed by huge pages
    (numpy asks for them), a numba one is not, and with 4 kB pages the search front of a
    16 M-cell map misses the TLB on almost every cell. Returns (completed, limit)."""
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
    ring = [np.empty(1024, dtype=np.int64) for _ in range(nr)]
    size = np.zeros(nr, dtype=np.int64)
    dist[source] = 0.0
    ring[0][0] = source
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
                    v = ring[t][i]
                    if dist[v] >= bucket:
                        dist[v] = np.inf
            break
        b = bucket & ring_mask
        i = 0
        while i < size[b]:
            u = ring[b][i]
            i += 1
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
                    if size[t] == ring[t].shape[0]:
                        ring[t] = grow(ring[t], size[t] + 1)
                    ring[t][size[t]] = v
                    size[t] += 1
                    pending += 1
        pending -= size[b]
        size[b] = 0
        bucket += 1
    return True, limit


@nb.njit(**JIT)
def geodesic_distances(
    grid: Grid, source: int, stop: np.ndarray, until: int, factor: float, margin: float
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
    `stop[0]` was raised (checked every 65536 cells); limit is the bound (inf if none).
    (`geodesic_fill` is the same search into an array the caller allocates.)
    """
    dist = np.empty(grid.lmask.shape[0], dtype=np.float64)
    complete, limit = geodesic_fill(dist, grid, source, stop, until, factor, margin)
    return dist, complete, limit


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
    grid: Grid,
    source: int,
    target: int,
    stop: np.ndarray,
    slack: float,
    margin: float,
    max_closed: int,
    clean: bool,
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
    of a grid). Only a completed search leaves `dist` +inf on every cell.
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
    size = np.zeros(nr, dtype=np.int64)
    dist[source] = 0.0
    bucket = int(_octile(source // wp - tr, source % wp - tc))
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
            if (done & 65535) == 0 and stop[0] != 0:
                return False, np.inf, False, 0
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
    rows swept).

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
    completed is False if `stop[0]` was raised (checked every 64 row sweeps).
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
# Row sweeps after which `geodesic_sweep` gives up and the field is filled exactly
# (`geodesic_fill`), as many as this many passes over the grid's rows
SWEEP_MAX_PASSES = 6
# ... or sooner, when its first pass each way reached fewer than this share of the free
# cells (a maze, rooms): the fill then costs less than the sweeps still to come
# (benchmarks/field.py).
SWEEP_MIN_REACHED_SHARE = 0.5


_warm = threading.Event()


def warm() -> float:
    """Compile (or load from numba's cache) the field's kernels on a tiny grid, with and
    without a traversal cost, once per process; returns seconds taken. A FieldCache of a
    grid that will compute band fields calls it when it is made (on the node's map
    worker), so that no plan's time budget pays for the band and the sweep."""
    t0 = time.perf_counter()
    if _warm.is_set():
        return time.perf_counter() - t0
    free_p = pad(np.ones((3, 3), dtype=bool))
    n, wp, stop = free_p.shape[0], 5, np.zeros(1, dtype=np.uint8)
    lmask = np.empty(n, dtype=np.uint8)
    legal_moves_into(free_p, wp, False, lmask)
    grid = Grid(free_p, lmask, wp, np.zeros(n, np.uint8), 0.0)
    for hw in (0.0, 0.01):
        out = np.empty(n, dtype=np.float32)
        g = grid._replace(hw=hw)
        geodesic_fill(np.empty(n), g, 6, stop, -1, 1.0, 0.0)
        geodesic_band(np.empty(n), out, g, 6, 18, stop, BAND_SLACK, BAND_MARGIN, n, False)
        geodesic_sweep(np.empty(n), g, 6, stop, n)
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
    """Where a field's per-cell arrays come from and go back to (a `PreparedGrid`), with
    what each holds (`holds`: +inf on every cell for a scratch that a band search left
    clean, None if not known)."""

    def take_array(self, name: str, dtype: type) -> np.ndarray: ...

    def take_filled(self, name: str, dtype: type) -> tuple[np.ndarray, float | None]: ...

    def keep_array(
        self, name: str, array: np.ndarray, replace: bool = True, holds: float | None = None
    ) -> None: ...


class FieldCache:
    """The geodesic fields of one prepared grid, per (goal, weight): the choice between
    the exact fill, the band and the sweep (`field`), and at most FIELD_CACHE_SIZE fields
    kept. Thread-safe. A grid of more than BOUNDED_FIELD_CELLS cells (`cells`) compiles
    the field's kernels when its cache is made (`warm`)."""

    def __init__(self, cells: int) -> None:
        if cells > BOUNDED_FIELD_CELLS:
            warm()
        self.computations = 0  # geodesic fields computed (not served from the cache)
        # (goal, hw) -> (values, start of a band field or -1, its limit, exact everywhere,
        # cells the band's search closed (-1 for a full field))
        self.entries: OrderedDict[tuple[int, float], tuple] = OrderedDict()
        self._lock = threading.Lock()

    def field(
        self,
        grid: Grid,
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

        Without `start`, or on grids of at most BOUNDED_FIELD_CELLS cells, the field is
        exact everywhere (`geodesic_fill`, a bucket Dijkstra). On larger grids,
        with `start` given, it is a band field (`geodesic_band`, A* from the goal
        towards the start): exact at the start and on every cell of every path from the
        start costing at most (1 + BAND_SLACK) x the optimum + BAND_MARGIN (every cell an
        ant on a near-optimal path reads), a lower bound elsewhere; `exact` is False then
        (True if the search reached every cell it could, e.g. an unreachable start) and
        `exact_at_start` True. A cached band field serves a later start only if that
        start's band lies within it (a robot moving along its path); otherwise the field
        is computed again for the new start. A band search that would close more than
        BAND_MAX_CLOSED_SHARE of the cells stops, and the exact field is swept instead
        (`geodesic_sweep`; the same values as `geodesic_fill`), unless the sweeps
        would not settle soon (their first pass each way reached less than
        SWEEP_MIN_REACHED_SHARE of the free cells, or SWEEP_MAX_PASSES passes did not
        settle): then the exact field is filled (`geodesic_fill`).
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
    grid: Grid,
    goal: int,
    start: int,
    flag: np.ndarray,
    clean: bool,
) -> tuple[bool, tuple, bool]:
    """(completed, cache entry, whether `dist` is left +inf on every cell) of `field`'s
    band field, or, where the band would close too much of the grid, of the exact field:
    swept, or filled where the sweeps would not settle soon (the entry None if not
    completed); `clean`: `dist` is +inf on every cell now."""
    n = grid.lmask.shape[0]
    most = int(BAND_MAX_CLOSED_SHARE * n)
    complete, limit, exact, closed = geodesic_band(
        dist, values, grid, goal, start, flag, BAND_SLACK, BAND_MARGIN, most, clean
    )
    if closed < 0:  # gave up
        rows = n // grid.wp
        reached = int(SWEEP_MIN_REACHED_SHARE * np.count_nonzero(grid.free))
        complete, settled, _swept = geodesic_sweep(
            dist, grid, goal, flag, SWEEP_MAX_PASSES * rows, reached
        )
        if complete and not settled:  # a maze, rooms: the exact fill, whatever it closes
            complete, _ = geodesic_fill(dist, grid, goal, flag, -1, 1.0, 0.0)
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
    # octile(start, band_start) (triangle inequality); allow for values' rounding
    d = float(values[start]) * (1.0 + 1e-6)
    reach = heuristic(start // wp, start % wp, band_start // wp, band_start % wp, True)
    if (1.0 + BAND_SLACK) * d + BAND_MARGIN + reach + 1e-3 < limit:
        return Field(values, False, True)
    return None


def _exact_entry(dist: np.ndarray, values: np.ndarray) -> tuple:
    """The cache entry of an exact field: `dist` (float64) rounded into `values` to the
    nearest float32, as astype does."""
    values[:] = dist
    return (values, -1, math.inf, True, -1)
