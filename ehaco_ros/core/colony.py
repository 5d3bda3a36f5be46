"""The EH-ACO loop (Sect. 3.5, Steps 1-8) over the kernels, plus reachability helpers.

`plan` is the one entry point: a free mask (or a `PreparedGrid`) in, a ColonyResult out.
Cells are (row, col). The algorithms differ only in the `rules.Rules` handed to the
same kernels, composed by their entry of the variant registry (core/variants.py).

Each iteration walks its ants first (`walk.walk_ants`: in this thread on small maps,
otherwise spread over `params.threads` worker threads that also let the time budget and
a cancel stop a walk within a few microseconds), then settles them in ant order
(`settle.settle_iteration`: best path, merging, deposits, evaporation). Every ant's
random stream depends only on (seed, iteration, ant), so the result is the same for
any number of threads.
"""

from __future__ import annotations

import math
import secrets
import time
from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from ehaco_ros.core import variants
from ehaco_ros.core.field import FIELD_SCRATCH, FIELD_VALUES, Field, heuristic_field
from ehaco_ros.core.grid import Cell, cell_path_length, check_endpoints, inflation_cost
from ehaco_ros.core.jit import FILL_BLOCK
from ehaco_ros.core.moves import pad, reaches
from ehaco_ros.core.params import ColonyParams, ColonyResult, InputError, PheromoneField
from ehaco_ros.core.prepared import (
    PHEROMONE,
    PreparedGrid,
    nearest_free,
    reachable,
    to_cells,
    to_index,
    workspace_for,
)
from ehaco_ros.core.rules import (
    N_QUERY,
    N_STATS,
    Q_ANTS,
    Q_FIRST_ITERATION,
    Q_GOAL,
    Q_ITERATIONS,
    Q_START,
    RUN_FIRST_SUCCESS,
    RUN_GO_ON,
    RUN_INTERRUPTED,
    RUN_OPTIMAL,
    RUN_STOPPED,
    STAT_LOST,
    STAT_STEPS,
    STAT_SUCCESSES,
    VIS_EQ8,
    VIS_EQ9,
    Colony,
    Rules,
    Schedule,
    Spread,
)
from ehaco_ros.core.settle import run_iterations, settle_iteration
from ehaco_ros.core.stops import Callback, CancelToken, Clock, budget_deadline, watched
from ehaco_ros.core.walkers import (
    INLINE_SECONDS,
    POLL_SECONDS,
    Walks,
    available_cores,
    take_scratch,
    walker_count,
)
from ehaco_ros.core.workspace import Workspace

__all__ = [
    "CancelToken",
    "available_cores",
    "nearest_free",
    "pad",
    "plan",
    "reachable",
    "to_cells",
    "to_index",
    "warm",
]


# Small maps run several iterations per kernel call, about this long: the planning thread
# then asks for the GIL once per chunk. Other threads of the process (a ROS executor)
# wait up to the interpreter's switch interval (5 ms) for it each time it is taken
# straight back, so a thread that takes it back after every short call starves them.
_CHUNK_SECONDS = 0.002
_MAX_CHUNK = 256
_WATCH_CELLS = 1 << 20  # larger grids compute their geodesic field under a deadline watcher
_TAU_BLOCK = FILL_BLOCK  # cells of the initial pheromone written between two stop checks
# The certified stop's tolerance: a best cost within this relative margin of the lower
# bound is the optimum. The geodesic field is stored as float32 (rounded to nearest,
# within 2^-24 relative; the bound is taken 2^-23 below it) and path costs are float64
# sums (1e-12 relative at most on any map), so an optimal path always meets it.
OPTIMAL_RTOL = 1e-6
_F32_ROUNDING = 2.0**-23


class _Ended(NamedTuple):
    """How a plan ended: its best path ((n, 2) (row, col) cells, empty without one), its
    cost in cells, the stop reason, the cells its ants visited and the colony's counters
    (`STAT_*` columns)."""

    path: np.ndarray
    cost: float
    reason: str
    visited: int
    stats: np.ndarray


def _no_path(reason: str) -> _Ended:
    """The end of a plan that found no path before or without its colony."""
    no_stats = np.zeros(N_STATS, dtype=np.int64)
    return _Ended(np.empty((0, 2), dtype=np.int64), math.inf, reason, 0, no_stats)


