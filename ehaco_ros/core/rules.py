"""What an algorithm hands the colony's kernels, and the records they share.

Rule components: an algorithm (core/variants.py) is a composition of one value per
component; the kernels dispatch on the components, never on an algorithm. Kernels take
a few named structures instead of long argument lists: `Rules` (one value per rule
component, the constants of eq 3-11 and the fields some components read), `Schedule`
(what ends or adapts the run), `Slot` (one walker's scratch) and `Colony` (pheromone,
deposits, best path, counters); the map is core/moves.py's `PaddedGrid`. Array columns have
names: REC_* (per-ant records), STAT_* (`Colony.stats`), Q_* (`run_iterations`' query),
and statuses WALK_* and RUN_*.

Pheromone is stored as `tau` with a global scale `sigma` (true tau = sigma*tau):
evaporation, eq (4), multiplies sigma only, which is O(1) instead of O(H*W) per
iteration; the scale cancels in the transition rule, eq (3).
"""

from __future__ import annotations

from enum import IntEnum
from typing import NamedTuple

import numpy as np

# Rule components. An algorithm (core/variants.py) is a composition of one value per
# component; the kernels dispatch on these values, never on the algorithm. The
# components are IntEnums for the Python side; the kernels compare against the plain
# ints below them (numba freezes a global int as a compile-time constant, so a named
# value compiles exactly as the bare number would).


class Visibility(IntEnum):
    """The heuristic eta_ij of the transition rule, eq (3)."""

    EQ8 = 0  # eta = 1 / (d(i,j) + d(j,T)), eq (8)
    EQ9 = 1  # eta = 1 / (d(i,j) + d(j,T) - d(i,T) + eps), eq (9)
    FIELD = 2  # eta = eta_field[j] (Two-stage ACO reading B: scent as heuristic)
    STEP = 3  # eta = 1 / d(i,j) (Two-stage ACO reading A)


class Candidates(IntEnum):
    """Which neighbours an ant may move to (before the roulette of eq 3)."""

    TABU = 0  # eq (1): legal and not yet entered by this ant
    DESCENT = 1  # eq (1) and one scent step closer to the goal (Two-stage A's "1-minus")


class DeadEnd(IntEnum):
    """What an ant with no candidate does."""

    DIE = 0  # the ant is lost (traditional ACO)
    BACKTRACK = 1  # Step 5: it steps back; the cell it leaves stays tabu


class Spread(IntEnum):
    """Pheromone that an ant moves while it walks (writes shared state: ants walk alone)."""

    NONE = 0
    FORCE = 1  # ACO-PDG: tau[cur] spreads along the potential-field force (Liu 2017 3.2)


class Optimise(IntEnum):
    """What becomes of an arrived ant's path before it deposits (Step 6)."""

    NONE = 0
    SHORTCUT = 1  # geometric optimisation: jump to the farthest later path cell in reach


class Deposit(IntEnum):
    """How one path lays pheromone (Step 7)."""

    PATH = 0  # eq (5): Q/L on each path cell
    DIFFUSE_SUM = 1  # eq (10)/(11): the eq (10) kernels of the path cells summed
    DIFFUSE_MAX = 2  # eq (10)/(11) with overlapping kernels of one path combined by max


class DepositPaths(IntEnum):
    """Which paths of an arrived ant deposit."""

    OPTIMISED = 0  # its path after Step 6
    RAW_AND_OPTIMISED = 1  # ACO-PDG: its raw path too (Liu 2017 Steps 8 and 10)


class Merging(IntEnum):
    """Path merging (Step 6, eq 12-13)."""

    NONE = 0
    MOVE_UNION = 1  # the shortest path over every move of the iteration's ants
    # MOVE_UNION, and every legal move between the cells within one move of that graph:
    # a local search around the ants' paths (`widen_union`), not in the paper
    NEIGHBOURHOOD = 2


VIS_EQ8 = int(Visibility.EQ8)
VIS_EQ9 = int(Visibility.EQ9)
VIS_FIELD = int(Visibility.FIELD)
VIS_STEP = int(Visibility.STEP)
CAND_DESCENT = int(Candidates.DESCENT)
DEAD_END_BACKTRACK = int(DeadEnd.BACKTRACK)
SPREAD_FORCE = int(Spread.FORCE)
OPTIMISE_SHORTCUT = int(Optimise.SHORTCUT)
DEPOSIT_PATH = int(Deposit.PATH)
DEPOSIT_DIFFUSE_MAX = int(Deposit.DIFFUSE_MAX)
DEPOSIT_RAW_AND_OPTIMISED = int(DepositPaths.RAW_AND_OPTIMISED)
MERGE_NONE = int(Merging.NONE)
MERGE_NEIGHBOURHOOD = int(Merging.NEIGHBOURHOOD)

# Walk outcomes.
WALK_ARRIVED = 0
WALK_DEAD_END = 1  # blocked and not allowed to backtrack (traditional ACO: the ant dies)
WALK_BACKTRACKED_OUT = 2  # backtracked past the start
WALK_STEP_BUDGET = 3
WALK_STOPPED = 4  # the caller raised the stop flag (time budget or cancel)
WALK_FULL = 5  # internal to walk_ants: the path or move log buffer is full (see `walk`)

# Columns of the per-ant records `walk_ants` returns.
REC_OUTCOME, REC_STEPS, REC_RAW_OFF, REC_RAW_LEN, REC_OPT_OFF, REC_OPT_LEN = 0, 1, 2, 3, 4, 5
REC_LOG_OFF, REC_LOG_LEN = 6, 7
N_REC = 8

