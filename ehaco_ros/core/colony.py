"""The EH-ACO loop (Sect. 3.5, Steps 1-8) over the kernels, plus reachability helpers.

`plan` is the one entry point: a free mask in, a PlanResult out. Cells are
(row, col). The four algorithms differ only in the rules handed to the same
kernels (see core/baselines.py for the baselines' rules).
"""

from __future__ import annotations

import math
import secrets
import time
from collections.abc import Callable

import numpy as np

from ehaco_ros.core import kernels as K
from ehaco_ros.core.grid import Cell, check_endpoints
from ehaco_ros.core.params import ColonyParams, InputError, PlanResult

Callback = Callable[[int, "np.ndarray | None", float], None]

# A kernel call that takes longer than this makes the loop fall back to one ant per
# call, so cancel and the time budget are honoured between ants on large maps.
_CHUNK_SECONDS = 0.02


def pad(free: np.ndarray) -> np.ndarray:
    """The kernels' layout: a blocked border of one cell, flattened row-major as uint8."""
    h, w = free.shape
    p = np.zeros((h + 2, w + 2), dtype=np.uint8)
    p[1:-1, 1:-1] = free
    return p.ravel()


def to_index(cell: Cell, w: int) -> int:
    return (int(cell[0]) + 1) * (w + 2) + (int(cell[1]) + 1)


