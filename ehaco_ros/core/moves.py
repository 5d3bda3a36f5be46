"""The grid model as the kernels see it: the padded flat layout, the 8 moves and their
legality (the corner rule), move and path costs with the traversal cost, reachability,
move counts, and the inflation distance.

Layout shared by all kernels: the (H, W) free mask is padded with one blocked cell on
every side and flattened row-major, so a cell (row, col) has index
(row + 1) * Wp + (col + 1) with Wp = W + 2, and a neighbour is index + OFF[k] with no
bounds check. Move k follows grid.MOVES: 0-3 straight (N, S, W, E), 4-7 diagonal
(NW, NE, SW, SE); OPP[k] is the reverse move. Distances are in cells.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba as nb
import numpy as np

from ehaco_ros.core.jit import JIT

SQRT2 = math.sqrt(2.0)
DR = np.array([-1, 1, 0, 0, -1, -1, 1, 1], dtype=np.int64)
DC = np.array([0, 0, -1, 1, -1, 1, -1, 1], dtype=np.int64)
OPP = np.array([1, 0, 3, 2, 7, 6, 5, 4], dtype=np.int64)
STEP = np.array([1.0, 1.0, 1.0, 1.0, SQRT2, SQRT2, SQRT2, SQRT2], dtype=np.float64)


class PaddedGrid(NamedTuple):
    """The map as the kernels see it (padded flat layout, see the module docstring).

    Traversal cost: a cell's cost is a percentage p in 0..99 (the OccupancyGrid scale,
    c = p / 100 in [0, 1)). With `hw` > 0, move k from u to v costs
    STEP[k] * (1 + hw * (cost[u] + cost[v])), hw = cost_weight / 200: the move's length
    times 1 + cost_weight x the mean c of its two cells (symmetric, so a field computed
    from the goal is also the cost to reach it). With `hw` = 0 (`cost` then empty) a
    move costs its length, STEP[k], exactly as the paper's eq (7).
    """

    free: np.ndarray  # uint8 (n,): 1 = traversable
    lmask: np.ndarray  # uint8 (n,): bit k set when move k from the cell is legal
    wp: int  # padded width W + 2
    cost: np.ndarray  # uint8 (n,): traversal cost per cell in percent (0..99), or empty
    hw: float  # cost_weight / 200 (0 = moves cost their length)


def pad(free: np.ndarray) -> np.ndarray:
    """The kernels' layout: a blocked border of one cell, flattened row-major as uint8.

    Parameters
    ----------
    free : ndarray of bool, shape (H, W)
        True = traversable, indexed (row, col).

    Returns
    -------
    ndarray of uint8, shape ((H + 2) * (W + 2),)
        1 = traversable; cell (row, col) at padded flat index (row + 1) * (W + 2) + col + 1.
    """
    h, w = free.shape
    p = np.zeros((h + 2, w + 2), dtype=np.uint8)
    p[1:-1, 1:-1] = free
    return p.ravel()


@nb.njit(**JIT)
def offsets(wp: int) -> np.ndarray:
    """The flat index offset of each of the 8 moves (grid.MOVES order) in the padded layout.

    Parameters
    ----------
    wp : int
        Padded width W + 2, in cells.

    Returns
    -------
    ndarray of int64, shape (8,)
        OFF[k] = DR[k] * wp + DC[k]: padded flat index of the neighbour minus that of the cell.
    """
    off = np.empty(8, dtype=np.int64)
    for k in range(8):
        off[k] = DR[k] * wp + DC[k]
    return off


@nb.njit(**JIT)
def heuristic(r: int, c: int, gr: int, gc: int, octile: bool) -> float:
    """d(g, target) in cells: Euclidean, or octile (the exact free-space 8-connected length).

    Parameters
    ----------
    r, c : int
        (row, col) of the cell g, padded or not (only the differences to gr, gc count).
    gr, gc : int
        (row, col) of the target, in the same frame as r, c.
    octile : bool
        Octile distance if True, else Euclidean.

    Returns
    -------
    float
        The distance in cells (float64).
    """
    dr = abs(r - gr)
    dc = abs(c - gc)
    if octile:
        lo = min(dr, dc)
        return float(max(dr, dc) - lo) + SQRT2 * lo
    return math.sqrt(float(dr * dr + dc * dc))


@nb.njit(inline="always", **JIT)
def move_cost(k: int, u: int, v: int, cost: np.ndarray, hw: float) -> float:
    """The cost of move k from u to v (see `PaddedGrid`): its length, weighted by the mean
    traversal cost of the two cells when hw > 0. (The same expression, in float64, as
    `path_cost` and the oracle's graph, so that their sums agree to the last bit.)

    Parameters
    ----------
    k : int
        Move index 0..7 (grid.MOVES order; only straight (k < 4) or diagonal matters).
    u, v : int
        Padded flat indices of the move's two cells.
    cost : ndarray of uint8, shape (n,)
        Traversal cost per padded cell in percent (0..99); not read when hw = 0.
    hw : float
        cost_weight / 200 (0 = the move costs its length).

    Returns
    -------
    float
        The move's cost in cells of length (float64).
    """
    if hw == 0.0:
        return STEP[k]
    return STEP[k] * (1.0 + hw * (np.float64(cost[u]) + np.float64(cost[v])))


@nb.njit(**JIT)
def legal(free: np.ndarray, cur: int, k: int, wp: int, allow_cut: bool) -> bool:
    """Move k from cur is legal: target free and, for a diagonal without corner cutting,
    both orthogonal side cells free.

    Parameters
    ----------
    free : ndarray of uint8, shape (n,)
        Padded flat free mask (1 = traversable).
    cur : int
        Padded flat index of the move's start.
    k : int
        Move index 0..7 (grid.MOVES order).
    wp : int
        Padded width W + 2, in cells.
    allow_cut : bool
        Allow a diagonal move past a blocked side cell.

    Returns
    -------
    bool
        True if the move is legal.
    """
    if free[cur + DR[k] * wp + DC[k]] == 0:
        return False
    if k >= 4 and not allow_cut:
        if free[cur + DR[k] * wp] == 0 or free[cur + DC[k]] == 0:
            return False
    return True


@nb.njit(**JIT)
def legal_moves(free: np.ndarray, wp: int, allow_cut: bool) -> np.ndarray:
    """Per padded cell, the bit mask of its legal moves (bit k = move k, see `legal`).

    Parameters
    ----------
    free : ndarray of uint8, shape (n,)
        Padded flat free mask (1 = traversable).
    wp : int
        Padded width W + 2, in cells.
    allow_cut : bool
        Allow a diagonal move past a blocked side cell.

    Returns
    -------
    ndarray of uint8, shape (n,)
        Per padded cell, bit k set when move k is legal (0 on blocked and border cells).
    """
    out = np.empty(free.shape[0], dtype=np.uint8)
    legal_moves_into(free, wp, allow_cut, out)
    return out


@nb.njit(**JIT)
def legal_moves_into(free: np.ndarray, wp: int, allow_cut: bool, out: np.ndarray) -> None:
    """`legal_moves` into `out` (uint8, one per padded cell), so that the caller allocates
    it (see `geodesic_fill`: numpy backs large arrays with huge pages).

    Parameters
    ----------
    free : ndarray of uint8, shape (n,)
        Padded flat free mask (1 = traversable).
    wp : int
        Padded width W + 2, in cells.
    allow_cut : bool
        Allow a diagonal move past a blocked side cell.
    out : ndarray of uint8, shape (n,)
        Written in place: per padded cell, bit k set when move k is legal.

    Returns
    -------
    ndarray of uint8, shape (n,)
        `out` itself.
    """
    n = free.shape[0]
    out[:] = 0
    for c in range(wp + 1, n - wp - 1):
        if free[c] == 0:
            continue
        up = free[c - wp]
        dn = free[c + wp]
        lf = free[c - 1]
        rt = free[c + 1]
        nw = free[c - wp - 1]
        ne = free[c - wp + 1]
        sw = free[c + wp - 1]
        se = free[c + wp + 1]
        if not allow_cut:
            nw &= up & lf
            ne &= up & rt
            sw &= dn & lf
            se &= dn & rt
        straight = up | (dn << 1) | (lf << 2) | (rt << 3)
        out[c] = straight | (nw << 4) | (ne << 5) | (sw << 6) | (se << 7)
    return out


@nb.njit(**JIT)
def cell_path_cost(path: np.ndarray, n: int, wp: int) -> float:
    """eq (7): the length of path[:n], the sum of its move lengths.

    Parameters
    ----------
    path : ndarray of int, shape (>= n,)
        Padded flat indices of consecutive cells, each one move from the previous.
    n : int
        Number of cells of the path to count.
    wp : int
        Padded width W + 2, in cells.

    Returns
    -------
    float
        The length in cells (float64): 1 per straight move, sqrt(2) per diagonal one.
    """
    cost = 0.0
    for i in range(n - 1):
        d = abs(path[i + 1] - path[i])
        cost += 1.0 if (d == 1 or d == wp) else SQRT2
    return cost


@nb.njit(**JIT)
def path_cost(grid: PaddedGrid, path: np.ndarray, n: int) -> float:
    """eq (7) with the traversal cost: the sum of `move_cost` along path[:n] (its length
    when grid.hw = 0). The L of eq (2)/(7) and of the deposits Q/L.

    Parameters
    ----------
    grid : PaddedGrid
        The padded map (free mask, legal moves, traversal cost, hw).
    path : ndarray of int, shape (>= n,)
        Padded flat indices of consecutive cells, each one move from the previous.
    n : int
        Number of cells of the path to count.

    Returns
    -------
    float
        The path's cost in cells of length (float64).
    """
    wp = grid.wp
    if grid.hw == 0.0:
        return cell_path_cost(path, n, wp)
    cost = grid.cost
    hw = grid.hw
    total = 0.0
    for i in range(n - 1):
        u = path[i]
        v = path[i + 1]
        d = abs(v - u)
        # move 0 is a straight move and move 4 a diagonal one: move_cost needs only that
        total += move_cost(0 if (d == 1 or d == wp) else 4, u, v, cost, hw)
    return total


@nb.njit(**JIT)
def reaches(lmask: np.ndarray, wp: int, source: int, target: int) -> bool:
    """Whether `target` can be reached from `source` by legal moves (a flood fill that
    stops at the target; 5 bytes a cell of scratch).

    Parameters
    ----------
    lmask : ndarray of uint8, shape (n,)
        Per padded cell, the bit mask of its legal moves (see `legal_moves`).
    wp : int
        Padded width W + 2, in cells.
    source, target : int
        Padded flat indices.

    Returns
    -------
    bool
        True if a sequence of legal moves leads from `source` to `target`.
    """
    if source == target:
        return True
    n = lmask.shape[0]
    seen = np.zeros(n, dtype=np.uint8)
    queue = np.empty(n, dtype=np.int32)
    off = offsets(wp)
    seen[source] = 1
    queue[0] = source
    head = 0
    tail = 1
    while head < tail:
        u = queue[head]
        head += 1
        bits = lmask[u]
        for k in range(8):
            if (bits >> k) & 1:
                v = u + off[k]
                if seen[v] == 0:
                    if v == target:
                        return True
                    seen[v] = 1
                    queue[tail] = v
                    tail += 1
    return False


@nb.njit(**JIT)
def bfs_steps(free: np.ndarray, wp: int, source: int, allow_cut: bool) -> np.ndarray:
    """Move count from `source` to every cell over legal moves (-1 = unreachable).

    The Two-stage ACO scent field (its "1-minus" rule: one unit less per pervasion step).

    Parameters
    ----------
    free : ndarray of uint8, shape (n,)
        Padded flat free mask (1 = traversable).
    wp : int
        Padded width W + 2, in cells.
    source : int
        Padded flat index of the source cell.
    allow_cut : bool
        Allow a diagonal move past a blocked side cell.

    Returns
    -------
    ndarray of int64, shape (n,)
        Per padded cell, the fewest moves from `source` (straight and diagonal count 1
        each), -1 where unreachable; all -1 if `source` is blocked.
    """
    n = free.shape[0]
    dist = np.empty(n, dtype=np.int64)
    dist[:] = -1
    queue = np.empty(n, dtype=np.int64)
    if free[source] == 0:
        return dist
    head = 0
    tail = 0
    dist[source] = 0
    queue[tail] = source
    tail += 1
    while head < tail:
        u = queue[head]
        head += 1
        for k in range(8):
            v = u + DR[k] * wp + DC[k]
            if dist[v] < 0 and legal(free, u, k, wp, allow_cut):
                dist[v] = dist[u] + 1
                queue[tail] = v
                tail += 1
    return dist


@nb.njit(**JIT)
def distance_lookup(blocked: np.ndarray, r2: int, table: np.ndarray) -> np.ndarray:
    """table[d2] for every cell, d2 its squared centre distance in cells to the nearest
    blocked cell of the (H, W) uint8 mask, exact for d2 <= r2; table[r2 + 1] where d2 >
    r2, and on blocked cells themselves table[0]. `table` has r2 + 2 entries. r2 need not
    be a square: a reach of 18.3 cells is r2 = 334, which takes in the cells at d2 = 325
    to 334 beyond the 18-cell square.

    A vertical distance per cell (capped at floor(sqrt r2) + 1, two passes), then per row
    the lower envelope of the parabolas V(q)^2 + (c - q)^2 (Felzenszwalb and
    Huttenlocher's squared distance transform), O(H x W) whatever r2; 2 bytes a cell of
    scratch. Used for the inflation cost (core.grid.inflation_cost).

    Parameters
    ----------
    blocked : ndarray of uint8, shape (H, W)
        1 = blocked, indexed (row, col); not padded.
    r2 : int
        The largest squared distance, in cells squared, looked up exactly.
    table : ndarray, shape (r2 + 2,)
        The value per squared distance 0..r2, then the value beyond r2.

    Returns
    -------
    ndarray, shape (H, W), of `table`'s dtype
        table[d2] per cell (row, col), as described above.
    """
    h, w = blocked.shape
    r = int(math.sqrt(float(r2)))  # no cell within r2 lies more than r rows away
    while (r + 1) * (r + 1) <= r2:
        r += 1
    while r * r > r2:
        r -= 1
    cap = r + 1
    v = np.empty((h, w), dtype=np.int16)
    for c in range(w):
        v[0, c] = 0 if blocked[0, c] else cap
    for i in range(1, h):
        for c in range(w):
            v[i, c] = 0 if blocked[i, c] else min(v[i - 1, c] + 1, cap)
    for i in range(h - 2, -1, -1):
        for c in range(w):
            v[i, c] = min(v[i, c], v[i + 1, c] + 1)
    out = np.empty((h, w), dtype=table.dtype)
    far = table[r2 + 1]
    apex = np.empty(w, dtype=np.int64)  # columns of the envelope's parabolas
    bound = np.empty(w + 1, dtype=np.float64)  # where each one starts to be the lowest
    for i in range(h):
        k = -1
        for q in range(w):
            vq = np.int64(v[i, q])
            if vq > r:
                continue  # nothing within r in this column: no parabola
            fq = float(vq * vq + q * q)
            s = -np.inf
            while k >= 0:
                p = apex[k]
                vp = np.int64(v[i, p])
                s = (fq - float(vp * vp + p * p)) / (2.0 * (q - p))
                if s > bound[k]:
                    break
                k -= 1  # the new parabola is lower wherever that one was the lowest
                s = -np.inf
            k += 1
            apex[k] = q
            bound[k] = s
        j = 0
        for c in range(w):
            if blocked[i, c]:
                out[i, c] = table[0]
                continue
            if k < 0:
                out[i, c] = far
                continue
            while j < k and bound[j + 1] <= c:
                j += 1
            p = apex[j]
            vp = np.int64(v[i, p])
            d2 = vp * vp + (c - p) * (c - p)
            out[i, c] = table[d2] if d2 <= r2 else far
    return out