_NO_CELLS = np.empty(0, dtype=np.int32)  # no cell's pheromone changed


def _pheromone(
    grid: PreparedGrid,
    workspace: Workspace,
    tau: np.ndarray | None,
    tau0: float,
    sigma: float = 1.0,
    dirty: np.ndarray | None = None,
) -> PheromoneField:
    """The plan's final pheromone from the padded flat `tau` and its scale `sigma`
    (rules.Colony); empty if the colony never began (`tau` None). With `dirty`, the
    cells whose stored tau left its initial value (tau0 on free cells, Colony.dirty), the
    field keeps only their values, and `tau`, those cells reset, goes back to `workspace`
    for the next plan: no pass over the map. Without (any cell may have changed: a warm
    start, ACO-PDG's spread, a renormalisation) the field is `tau` itself, scaled in place."""
    if tau is None:
        return PheromoneField((0, 0))
    h, w = grid.shape
    if dirty is None:
        np.multiply(tau, sigma, out=tau)
        return PheromoneField(grid.shape, dense=tau.reshape(h + 2, w + 2)[1:-1, 1:-1])
    cells = dirty.astype(np.int64)
    values = tau[cells] * sigma
    tau[cells] = grid.free_p[cells] * float(tau0)  # tau0 on a free cell, 0 on a blocked one
    workspace.keep_array(PHEROMONE, tau, holds=float(tau0))
    return PheromoneField(
        grid.shape, free=grid.free, base=float(tau0) * sigma, cells=cells, values=values
    )


def _result(
    params: ColonyParams,
    t0: float,
    lower_bound: float,
    ended: _Ended,
    pheromone: PheromoneField,
    run: _Run | None,
) -> ColonyResult:
    """The ColonyResult of a plan begun at `t0` (perf_counter seconds) that ended as `ended`,
    with the colony's run (None if it never ran) and the plan's lower bound in cells."""
    path, cost, stats = ended.path, ended.cost, ended.stats
    ok = len(path) > 0
    if not ok:
        gap = math.inf
    elif not lower_bound > 0.0:  # nan (no bound yet) stays nan; 0: start == goal
        gap = 0.0 if lower_bound == 0.0 else math.nan
    else:
        gap = float(cost) / lower_bound - 1.0
    it, history, it_best, first = (
        (run.it, run.history, run.it_best, run.first) if run else (0, [], [], 0 if ok else -1)
    )
    return ColonyResult(
        success=ok,
        path=path if ok else np.empty((0, 2), dtype=np.int64),
        cost=float(cost) if ok else math.inf,
        iterations=it,
        history=np.asarray(history, dtype=np.float64),
        iteration_best=np.asarray(it_best, dtype=np.float64),
        first_success_iteration=first,
        lost_ants=int(stats[STAT_LOST]),
        successful_ants=int(stats[STAT_SUCCESSES]),
        visited_cells=ended.visited,
        ant_steps=int(stats[STAT_STEPS]),
        pheromone_field=pheromone,
        time_s=time.perf_counter() - t0,
        stop_reason=ended.reason,
        params=params,
        length=cell_path_length(path) if ok else math.inf,
        lower_bound=lower_bound,
        gap=gap,
    )


# The stop reason of a RUN_* status (None: the run goes on).
_STATUS_REASON = {
    RUN_GO_ON: None,
    RUN_INTERRUPTED: "cancelled",
    RUN_FIRST_SUCCESS: "first_success",
    RUN_STOPPED: "cancelled",
    RUN_OPTIMAL: "optimal",
}


