"""The band search's options as lab kernels, measured by `band_profile` beside the core's
`geodesic_band` (core/field/band.py): a band search whose heuristic also reads landmark
fields (ALT: a cheap tighter bound, or the exact field as the tightest one) over a ring
of buckets held in one 2-D int32 array, with counters of its queue; and pyastar2d's
A* loop (a binary heap, no closed set) re-written to count what it pops, on pyastar2d's
own graph. Neither is used by the package: they exist to report what each option gives.

Cells are padded flat indices (core/moves.py's layout) in the band kernel and flat
indices of the unpadded (H, W) map in the A*; costs in cells of length.
"""

from __future__ import annotations

import heapq
import math

import numba as nb
import numpy as np

from ehaco_ros.core.field.fill import _bucket_ring, _cost_table
from ehaco_ros.core.moves import DC, DR, SQRT2, STEP, PaddedGrid, offsets

JIT = dict(nogil=True, cache=True)
# landmark bounds are lowered by this much (cells) against their float32 rounding
LANDMARK_SLACK = 1e-3


@nb.njit(inline="always", **JIT)
def _octile(dr: int, dc: int) -> float:
    dr = abs(dr)
    dc = abs(dc)
    lo = min(dr, dc)
    return float(max(dr, dc) - lo) + SQRT2 * lo


@nb.njit(inline="always", **JIT)
def _bound(h: float, lm: np.ndarray, lt: np.ndarray, v: int) -> float:
    """max(h, |d(l, v) - d(l, target)|) over the landmarks l: the ALT bound (a triangle
    inequality each way), admissible and consistent as every such difference is."""
    for k in range(lm.shape[1]):
        a = abs(np.float64(lm[v, k]) - lt[k]) - LANDMARK_SLACK
        if a > h:
            h = a
    return h


@nb.njit(**JIT)
def _grow_ring(ring: np.ndarray) -> np.ndarray:
    out = np.empty((ring.shape[0], 2 * ring.shape[1]), dtype=ring.dtype)
    for t in range(ring.shape[0]):
        for i in range(ring.shape[1]):
            out[t, i] = ring[t, i]
    return out