def to_cells(idx: np.ndarray, w: int) -> np.ndarray:
    """Padded flat indices -> (n, 2) int64 (row, col)."""
    idx = np.asarray(idx, dtype=np.int64)
    wp = w + 2
    return np.stack([idx // wp - 1, idx % wp - 1], axis=1)


def _as_free(free: np.ndarray) -> np.ndarray:
    f = np.asarray(free)
    if f.dtype != bool:
        raise InputError(f"free mask must be a bool array, got dtype {f.dtype}")
    return f


def reachable(free: np.ndarray, start: Cell, allow_corner_cutting: bool = False) -> np.ndarray:
    """Bool (H, W) mask of the cells reachable from `start` by legal moves."""
    f = _as_free(free)
    h, w = f.shape
    if not (0 <= start[0] < h and 0 <= start[1] < w) or not f[start]:
        return np.zeros_like(f)
    d = K.bfs_steps(pad(f), w + 2, to_index(start, w), allow_corner_cutting)
    return (d.reshape(h + 2, w + 2)[1:-1, 1:-1] >= 0).copy()


def nearest_free(mask: np.ndarray, cell: Cell, radius_cells: float) -> Cell | None:
    """The True cell of `mask` nearest to `cell` (Euclidean, cell units) within radius_cells.

    Ties go to the lowest (row, col). `cell` may lie outside the mask.
    """
    h, w = mask.shape
    r = int(math.floor(max(radius_cells, 0.0)))
    r0, r1 = max(0, cell[0] - r), min(h, cell[0] + r + 1)
    c0, c1 = max(0, cell[1] - r), min(w, cell[1] + r + 1)
    if r0 >= r1 or c0 >= c1:
        return None
    rows, cols = np.nonzero(mask[r0:r1, c0:c1])
    if len(rows) == 0:
        return None
    rows = rows + r0
    cols = cols + c0
    d2 = (rows - cell[0]) ** 2 + (cols - cell[1]) ** 2
    ok = d2 <= radius_cells * radius_cells + 1e-9
    if not ok.any():
        return None
    i = np.flatnonzero(ok)[np.argmin(d2[ok])]
    return int(rows[i]), int(cols[i])


class _Rules:
    """What distinguishes an algorithm: visibility rule, move restriction, extra fields."""

    def __init__(self, params: ColonyParams, free_p: np.ndarray, wp: int, goal: int) -> None:
        empty_i = np.empty(0, dtype=np.int64)
        self.vis_mode = K.VIS_EQ9 if params.enhanced_visibility else K.VIS_EQ8
        self.restrict = empty_i
        self.eta_field = np.empty(0, dtype=np.float64)
        self.force_dir = np.empty(0, dtype=np.int64)
        self.pdg_gamma = 0.0
        self.deposit_raw = False
        if params.algorithm != "ehaco":
            from ehaco_ros.core import baselines

            baselines.apply_rules(self, params, free_p, wp, goal)


class _Workspace:
    """Arrays reused across the iterations of one run (one allocation per plan)."""

    def __init__(self, n: int) -> None:
        self.stamp = np.zeros(n, dtype=np.int64)
        self.seen = np.zeros(n, dtype=np.uint8)
        self.path = np.empty(n, dtype=np.int64)
        self.opt = np.empty(n, dtype=np.int64)
        self.merged = np.empty(n, dtype=np.int64)
        self.merged_opt = np.empty(n, dtype=np.int64)
        self.pos = np.full(n, -1, dtype=np.int64)
        self.moves = np.zeros(n, dtype=np.uint8)
        self.touched = np.empty(n, dtype=np.int64)
        self.n_touched = np.zeros(1, dtype=np.int64)
        self.delta = np.zeros(n, dtype=np.float64)
        self.dstamp = np.zeros(n, dtype=np.int64)
        self.dlist = np.empty(n, dtype=np.int64)
        self.n_dlist = np.zeros(1, dtype=np.int64)
        self.dist = np.full(n, np.inf, dtype=np.float64)
        self.parent = np.empty(n, dtype=np.int64)
        self.best = np.empty(n, dtype=np.int64)
        self.best_len = np.zeros(1, dtype=np.int64)
        self.best_cost = np.full(1, np.inf, dtype=np.float64)
        self.stats = np.zeros(6, dtype=np.int64)
        self.iteration_best = np.full(1, np.inf, dtype=np.float64)
        self.sigma = np.ones(1, dtype=np.float64)


def _result(
    params: ColonyParams,
    free: np.ndarray,
    path: np.ndarray,
    cost: float,
    iterations: int,
    history: list[float],
    it_best: list[float],
    first: int,
    stats: np.ndarray,
    pheromone: np.ndarray,
    t0: float,
    reason: str,
) -> PlanResult:
    ok = len(path) > 0
    return PlanResult(
        success=ok,
        path=path if ok else np.empty((0, 2), dtype=np.int64),
        cost=float(cost) if ok else math.inf,
        iterations=iterations,
        history=np.asarray(history, dtype=np.float64),
        iteration_best=np.asarray(it_best, dtype=np.float64),
        first_success_iteration=first,
        lost_ants=int(stats[1]),
        successful_ants=int(stats[0]),
        visited_cells=int(stats[3]),
        ant_steps=int(stats[2]),
        pheromone=pheromone,
        time_s=time.perf_counter() - t0,
        stop_reason=reason,
        params=params,
    )


def plan(
    free: np.ndarray,
    start: Cell,
    goal: Cell,
    params: ColonyParams | None = None,
    *,
    callback: Callback | None = None,
    cancel: Callable[[], bool] | None = None,
    initial_pheromone: np.ndarray | None = None,
) -> PlanResult:
    """Plan a path from `start` to `goal` (both (row, col)) on a bool free mask.

    Runs `params.iterations` iterations of `params.ants` ants (Steps 2-8), or
    fewer if the time budget runs out, `cancel()` returns True, or the first
    ant arrives with `stop_at_first_success`. `callback(iteration, best_path,
    best_cost)` is called after every iteration with the best (row, col) path so
    far (None before the first success). `initial_pheromone` (H, W) warm-starts
    the field instead of tau0 (free cells with a non-positive or non-finite value
    get tau0). Raises InputError / ParamError on bad input.
    """
    t0 = time.perf_counter()
    params = (params or ColonyParams()).validate()
    free = _as_free(free)
    start = (int(start[0]), int(start[1]))
    goal = (int(goal[0]), int(goal[1]))
    check_endpoints(free, start, goal)
    if params.seed is None:
        params = params.replace(seed=secrets.randbits(63))
    h, w = free.shape
    wp = w + 2
    free_p = pad(free)
    n = free_p.shape[0]
    s_idx, g_idx = to_index(start, w), to_index(goal, w)
    allow_cut = params.allow_corner_cutting

    tau = np.zeros(n, dtype=np.float64)
    tau[free_p != 0] = params.tau0
    if initial_pheromone is not None:
        init = np.asarray(initial_pheromone, dtype=np.float64)
        if init.shape != free.shape:
            raise InputError(f"initial pheromone has shape {init.shape}, the map is {free.shape}")
        ip = np.zeros((h + 2, w + 2))
        ip[1:-1, 1:-1] = init
        ip = ip.ravel()
        use = (free_p != 0) & np.isfinite(ip) & (ip > 0)
        tau[use] = ip[use]

    def field() -> np.ndarray:
        # Scaled in place and returned as a view: no (H, W) copy while the workspace is alive.
        np.multiply(tau, ws.sigma[0], out=tau)
        ws.sigma[0] = 1.0
        return tau.reshape(h + 2, w + 2)[1:-1, 1:-1]

    ws = _Workspace(n)
    history: list[float] = []
    it_best: list[float] = []
    if start == goal:
        ws.sigma[0] = 1.0
        path = np.array([start], dtype=np.int64)
        return _result(params, free, path, 0.0, 0, [], [], 0, ws.stats, field(), t0, "completed")

    # Only the goal's entry is needed: the (n,) int64 distance array is not kept alive.
    if K.bfs_steps(free_p, wp, s_idx, allow_cut)[g_idx] < 0:
        empty = np.empty((0, 2), dtype=np.int64)
        return _result(params, free, empty, math.inf, 0, [], [], -1, ws.stats, field(), t0,
                       "unreachable")  # fmt: skip
    rules = _Rules(params, free_p, wp, g_idx)
    # Each ant enters a cell at most once and leaves it at most once, so 2 x free cells
    # bounds every walk; max_steps can only lower that.
    natural = 2 * int(np.count_nonzero(free_p))
    hard_steps = min(params.max_steps, natural) if params.max_steps > 0 else natural
    max_steps = hard_steps
    seed = np.uint64(params.seed & 0xFFFFFFFFFFFFFFFF)
    octile = params.heuristic == "octile"
    deadline = t0 + params.time_budget if params.time_budget > 0 else math.inf
    lmask = K.legal_moves(free_p, wp, allow_cut)
    if rules.vis_mode in (K.VIS_EQ8, K.VIS_EQ9):
        hfield = K.heuristic_field(n, wp, g_idx, octile)
    else:
        hfield = np.empty(0, dtype=np.float64)
    chunk = params.ants
    first = -1
    reason = "completed"
    it = 0

    def stop_now() -> str | None:
        if cancel is not None and cancel():
            return "cancelled"
        if time.perf_counter() >= deadline:
            return "time_budget"
        return None

    while it < params.iterations:
        a = 0
        ws.stats[4] = 0
        ws.iteration_best[0] = np.inf
        while a < params.ants:
            b = min(params.ants, a + chunk)
            tc = time.perf_counter()
            K.run_ants(
                a, b, it, seed, free_p, wp, tau, float(params.alpha), float(params.beta),
                float(params.epsilon), rules.vis_mode, octile, allow_cut,
                params.backtracking, max_steps, params.geometric, params.diffusion,
                params.diffusion_combine == "max", float(params.q), params.merging,
                s_idx, g_idx, ws.stamp, 1 + it * params.ants, ws.path, ws.opt, ws.pos,
                ws.moves, ws.touched, ws.n_touched, ws.seen, rules.restrict,
                rules.eta_field, rules.force_dir, rules.pdg_gamma, rules.deposit_raw,
                ws.delta, ws.dstamp, ws.dlist, ws.n_dlist, ws.best, ws.best_len,
                ws.best_cost, ws.stats, ws.iteration_best, lmask, hfield,
            )  # fmt: skip
            a = b
            if chunk > 1 and time.perf_counter() - tc > _CHUNK_SECONDS:
                chunk = 1
            if a < params.ants:
                why = stop_now()
                if why:
                    reason = why
                    break
        if reason != "completed":
            # An interrupted iteration still counts for the paths it found, but its
            # half-built deposits and move graph are dropped.
            ws.delta[ws.dlist[: ws.n_dlist[0]]] = 0.0
            ws.n_dlist[0] = 0
            ws.moves[ws.touched[: ws.n_touched[0]]] = 0
            ws.n_touched[0] = 0
            history.append(float(ws.best_cost[0]))
            it_best.append(float(ws.iteration_best[0]))
            if first < 0 and ws.stats[4] > 0:
                first = it
            it += 1
            break
        if params.merging:
            if ws.best_len[0] > 0:
                K.add_path_moves(ws.best, ws.best_len[0], wp, ws.moves, ws.touched, ws.n_touched)
            m = K.merge_paths(
                wp, ws.moves, ws.touched, ws.n_touched, s_idx, g_idx, ws.dist, ws.parent,
                ws.merged,
            )  # fmt: skip
            if m > 0:
                if params.geometric:
                    m = K.shortcut(free_p, wp, allow_cut, ws.merged, m, ws.pos, ws.merged_opt)
                    merged = ws.merged_opt
                else:
                    merged = ws.merged
                cost = K.cell_path_cost(merged, m, wp)
                ws.iteration_best[0] = min(ws.iteration_best[0], cost)
                # The merged path deposits once per iteration, like an elitist ant.
                K.diffuse_deposit(
                    free_p, wp, merged, m, params.q / cost, params.diffusion,
                    params.diffusion_combine == "max", ws.delta, ws.dstamp,
                    -(it + 1), ws.dlist, ws.n_dlist,
                )  # fmt: skip
                if cost < ws.best_cost[0] - 1e-12:
                    ws.best_cost[0] = cost
                    ws.best_len[0] = m
                    ws.best[:m] = merged[:m]
        K.apply_pheromone(tau, ws.sigma, float(params.rho), ws.delta, ws.dlist, ws.n_dlist,
                          free_p)  # fmt: skip
        if params.step_budget_factor > 0 and ws.stats[0] > 0:
            # Adaptive step budget: once ants have arrived, a later ant that needs many
            # times the mean walk of the arrived ants is exhausting a pocket (a
            # backtracking DFS of a large dead-end region); it is counted as lost.
            mean_ok = ws.stats[5] / ws.stats[0]
            max_steps = min(hard_steps, max(64, int(params.step_budget_factor * mean_ok)))
        history.append(float(ws.best_cost[0]))
        it_best.append(float(ws.iteration_best[0]))
        if first < 0 and ws.stats[4] > 0:
            first = it
        it += 1
        if callback is not None:
            bl = int(ws.best_len[0])
            callback(it - 1, to_cells(ws.best[:bl], w) if bl else None, float(ws.best_cost[0]))
        if params.stop_at_first_success and first >= 0:
            reason = "first_success"
            break
        if it < params.iterations:
            why = stop_now()
            if why:
                reason = why
                break

    bl = int(ws.best_len[0])
    path = to_cells(ws.best[:bl], w) if bl else np.empty((0, 2), dtype=np.int64)
    cost = float(ws.best_cost[0])
    return _result(params, free, path, cost, it, history, it_best, first, ws.stats, field(), t0,
                   reason)  # fmt: skip


def warmup() -> float:
    """Compile (or load from the cache) every kernel on a tiny map; returns seconds taken."""
    t0 = time.perf_counter()
    free = np.ones((6, 6), dtype=bool)
    free[2, 1:4] = False
    for p in (
        ColonyParams(ants=2, iterations=2, seed=1),
        ColonyParams(ants=2, iterations=2, seed=1, diffusion_combine="max", alpha=2.0),
        ColonyParams.traditional(ants=2, iterations=2, seed=1),
    ):
        plan(free, (0, 0), (5, 5), p)
    reachable(free, (0, 0))
    return time.perf_counter() - t0
