"""Reference shortest paths with scipy.sparse.csgraph (tests and benchmarks only).

scipy is a development dependency: nothing in ehaco_ros.core or ehaco_ros.ros
imports this module. Cells are (row, col); the move model is the core's
(8-connected, costs 1 / sqrt(2), corner cutting optional), with the core's traversal
cost when one is given (percent 0..99 per cell, c = percent / 100): a move costs
length x (1 + cost_weight x the mean c of its two cells), as moves.PaddedGrid.
"""

from __future__ import annotations

import math

import numpy as np


def grid_graph(
    free: np.ndarray,
    allow_corner_cutting: bool = False,
    cost: np.ndarray | None = None,
    cost_weight: float = 0.0,
):
    """The move graph of a bool free mask as a scipy CSR matrix over flat row-major cells
    (edge weights: move lengths, weighted by `cost` (H, W, percent) with `cost_weight`)."""
    from scipy.sparse import csr_matrix

    free = np.asarray(free, dtype=bool)
    weighted = cost is not None and cost_weight > 0
    c = np.asarray(cost).astype(np.float64) if weighted else None
    hw = float(cost_weight) / 200.0
    h, w = free.shape
    idx = np.arange(h * w).reshape(h, w)
    rows, cols, vals = [], [], []
    for dr, dc in ((0, 1), (1, 0), (1, 1), (1, -1)):
        r0, r1 = 0, h - dr
        c0, c1 = max(0, -dc), min(w, w - dc)
        a = free[r0:r1, c0:c1] & free[r0 + dr : r1 + dr, c0 + dc : c1 + dc]
        if dr and dc and not allow_corner_cutting:
            a &= free[r0 + dr : r1 + dr, c0:c1] & free[r0:r1, c0 + dc : c1 + dc]
        src = idx[r0:r1, c0:c1][a]
        dst = idx[r0 + dr : r1 + dr, c0 + dc : c1 + dc][a]
        step = math.sqrt(2.0) if (dr and dc) else 1.0
        if c is not None:
            cf = c.ravel()
            val = step * (1.0 + hw * (cf[src] + cf[dst]))
        else:
            val = np.full(len(src), step)
        rows += [src, dst]
        cols += [dst, src]
        vals += [val, val]
    r = np.concatenate(rows) if rows else np.empty(0, dtype=np.int64)
    c = np.concatenate(cols) if cols else np.empty(0, dtype=np.int64)
    v = np.concatenate(vals) if vals else np.empty(0)
    return csr_matrix((v, (r, c)), shape=(h * w, h * w))


def distances_from(
    free: np.ndarray,
    source: tuple[int, int],
    allow_corner_cutting: bool = False,
    cost: np.ndarray | None = None,
    cost_weight: float = 0.0,
) -> np.ndarray:
    """(H, W) shortest-path costs from `source` (inf where unreachable): lengths, or
    weighted costs with `cost` and `cost_weight` > 0."""
    from scipy.sparse.csgraph import dijkstra

    h, w = free.shape
    g = grid_graph(free, allow_corner_cutting, cost, cost_weight)
    d = dijkstra(g, directed=False, indices=source[0] * w + source[1])
    return d.reshape(h, w)


def optimal_cost(
    free: np.ndarray,
    start: tuple[int, int],
    goal: tuple[int, int],
    allow_corner_cutting: bool = False,
    cost: np.ndarray | None = None,
    cost_weight: float = 0.0,
) -> float:
    """Cost of a cheapest start->goal path (its length without a weighted cost; inf if
    none)."""
    return float(distances_from(free, start, allow_corner_cutting, cost, cost_weight)[goal])