def prepare_working_arrays(workspace: Workspace, params: ColonyParams) -> None:
    """Allocate the per-cell working arrays of a plan with `params` now and keep them in
    `workspace` as its spare set, which the next such plan given that workspace takes.
    Called where a map is prepared (the node's map worker), so that the first plan on a
    large map does not pay for them: on a 16 M-cell map they are 290 MB, a third of a
    second to write. A plan that reads the geodesic field also gets that field's arrays;
    the pheromone array is written ahead too, tau0 on every free cell
    (`Workspace.prepare_filled`).

    Parameters
    ----------
    workspace : Workspace
        The working arrays of the plans on one prepared grid (`Workspace(grid.free_p)`).
    params : ColonyParams
        The plans' parameters (their variant, threads and tau0 size the arrays).
    """
    comp = variants.composition(params)
    walkers = walker_count(params, int(comp.spread))
    scratch = take_scratch(workspace, walkers, int(comp.deposit), int(comp.merging))
    workspace.keep_spare(scratch.key, scratch._replace(clean=True))
    workspace.prepare_filled(PHEROMONE, params.tau0)  # Step 1 done ahead (`_initial_tau`)
    if _geodesic(params, int(comp.visibility)):
        workspace.prepare_arrays({FIELD_VALUES: np.float32})
        # +inf everywhere, as a band search leaves it: the first band field needs no fill
        workspace.keep_array(FIELD_SCRATCH, np.full(workspace.cells, np.inf), holds=math.inf)