# How an iteration left the run (`settle_iteration`) and how a chunk ended (`run_iterations`)
RUN_GO_ON = 0  # the run goes on (a chunk: every iteration of it ran)
RUN_INTERRUPTED = 1  # `stop` interrupted the (last) iteration
RUN_FIRST_SUCCESS = 2  # the first arrival ended the run (stop_at_first_success)
RUN_STOPPED = 3  # `stop` was raised after a complete iteration (chunks only)
RUN_OPTIMAL = 4  # the best cost met the plan's lower bound (stop_at_optimum)

# Columns of `Colony.stats`, the run's counters (int64, N_STATS).
STAT_SUCCESSES = 0  # ants that arrived, over the run
STAT_LOST = 1  # ants that did not (dead end, backtracked out, step budget)
STAT_STEPS = 2  # forward + backward moves of all ants, over the run
STAT_ARRIVALS = 3  # ants that arrived in the current iteration
STAT_SUCCESS_STEPS = 4  # moves of the arrived ants, over the run (the step budget's mean)
N_STATS = 5

# Columns of `run_iterations`' int64 `query`.
Q_START = 0  # the start's padded index
Q_GOAL = 1  # the goal's padded index
Q_FIRST_ITERATION = 2  # the chunk's first iteration (0-based, over the run)
Q_ITERATIONS = 3  # iterations in the chunk at most
Q_ANTS = 4  # ants per iteration
N_QUERY = 5


class Rules(NamedTuple):
    """What an algorithm hands the kernels: one value per rule component (the IntEnums
    above; core/variants.py composes them per algorithm), the constants of eq (3)-(11),
    and the per-plan fields that some components read."""

    visibility: int  # Visibility: eta of eq (3)
    candidates: int  # Candidates: the moves eq (3) picks from
    dead_end: int  # DeadEnd: a blocked ant dies or backtracks (Step 5)
    spread: int  # Spread: pheromone moved during the walk
    optimise: int  # Optimise: an arrived ant's path before it deposits (Step 6)
    deposit: int  # Deposit: eq (5) or eq (10)/(11)
    deposit_paths: int  # DepositPaths: which paths of an ant deposit
    merging: int  # Merging: Step 6, eq (12)-(13)
    alpha: float  # pheromone exponent, eq (3)
    beta: float  # visibility exponent, eq (3)
    eps: float  # eq (9) offset
    q: float  # deposit constant Q, eq (5)/(11)
    spread_gamma: float  # Spread.FORCE coefficient (ACO-PDG's gamma)
    restrict: np.ndarray  # int64 (n,), Candidates.DESCENT: scent steps per cell, else empty
    eta_field: np.ndarray  # float64 (n,), Visibility.FIELD: eta per cell, else empty
    force_dir: np.ndarray  # int64 (n,), Spread.FORCE: force direction per cell, else empty
    merge_h: np.ndarray  # float32 (n,) or empty: the merge's A* heuristic (else octile)


class Schedule(NamedTuple):
    """How the run goes on after each iteration (Step 8), read by `settle_iteration`."""

    rho: float  # evaporation rate, eq (4)
    step_factor: float  # adaptive step budget: factor x the arrived ants' mean walk (0 = off)
    optimal: float  # a best cost <= this ends the run (the certified stop; -1 = off)
    stop_at_first: bool  # the first arrival ends the run
    tau0: float  # the stored pheromone of a cell no deposit has reached (Colony.dirty)


class Slot(NamedTuple):
    """One walker's scratch, reused by all the ants it walks.

    `stamp` is the tabu list and the path index at once: an ant with base b that enters a
    cell as its i-th path cell writes b + i, so "stamp >= b" is "visited by this ant"
    and a path cell's index is stamp - b. The next ant starts above every stamp written.
    """

    stamp: np.ndarray  # int32 (n,)
    # int64 (1,): the next ant's base; or (3,): and the plan's floor, below which every
    # stamp is an earlier plan's (a slot kept between plans is never cleared), and the
    # cells listed in `seen`
    base: np.ndarray
    # int32 (n,) with a floor, else empty: the cells whose stamp rose to the floor, in
    # that order (each once: `walk.note_seen`), so that the plan's visited cells are
    # counted without a pass over the map
    seen: np.ndarray


class Colony(NamedTuple):
    """Per-plan state that `settle_iteration` updates (fixed-size arrays only)."""

    tau: np.ndarray  # float64 (n,): pheromone / sigma
    sigma: np.ndarray  # float64 (1,): global evaporation scale, eq (4)
    delta: np.ndarray  # float64 (n,): this iteration's deposits (and the merge's distances)
    dstamp: np.ndarray  # int64 (n,) with Deposit.DIFFUSE_MAX, else empty
    moves: np.ndarray  # uint8 (n,) with merging, else empty: the move-union graph
    parent: np.ndarray  # uint8 (n,) with merging, else empty: the merge search's moves
    best_cost: np.ndarray  # float64 (1,)
    best_len: np.ndarray  # int64 (1,)
    stats: np.ndarray  # int64 (N_STATS,): the STAT_* counters
    iteration_best: np.ndarray  # float64 (1,): the best cost of the current iteration
    steps: np.ndarray  # int64 (2,): an ant's step budget now, and its hard limit
    first: np.ndarray  # int64 (1,): the first iteration with an arrival, -1 before it
    # int32 (n,): the cells whose stored tau left the plan's initial value (tau0), in the
    # order they did, so that the next plan resets only them; dirty[:n_dirty[0]] is set
    dirty: np.ndarray
    n_dirty: np.ndarray  # int64 (1,): the cells listed, -1 if any cell may have changed