@nb.njit(**JIT)
def band_variant(
    dist: np.ndarray,
    out: np.ndarray,
    grid: PaddedGrid,
    source: int,
    target: int,
    slack: float,
    margin: float,
    lm: np.ndarray,
    lt: np.ndarray,
) -> tuple:
    """`geodesic_band`'s search and field (the same invariants and the same values on
    the cells it closes) with h = max(octile, the landmark bounds of `lm`), its ring
    one (buckets, capacity) int32 array; `dist` must be +inf on every cell and is left
    so. `lm` (n, k) float32 holds d(l, c) per landmark l (0 where l does not reach c;
    a cell's k values side by side, one cache line per relaxation),
    `lt` (k,) float64 d(l, target). The output pass computes the bound per cell
    (max(L - h(c), octile(c, source))), a scalar loop that reads the landmarks.

    Returns
    -------
    tuple of (float, bool, int, int, int, int)
        (limit, exhausted, closed, pops, pushes, re-opened): pops counts every entry
        taken from the ring (stale ones too), pushes every entry filed.
    """
    lmask = grid.lmask
    cost = grid.cost
    hw = grid.hw
    wp = grid.wp
    off = offsets(wp)
    nr = _bucket_ring(hw, 2.0)
    ring_mask = nr - 1
    weighted = hw != 0.0
    tbl = _cost_table(hw)
    tr = target // wp
    tc = target % wp
    inv_wp = 1.0 / wp
    ring = np.empty((nr, 4096), dtype=np.int32)
    size = np.zeros(nr, dtype=np.int64)
    dist[source] = 0.0
    h0 = _bound(_octile(source // wp - tr, source % wp - tc), lm, lt, source)
    bucket = int(h0)
    ring[bucket & ring_mask, 0] = source
    size[bucket & ring_mask] = 1
    pending = 1
    closed = 0
    pops = 0
    pushes = 1
    reopened = 0
    shut = np.empty(1 << 16, dtype=np.int32)
    done = 0
    stop_at = np.inf
    while pending > 0 and bucket <= stop_at:
        b = bucket & ring_mask
        i = 0
        while i < size[b]:
            u = np.int64(ring[b, i])
            i += 1
            pops += 1
            du = dist[u]
            if math.copysign(1.0, du) < 0.0:
                continue
            dist[u] = -du
            closed += 1
            if done == shut.shape[0]:
                bigger = np.empty(2 * done, dtype=np.int32)
                bigger[:done] = shut
                shut = bigger
            shut[done] = u
            done += 1
            ru = int(u * inv_wp)  # u // wp without a division, as geodesic_band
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
                    closed -= 1
                    reopened += 1
                hv = _bound(_octile(ru + DR[k] - tr, cu_ + DC[k] - tc), lm, lt, v)
                t = int(nd + hv)
                dist[v] = nd
                if not was_closed and dv != np.inf and t == int(dv + hv):
                    continue
                t &= ring_mask
                if size[t] == ring.shape[1]:
                    ring = _grow_ring(ring)
                ring[t, size[t]] = v
                size[t] += 1
                pending += 1
                pushes += 1
        pending -= size[b]
        size[b] = 0
        bucket += 1
        if stop_at == np.inf and math.copysign(1.0, dist[target]) < 0.0:
            stop_at = -dist[target] * (1.0 + slack) + margin
    exhausted = pending == 0
    limit = np.inf if exhausted else float(bucket)
    _write_field(out, grid, source, target, limit, lm, lt)
    for i in range(done):
        u = shut[i]
        if dist[u] <= 0.0:
            out[u] = -dist[u]
        dist[u] = np.inf
    for t in range(nr):
        for i in range(size[t]):
            dist[ring[t, i]] = np.inf
    return limit, exhausted, closed, pops, pushes, reopened


@nb.njit(**JIT)
def _write_field(
    out: np.ndarray, grid: PaddedGrid, source: int, target: int, limit: float, lm, lt
) -> None:
    """The band's bound max(L - h(c), octile(c, source)) (lowered by a relative 1e-9, as
    `geodesic_band`) on every free cell, +inf on blocked ones (all, if exhausted): row
    by row over column tables, as `geodesic_band` writes it with h = octile, then
    with the landmarks only where they can change it: h >= octile, so L - h wins over
    octile(c, source) only where octile(c, target) + octile(c, source) < L, an interval
    of each row (a convex function's sublevel set)."""
    wp = grid.wp
    free = grid.free
    if limit == np.inf:
        out[:] = np.inf
        return
    tr, tc = target // wp, target % wp
    sr, sc = source // wp, source % wp
    col_t = np.abs(np.arange(wp) - tc).astype(np.float64)
    col_s = np.abs(np.arange(wp) - sc).astype(np.float64)
    shrink = 1.0 - 1e-9
    diag = SQRT2 - 1.0
    inf32 = np.float32(np.inf)
    for r in range(out.shape[0] // wp):
        base = r * wp
        at = float(abs(r - tr))
        ag = float(abs(r - sr))
        row = out[base : base + wp]
        row_free = free[base : base + wp]
        for c in range(wp):
            bt = col_t[c]
            bs = col_s[c]
            h = max(at, bt) + diag * min(at, bt)
            lb = max(limit - h, max(ag, bs) + diag * min(ag, bs))
            row[c] = np.float32(lb * shrink) if row_free[c] != 0 else inf32
        if lm.shape[1] == 0:
            continue
        c0, c1 = _ellipse_row(r - tr, r - sr, tc, sc, wp, limit)
        for c in range(c0, c1 + 1):
            if row_free[c] != 0:
                h = _bound(_octile(r - tr, c - tc), lm, lt, base + c)
                lb = max(limit - h, _octile(r - sr, c - sc))
                row[c] = np.float32(lb * shrink)


@nb.njit(**JIT)
def _ellipse_row(dt: int, ds: int, tc: int, sc: int, wp: int, limit: float) -> tuple:
    """The columns c of a row (dt, ds rows from the target and source) with
    octile(dt, c - tc) + octile(ds, c - sc) < limit: (c0, c1), empty if c0 > c1."""
    best, cbest = np.inf, 0
    for c in (tc - abs(dt), tc, tc + abs(dt), sc - abs(ds), sc, sc + abs(ds)):
        c = min(max(c, 0), wp - 1)
        f = _octile(dt, c - tc) + _octile(ds, c - sc)
        if f < best:
            best, cbest = f, c
    if best >= limit:
        return 1, 0
    lo, hi = 0, cbest  # the first column inside, in [lo, hi]
    while lo < hi:
        mid = (lo + hi) // 2
        if _octile(dt, mid - tc) + _octile(ds, mid - sc) < limit:
            hi = mid
        else:
            lo = mid + 1
    c0 = lo
    lo, hi = cbest, wp - 1  # the last column inside
    while lo < hi:
        mid = (lo + hi + 1) // 2
        if _octile(dt, mid - tc) + _octile(ds, mid - sc) < limit:
            lo = mid
        else:
            hi = mid - 1
    return c0, lo


@nb.njit(**JIT)
def astar_pops(weights: np.ndarray, h: int, w: int, start: int, goal: int) -> tuple:
    """pyastar2d's `astar` loop (8 moves, a move costs the weight of the cell it enters,
    h = the L-inf distance, a binary heap with repeated entries and no closed set: every
    entry popped is expanded), to count its work; ties may break otherwise than
    std::priority_queue's. `weights` (H * W,) float32, +inf on blocked cells.

    Returns
    -------
    tuple of (int, int, float)
        (entries popped and expanded, distinct cells expanded, cost of the path found;
        inf if none).
    """
    costs = np.full(h * w, np.inf, dtype=np.float32)
    seen = np.zeros(h * w, dtype=np.bool_)
    costs[start] = 0.0
    heap = [(np.float32(0.0), start)]
    gr, gc = goal // w, goal % w
    pops = 0
    distinct = 0
    while len(heap) > 0:
        _p, u = heap[0]
        if u == goal:
            return pops, distinct, float(costs[goal])
        heapq.heappop(heap)
        pops += 1
        if not seen[u]:
            seen[u] = True
            distinct += 1
        r, c = u // w, u % w
        for dr in range(-1, 2):
            for dc in range(-1, 2):
                rr, cc = r + dr, c + dc
                if (dr == 0 and dc == 0) or rr < 0 or rr >= h or cc < 0 or cc >= w:
                    continue
                v = rr * w + cc
                nc = costs[u] + weights[v]
                if nc < costs[v]:
                    costs[v] = nc
                    hv = np.float32(max(abs(rr - gr), abs(cc - gc)))
                    heapq.heappush(heap, (np.float32(nc + hv), v))
    return pops, distinct, np.inf