class _Run:
    """One colony run after its checks: the state of Steps 1-8 and the named steps."""

    def __init__(
        self,
        params: ColonyParams,
        grid: PreparedGrid,
        start: int,
        goal: int,
        tau: np.ndarray,
        rules: Rules,
        hfield: np.ndarray,
        stop_now: Callable[[], str | None],
        token: CancelToken | None,
        chunked: bool,
        optimal: float,
        workspace: Workspace,
    ) -> None:
        self.params, self.grid, self.start, self.goal = params, grid, start, goal
        self.rules, self.stop_now, self.hfield = rules, stop_now, hfield
        self.token, self.chunked = token, chunked
        seed = np.uint64(params.seed & 0xFFFFFFFFFFFFFFFF)
        self.kgrid = grid.weighted(params.cost_weight)
        walkers = walker_count(params, rules.spread)
        self.scratch = take_scratch(workspace, walkers, rules.deposit, rules.merging)
        self.walks = Walks(
            grid,
            self.kgrid,
            rules,
            hfield,
            tau,
            start,
            goal,
            seed,
            params.ants,
            self.scratch.stamps,
            self.scratch.bases,
            self.scratch.seen,
            stop_now,
        )
        # Each ant enters a cell at most once and leaves it at most once, so 2 x free cells
        # bounds every walk; max_steps can only lower that.
        natural = 2 * grid.free_count
        hard = min(params.max_steps, natural) if params.max_steps > 0 else natural
        first = hard
        if optimal > 0 and params.step_budget_factor > 0 and _geodesic(params, rules.visibility):
            # The adaptive budget's cap from the first iteration on, where ants follow the
            # exact field: every move costs at least one cell, so an optimal path has at
            # most `optimal` moves, and a walk of step_budget_factor x that is exhausting a
            # pocket its own trail closed, not finding the goal.
            first = min(hard, max(64, int(params.step_budget_factor * optimal)))
        self.col = Colony(
            tau=tau,
            sigma=np.ones(1, dtype=np.float64),
            delta=self.scratch.delta,
            dstamp=self.scratch.dstamp,
            moves=self.scratch.moves,
            parent=self.scratch.parent,
            best_cost=np.full(1, np.inf, dtype=np.float64),
            best_len=np.zeros(1, dtype=np.int64),
            stats=np.zeros(N_STATS, dtype=np.int64),
            iteration_best=np.full(1, np.inf, dtype=np.float64),
            steps=np.array([first, hard], dtype=np.int64),
            first=np.full(1, -1, dtype=np.int64),
            dirty=self.scratch.dirty,
            # ACO-PDG's spread writes pheromone outside the deposits' list
            n_dirty=np.array([0 if rules.spread == Spread.NONE else -1], dtype=np.int64),
        )
        self.sched = Schedule(
            rho=float(params.rho),
            step_factor=float(params.step_budget_factor),
            optimal=float(optimal),  # a best cost <= this is proven optimal (-1: off)
            stop_at_first=bool(params.stop_at_first_success),
            tau0=float(params.tau0),
        )
        # growable buffers of settle_iteration: best path, merge output, deposit and graph lists
        self.best = np.empty(0, dtype=np.int32)
        self.buffers = (np.empty(0, dtype=np.int32),) * 3
        self.history: list[float] = []
        self.it_best: list[float] = []
        self.it = 0

    @property
    def first(self) -> int:
        """The first iteration with an arrival, -1 before it."""
        return int(self.col.first[0])

    def iterate(self) -> int:
        """One iteration on the walker threads: the ants walk (Steps 2-5), then settle in
        ant order (Steps 6-8, `settle.settle_iteration`, which keeps the step budget and
        the first arrival as `run_iterations` does). Returns its RUN_* status."""
        col, p = self.col, self.params
        walked, complete = self.walks.run(self.it, int(col.steps[0]))
        status, self.best, *rest = settle_iteration(
            self.kgrid,
            self.rules,
            col,
            self.walks.slots[0],
            *walked,
            1 + self.it * p.ants,
            self.it,
            self.start,
            self.goal,
            complete,
            self.sched,
            self.best,
            *self.buffers,
        )
        self.buffers = tuple(rest)
        self.history.append(float(col.best_cost[0]))
        self.it_best.append(float(col.iteration_best[0]))
        self.it += 1
        return int(status)

    def iterate_chunk(self, k: int, callback: Callback | None, last: bool = True) -> str | None:
        """Up to k iterations in one kernel call (`settle.run_iterations`), then the
        callback for each (with `last` False, not for one that ends the run by itself);
        returns a stop reason, or None to go on."""
        p, it0 = self.params, self.it
        before = self.best_path()
        stop = self.token.flag if self.token is not None else self.walks.stop
        query = np.empty(N_QUERY, dtype=np.int64)
        query[Q_START], query[Q_GOAL] = self.start, self.goal
        query[Q_FIRST_ITERATION], query[Q_ITERATIONS], query[Q_ANTS] = it0, k, p.ants
        done, status, hist, itb, imp, self.best, self.buffers = run_iterations(
            self.kgrid,
            self.rules,
            self.hfield,
            self.col,
            self.walks.slots[0],
            query,
            self.walks.seed,
            self.sched,
            stop,
            self.best,
            self.buffers,
        )
        self.history += hist.tolist()
        self.it_best += itb.tolist()
        self.it += done
        # An interrupted iteration counts for the paths it found but gets no callback.
        complete = done - 1 if status == RUN_INTERRUPTED else done
        if not last and complete > 0 and self.ends(status):
            complete -= 1  # its path is the result, returned now
        if callback is not None:
            paths, offsets, iters = imp
            w, path, nxt = self.grid.shape[1], before, 0
            for j in range(complete):
                while nxt < len(iters) and iters[nxt] <= it0 + j:
                    path = to_cells(paths[offsets[nxt] : offsets[nxt + 1]], w)
                    nxt += 1
                callback(it0 + j, path, float(hist[j]))
        return _STATUS_REASON[status]

    def ends(self, status: int) -> bool:
        """Whether the run ends by itself after the iteration that returned `status`:
        its own stop, or its last iteration."""
        return status != RUN_GO_ON or self.it >= self.params.iterations

    def best_path(self) -> np.ndarray | None:
        bl = int(self.col.best_len[0])
        return to_cells(self.best[:bl], self.grid.shape[1]) if bl else None

    def loop(self, callback: Callback | None, last: bool = True) -> str:
        """Steps 2-8 until the iterations, the time budget, a cancel or the first success
        end the run; returns the stop reason. `last`: see `plan`'s callback_last."""
        p = self.params
        chunk = 1
        while self.it < p.iterations:
            if self.chunked and self.walks.inline:
                t, it0 = time.perf_counter(), self.it
                reason = self.iterate_chunk(min(chunk, p.iterations - self.it), callback, last)
                per_it = (time.perf_counter() - t) / max(1, self.it - it0)
                chunk = max(1, min(_MAX_CHUNK, int(_CHUNK_SECONDS / max(per_it, 1e-9))))
                if per_it > INLINE_SECONDS:
                    self.walks.inline = False  # long iterations: walker threads from now on
                if reason:
                    return reason
            else:
                status = self.iterate()
                if status == RUN_INTERRUPTED:
                    # An interrupted iteration still counts for the paths it found, but its
                    # deposits and merging are skipped.
                    return self.walks.reason or "cancelled"
                if callback is not None and (last or not self.ends(status)):
                    callback(self.it - 1, self.best_path(), float(self.col.best_cost[0]))
                if status != RUN_GO_ON:
                    return _STATUS_REASON[status]
            if self.it < p.iterations:
                why = self.stop_now()
                if why:
                    return why
        return "completed"


