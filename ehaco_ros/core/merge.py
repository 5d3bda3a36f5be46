"""Path merging (Step 6, eq 12-13): the shortest path over the union of the moves of an
iteration's ants (optionally widened by every legal move around it), by A*.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from ehaco_ros.core.jit import JIT, grow
from ehaco_ros.core.moves import DC, DR, OPP, PaddedGrid, heuristic, move_cost, offsets
from ehaco_ros.core.rules import Colony


@nb.njit(**JIT)
def _heap_push(hk: np.ndarray, hv: np.ndarray, size: int, key: float, val: int) -> int:
    """Push onto a binary min-heap (keys hk, values hv), moving parents down into the hole."""
    i = size
    while i > 0:
        p = (i - 1) // 2
        if hk[p] <= key:
            break
        hk[i] = hk[p]
        hv[i] = hv[p]
        i = p
    hk[i] = key
    hv[i] = val
    return size + 1


@nb.njit(**JIT)
def _heap_pop(hk: np.ndarray, hv: np.ndarray, size: int) -> int:
    """Remove the minimum (hk[0], hv[0]); the same comparisons as a swapping sift-down."""
    size -= 1
    key = hk[size]
    val = hv[size]
    i = 0
    while True:
        a = 2 * i + 1
        if a >= size:
            break
        b = a + 1
        m = b if (b < size and hk[b] < hk[a]) else a
        if key <= hk[m]:
            break
        hk[i] = hk[m]
        hv[i] = hv[m]
        i = m
    hk[i] = key
    hv[i] = val
    return size


@nb.njit(**JIT)
def add_moves(
    moves: np.ndarray, log: np.ndarray, o: int, k: int, wp: int, touched: np.ndarray, nt: int
) -> int:
    """Add the logged moves log[o:o + k] (cur * 8 + move, see `walk`) to the move-union
    graph (bit m at the cell for move m, OPP[m] at its target); cells are listed in `touched` the
    first time they gain an edge. Returns the new count. One call for many moves: an
    inlined helper with array arguments costs an atomic reference count increment and
    decrement per call, which took 3.5 x as long as the moves themselves.

    Parameters
    ----------
    moves : ndarray of uint8, shape (n,)
        The move-union graph: per padded cell, bit m set for move m; updated.
    log : ndarray of int64
        Logged moves, cell * 8 + move with the cell a padded flat index.
    o : int
        Offset of the first move in `log`.
    k : int
        Number of moves to add.
    wp : int
        Padded width W + 2, in cells.
    touched : ndarray of int32
        The graph's padded flat cells; needs room for nt + 2 * k entries.
    nt : int
        Entries of `touched` filled on entry.

    Returns
    -------
    int
        The new count of `touched`.
    """
    for j in range(o, o + k):
        a = log[j] >> 3
        m = log[j] & 7
        b = a + DR[m] * wp + DC[m]
        if moves[a] == 0:
            touched[nt] = a
            nt += 1
        moves[a] |= np.uint8(1 << m)
        if moves[b] == 0:
            touched[nt] = b
            nt += 1
        moves[b] |= np.uint8(1 << OPP[m])
    return nt


@nb.njit(**JIT)
def add_path_moves(
    grid: PaddedGrid, moves: np.ndarray, path: np.ndarray, n: int, touched: np.ndarray, nt: int
) -> tuple:
    """OR the moves of path[:n] into the move-union graph; returns (touched, nt).

    Parameters
    ----------
    grid : PaddedGrid
        The padded map.
    moves : ndarray of uint8, shape (n,)
        The move-union graph (bit m per move m), updated.
    path : ndarray of int32
        The path as padded flat indices, consecutive cells one move apart.
    n : int
        Cells of the path.
    touched : ndarray of int32
        The graph's padded flat cells, touched[:nt] filled, each listed once.
    nt : int
        Entries of `touched` filled on entry.

    Returns
    -------
    tuple of (ndarray of int32, int)
        `touched` (possibly grown) and its new count.
    """
    off = offsets(grid.wp)
    log = np.empty(max(n - 1, 0), dtype=np.int64)
    k = np.int64(0)  # see core.jit: a literal 0 would compile add_moves once more
    for i in range(n - 1):
        a = path[i]
        d = path[i + 1] - a
        for m in range(8):
            if off[m] == d:
                log[k] = np.int64(a) * 8 + m
                k += 1
                break
    touched = grow(touched, nt + 2 * n)
    return touched, add_moves(moves, log, np.int64(0), k, grid.wp, touched, nt)


@nb.njit(**JIT)
def widen_union(grid: PaddedGrid, moves: np.ndarray, touched: np.ndarray, nt: int) -> tuple:
    """`Merging.NEIGHBOURHOOD`: grow the merge graph (cells touched[:nt] with their move
    bits in `moves`) to every cell within one legal move of it, with every legal move
    between two of its cells. The merged path is then the cheapest path within one cell
    of the ants' paths and the best path so far, not only along their moves: a path that
    runs one cell beside the optimum for a stretch, which no single move can repair and
    which ants in open space meet again and again, is repaired in the same iteration.
    The graph stays symmetric (legal moves are). Returns (touched, nt), grown.

    Parameters
    ----------
    grid : PaddedGrid
        The padded map (legal moves in grid.lmask).
    moves : ndarray of uint8, shape (n,)
        The move-union graph (bit m per move m), updated.
    touched : ndarray of int32
        The graph's padded flat cells, touched[:nt] filled, each listed once.
    nt : int
        Entries of `touched` filled on entry.

    Returns
    -------
    tuple of (ndarray of int32, int)
        `touched` (possibly grown) and its new count.
    """
    off = offsets(grid.wp)
    lmask = grid.lmask
    touched = grow(touched, nt * 9 + 1)
    n0 = nt
    # every legal move of a graph cell (its new neighbours join the list); then the moves
    # between two new cells (a cell is in the graph once it has a move bit)
    for i in range(n0):
        u = touched[i]
        bits = lmask[u]
        for k in range(8):
            if (bits >> k) & 1:
                v = u + off[k]
                if moves[v] == 0:
                    touched[nt] = v
                    nt += 1
                moves[u] |= np.uint8(1 << k)
                moves[v] |= np.uint8(1 << OPP[k])
    for i in range(n0, nt):
        v = touched[i]
        bits = lmask[v]
        for k in range(8):
            if (bits >> k) & 1:
                w = v + off[k]
                if moves[w] != 0:
                    moves[v] |= np.uint8(1 << k)
                    moves[w] |= np.uint8(1 << OPP[k])
    return touched, nt


@nb.njit(inline="always", **JIT)
def _merge_h(hf: float, v: int, wp: int, gr: int, gc: int) -> float:
    """The merge's A* heuristic at cell v, given hf = merge_h[v] (inf without a field; see
    `merge_paths`). Scalars only: an array argument costs an atomic reference count
    increment and decrement at every inlined call."""
    if hf < np.inf:
        return hf * (1.0 - 1e-6)
    return heuristic(v // wp, v % wp, gr, gc, np.bool_(True))


@nb.njit(**JIT)
def _merge_search(
    grid: PaddedGrid,
    col: Colony,
    goal: int,
    merge_h: np.ndarray,
    hk: np.ndarray,
    hv: np.ndarray,
    size: int,
) -> tuple:
    """The A* loop of `merge_paths` on the heap hk, hv[:size]. Returns (size, done): done
    once the goal is popped or the heap is empty; not done, before popping, when the next
    expansion (at most 8 pushes) might not fit, so that the caller grows the heap and
    calls again (the same search: only the capacity changed). The loop never rebinds an
    array: numba would then count references on every edge (2.5 x the search's time)."""
    wp = grid.wp
    off = offsets(wp)
    cost = grid.cost
    hw = grid.hw
    dist = col.delta
    moves = col.moves
    parent = col.parent
    gr = goal // wp
    gc = goal % wp
    use_field = merge_h.shape[0] > 0
    cap = hk.shape[0]
    while size > 0:
        if size + 8 > cap:
            return size, False
        f = hk[0]
        u = hv[0]
        size = _heap_pop(hk, hv, size)
        d = dist[u]
        hu = _merge_h(np.float64(merge_h[u]) if use_field else np.inf, u, wp, gr, gc)
        if f > d + hu + 1e-9:
            continue  # stale heap entry
        if u == goal:
            break
        bits = moves[u]
        for k in range(8):
            if bits & (1 << k):
                v = u + off[k]
                nd = d + move_cost(k, u, v, cost, hw)
                if nd < dist[v] - 1e-12:
                    dist[v] = nd
                    parent[v] = k
                    hf = np.float64(merge_h[v]) if use_field else np.inf
                    size = _heap_push(hk, hv, size, nd + _merge_h(hf, v, wp, gr, gc), v)
    return size, True


@nb.njit(**JIT)
def merge_paths(
    grid: PaddedGrid,
    col: Colony,
    touched: np.ndarray,
    nt: int,
    start: int,
    goal: int,
    out: np.ndarray,
    merge_h: np.ndarray,
) -> int:
    """Path merging (Step 6, eq 12-13): the shortest path over the union of every move
    the iteration's ants made (dead-end branches included) and the best path so far.

    Any exchange of segments between common cells, eq (13), is a path in this
    graph, so the result is at least as short as every pairwise merge. Searched
    with A* and the octile distance, which is admissible and consistent for 8-connected
    moves (a traversal cost only raises move costs), so the result is the exact
    cheapest path of the graph under `move_cost`. With a traversal cost the octile
    distance is a weak bound (a move may cost three times its length) and A* would
    search most of the graph, so `merge_h`, the plan's weighted geodesic field when it
    has one, is the heuristic instead: the exact cost to the goal on the whole grid, a
    lower bound on any subgraph (scaled by 1 - 1e-6 against its float32 rounding; A*
    re-opens cells, so an admissible heuristic gives the exact optimum). Distances live in
    `col.delta` (all 0 before the iteration's deposits) on the graph's cells only, and
    are reset to 0. Clears the graph. Returns the length of the path written to `out`
    (room for every graph cell), 0 if the goal is not in the graph.

    Parameters
    ----------
    grid : PaddedGrid
        The padded map (legal moves, traversal cost, hw).
    col : Colony
        The colony: the graph in col.moves, distances in col.delta, moves back in
        col.parent.
    touched : ndarray of int32
        The graph's padded flat cells, touched[:nt] filled, each listed once.
    nt : int
        Entries of `touched` filled on entry.
    start, goal : int
        Padded flat indices of the start and goal cells.
    out : ndarray of int32
        Receives the merged path (padded flat indices, start first).
    merge_h : ndarray of float32, shape (n,) or (0,)
        The weighted geodesic cost to the goal per padded cell, in cells of length; empty
        for the octile distance.

    Returns
    -------
    int
        Cells of the merged path written to out[:m]; 0 if none.
    """
    wp = grid.wp
    off = offsets(wp)
    dist = col.delta
    moves = col.moves
    parent = col.parent
    m = 0
    gr = goal // wp
    gc = goal % wp
    if nt > 0 and moves[start] != 0 and moves[goal] != 0:
        for i in range(nt):
            dist[touched[i]] = np.inf
        hk = np.empty(2 * nt + 16, dtype=np.float64)
        hv = np.empty(2 * nt + 16, dtype=np.int64)
        dist[start] = 0.0
        hs = np.float64(merge_h[start]) if merge_h.shape[0] > 0 else np.inf
        size = _heap_push(hk, hv, np.int64(0), _merge_h(hs, start, wp, gr, gc), start)
        while True:
            size, done = _merge_search(grid, col, goal, merge_h, hk, hv, size)
            if done:
                break
            hk = grow(hk, size + 8)
            hv = grow(hv, size + 8)
        if dist[goal] < np.inf:
            v = goal
            while v != start:
                out[m] = v
                m += 1
                v -= off[parent[v]]
            out[m] = start
            m += 1
            for i in range(m // 2):
                out[i], out[m - 1 - i] = out[m - 1 - i], out[i]
        for i in range(nt):
            dist[touched[i]] = 0.0
    for i in range(nt):
        moves[touched[i]] = 0
    return m
