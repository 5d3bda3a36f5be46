"""The colony's settle step and its chunk driver kernel.

`settle_iteration` (Steps 6-8, one call, ants in index order): best path, move-union
graph, merging, deposits (eq 5, 10/11) and evaporation (eq 4), then the run's
bookkeeping (first arrival, adaptive step budget, whether the run ends). It is called
by `run_iterations` (several whole iterations in one kernel call, small maps) and by
core/colony.py's walker threads.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from ehaco_ros.core.jit import JIT, copy_into, grow
from ehaco_ros.core.merge import add_moves, add_path_moves, merge_paths, widen_union
from ehaco_ros.core.moves import PaddedGrid, offsets, path_cost
from ehaco_ros.core.rules import (
    DEPOSIT_DIFFUSE_MAX,
    DEPOSIT_PATH,
    DEPOSIT_RAW_AND_OPTIMISED,
    MERGE_NEIGHBOURHOOD,
    MERGE_NONE,
    OPTIMISE_SHORTCUT,
    Q_ANTS,
    Q_FIRST_ITERATION,
    Q_GOAL,
    Q_ITERATIONS,
    Q_START,
    REC_LOG_LEN,
    REC_LOG_OFF,
    REC_OPT_LEN,
    REC_OPT_OFF,
    REC_OUTCOME,
    REC_RAW_LEN,
    REC_RAW_OFF,
    REC_STEPS,
    RUN_FIRST_SUCCESS,
    RUN_GO_ON,
    RUN_INTERRUPTED,
    RUN_OPTIMAL,
    RUN_STOPPED,
    STAT_ARRIVALS,
    STAT_LOST,
    STAT_STEPS,
    STAT_SUCCESS_STEPS,
    STAT_SUCCESSES,
    WALK_ARRIVED,
    WALK_STOPPED,
    Colony,
    Rules,
    Schedule,
    Slot,
)
from ehaco_ros.core.walk import claim_base, note_seen, shortcut, walk_ants

# A merged path at most this much (relative) above the certified optimum is merged again
# within three cells of itself. On long paths (a 16 M-cell maze, costs near
# 1e5) the float32 field cannot tell apart moves 1e-3 of a cell apart, so the ants' union
# can miss the optimum by 1e-5 of it while the optimum runs within a few cells of their
# paths (benchmarks/field.py's maze: certified in the first iteration instead of the
# second).
NEAR_OPTIMAL_RTOL = 1e-4


@nb.njit(**JIT)
def merge_union(
    grid: PaddedGrid,
    col: Colony,
    rules: Rules,
    moves: np.ndarray,
    touched: np.ndarray,
    nt: int,
    start: int,
    goal: int,
    buf: np.ndarray,
    optimal: float,
) -> tuple:
    """Step 6's merge: the cheapest path over the move union (`merge_paths`), widened by
    one cell with `MERGE_NEIGHBOURHOOD`; when that path is a hair (NEAR_OPTIMAL_RTOL)
    above the certified optimum, the cheapest path within three cells of it.

    Parameters
    ----------
    grid : PaddedGrid
        The padded map.
    col : Colony
        The run's records (the merge's heap and costs).
    rules : Rules
        The rule components (`merging`, `merge_h`).
    moves : ndarray of uint8, shape (n,)
        The move-union graph (bit m per move m), widened in place.
    touched : ndarray of int32
        The graph's padded flat cells, touched[:nt] filled.
    nt : int
        Entries of `touched` filled.
    start, goal : int
        Padded flat indices.
    buf : ndarray of int32
        Receives the merged path (padded flat indices).
    optimal : float
        A cost at or below which a path is proven optimal, in cells (-1: none).

    Returns
    -------
    tuple of (int, ndarray, ndarray)
        (the merged path's cells in buf, or 0; buf and touched, possibly grown: the
        graph itself is cleared).
    """
    if rules.merging == MERGE_NEIGHBOURHOOD:
        touched, nt = widen_union(grid, moves, touched, nt)
    buf = grow(buf, 2 * nt + 2)
    m = merge_paths(grid, col, touched, nt, start, goal, buf, rules.merge_h)
    if rules.merging != MERGE_NEIGHBOURHOOD or m == 0 or optimal <= 0.0:
        return m, buf, touched
    cost = path_cost(grid, buf[:m], m)
    if optimal < cost <= optimal * (1.0 + NEAR_OPTIMAL_RTOL):
        # merge_paths cleared the graph: search again within three cells of its path
        path = buf[:m].copy()
        touched, nt = add_path_moves(grid, moves, path, m, touched, np.int64(0))
        for _ in range(3):
            touched, nt = widen_union(grid, moves, touched, nt)
        buf = grow(buf, 2 * nt + 2)
        m = merge_paths(grid, col, touched, nt, start, goal, buf, rules.merge_h)
    return m, buf, touched


@nb.njit(**JIT)
def diffuse_deposit(
    grid: PaddedGrid,
    rules: Rules,
    col: Colony,
    path: np.ndarray,
    n: int,
    amount: float,
    duid: int,
    dlist: np.ndarray,
    n_dlist: int,
) -> tuple:
    """Add one ant's deposit to `col.delta`; returns (dlist, n_dlist), the cells touched.

    `Deposit.PATH`: eq (5), `amount` = Q/L on each path cell. Otherwise eq (11), the
    path convolved with the kernel of eq (10): 1 on the cell and 0.5 on each free
    8-neighbour. `Deposit.DIFFUSE_SUM` sums the kernels as eq (11) is written (a cell
    next to two path cells gets 2 x 0.5); `Deposit.DIFFUSE_MAX` takes, per ant, the max
    instead (path cells 1, other touched free cells 0.5).

    Parameters
    ----------
    grid : PaddedGrid
        The padded map (free mask, legal moves, traversal cost, hw).
    rules : Rules
        The variant's rules (deposit, merging, optimisation, q).
    col : Colony
        The plan's colony state, updated in place.
    path : ndarray of int32
        The path as padded flat indices; path[:n] deposits.
    n : int
        Cells of the path.
    amount : float
        The deposit per path cell, Q/L (pheromone per cell, L in cells of length).
    duid : int
        The deposit's id: the stamp of Deposit.DIFFUSE_MAX is 2 * duid (path) or
        2 * duid + 1 (neighbour).
    dlist : ndarray of int32
        The padded flat cells whose delta left 0 so far, dlist[:n_dlist] filled.
    n_dlist : int
        Entries of `dlist` filled on entry.

    Returns
    -------
    tuple of (ndarray of int32, int)
        `dlist` (possibly grown) and its new count.
    """
    delta = col.delta
    dstamp = col.dstamp
    cm = rules.deposit == DEPOSIT_DIFFUSE_MAX
    diffusion = rules.deposit != DEPOSIT_PATH
    dlist = grow(dlist, n_dlist + (9 * n if diffusion else n))
    for i in range(n):
        c = path[i]
        if delta[c] == 0.0:
            dlist[n_dlist] = c
            n_dlist += 1
        delta[c] += amount
        if cm:
            dstamp[c] = 2 * duid
    if not diffusion:
        return dlist, n_dlist
    off = offsets(grid.wp)
    free = grid.free
    half = 0.5 * amount
    for i in range(n):
        c = path[i]
        for k in range(8):
            nbr = c + off[k]
            if free[nbr] == 0:
                continue
            if cm and (dstamp[nbr] == 2 * duid or dstamp[nbr] == 2 * duid + 1):
                continue
            if delta[nbr] == 0.0:
                dlist[n_dlist] = nbr
                n_dlist += 1
            delta[nbr] += half
            if cm:
                dstamp[nbr] = 2 * duid + 1
    return dlist, n_dlist


@nb.njit(**JIT)
def apply_pheromone(
    col: Colony, rho: float, dlist: np.ndarray, n_dlist: int, free: np.ndarray, tau0: float
) -> None:
    """eq (4): tau <- (1 - rho) tau + sum of deposits; evaporation through the scale sigma.

    A cell whose stored tau leaves its initial value (`tau0` on a free cell, 0 on a
    blocked one, which every cell not yet deposited on holds) joins `col.dirty`, so
    that the next plan resets only those cells; the renormalisation, which rewrites
    every free cell, sets `col.n_dirty` to -1.

    Parameters
    ----------
    col : Colony
        The plan's colony state, updated in place.
    rho : float
        The evaporation rate of eq (4), in [0, 1).
    dlist : ndarray of int32
        The padded flat cells with a deposit this iteration, dlist[:n_dlist]; their delta
        is reset to 0.
    n_dlist : int
        Entries of `dlist`.
    free : ndarray of uint8, shape (n,)
        Padded flat free mask (1 = traversable).
    tau0 : float
        The initial pheromone of a free cell.
    """
    tau = col.tau
    delta = col.delta
    sigma = col.sigma
    dirty = col.dirty
    nd = col.n_dirty[0]
    sigma[0] *= 1.0 - rho
    inv = 1.0 / sigma[0]
    for i in range(n_dlist):
        c = dlist[i]
        old = tau[c]
        tau[c] = old + delta[c] * inv
        delta[c] = 0.0
        if nd >= 0 and old == (tau0 if free[c] != 0 else 0.0) and tau[c] != old:
            dirty[nd] = c
            nd += 1
    col.n_dirty[0] = nd
    if sigma[0] < 1e-200:  # renormalise long before the stored values could overflow
        s = sigma[0]
        for c in range(tau.shape[0]):
            if free[c] != 0:
                tau[c] *= s
        sigma[0] = 1.0
        col.n_dirty[0] = -1


@nb.njit(**JIT)
def settle_iteration(
    grid: PaddedGrid,
    rules: Rules,
    col: Colony,
    slot: Slot,
    recs: np.ndarray,
    costs: np.ndarray,
    raw_costs: np.ndarray,
    paths: np.ndarray,
    log: np.ndarray,
    uid_base: int,
    iteration: int,
    start: int,
    goal: int,
    complete: bool,
    sched: Schedule,
    best: np.ndarray,
    buf: np.ndarray,
    dlist: np.ndarray,
    touched: np.ndarray,
) -> tuple:
    """The rest of one iteration after its walks, ants in index order (Steps 6-8).

    Every arrived ant may improve the best path; then, if the iteration is `complete`
    (not cut short by the time budget or a cancel): the ants' moves and the best path
    form the merge graph, the merged path is searched (Step 6), every arrived ant
    deposits on its optimised path (`DepositPaths.RAW_AND_OPTIMISED`: on its raw path
    first), the merged path deposits once more like an elitist ant, and eq (4)
    evaporates and applies the deposits (Step 7). Ant a0 + i deposits with stamp id
    2 * (uid_base + i) (+1 for the optimised path), the merged path with
    -(iteration + 1). `slot` (idle between walks) is the scratch of the merged path's
    shortcut.

    Step 8, the one place of the run's bookkeeping for both iteration drivers (the
    chunks of `run_iterations` and the walker threads of core/colony.py): the first
    iteration with an arrival (`col.first`), the adaptive step budget (`col.steps`)
    and whether the run ends here. Returns (status, best, buf, dlist, touched): status
    RUN_INTERRUPTED (not `complete`), RUN_OPTIMAL, RUN_FIRST_SUCCESS or RUN_GO_ON; the
    buffers possibly grown.

    Parameters
    ----------
    grid : PaddedGrid
        The padded map (free mask, legal moves, traversal cost, hw).
    rules : Rules
        The variant's rules (deposit, merging, optimisation, q).
    col : Colony
        The plan's colony state, updated in place.
    slot : Slot
        Scratch for the merged path's shortcut.
    recs : ndarray of int64, shape (ants, N_REC)
        The ants' REC_* records (`walk.walk_ants`).
    costs, raw_costs : ndarray of float64, shape (ants,)
        Cost of each ant's optimised and raw path, in cells of length (inf: not arrived).
    paths : ndarray of int32
        The ants' paths as padded flat indices, at the records' offsets.
    log : ndarray of int64
        The ants' logged moves (cell * 8 + k), at the records' offsets.
    uid_base : int
        The deposit id of the iteration's first ant (see above).
    iteration : int
        The iteration's index, 0-based.
    start, goal : int
        Padded flat indices of the start and goal cells.
    complete : bool
        False if a walk of the iteration was stopped: no merge, deposit nor evaporation.
    sched : Schedule
        Evaporation, step budget and the run's stops.
    best : ndarray of int32
        The best path so far as padded flat indices (col.best_len cells).
    buf, dlist, touched : ndarray
        Growing scratch buffers: the merge's path, the deposited cells, the cells of the
        move-union graph.

    Returns
    -------
    tuple
        (status, best, buf, dlist, touched) as described above.
    """
    wp = grid.wp
    stats = col.stats
    moves = col.moves
    m_ants = recs.shape[0]
    record = rules.merging != MERGE_NONE
    stats[STAT_ARRIVALS] = 0
    col.iteration_best[0] = np.inf
    nt = np.int64(0)  # see core.jit
    for i in range(m_ants):
        stats[STAT_STEPS] += recs[i, REC_STEPS]
        outcome = recs[i, REC_OUTCOME]
        if outcome == WALK_STOPPED:
            continue
        if outcome != WALK_ARRIVED:
            stats[STAT_LOST] += 1
        else:
            stats[STAT_SUCCESSES] += 1
            stats[STAT_ARRIVALS] += 1
            stats[STAT_SUCCESS_STEPS] += recs[i, REC_STEPS]
            cost = costs[i]
            if cost < col.iteration_best[0]:
                col.iteration_best[0] = cost
            if cost < col.best_cost[0]:
                k = recs[i, REC_OPT_LEN]
                o = recs[i, REC_OPT_OFF]
                best = grow(best, k)
                copy_into(best, 0, paths, o, k)
                col.best_cost[0] = cost
                col.best_len[0] = k
        if complete and record:
            o = recs[i, REC_LOG_OFF]
            k = recs[i, REC_LOG_LEN]
            touched = grow(touched, nt + 2 * k)
            nt = add_moves(moves, log, o, k, wp, touched, nt)
    if col.first[0] < 0 and stats[STAT_ARRIVALS] > 0:
        col.first[0] = iteration
    if not complete:
        return RUN_INTERRUPTED, best, buf, dlist, touched
    m = 0
    if record:
        if col.best_len[0] > 0:
            touched, nt = add_path_moves(grid, moves, best, col.best_len[0], touched, nt)
        m, buf, touched = merge_union(
            grid, col, rules, moves, touched, nt, start, goal, buf, sched.optimal
        )
    n_dl = np.int64(0)  # see core.jit
    for i in range(m_ants):
        if recs[i, REC_OUTCOME] != WALK_ARRIVED:
            continue
        uid = uid_base + i
        if rules.deposit_paths == DEPOSIT_RAW_AND_OPTIMISED:
            # ACO-PDG's first update: the raw path deposits Q/L as well (Liu 2017 Step 8).
            o = recs[i, REC_RAW_OFF]
            k = recs[i, REC_RAW_LEN]
            dlist, n_dl = diffuse_deposit(
                grid,
                rules,
                col,
                paths[o : o + k],
                k,
                rules.q / raw_costs[i],
                2 * uid,
                dlist,
                n_dl,
            )
        k = recs[i, REC_OPT_LEN]
        if k > 1:
            o = recs[i, REC_OPT_OFF]
            dlist, n_dl = diffuse_deposit(
                grid,
                rules,
                col,
                paths[o : o + k],
                k,
                rules.q / costs[i],
                2 * uid + 1,
                dlist,
                n_dl,
            )
    if m > 0:
        merged = buf[:m]
        if rules.optimise == OPTIMISE_SHORTCUT:
            # the merged path is shortcut like an ant's: stamped as a pseudo-ant of `slot`
            b = claim_base(slot, m + 1)
            stamp, seen, base = slot.stamp, slot.seen, slot.base
            for i in range(m):
                note_seen(stamp, seen, base, buf[i])
                stamp[buf[i]] = b + i
            slot.base[0] = b + m
            k = shortcut(grid, buf, m, slot.stamp, b, buf, m)
            merged = buf[m : m + k]
        cost = path_cost(grid, merged, merged.shape[0])
        if cost < col.iteration_best[0]:
            col.iteration_best[0] = cost
        # The merged path deposits once per iteration, like an elitist ant.
        dlist, n_dl = diffuse_deposit(
            grid,
            rules,
            col,
            merged,
            merged.shape[0],
            rules.q / cost,
            -(iteration + 1),
            dlist,
            n_dl,
        )
        if cost < col.best_cost[0] - 1e-12:
            k = merged.shape[0]
            best = grow(best, k)
            copy_into(best, 0, merged, 0, k)
            col.best_cost[0] = cost
            col.best_len[0] = k
    apply_pheromone(col, sched.rho, dlist, n_dl, grid.free, sched.tau0)
    if sched.step_factor > 0 and stats[STAT_SUCCESSES] > 0:
        # Adaptive step budget: once ants have arrived, a later ant that needs many times
        # the mean walk of the arrived ants is exhausting a pocket (a backtracking DFS of
        # a large dead-end region); it is counted as lost.
        mean_ok = stats[STAT_SUCCESS_STEPS] / stats[STAT_SUCCESSES]
        col.steps[0] = min(col.steps[1], max(64, int(sched.step_factor * mean_ok)))
    elif stats[STAT_SUCCESSES] == 0:
        # No ant has arrived yet: a first budget set from the optimum (colony._Run) was
        # too tight for this map, so the next iteration walks to the hard limit.
        col.steps[0] = col.steps[1]
    if col.best_cost[0] <= sched.optimal:
        return RUN_OPTIMAL, best, buf, dlist, touched
    if sched.stop_at_first and col.first[0] >= 0:
        return RUN_FIRST_SUCCESS, best, buf, dlist, touched
    return RUN_GO_ON, best, buf, dlist, touched


@nb.njit(**JIT)
def run_iterations(
    grid: PaddedGrid,
    rules: Rules,
    hfield: np.ndarray,
    col: Colony,
    slot: Slot,
    query: np.ndarray,
    seed: np.uint64,
    sched: Schedule,
    stop: np.ndarray,
    best: np.ndarray,
    bufs: tuple,
) -> tuple:
    """Several whole iterations in one call (walk and settle, all ants on `slot`), so a
    small map's plan takes the GIL once per chunk instead of twice per iteration.

    `query` is int64 with the Q_* columns (start, goal, the chunk's first iteration,
    its iterations, ants). `settle_iteration` keeps the step budget, the first arrival
    and the run's own stops (`sched`); `stop[0]` != 0 ends the chunk (and any walk
    within STOP_CHECK_STEPS steps). Returns (done, status, history, iteration_best,
    improvements, best, bufs): status one of RUN_*; history[j] and iteration_best[j]
    per iteration run; improvements = (paths, offsets, iterations), a copy of the best
    path after each iteration that improved it.

    Parameters
    ----------
    grid : PaddedGrid
        The padded map (free mask, legal moves, traversal cost, hw).
    rules : Rules
        The variant's rules.
    hfield : ndarray of float32 or float64, shape (n,)
        d(j, T) per padded cell, in cells: Euclidean, octile or geodesic.
    col : Colony
        The plan's colony state, updated in place.
    slot : Slot
        The walker's scratch, used by every ant of the chunk.
    query : ndarray of int64, shape (5,)
        The Q_* columns; start and goal as padded flat indices.
    seed : uint64
        The plan's random seed.
    sched : Schedule
        Evaporation, step budget and the run's stops.
    stop : ndarray of uint8, shape (1,)
        The stop flag (non-zero = stop).
    best : ndarray of int32
        The best path so far as padded flat indices.
    bufs : tuple of ndarray
        (buf, dlist, touched), `settle_iteration`'s scratch.

    Returns
    -------
    tuple
        (done, status, history, iteration_best, improvements, best, bufs): done the
        iterations run (int), costs in cells of length (float64, inf: no path yet), paths
        as padded flat int32 indices, as described above.
    """
    start, goal = query[Q_START], query[Q_GOAL]
    it0, n_iter, ants = query[Q_FIRST_ITERATION], query[Q_ITERATIONS], query[Q_ANTS]
    hist = np.empty(n_iter, dtype=np.float64)
    itb = np.empty(n_iter, dtype=np.float64)
    imp_paths = np.empty(0, dtype=np.int32)
    imp_off = np.empty(n_iter + 1, dtype=np.int64)
    imp_off[:] = 0
    imp_it = np.empty(n_iter, dtype=np.int64)
    n_imp = 0
    buf, dlist, touched = bufs
    done = 0
    status = RUN_GO_ON
    for j in range(n_iter):
        it = it0 + j
        before = col.best_cost[0]
        recs, costs, raw, paths, log = walk_ants(
            grid,
            rules,
            hfield,
            col.tau,
            start,
            goal,
            seed,
            it,
            np.int64(0),
            ants,
            col.steps[0],
            grid.free.shape[0],
            slot,
            stop,
        )
        complete = np.bool_(True)
        for i in range(recs.shape[0]):
            if recs[i, REC_OUTCOME] == WALK_STOPPED:
                complete = False
        status, best, buf, dlist, touched = settle_iteration(
            grid,
            rules,
            col,
            slot,
            recs,
            costs,
            raw,
            paths,
            log,
            1 + it * ants,
            it,
            start,
            goal,
            complete,
            sched,
            best,
            buf,
            dlist,
            touched,
        )
        hist[j] = col.best_cost[0]
        itb[j] = col.iteration_best[0]
        if col.best_cost[0] < before:
            k = col.best_len[0]
            imp_paths = grow(imp_paths, imp_off[n_imp] + k)
            copy_into(imp_paths, imp_off[n_imp], best, 0, k)
            imp_off[n_imp + 1] = imp_off[n_imp] + k
            imp_it[n_imp] = it
            n_imp += 1
        done = j + 1
        if status != RUN_GO_ON:
            break
        if stop[0] != 0:
            status = RUN_STOPPED
            break
    improvements = (imp_paths, imp_off[: n_imp + 1], imp_it[:n_imp])
    return done, status, hist[:done], itb[:done], improvements, best, (buf, dlist, touched)