def lower_bound(field: np.ndarray | None, start: Cell, goal: Cell, s_idx: int) -> float:
    """A lower bound, in cells, on the cost of every path from `start` to `goal` (row,
    col) under the plan's move model: the octile distance (every move costs at least its
    length), or the geodesic `field` (padded, float32) at the start index `s_idx` when
    that is larger. Where the field is exact this is the optimum's cost; it is taken
    2^-23 below the stored value, which float32 rounding moved by up to 2^-24.

    Parameters
    ----------
    field : ndarray of float32, shape (n,), or None
        The geodesic cost to `goal` per padded flat cell, in cells of length.
    start, goal : tuple of int
        (row, col) cells.
    s_idx : int
        The padded flat index of `start`.

    Returns
    -------
    float
        The bound, in cells of length (the unit of a straight move).
    """
    dr, dc = abs(start[0] - goal[0]), abs(start[1] - goal[1])
    octile = max(dr, dc) + (math.sqrt(2.0) - 1.0) * min(dr, dc)
    if field is None or not math.isfinite(field[s_idx]):
        return octile
    return max(octile, float(field[s_idx]) * (1.0 - _F32_ROUNDING))


def _initial_field(grid: PreparedGrid, initial: np.ndarray | None) -> np.ndarray | None:
    """The warm-start field as float64 (H, W), checked against the map before any work."""
    if initial is None:
        return None
    init = np.asarray(initial, dtype=np.float64)
    if init.shape != grid.shape:
        raise InputError(f"initial pheromone has shape {init.shape}, the map is {grid.shape}")
    return init


def _initial_tau(
    grid: PreparedGrid,
    workspace: Workspace,
    tau0: float,
    init: np.ndarray | None,
    stop_now: Callable[[], str | None] | None = None,
) -> np.ndarray | None:
    """Step 1: tau0 on every free cell, or the warm-start field `init` (H, W) where it is
    positive; None if `stop_now()` said stop first. The workspace's array holds tau0 already
    when the last plan gave it back (`_pheromone`) or the map's preparation wrote it;
    otherwise it is written in blocks of _TAU_BLOCK cells with a stop check between them:
    on a 100 M-cell map this first touch of 800 MB took 2 s, longer than the node's whole
    time budget."""
    h, w = grid.shape
    n = grid.free_p.shape[0]
    tau, holds = workspace.take_filled(PHEROMONE, np.float64)
    if holds != float(tau0):
        for a in range(0, n, _TAU_BLOCK):
            if a and stop_now is not None and stop_now():
                workspace.keep_array(PHEROMONE, tau, replace=False)  # written in part: unknown
                return None
            b = min(n, a + _TAU_BLOCK)
            # one pass (free_p is 0 or 1): a masked assignment took 1.6 s on 100 M cells
            np.multiply(grid.free_p[a:b], float(tau0), out=tau[a:b], dtype=np.float64)
    if init is not None:
        ip = np.zeros((h + 2, w + 2))
        ip[1:-1, 1:-1] = init
        ip = ip.ravel()
        use = (grid.free_p != 0) & np.isfinite(ip) & (ip > 0)
        tau[use] = ip[use]
    return tau


def _geodesic(params: ColonyParams, visibility: int) -> bool:
    """Whether a plan whose rules have `visibility` (rules.Visibility) reads eq
    (8)/(9)'s d from the geodesic field."""
    return visibility in (VIS_EQ8, VIS_EQ9) and params.heuristic == "geodesic"


def _visibility_field(
    params: ColonyParams,
    rules: Rules,
    grid: PreparedGrid,
    workspace: Workspace,
    start: int,
    goal: int,
    stop_now: Callable[[], str | None] | None,
) -> tuple[np.ndarray | None, bool, bool]:
    """d(., target) of eq (8)/(9) per cell (empty for the other rules; a geodesic field
    computed in `workspace`'s arrays), whether the goal is reachable from the start (the
    geodesic field answers that too), and whether the field's value at the start is the
    optimum's cost (a geodesic field exact there). The field is None if `stop_now` ended
    its computation."""
    eq8_9 = rules.visibility in (VIS_EQ8, VIS_EQ9)
    if _geodesic(params, rules.visibility):

        def compute(stop: np.ndarray) -> Field | None:
            return grid.field(goal, stop, start, params.cost_weight, workspace)

        if stop_now is not None and grid.cells > _WATCH_CELLS:
            field = watched(compute, stop_now, POLL_SECONDS)
        else:
            field = compute(np.zeros(1, dtype=np.uint8))
        if field is None:
            return None, False, False
        reach = bool(np.isfinite(field.values[start]))
        return field.values, reach, field.exact_at_start
    if eq8_9:
        field = heuristic_field(grid.cells, grid.wp, goal, params.heuristic == "octile")
    else:
        field = np.empty(0, dtype=np.float64)
    return field, reaches(grid.lmask, grid.wp, start, goal), False


