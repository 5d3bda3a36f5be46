"""The colony's walk (Steps 2-6 of each ant): the transition rule of eq (1), (3) and
(8)/(9), backtracking (Step 5) and the geometric optimisation of an arrived ant's path.

`walk_ants` is read-only on the shared arrays, so an iteration's ants can walk in
parallel and still give the same result for any number of threads: each walker has its
own `Slot` (tabu stamps); an ant's outcome, its optimised path and the moves it made are
returned as records, never written to shared state.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from ehaco_ros.core.jit import INT32_MAX, JIT, STOP_CHECK_STEPS, copy_into, grow
from ehaco_ros.core.moves import SQRT2, STEP, PaddedGrid, move_cost, offsets, path_cost
from ehaco_ros.core.rng import ant_stream, next_uniform
from ehaco_ros.core.rules import (
    CAND_DESCENT,
    DEAD_END_BACKTRACK,
    DEPOSIT_RAW_AND_OPTIMISED,
    MERGE_NONE,
    N_REC,
    OPTIMISE_SHORTCUT,
    REC_LOG_LEN,
    REC_LOG_OFF,
    REC_OPT_LEN,
    REC_OPT_OFF,
    REC_OUTCOME,
    REC_RAW_LEN,
    REC_RAW_OFF,
    REC_STEPS,
    SPREAD_FORCE,
    VIS_EQ8,
    VIS_EQ9,
    VIS_FIELD,
    WALK_ARRIVED,
    WALK_BACKTRACKED_OUT,
    WALK_DEAD_END,
    WALK_FULL,
    WALK_STEP_BUDGET,
    WALK_STOPPED,
    Rules,
    Slot,
)


@nb.njit(**JIT)
def _pow(x: float, e: float) -> float:
    if e == 1.0:
        return x
    if e == 0.0:
        return 1.0
    if e == 2.0:
        return x * x
    return x**e


@nb.njit(inline="always", **JIT)
def visibility_weight(
    visibility: int, d_ij: float, h_i: float, h_j: float, eps: float, eta_j: float
) -> float:
    """eta_ij for the move from i to j of cost d_ij (`move_cost`); eq (8), eq (9), or the
    baselines' rules.

    h_i = d(i, T) and h_j = d(j, T) (read only by eq 8/9), eta_j = eta_field[j] (read
    only by VIS_FIELD). Scalars only, as every helper of the walk's inner loop: an array
    argument costs an atomic reference count increment and decrement per inlined call.

    Parameters
    ----------
    visibility : int
        The rule, a rules.VIS_* constant.
    d_ij : float
        Cost of the move from i to j, in cells of length.
    h_i, h_j : float
        d(i, T) and d(j, T), in cells.
    eps : float
        Keeps eq (9)'s denominator positive (> 0).
    eta_j : float
        The precomputed visibility of j (VIS_FIELD).

    Returns
    -------
    float
        eta_ij (float64, > 0).
    """
    if visibility == VIS_EQ9:
        # d(i,j) + d(j,T) - d(i,T) >= 0 by the triangle inequality; eps > 0 keeps it finite.
        return 1.0 / (d_ij + h_j - h_i + eps)
    if visibility == VIS_EQ8:
        return 1.0 / (d_ij + h_j)
    if visibility == VIS_FIELD:
        return eta_j
    return 1.0 / d_ij


@nb.njit(inline="always", **JIT)
def roulette(weights: np.ndarray, cnt: int, total: float, x: np.uint64) -> tuple:
    """eq (3) by roulette: candidate j with probability weights[j] / total, or uniformly
    if the weights are all 0 or not finite. Returns (pick, next random state).

    Parameters
    ----------
    weights : ndarray of float64, shape (>= cnt,)
        The candidates' eq (3) weights, each >= 0.
    cnt : int
        Number of candidates, >= 1.
    total : float
        Sum of weights[:cnt].
    x : uint64
        The ant's random state (`rng.next_uniform`).

    Returns
    -------
    tuple of (int, uint64)
        The picked candidate's index in 0..cnt-1 and the next random state.
    """
    if total > 0.0 and math.isfinite(total):
        x, u = next_uniform(x)
        u *= total
        acc = 0.0
        for j in range(cnt):
            acc += weights[j]
            if u < acc:
                return j, x
        return cnt - 1, x
    x, u = next_uniform(x)
    return min(int(u * cnt), cnt - 1), x


@nb.njit(inline="always", **JIT)
def step_back(n: int, steps: int) -> tuple:
    """Step 5, backtracking: a blocked ant pops its last cell and stands on the one before
    (one more step). The popped cell keeps its stamp, so it stays tabu: a proven dead end.
    Returns (path length, steps).

    Parameters
    ----------
    n : int
        The path's length in cells before the step back.
    steps : int
        The ant's steps so far.

    Returns
    -------
    tuple of (int, int)
        n - 1 and steps + 1.
    """
    return n - 1, steps + 1


@nb.njit(inline="always", **JIT)
def note_seen(stamp: np.ndarray, seen: np.ndarray, base: np.ndarray, c: int) -> None:
    """Before cell c is stamped at or above the plan's floor (`Slot`): list it in `seen`
    if its stamp is below the floor, the first time the plan reaches it on this slot.

    Parameters
    ----------
    stamp : ndarray of int32, shape (n,)
        The slot's stamps per padded cell (`Slot.stamp`).
    seen : ndarray of int32
        The slot's list of cells that reached the floor (`Slot.seen`); appended to.
    base : ndarray of int64, shape (1,) or (3,)
        The slot's base, floor and count of `seen` (`Slot.base`); base[2] is incremented.
    c : int
        Padded flat index of the cell about to be stamped.
    """
    if base.shape[0] > 2 and stamp[c] < base[1]:
        seen[base[2]] = c
        base[2] += 1


@nb.njit(**JIT)
def walk(
    grid: PaddedGrid,
    rules: Rules,
    hfield: np.ndarray,
    tau: np.ndarray,
    goal: int,
    max_steps: int,
    x: np.uint64,
    stamp: np.ndarray,
    seen: np.ndarray,
    base: np.ndarray,
    b: int,
    path: np.ndarray,
    n: int,
    steps: int,
    entered: int,
    log: np.ndarray,
    n_log: int,
    stop: np.ndarray,
) -> tuple:
    """One ant towards goal, Steps 2-5, with tabu base `b` (see `Slot`, whose stamp, seen
    and base arrays come unpacked; `note_seen` lists a cell the plan first enters), from
    the state (path[:n], steps, cells entered, log[:n_log], random state x) that
    `walk_ants` starts it in: path[:1] = [start], stamped b.

    Candidates are eq (1): legal, unvisited neighbours, picked by `roulette` on the eq (3)
    weights tau^alpha * eta^beta. A blocked ant backtracks (Step 5): it pops its path;
    the popped cell stays tabu, so it is a proven dead end. With merging (`Merging`),
    every forward move is logged as cur * 8 + k for path merging.

    Returns (outcome, n, steps, entered, n_log, x). WALK_FULL: `path` or `log` has no
    room for another move, and the caller calls again with larger buffers and the state
    returned, which goes on with the same walk. (Growing them here would rebind arrays in
    the loop, which costs numba an atomic reference count update on every step.)

    Parameters
    ----------
    grid : PaddedGrid
        The padded map (free mask, legal moves, traversal cost, hw).
    rules : Rules
        The variant's walk rules (visibility, candidates, exponents, dead ends, merging).
    hfield : ndarray of float32 or float64, shape (n,)
        d(j, T) per padded cell, in cells (read by eq 8/9 only): Euclidean, octile or
        geodesic (`field.Field`).
    tau : ndarray of float64, shape (n,)
        Pheromone per padded cell, divided by the colony's scale sigma (rules.Colony);
        written only by ACO-PDG's in-walk spread.
    goal : int
        Padded flat index of the goal cell.
    max_steps : int
        The ant's step budget (moves and steps back).
    x : uint64
        The ant's random state.
    stamp, seen, base : ndarray
        The slot's arrays (`Slot`): int32 stamps, int32 seen list, int64 base.
    b : int
        The ant's tabu base (`claim_base`).
    path : ndarray of int32
        The ant's path as padded flat indices; path[:n] on entry, written from n.
    n : int
        Cells of `path` filled on entry (>= 1).
    steps : int
        Steps taken so far.
    entered : int
        Cells entered so far (stamped cells, a bound on the stamps used).
    log : ndarray of int64
        The logged moves (cell * 8 + k, padded flat cell); log[:n_log] on entry.
    n_log : int
        Entries of `log` filled on entry.
    stop : ndarray of uint8, shape (1,)
        The stop flag, polled every STOP_CHECK_STEPS steps (non-zero = stop).

    Returns
    -------
    tuple of (int, int, int, int, int, uint64)
        (outcome, n, steps, entered, n_log, x): a rules.WALK_* outcome and the state after
        it.
    """
    off = offsets(grid.wp)
    cand = np.empty(8, dtype=np.int64)
    kk = np.empty(8, dtype=np.int64)
    tv = np.empty(8, dtype=np.float64)
    ev = np.empty(8, dtype=np.float64)
    free = grid.free
    lmask = grid.lmask
    cost = grid.cost
    hw = grid.hw
    use_restrict = rules.candidates == CAND_DESCENT
    use_pdg = rules.spread == SPREAD_FORCE
    # alpha = beta = 1 (the paper's EH-ACO setting): eq (3) weights are plain products,
    # accumulated while the candidates are collected; roulette is scale-free.
    unit_exp = rules.alpha == 1.0 and rules.beta == 1.0
    eq9 = rules.visibility == VIS_EQ9
    eq8_9 = rules.visibility == VIS_EQ8 or eq9
    by_field = rules.visibility == VIS_FIELD
    # Fields of a NamedTuple holding arrays are unpacked once: reading them inside the loop
    # (or passing the tuple on) costs reference counting on every step.
    visibility = rules.visibility
    eps = rules.eps
    backtracking = rules.dead_end == DEAD_END_BACKTRACK
    record = rules.merging != MERGE_NONE
    eta_field = rules.eta_field
    restrict = rules.restrict
    while True:
        if n == path.shape[0] or (record and n_log == log.shape[0]):
            return WALK_FULL, n, steps, entered, n_log, x
        cur = path[n - 1]
        if cur == goal:
            return WALK_ARRIVED, n, steps, entered, n_log, x
        if steps >= max_steps:
            return WALK_STEP_BUDGET, n, steps, entered, n_log, x
        if steps % STOP_CHECK_STEPS == 0 and stop[0] != 0:
            return WALK_STOPPED, n, steps, entered, n_log, x
        h_i = hfield[cur] if eq9 else 0.0
        cnt = 0
        total = 0.0
        lm = lmask[cur]
        for k in range(8):
            if (lm >> k) & 1 == 0:
                continue
            nbr = cur + off[k]
            if stamp[nbr] >= b:
                continue  # tabu: entered by this ant
            if use_restrict and restrict[nbr] != restrict[cur] - 1:
                continue
            d_ij = move_cost(k, cur, nbr, cost, hw)
            h_j = hfield[nbr] if eq8_9 else 0.0
            eta_j = eta_field[nbr] if by_field else 0.0
            e = visibility_weight(visibility, d_ij, h_i, h_j, eps, eta_j)
            cand[cnt] = nbr
            kk[cnt] = k
            ev[cnt] = e
            if unit_exp:
                tv[cnt] = tau[nbr] * e
                total += tv[cnt]
            cnt += 1
        if cnt == 0:
            if not backtracking:
                return WALK_DEAD_END, n, steps, entered, n_log, x
            n, steps = step_back(n, steps)
            if n == 0:
                return WALK_BACKTRACKED_OUT, n, steps, entered, n_log, x
            continue
        # Otherwise, or if the sum is 0 or not finite, the weights are taken relative to
        # the best candidate so that large exponents (alpha = 50 in Sect. 4.1.3) neither
        # overflow nor underflow.
        if not unit_exp or not (total > 0.0 and math.isfinite(total)):
            tmax = 0.0
            emax = 0.0
            for j in range(cnt):
                tmax = max(tmax, tau[cand[j]])
                emax = max(emax, ev[j])
            total = 0.0
            for j in range(cnt):
                a = _pow(tau[cand[j]] / tmax, rules.alpha) if tmax > 0.0 else 1.0
                e = _pow(ev[j] / emax, rules.beta) if emax > 0.0 else 1.0
                tv[j] = a * e
                total += tv[j]
        pick, x = roulette(tv, cnt, total, x)
        nxt = cand[pick]
        if use_pdg:
            # ACO-PDG (Liu 2017, Sect. 3.2): the current cell's pheromone spreads to the
            # neighbour in the potential-field force direction, cone weight (r - xi) / r.
            fd = rules.force_dir[cur]
            if fd >= 0:
                tgt = cur + off[fd]
                if free[tgt] != 0:
                    radius = 1.5 * SQRT2
                    tau[tgt] += rules.spread_gamma * tau[cur] * (radius - STEP[fd]) / radius
        note_seen(stamp, seen, base, nxt)
        stamp[nxt] = b + n
        path[n] = nxt
        n += 1
        entered += 1
        steps += 1
        if record:
            log[n_log] = cur * 8 + kk[pick]
            n_log += 1


@nb.njit(**JIT)
def shortcut(
    grid: PaddedGrid, path: np.ndarray, n: int, stamp: np.ndarray, b: int, out: np.ndarray, o: int
) -> int:
    """Geometric optimisation (Step 6): from each cell jump to the farthest later path
    cell one legal move away. Never lengthens a path: a jump replaces >= 2 moves
    (length >= 2) by one move (length <= sqrt(2)). One greedy pass is a fixed point:
    every later cell of the result was a candidate when its predecessor jumped.
    With a traversal cost (grid.hw > 0) a jump is taken only if its move costs no more
    than the stretch of path it replaces, so the cost never rises either.

    `path[:n]` must be a simple path whose i-th cell has stamp b + i (see `Slot`).
    Writes the result to out[o:], which must have room for n cells; returns its length.

    Parameters
    ----------
    grid : PaddedGrid
        The padded map (free mask, legal moves, traversal cost, hw).
    path : ndarray of int32
        The ant's path as padded flat indices, path[:n] read.
    n : int
        Cells of the path, >= 1.
    stamp : ndarray of int32, shape (n_cells,)
        The slot's stamps: path cell i holds b + i.
    b : int
        The ant's tabu base.
    out : ndarray of int32
        Receives the optimised path at out[o:o + m] (padded flat indices).
    o : int
        Offset in `out` of the result's first cell.

    Returns
    -------
    int
        m, the optimised path's length in cells (1 <= m <= n).
    """
    off = offsets(grid.wp)
    lmask = grid.lmask
    cost = grid.cost
    hw = grid.hw
    weighted = hw != 0.0
    pre = np.empty(n if weighted else 0, dtype=np.float64)  # cost of path[:i + 1]
    if weighted:
        pre[0] = 0.0
        for i in range(n - 1):
            pre[i + 1] = pre[i] + path_cost(grid, path[i : i + 2], np.int64(2))
    out[o] = path[0]
    m = 1
    i = 0
    while i < n - 1:
        cur = path[i]
        best = i + 1
        lm = lmask[cur]
        for k in range(8):
            if (lm >> k) & 1 == 0:
                continue
            nbr = cur + off[k]
            j = stamp[nbr] - b
            if j > best and j < n and path[j] == nbr:
                if weighted and move_cost(k, cur, nbr, cost, hw) > pre[j] - pre[i]:
                    continue
                best = j
        out[o + m] = path[best]
        m += 1
        i = best
    return m


@nb.njit(**JIT)
def claim_base(slot: Slot, span: int) -> int:
    """The tabu base for the next ant of `slot`, able to stamp `span` cells; when the int32
    stamps would overflow, they restart (cells ever entered keep a non-zero stamp). A slot
    whose `base` has a second entry, the plan's floor (every stamp of the plan's ants is
    at least that), keeps it so through a restart: the plan's cells restart at 2, older
    ones at 1.

    Parameters
    ----------
    slot : Slot
        The walker's scratch; its stamps and floor are rewritten on a restart.
    span : int
        The most cells the ant can stamp (the free cells + 1).

    Returns
    -------
    int
        The ant's base b (>= 1); its stamps b .. b + span stay below 2**31 - 1.
    """
    b = slot.base[0]
    if b + span + 1 > INT32_MAX:
        st = slot.stamp
        floor = slot.base[1] if slot.base.shape[0] > 1 else INT32_MAX
        for c in range(st.shape[0]):
            if st[c] >= floor:
                st[c] = 2
            elif st[c] != 0:
                st[c] = 1
        b = 2
        if slot.base.shape[0] > 1:
            slot.base[1] = 2
            b = 3
    return b


@nb.njit(**JIT)
def walk_ants(
    grid: PaddedGrid,
    rules: Rules,
    hfield: np.ndarray,
    tau: np.ndarray,
    start: int,
    goal: int,
    seed: np.uint64,
    iteration: int,
    a0: int,
    a1: int,
    max_steps: int,
    span: int,
    slot: Slot,
    stop: np.ndarray,
) -> tuple:
    """Ants a0..a1-1 of one iteration: walk (Steps 2-5) and optimise (Step 6), writing
    nothing shared (ACO-PDG's in-walk diffusion aside, which is why it walks alone).

    `span` bounds the cells one ant can enter (the free cells + 1). Returns
    (records, costs, raw_costs, paths, log): records[i] holds the REC_* columns of ant
    a0 + i; its optimised path is paths[opt_off:opt_off + opt_len] (and its raw path
    at raw_off with `DepositPaths.RAW_AND_OPTIMISED`), its logged moves log[log_off:...]; costs are
    eq (7) lengths of those paths.

    Parameters
    ----------
    grid : PaddedGrid
        The padded map (free mask, legal moves, traversal cost, hw).
    rules : Rules
        The variant's walk rules (visibility, candidates, exponents, dead ends, merging).
    hfield : ndarray of float32 or float64, shape (n,)
        d(j, T) per padded cell, in cells (read by eq 8/9 only): Euclidean, octile or
        geodesic (`field.Field`).
    tau : ndarray of float64, shape (n,)
        Pheromone per padded cell, divided by the colony's scale sigma (rules.Colony);
        written only by ACO-PDG's in-walk spread.
    start, goal : int
        Padded flat indices of the start and goal cells.
    seed : uint64
        The plan's random seed (`rng.ant_stream`).
    iteration : int
        The iteration's index, 0-based.
    a0, a1 : int
        The ants to walk, a0 <= a < a1 (0-based indices within the iteration).
    max_steps : int
        Each ant's step budget.
    span : int
        The most cells one ant can enter (the free cells + 1).
    slot : Slot
        The walker's scratch (stamps, base, seen), updated.
    stop : ndarray of uint8, shape (1,)
        The stop flag, polled every STOP_CHECK_STEPS steps (non-zero = stop).

    Returns
    -------
    tuple of ndarray
        records (int64, (a1 - a0, N_REC)), costs and raw_costs (float64, (a1 - a0,),
        inf where the ant did not arrive), paths (int32, padded flat indices) and log
        (int64, cell * 8 + k), as described above.
    """
    m = a1 - a0
    record = rules.merging != MERGE_NONE
    raw_too = rules.deposit_paths == DEPOSIT_RAW_AND_OPTIMISED
    # np.empty and a fill: np.zeros and np.full are kernels of their own to compile
    recs = np.empty((m, N_REC), dtype=np.int64)
    recs[:] = 0
    costs = np.empty(m, dtype=np.float64)
    costs[:] = np.inf
    raw_costs = np.empty(m, dtype=np.float64)
    raw_costs[:] = np.inf
    path = np.empty(min(span, 1024), dtype=np.int32)
    paths = np.empty(min(span, 1024), dtype=np.int32)
    n_paths = 0
    log = np.empty(1024 if record else 0, dtype=np.int64)
    n_log = np.int64(0)  # see core.jit
    for i in range(m):
        a = a0 + i
        b = claim_base(slot, span)
        log0 = n_log
        path[0] = start
        note_seen(slot.stamp, slot.seen, slot.base, start)
        slot.stamp[start] = b
        x = ant_stream(seed, iteration, a)
        n, steps, entered = np.int64(1), np.int64(0), np.int64(1)
        while True:
            outcome, n, steps, entered, n_log, x = walk(
                grid,
                rules,
                hfield,
                tau,
                goal,
                max_steps,
                x,
                slot.stamp,
                slot.seen,
                slot.base,
                b,
                path,
                n,
                steps,
                entered,
                log,
                n_log,
                stop,
            )
            if outcome != WALK_FULL:
                break
            if n == path.shape[0]:
                path = grow(path, n + 1)
            if record and n_log == log.shape[0]:
                log = grow(log, n_log + 1)
        slot.base[0] = b + entered
        recs[i, REC_OUTCOME] = outcome
        recs[i, REC_STEPS] = steps
        recs[i, REC_LOG_OFF] = log0
        recs[i, REC_LOG_LEN] = n_log - log0
        if outcome != WALK_ARRIVED:
            continue
        if raw_too:
            paths = grow(paths, n_paths + n)
            copy_into(paths, n_paths, path, 0, n)
            recs[i, REC_RAW_OFF] = n_paths
            recs[i, REC_RAW_LEN] = n
            raw_costs[i] = path_cost(grid, path, n)
            n_paths += n
        paths = grow(paths, n_paths + n)
        if rules.optimise == OPTIMISE_SHORTCUT:
            k = shortcut(grid, path, n, slot.stamp, b, paths, n_paths)
        else:
            copy_into(paths, n_paths, path, 0, n)
            k = n
        recs[i, REC_OPT_OFF] = n_paths
        recs[i, REC_OPT_LEN] = k
        costs[i] = path_cost(grid, paths[n_paths : n_paths + k], k)
        n_paths += k
    return recs, costs, raw_costs, paths[:n_paths], log[:n_log]
