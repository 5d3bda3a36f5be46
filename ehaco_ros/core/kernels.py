"""numba kernels: every hot loop of the colony, with explicit dtypes and no Python objects.

Grid layout shared by all kernels: the (H, W) free mask is padded with one
blocked cell on every side and flattened row-major, so a cell (row, col) has
index (row + 1) * Wp + (col + 1) with Wp = W + 2, and a neighbour is
index + OFF[k] with no bounds check. Move k follows grid.MOVES: 0-3 straight
(N, S, W, E), 4-7 diagonal (NW, NE, SW, SE); OPP[k] is the reverse move.

Pheromone is stored as `tau` with a global scale `sigma` (true tau = sigma*tau):
evaporation, eq (4), multiplies sigma only, which is O(1) instead of O(H*W)
per iteration; the scale cancels in the transition rule, eq (3).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

SQRT2 = math.sqrt(2.0)
DR = np.array([-1, 1, 0, 0, -1, -1, 1, 1], dtype=np.int64)
DC = np.array([0, 0, -1, 1, -1, 1, -1, 1], dtype=np.int64)
OPP = np.array([1, 0, 3, 2, 7, 6, 5, 4], dtype=np.int64)
STEP = np.array([1.0, 1.0, 1.0, 1.0, SQRT2, SQRT2, SQRT2, SQRT2], dtype=np.float64)

# Visibility rules (the only thing besides switches that distinguishes the algorithms).
VIS_EQ8 = 0  # eta = 1 / (d(i,j) + d(j,T)), eq (8)
VIS_EQ9 = 1  # eta = 1 / (d(i,j) + d(j,T) - d(i,T) + eps), eq (9)
VIS_FIELD = 2  # eta = eta_field[j] (Two-stage ACO reading B: scent as heuristic)
VIS_STEP = 3  # eta = 1 / d(i,j) (Two-stage ACO reading A)

# Walk outcomes.
WALK_ARRIVED = 0
WALK_DEAD_END = 1  # blocked and not allowed to backtrack (traditional ACO: the ant dies)
WALK_BACKTRACKED_OUT = 2  # backtracked past the start
WALK_STEP_BUDGET = 3

_JIT = dict(nogil=True, cache=True)


@nb.njit(**_JIT)
def offsets(wp: int) -> np.ndarray:
    off = np.empty(8, dtype=np.int64)
    for k in range(8):
        off[k] = DR[k] * wp + DC[k]
    return off


@nb.njit(**_JIT)
def splitmix64(x: np.uint64) -> np.uint64:
    """One splitmix64 step: seeds one independent stream per (run, iteration, ant)."""
    x = x + np.uint64(0x9E3779B97F4A7C15)
    z = x
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return z ^ (z >> np.uint64(31))


@nb.njit(**_JIT)
def rand_uniform(state: np.ndarray) -> float:
    """xorshift64* in a 1-element uint64 array; returns a float in [0, 1)."""
    x = state[0]
    x ^= x >> np.uint64(12)
    x ^= x << np.uint64(25)
    x ^= x >> np.uint64(27)
    state[0] = x
    r = (x * np.uint64(2685821657736338717)) >> np.uint64(11)
    return float(r) * (1.0 / 9007199254740992.0)


@nb.njit(**_JIT)
def _pow(x: float, e: float) -> float:
    if e == 1.0:
        return x
    if e == 0.0:
        return 1.0
    if e == 2.0:
        return x * x
    return x**e


@nb.njit(**_JIT)
def heuristic(r: int, c: int, gr: int, gc: int, octile: bool) -> float:
    """d(g, target) in cells: Euclidean, or octile (the exact free-space 8-connected length)."""
    dr = abs(r - gr)
    dc = abs(c - gc)
    if octile:
        lo = min(dr, dc)
        return float(max(dr, dc) - lo) + SQRT2 * lo
    return math.sqrt(float(dr * dr + dc * dc))


@nb.njit(**_JIT)
def legal(free: np.ndarray, cur: int, k: int, wp: int, allow_cut: bool) -> bool:
    """Move k from cur is legal: target free and, for a diagonal without corner cutting,
    both orthogonal side cells free."""
    if free[cur + DR[k] * wp + DC[k]] == 0:
        return False
    if k >= 4 and not allow_cut:
        if free[cur + DR[k] * wp] == 0 or free[cur + DC[k]] == 0:
            return False
    return True


@nb.njit(**_JIT)
def legal_moves(free: np.ndarray, wp: int, allow_cut: bool) -> np.ndarray:
    """Per padded cell, the bit mask of its legal moves (bit k = move k, see `legal`)."""
    n = free.shape[0]
    out = np.zeros(n, dtype=np.uint8)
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


@nb.njit(**_JIT)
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


@nb.njit(**_JIT)
def visibility_weight(
    vis_mode: int, k: int, h_i: float, hfield: np.ndarray, eps: float, eta_field: np.ndarray,
    nbr: int,
) -> float:  # fmt: skip
    """eta_ij for move k to nbr; eq (8), eq (9), or the baselines' rules.

    h_i = d(i, T) and hfield[nbr] = d(j, T) (`heuristic_field`, read only by eq 8/9).
    """
    if vis_mode == VIS_EQ9:
        # d(i,j) + d(j,T) - d(i,T) >= 0 by the triangle inequality; eps > 0 keeps it finite.
        return 1.0 / (STEP[k] + hfield[nbr] - h_i + eps)
    if vis_mode == VIS_EQ8:
        return 1.0 / (STEP[k] + hfield[nbr])
    if vis_mode == VIS_FIELD:
        return eta_field[nbr]
    return 1.0 / STEP[k]


@nb.njit(inline="always", **_JIT)
def record_move(
    a: int, b: int, k: int, moves: np.ndarray, touched: np.ndarray, n_touched: np.ndarray
) -> None:
    """Add move k (a -> b) to the move-union graph: bit k at a, OPP[k] at b; cells get
    listed in `touched` the first time they gain an edge."""
    if moves[a] == 0:
        touched[n_touched[0]] = a
        n_touched[0] += 1
    moves[a] |= np.uint8(1 << k)
    if moves[b] == 0:
        touched[n_touched[0]] = b
        n_touched[0] += 1
    moves[b] |= np.uint8(1 << OPP[k])


@nb.njit(**_JIT)
def walk_ant(
    free: np.ndarray, wp: int, tau: np.ndarray, alpha: float, beta: float, eps: float,
    vis_mode: int, octile: bool, allow_cut: bool, backtracking: bool, max_steps: int,
    start: int, goal: int, stamp: np.ndarray, uid: int, rng: np.ndarray, path: np.ndarray,
    record_moves: bool, moves: np.ndarray, touched: np.ndarray, n_touched: np.ndarray,
    seen: np.ndarray, restrict: np.ndarray, eta_field: np.ndarray,
    force_dir: np.ndarray, pdg_gamma: float, lmask: np.ndarray, hfield: np.ndarray,
) -> tuple:  # fmt: skip
    """One ant from start towards goal, Steps 2-5.

    `lmask[c]` has bit k set when move k from c is legal (`legal_moves`), `hfield[c]`
    is d(c, target) (`heuristic_field`, used by eq 8/9); both are per-plan constants,
    precomputed so that a step reads them instead of re-deriving them per neighbour.

    The tabu list is `stamp == uid` (cells this ant has entered). Candidates are
    eq (1): legal, unvisited, free neighbours, picked by roulette on eq (3)
    weights tau^alpha * eta^beta. Blocked ants backtrack (Step 5): they pop their
    path; the popped cell stays tabu, so it is a proven dead end. Every forward
    move is OR-ed into `moves` (bit k at the source, OPP[k] at the target) for
    path merging. Returns (outcome, path_length, steps, new_cells).
    """
    off = offsets(wp)
    cand = np.empty(8, dtype=np.int64)
    kk = np.empty(8, dtype=np.int64)
    tv = np.empty(8, dtype=np.float64)
    ev = np.empty(8, dtype=np.float64)
    path[0] = start
    n = 1
    stamp[start] = uid
    new_cells = 0
    if seen[start] == 0:
        seen[start] = 1
        new_cells += 1
    steps = 0
    use_restrict = restrict.shape[0] > 0
    use_pdg = pdg_gamma > 0.0 and force_dir.shape[0] > 0
    # alpha = beta = 1 (the paper's EH-ACO setting): eq (3) weights are plain products,
    # accumulated while the candidates are collected; roulette is scale-free.
    unit_exp = alpha == 1.0 and beta == 1.0
    while True:
        cur = path[n - 1]
        if cur == goal:
            return WALK_ARRIVED, n, steps, new_cells
        if steps >= max_steps:
            return WALK_STEP_BUDGET, n, steps, new_cells
        h_i = hfield[cur] if vis_mode == VIS_EQ9 else 0.0
        cnt = 0
        total = 0.0
        lm = lmask[cur]
        for k in range(8):
            if (lm >> k) & 1 == 0:
                continue
            nbr = cur + off[k]
            if stamp[nbr] == uid:
                continue
            if use_restrict and restrict[nbr] != restrict[cur] - 1:
                continue
            e = visibility_weight(vis_mode, k, h_i, hfield, eps, eta_field, nbr)
            cand[cnt] = nbr
            kk[cnt] = k
            ev[cnt] = e
            if unit_exp:
                tv[cnt] = tau[nbr] * e
                total += tv[cnt]
            cnt += 1
        if cnt == 0:
            if not backtracking:
                return WALK_DEAD_END, n, steps, new_cells
            n -= 1  # Step 5: step back; the dead cell stays in the tabu list
            steps += 1
            if n == 0:
                return WALK_BACKTRACKED_OUT, 0, steps, new_cells
            continue
        # eq (3) by roulette. With alpha = beta = 1 the weights tau * eta are summed above
        # (roulette is scale-free); otherwise, or if that sum is 0 or not finite, they are
        # taken relative to the best candidate so that large exponents (alpha = 50 in
        # Sect. 4.1.3) neither overflow nor underflow.
        if not unit_exp or not (total > 0.0 and math.isfinite(total)):
            tmax = 0.0
            emax = 0.0
            for j in range(cnt):
                tmax = max(tmax, tau[cand[j]])
                emax = max(emax, ev[j])
            total = 0.0
            for j in range(cnt):
                a = _pow(tau[cand[j]] / tmax, alpha) if tmax > 0.0 else 1.0
                b = _pow(ev[j] / emax, beta) if emax > 0.0 else 1.0
                tv[j] = a * b
                total += tv[j]
        pick = cnt - 1
        if total > 0.0 and math.isfinite(total):
            u = rand_uniform(rng) * total
            acc = 0.0
            for j in range(cnt):
                acc += tv[j]
                if u < acc:
                    pick = j
                    break
        else:
            pick = min(int(rand_uniform(rng) * cnt), cnt - 1)
        nxt = cand[pick]
        if use_pdg:
            # ACO-PDG (Liu 2017, Sect. 3.2): the current cell's pheromone spreads to the
            # neighbour in the potential-field force direction, cone weight (r - xi) / r.
            fd = force_dir[cur]
            if fd >= 0:
                tgt = cur + DR[fd] * wp + DC[fd]
                if free[tgt] != 0:
                    radius = 1.5 * SQRT2
                    tau[tgt] += pdg_gamma * tau[cur] * (radius - STEP[fd]) / radius
        stamp[nxt] = uid
        if seen[nxt] == 0:
            seen[nxt] = 1
            new_cells += 1
        path[n] = nxt
        n += 1
        steps += 1
        if record_moves:
            record_move(cur, nxt, kk[pick], moves, touched, n_touched)


@nb.njit(**_JIT)
def cell_path_cost(path: np.ndarray, n: int, wp: int) -> float:
    """eq (7): sum of move costs along path[:n]."""
    cost = 0.0
    for i in range(n - 1):
        d = abs(path[i + 1] - path[i])
        cost += 1.0 if (d == 1 or d == wp) else SQRT2
    return cost


@nb.njit(**_JIT)
def shortcut(
    free: np.ndarray, wp: int, allow_cut: bool, path: np.ndarray, n: int,
    pos: np.ndarray, out: np.ndarray,
) -> int:  # fmt: skip
    """Geometric optimisation (Step 6): from each cell jump to the farthest later path
    cell one legal move away. Never lengthens a path: a jump replaces >= 2 moves
    (length >= 2) by one move (length <= sqrt(2)). One greedy pass is a fixed point:
    every later cell of the result was a candidate when its predecessor jumped.

    `pos` is an all -1 int64 scratch array of grid size, restored on return.
    `path[:n]` must be a simple path. Writes the result to out, returns its length.
    """
    for i in range(n):
        pos[path[i]] = i
    out[0] = path[0]
    m = 1
    i = 0
    while i < n - 1:
        cur = path[i]
        best = i + 1
        for k in range(8):
            j = pos[cur + DR[k] * wp + DC[k]]
            if j > best and legal(free, cur, k, wp, allow_cut):
                best = j
        out[m] = path[best]
        m += 1
        i = best
    for i in range(n):
        pos[path[i]] = -1
    return m


@nb.njit(**_JIT)
def diffuse_deposit(
    free: np.ndarray, wp: int, path: np.ndarray, n: int, amount: float, diffusion: bool,
    combine_max: bool, delta: np.ndarray, dstamp: np.ndarray, duid: int,
    dlist: np.ndarray, n_dlist: np.ndarray,
) -> None:  # fmt: skip
    """Add one ant's deposit to `delta`.

    Without diffusion: eq (5), `amount` = Q/L on each path cell. With diffusion:
    eq (11), the path convolved with the kernel of eq (10): 1 on the cell and 0.5
    on each free 8-neighbour. combine_max=False sums the kernels as eq (11) is
    written (a cell next to two path cells gets 2 x 0.5); combine_max=True takes,
    per ant, the max instead (path cells 1, other touched free cells 0.5).
    """
    for i in range(n):
        c = path[i]
        if delta[c] == 0.0:
            dlist[n_dlist[0]] = c
            n_dlist[0] += 1
        delta[c] += amount
        dstamp[c] = 2 * duid
    if not diffusion:
        return
    half = 0.5 * amount
    for i in range(n):
        c = path[i]
        for k in range(8):
            nbr = c + DR[k] * wp + DC[k]
            if free[nbr] == 0:
                continue
            if combine_max and (dstamp[nbr] == 2 * duid or dstamp[nbr] == 2 * duid + 1):
                continue
            if delta[nbr] == 0.0:
                dlist[n_dlist[0]] = nbr
                n_dlist[0] += 1
            delta[nbr] += half
            if combine_max:
                dstamp[nbr] = 2 * duid + 1


@nb.njit(**_JIT)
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


@nb.njit(**_JIT)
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


@nb.njit(**_JIT)
def add_path_moves(
    path: np.ndarray, n: int, wp: int, moves: np.ndarray, touched: np.ndarray,
    n_touched: np.ndarray,
) -> None:  # fmt: skip
    """OR the moves of a path into the move-union graph."""
    off = offsets(wp)
    for i in range(n - 1):
        a = path[i]
        b = path[i + 1]
        for k in range(8):
            if a + off[k] == b:
                record_move(a, b, k, moves, touched, n_touched)
                break


@nb.njit(**_JIT)
def merge_paths(
    wp: int, moves: np.ndarray, touched: np.ndarray, n_touched: np.ndarray, start: int,
    goal: int, dist: np.ndarray, parent: np.ndarray, out: np.ndarray,
) -> int:  # fmt: skip
    """Path merging (Step 6, eq 12-13): the shortest path over the union of every move
    the iteration's ants made (dead-end branches included) and the best path so far.

    Any exchange of segments between common cells, eq (13), is a path in this
    graph, so the result is at least as short as every pairwise merge. Searched
    with A* and the octile distance, which is admissible and consistent for 8-connected
    moves, so the result is the exact shortest path of the graph. Clears the graph
    (`moves`, `touched`) and restores `dist` to +inf. Returns the length of the path
    written to `out`, 0 if the goal is not in the graph.
    """
    nt = n_touched[0]
    m = 0
    gr = goal // wp
    gc = goal % wp
    if nt > 0 and moves[start] != 0 and moves[goal] != 0:
        cap = 8 * nt + 8
        hk = np.empty(cap, dtype=np.float64)
        hv = np.empty(cap, dtype=np.int64)
        size = 0
        dist[start] = 0.0
        parent[start] = -1
        size = _heap_push(hk, hv, size, heuristic(start // wp, start % wp, gr, gc, True), start)
        while size > 0:
            f = hk[0]
            u = hv[0]
            size = _heap_pop(hk, hv, size)
            d = dist[u]
            if f > d + heuristic(u // wp, u % wp, gr, gc, True) + 1e-9:
                continue  # stale heap entry
            if u == goal:
                break
            bits = moves[u]
            for k in range(8):
                if bits & (1 << k):
                    v = u + DR[k] * wp + DC[k]
                    nd = d + STEP[k]
                    if nd < dist[v] - 1e-12:
                        dist[v] = nd
                        parent[v] = u
                        fv = nd + heuristic(v // wp, v % wp, gr, gc, True)
                        size = _heap_push(hk, hv, size, fv, v)
        if dist[goal] < np.inf:
            v = goal
            while v != -1:
                out[m] = v
                m += 1
                v = parent[v]
            for i in range(m // 2):
                out[i], out[m - 1 - i] = out[m - 1 - i], out[i]
    for i in range(nt):
        c = touched[i]
        moves[c] = 0
        dist[c] = np.inf
    dist[start] = np.inf
    n_touched[0] = 0
    return m


@nb.njit(**_JIT)
def bfs_steps(free: np.ndarray, wp: int, source: int, allow_cut: bool) -> np.ndarray:
    """Move count from `source` to every cell over legal moves (-1 = unreachable).

    Used for the reachability pre-check, goal tolerance, and as the Two-stage
    ACO scent field (its "1-minus" rule: one unit less per pervasion step).
    """
    n = free.shape[0]
    dist = np.full(n, -1, dtype=np.int64)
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


@nb.njit(**_JIT)
def run_ants(
    a0: int, a1: int, iteration: int, seed: np.uint64,
    free: np.ndarray, wp: int, tau: np.ndarray, alpha: float, beta: float, eps: float,
    vis_mode: int, octile: bool, allow_cut: bool, backtracking: bool, max_steps: int,
    geometric: bool, diffusion: bool, combine_max: bool, q: float, record_moves: bool,
    start: int, goal: int, stamp: np.ndarray, uid_base: int, path: np.ndarray,
    opt: np.ndarray, pos: np.ndarray, moves: np.ndarray, touched: np.ndarray,
    n_touched: np.ndarray, seen: np.ndarray, restrict: np.ndarray, eta_field: np.ndarray,
    force_dir: np.ndarray, pdg_gamma: float, deposit_raw: bool,
    delta: np.ndarray, dstamp: np.ndarray, dlist: np.ndarray, n_dlist: np.ndarray,
    best: np.ndarray, best_len: np.ndarray, best_cost: np.ndarray, stats: np.ndarray,
    iteration_best: np.ndarray, lmask: np.ndarray, hfield: np.ndarray,
) -> None:  # fmt: skip
    """Ants a0..a1-1 of one iteration: walk (Steps 2-5), optimise (Step 6) and queue
    their deposits in `delta` (applied after the iteration, Step 7, so every ant of
    an iteration sees the same pheromone).

    stats: [successes, lost, steps, new_cells, arrivals_this_iteration,
    steps_of_successes]. Ant streams are seeded from (seed, iteration, ant) only, so
    results do not depend on how the ants are chunked or on threads.
    """
    rng = np.empty(1, dtype=np.uint64)
    for a in range(a0, a1):
        s = splitmix64(seed ^ splitmix64(np.uint64(iteration) * np.uint64(1000003) + np.uint64(a)))
        if s == np.uint64(0):
            s = np.uint64(1)
        rng[0] = s
        uid = uid_base + a
        outcome, n, steps, newc = walk_ant(
            free, wp, tau, alpha, beta, eps, vis_mode, octile, allow_cut, backtracking,
            max_steps, start, goal, stamp, uid, rng, path, record_moves, moves, touched,
            n_touched, seen, restrict, eta_field, force_dir, pdg_gamma, lmask, hfield,
        )  # fmt: skip
        stats[2] += steps
        stats[3] += newc
        if outcome != WALK_ARRIVED:
            stats[1] += 1
            continue
        stats[0] += 1
        stats[4] += 1
        stats[5] += steps
        if deposit_raw:
            # ACO-PDG's first update: the raw path deposits Q/L as well (Liu 2017 Step 8).
            raw_cost = cell_path_cost(path, n, wp)
            diffuse_deposit(
                free, wp, path, n, q / raw_cost, diffusion, combine_max, delta, dstamp,
                2 * uid, dlist, n_dlist,
            )  # fmt: skip
        if geometric:
            m = shortcut(free, wp, allow_cut, path, n, pos, opt)
        else:
            for i in range(n):
                opt[i] = path[i]
            m = n
        cost = cell_path_cost(opt, m, wp)
        if cost < iteration_best[0]:
            iteration_best[0] = cost
        if m > 1:
            diffuse_deposit(
                free, wp, opt, m, q / cost, diffusion, combine_max, delta, dstamp,
                2 * uid + 1, dlist, n_dlist,
            )  # fmt: skip
        if cost < best_cost[0]:
            best_cost[0] = cost
            best_len[0] = m
            for i in range(m):
                best[i] = opt[i]


@nb.njit(**_JIT)
def apply_pheromone(
    tau: np.ndarray, sigma: np.ndarray, rho: float, delta: np.ndarray, dlist: np.ndarray,
    n_dlist: np.ndarray, free: np.ndarray,
) -> None:  # fmt: skip
    """eq (4): tau <- (1 - rho) tau + sum of deposits; evaporation through the scale sigma."""
    sigma[0] *= 1.0 - rho
    inv = 1.0 / sigma[0]
    for i in range(n_dlist[0]):
        c = dlist[i]
        tau[c] += delta[c] * inv
        delta[c] = 0.0
    n_dlist[0] = 0
    if sigma[0] < 1e-200:  # renormalise long before the stored values could overflow
        s = sigma[0]
        for c in range(tau.shape[0]):
            if free[c] != 0:
                tau[c] *= s
        sigma[0] = 1.0


# --------------------------------------------------------------------------- baselines
# Kernels used only by core/baselines.py (the three comparison algorithms).


@nb.njit(**_JIT)
def potential_force_dir(
    free: np.ndarray, wp: int, goal: int, ka: float, kr: float, rho0: float
) -> np.ndarray:
    """ACO-PDG's potential field (Liu et al. 2017, Sect. 3.2): per padded cell, the move
    index 0..7 closest in angle to the resultant force f = -grad(U_att + U_rep), -1 on
    blocked cells or where f = 0.

    U_att = 0.5 ka |p - goal|^2 gives f_att = ka (goal - p). Every blocked cell o within
    rho0 of p (the padding border counts: the map edge repels) adds Khatib's repulsion
    f_rep = kr (1/d - 1/rho0) / d^2 * (p - o)/d, d = |p - o|, "one attraction and m
    repulsions". Picking the move that maximises f . u_k (u_k the unit move vector) is
    Liu's eq (5) sector rule: sector k spans +-pi/8 around move k. Units: cells.
    """
    n = free.shape[0]
    hp = n // wp
    out = np.full(n, -1, dtype=np.int64)
    gr = goal // wp
    gc = goal % wp
    rad = int(math.floor(rho0))
    for idx in range(n):
        if free[idx] == 0:
            continue
        r = idx // wp
        c = idx % wp
        fr = ka * float(gr - r)
        fc = ka * float(gc - c)
        for dr in range(-rad, rad + 1):
            rr = r + dr
            if rr < 0 or rr >= hp:
                continue
            for dc in range(-rad, rad + 1):
                cc = c + dc
                if cc < 0 or cc >= wp or (dr == 0 and dc == 0):
                    continue
                if free[rr * wp + cc] != 0:
                    continue
                d = math.sqrt(float(dr * dr + dc * dc))
                if d > rho0:
                    continue
                mag = kr * (1.0 / d - 1.0 / rho0) / (d * d)
                # the obstacle sits at p + (dr, dc); the repulsion points from it to p
                fr -= mag * dr / d
                fc -= mag * dc / d
        if fr == 0.0 and fc == 0.0:
            continue
        best = -1
        bestv = -np.inf
        for k in range(8):
            v = (fr * DR[k] + fc * DC[k]) / STEP[k]
            if v > bestv:
                bestv = v
                best = k
        out[idx] = best
    return out