def plan(
    free: np.ndarray | PreparedGrid,
    start: Cell,
    goal: Cell,
    params: ColonyParams | None = None,
    *,
    callback: Callback | None = None,
    cancel: Callable[[], bool] | None = None,
    initial_pheromone: np.ndarray | None = None,
    deadline: float | None = None,
    cost: np.ndarray | None = None,
    reserve: float = 0.0,
    callback_last: bool = True,
    workspace: Workspace | None = None,
) -> ColonyResult:
    """Plan a path from `start` to `goal` on a bool free mask with the colony.

    Runs `params.iterations` iterations of `params.ants` ants (Steps 2-8), or fewer if
    the time budget runs out, `cancel()` returns True, the first ant arrives with
    `stop_at_first_success`, or, with `stop_at_optimum`, the best cost meets the plan's
    lower bound (`stop_reason` "optimal": with the geodesic heuristic the field at the
    start is the optimum's cost, so the first optimal path ends the run). Unless the
    deadline or a cancel ends it, the result depends only on the inputs and
    `params.seed`, not on `params.threads`.

    Parameters
    ----------
    free : ndarray of bool, shape (H, W), or PreparedGrid
        True = traversable, indexed (row, col), row 0 first. A `PreparedGrid` keeps the
        per-map work and the fields between plans (if its move rule is `params`').
    start, goal : tuple of int
        Free (row, col) cells.
    params : ColonyParams, optional
        The colony's parameters, validated here; default `ColonyParams()` (Table 4).
    callback : callable, optional
        ``callback(iteration, best_path, best_cost)`` after every iteration: the best
        (n, 2) (row, col) path so far (None before the first success), its cost in cells.
    cancel : callable, optional
        Returns True to end the run (`stop_reason` "cancelled"). A `CancelToken` is
        also read inside the kernels: a raised token stops a walk within 1024 steps.
    initial_pheromone : ndarray of float, shape (H, W), optional
        Warm-starts the pheromone field instead of `tau0`; free cells with a
        non-positive or non-finite value get `tau0`.
    deadline : float, optional
        A `time.perf_counter()` value where every part of the plan stops, used as given
        (the caller's). Default: `params.time_budget` from this call (`budget_deadline`).
    cost : ndarray of uint8, shape (H, W), optional
        The traversal cost in percent 0..99 for a bool mask (a `PreparedGrid` has its
        own): a move costs length x (1 + cost_weight x its two cells' mean percent / 100).
    reserve : float, optional
        Seconds: once a path exists, the iterations stop this long before the deadline,
        for the caller's work on the final path (the node's smoothing). Default 0.
    callback_last : bool, optional
        False: no callback for an iteration that ends the run by itself (its path is the
        result, which the node would publish twice). Default True.
    workspace : Workspace, optional
        The working arrays the caller's plans on the `PreparedGrid` `free` hand on
        (`Workspace(free.free_p)`), taken and given back. Default None: new ones.

    Returns
    -------
    ColonyResult
        The best (row, col) path, its cost and length in cells, the lower bound and gap,
        the pheromone field, the statistics and the stop reason. Without a path:
        ``success=False`` ("unreachable", "time_budget", "cancelled" or "completed").

    Raises
    ------
    ParamError, InputError
        Invalid `params`; a map that is not a non-empty 2-D grid, `start` or `goal` off
        the map or blocked, `cost` with a `PreparedGrid`, a `workspace` of another grid.
    """
    t0 = time.perf_counter()
    grid, ws, start, goal, params = _checked(free, start, goal, params, cost, workspace)
    deadline = budget_deadline(params.time_budget, t0) if deadline is None else deadline
    clock = Clock(deadline, cancel, reserve, callback)
    init = _initial_field(grid, initial_pheromone)
    if start == goal:
        return _at_goal(grid, ws, start, params, t0, init)
    return _colony(grid, ws, start, goal, params, t0, clock, init, callback_last)


def _checked(
    free: np.ndarray | PreparedGrid,
    start: Cell,
    goal: Cell,
    params: ColonyParams | None,
    cost: np.ndarray | None,
    workspace: Workspace | None,
) -> tuple[PreparedGrid, Workspace, Cell, Cell, ColonyParams]:
    """`plan`'s inputs checked: the PreparedGrid and its Workspace, the (row, col)
    endpoints as ints, and the validated parameters with a drawn seed if they had none.
    ParamError, InputError as `plan`."""
    params = (params or ColonyParams()).validate()
    grid, ws = _grid_for(free, params.allow_corner_cutting, cost, workspace)
    start = (int(start[0]), int(start[1]))
    goal = (int(goal[0]), int(goal[1]))
    check_endpoints(grid.free, start, goal)
    if params.seed is None:
        params = params.replace(seed=secrets.randbits(63))
    return grid, ws, start, goal, params


def _at_goal(
    grid: PreparedGrid,
    workspace: Workspace,
    start: Cell,
    params: ColonyParams,
    t0: float,
    init: np.ndarray | None,
) -> ColonyResult:
    """The result of a plan whose start is its goal: the one-cell path, Step 1's pheromone."""
    tau = _initial_tau(grid, workspace, params.tau0, init)
    reason = "optimal" if params.stop_at_optimum else "completed"
    no_stats = np.zeros(N_STATS, dtype=np.int64)
    ended = _Ended(np.array([start], dtype=np.int64), 0.0, reason, 1, no_stats)
    untouched = _NO_CELLS if init is None else None
    tau_out = _pheromone(grid, workspace, tau, params.tau0, 1.0, untouched)
    return _result(params, t0, 0.0, ended, tau_out, None)


def _grid_for(
    free: np.ndarray | PreparedGrid,
    allow_cut: bool,
    cost: np.ndarray | None,
    workspace: Workspace | None,
) -> tuple[PreparedGrid, Workspace]:
    """The PreparedGrid a plan runs on and its working arrays: `free` itself if it is one
    with the plan's move rule, with `workspace` (checked to serve it) or new arrays; else
    the mask (and `cost`) prepared, with new arrays. InputError for a cost with a
    PreparedGrid, a workspace of another grid or one with a bool mask."""
    if isinstance(free, PreparedGrid):
        if cost is not None:
            raise InputError("pass the traversal cost to the PreparedGrid, not to plan()")
        workspace = workspace_for(free, workspace)
        if free.allow_corner_cutting == allow_cut:
            return free, workspace
        free, cost = free.free, free.cost  # prepared again for this move rule
    elif workspace is not None:
        raise InputError("a workspace needs the PreparedGrid it was made for, not a bool mask")
    grid = PreparedGrid(free, allow_cut, cost)
    return grid, Workspace(grid.free_p)


def _colony(
    grid: PreparedGrid,
    workspace: Workspace,
    start: Cell,
    goal: Cell,
    params: ColonyParams,
    t0: float,
    clock: Clock,
    init: np.ndarray | None,
    callback_last: bool,
) -> ColonyResult:
    """Steps 1-8 of `plan` for start != goal (both checked, (row, col)) with `workspace`'s
    arrays: the rules and the visibility field, the initial pheromone, the lower bound,
    then the colony's run."""
    s_idx, g_idx = grid.index(start), grid.index(goal)
    tau: np.ndarray | None = None
    bound = math.nan  # the plan's lower bound, once known

    def no_path(reason: str) -> ColonyResult:
        """The result of a plan that ended before its colony ran."""
        untouched = _NO_CELLS if init is None else None
        tau_out = _pheromone(grid, workspace, tau, params.tau0, 1.0, untouched)
        return _result(params, t0, bound, _no_path(reason), tau_out, None)

    why = clock.stop_now()
    if why:  # the budget ended (or the caller cancelled) before the colony could start
        return no_path(why)
    rules = variants.rules_for(params, grid.free_p, grid.wp, g_idx)
    field_stop = (
        clock.stop_now if (clock.cancel is not None or math.isfinite(clock.deadline)) else None
    )
    hfield, reach, exact_at_start = _visibility_field(
        params, rules, grid, workspace, s_idx, g_idx, field_stop
    )
    if hfield is None:  # the deadline or a cancel ended the field
        return no_path(clock.stop_now() or "time_budget")
    # Step 1 after the field: a field that the deadline ends leaves nothing to initialise
    tau = _initial_tau(grid, workspace, params.tau0, init, clock.stop_now)
    if tau is None:
        return no_path(clock.stop_now() or "time_budget")
    if not reach:
        return no_path("unreachable")
    geodesic = _geodesic(params, rules.visibility)
    bound = lower_bound(hfield if geodesic else None, start, goal, s_idx)
    # The stop needs the optimum's cost: a geodesic field exact at the start, or the
    # octile distance, which only a path on it meets. A geodesic field that is only a
    # lower bound there (a large map's band field, away from the band) reports its gap
    # but never certifies.
    certifies = exact_at_start or not geodesic
    optimal = bound * (1.0 + OPTIMAL_RTOL) if params.stop_at_optimum and certifies else -1.0
    if grid.weighted(params.cost_weight).hw > 0 and geodesic:
        rules = rules._replace(merge_h=hfield)  # the weighted geodesic field (see merge_paths)
    # Iterations run in chunks unless `cancel` is a callable the kernels cannot read, or a
    # token that asks for no chunks.
    token = clock.cancel if isinstance(clock.cancel, CancelToken) else None
    chunked = clock.cancel is None or (token is not None and token.chunked)
    stop_now = clock.stop_now
    run = _Run(
        params, grid, s_idx, g_idx, tau, rules, hfield, stop_now, token, chunked, optimal, workspace
    )
    reason = run.loop(clock.first_path if clock.reserve > 0 else clock.callback, callback_last)
    path = run.best_path()
    visited = run.walks.visited()
    run.walks = None
    workspace.keep_spare(run.scratch.key, run.scratch)  # the next plan given it reuses it
    path = path if path is not None else np.empty((0, 2), dtype=np.int64)
    ended = _Ended(path, float(run.col.best_cost[0]), reason, visited, run.col.stats)
    nd = int(run.col.n_dirty[0])  # -1 when any cell may have changed
    dirty = run.col.dirty[:nd] if nd >= 0 and init is None else None
    tau_out = _pheromone(grid, workspace, tau, params.tau0, run.col.sigma[0], dirty)
    return _result(params, t0, bound, ended, tau_out, run)


def warm(params: ColonyParams | None = None) -> float:
    """Compile (or load from numba's cache) the colony's kernels (the walk, the settle
    step, the merge, the random streams and the algorithm's rules) on a tiny map, in
    both iteration forms, so that no plan pays for it. Changes no module state.

    The chunked form (small maps) runs with a cancel the kernels read; the other form
    calls the walk and the settle step from Python, as the walker threads of large maps
    do with the same argument types, and runs with a plain callable cancel.

    Parameters
    ----------
    params : ColonyParams, optional
        One configuration (its algorithm, heuristic and traversal cost); None: every
        algorithm and heuristic.

    Returns
    -------
    float
        Seconds taken.
    """
    t0 = time.perf_counter()
    free = np.ones((6, 6), dtype=bool)
    free[2, 1:4] = False
    tiny = dict(ants=2, iterations=2, seed=1)
    if params is not None:
        runs: tuple[ColonyParams, ...] = (params.replace(time_budget=0.0, threads=1, **tiny),)
    else:
        runs = (
            ColonyParams(**tiny),
            ColonyParams(**tiny, heuristic="geodesic"),
            ColonyParams(**tiny, diffusion_combine="max", alpha=2.0),
            ColonyParams.traditional(**tiny),
            ColonyParams.geodesic(**tiny, cost_weight=2.0),
        )
    for p in runs:
        cost = inflation_cost(~free, 1.0, 0.5, 2.0, 1.0) if p.cost_weight > 0 else None
        plan(free, (0, 0), (5, 5), p, cost=cost, cancel=CancelToken())
        plan(free, (0, 0), (5, 5), p, cost=cost, cancel=lambda: False, deadline=math.inf)
    reachable(free, (0, 0))
    return time.perf_counter() - t0
