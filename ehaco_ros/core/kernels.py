"""numba kernels: every hot loop of the colony, with explicit dtypes and no Python objects.

Grid layout shared by all kernels: the (H, W) free mask is padded with one
blocked cell on every side and flattened row-major, so a cell (row, col) has
index (row + 1) * Wp + (col + 1) with Wp = W + 2, and a neighbour is
index + OFF[k] with no bounds check. Move k follows grid.MOVES: 0-3 straight
(N, S, W, E), 4-7 diagonal (NW, NE, SW, SE); OPP[k] is the reverse move.

Pheromone is stored as `tau` with a global scale `sigma` (true tau = sigma*tau):
evaporation, eq (4), multiplies sigma only, which is O(1) instead of O(H*W)
per iteration; the scale cancels in the transition rule, eq (3).

One iteration runs in two phases, so that its ants can walk in parallel and still
give the same result for any number of threads:

* `walk_ants` (Steps 2-6 of each ant, read-only on the shared arrays): each walker has
  its own `Slot` (tabu stamps); an ant's outcome, its optimised path and the moves it
  made are returned as records, never written to shared state.
* `settle_iteration` (Steps 6-8, one call, ants in index order): best path, move-union
  graph, merging, deposits and evaporation, then the run's bookkeeping (first arrival,
  adaptive step budget, whether the run ends), for both iteration drivers: the chunks
  of `run_iterations` and core/colony.py's walker threads.

Kernels take a few named structures instead of long argument lists: `Grid` (the map
and its legal moves), `Rules` (one value per rule component, the constants of eq 3-11
and the fields some components read), `Schedule` (what ends or adapts the run), `Slot`
(one walker's scratch) and `Colony` (pheromone, deposits, best path, counters). An
algorithm is a composition of rule components (core/variants.py); the kernels dispatch
on the components, never on an algorithm. Array columns have names: REC_* (per-ant
records), STAT_* (`Colony.stats`), Q_* (`run_iterations`' query), and statuses RUN_*.
"""

from __future__ import annotations

import math
from enum import IntEnum
from typing import NamedTuple

import numba as nb
import numpy as np

SQRT2 = math.sqrt(2.0)
DR = np.array([-1, 1, 0, 0, -1, -1, 1, 1], dtype=np.int64)
DC = np.array([0, 0, -1, 1, -1, 1, -1, 1], dtype=np.int64)
OPP = np.array([1, 0, 3, 2, 7, 6, 5, 4], dtype=np.int64)
STEP = np.array([1.0, 1.0, 1.0, 1.0, SQRT2, SQRT2, SQRT2, SQRT2], dtype=np.float64)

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

STOP_CHECK_STEPS = 1024  # a walk polls the stop flag once per this many steps
FILL_BLOCK = 1 << 22  # cells of a large per-plan array first written between stop checks
INT32_MAX = 2**31 - 1

_JIT = dict(nogil=True, cache=True)
# A constant passed to a kernel, or a variable's first value in a loop, types as a
# Literal and compiles one more specialisation of the callee; such arguments are cast
# (np.int64(0), np.bool_(True)). An array assigned to a slice compiles numba's
# shape-mismatch message (see copy_into). So every kernel compiles once per argument
# types: 32 specialisations for core.warmup's full set, and 27 here (+ 5 smoothing) for
# the node's default configuration (benchmarks/cold_start.py).


class Grid(NamedTuple):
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


class Slot(NamedTuple):
    """One walker's scratch, reused by all the ants it walks.

    `stamp` is the tabu list and the path index at once: an ant with base b that enters a
    cell as its i-th path cell writes b + i, so "stamp >= b" is "visited by this ant"
    and a path cell's index is stamp - b. The next ant starts above every stamp written.
    """

    stamp: np.ndarray  # int32 (n,)
    base: np.ndarray  # int64 (1,): the next ant's base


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


@nb.njit(**_JIT)
def offsets(wp: int) -> np.ndarray:
    off = np.empty(8, dtype=np.int64)
    for k in range(8):
        off[k] = DR[k] * wp + DC[k]
    return off


@nb.njit(**_JIT)
def grow(buf: np.ndarray, need: int) -> np.ndarray:
    """`buf` if it holds `need` items, else a copy at least twice as large."""
    if need <= buf.shape[0]:
        return buf
    out = np.empty(max(need, 2 * buf.shape[0], 64), dtype=buf.dtype)
    copy_into(out, 0, buf, 0, buf.shape[0])
    return out


@nb.njit(inline="always", **_JIT)
def copy_into(dst: np.ndarray, d0: int, src: np.ndarray, s0: int, n: int) -> None:
    """dst[d0:d0 + n] = src[s0:s0 + n] as a loop: an array assigned to a slice compiles
    numba's shape-mismatch message (string formatting), 3.7 s of a cold start."""
    for i in range(n):
        dst[d0 + i] = src[s0 + i]


@nb.njit(**_JIT)
def splitmix64(x: np.uint64) -> np.uint64:
    """One splitmix64 step: seeds one independent stream per (run, iteration, ant)."""
    x = x + np.uint64(0x9E3779B97F4A7C15)
    z = x
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return z ^ (z >> np.uint64(31))


@nb.njit(inline="always", **_JIT)
def next_uniform(x: np.uint64) -> tuple:
    """xorshift64*: the next state and a float in [0, 1). The state stays in a register."""
    x ^= x >> np.uint64(12)
    x ^= x << np.uint64(25)
    x ^= x >> np.uint64(27)
    r = (x * np.uint64(2685821657736338717)) >> np.uint64(11)
    return x, float(r) * (1.0 / 9007199254740992.0)


@nb.njit(**_JIT)
def ant_stream(seed: np.uint64, iteration: int, ant: int) -> np.uint64:
    """The seed of ant `ant` in `iteration`: depends on nothing else (not chunks, threads)."""
    s = splitmix64(seed ^ splitmix64(np.uint64(iteration) * np.uint64(1000003) + np.uint64(ant)))
    return s if s != np.uint64(0) else np.uint64(1)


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


@nb.njit(inline="always", **_JIT)
def move_cost(k: int, u: int, v: int, cost: np.ndarray, hw: float) -> float:
    """The cost of move k from u to v (see `Grid`): its length, weighted by the mean
    traversal cost of the two cells when hw > 0. (The same expression, in float64, as
    `path_cost` and the oracle's graph, so that their sums agree to the last bit.)"""
    if hw == 0.0:
        return STEP[k]
    return STEP[k] * (1.0 + hw * (np.float64(cost[u]) + np.float64(cost[v])))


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
    out = np.empty(free.shape[0], dtype=np.uint8)
    legal_moves_into(free, wp, allow_cut, out)
    return out


@nb.njit(**_JIT)
def legal_moves_into(free: np.ndarray, wp: int, allow_cut: bool, out: np.ndarray) -> None:
    """`legal_moves` into `out` (uint8, one per padded cell), so that the caller allocates
    it (see `geodesic_fill`: numpy backs large arrays with huge pages)."""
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
def _bucket_ring(hw: float, spread: float) -> int:
    """Buckets in the ring of a bucket queue whose keys grow by at most `spread` x the
    costliest move (sqrt 2 x (1 + 198 hw): costs are <= 99 %) per relaxation, + 2, rounded
    up to a power of two (so that the bucket of a key is a mask, not a division)."""
    need = int(spread * SQRT2 * (1.0 + 198.0 * hw)) + 2
    nr = 4
    while nr < need:
        nr *= 2
    return nr


@nb.njit(**_JIT)
def _cost_table(hw: float) -> np.ndarray:
    """move_cost for every move k and cost sum t = cu + cv (exactly its value: the sum of
    two integers is exact) at k * 199 + t, read instead of computed in the inner loops;
    empty without a traversal cost."""
    weighted = hw != 0.0
    tbl = np.empty(8 * 199 if weighted else 0, dtype=np.float64)
    for k in range(8):
        for t in range(199 if weighted else 0):
            tbl[k * 199 + t] = STEP[k] * (1.0 + hw * np.float64(t))
    return tbl


@nb.njit(**_JIT)
def fill_inf(dist: np.ndarray, stop: np.ndarray) -> bool:
    """Write +inf into every cell of `dist`, in blocks of FILL_BLOCK with a stop check
    between them; False if `stop[0]` was raised first. On a 100 M-cell map this first
    touch of 800 MB takes seconds, as long as the node's whole time budget."""
    n = dist.shape[0]
    for a in range(0, n, FILL_BLOCK):
        if a > 0 and stop[0] != 0:
            return False
        dist[a : min(n, a + FILL_BLOCK)] = np.inf
    return True


@nb.njit(**_JIT)
def geodesic_fill(
    dist: np.ndarray,
    grid: Grid,
    source: int,
    stop: np.ndarray,
    until: int,
    factor: float,
    margin: float,
) -> tuple:
    """`geodesic_distances` into `dist` (float64, one per padded cell, written here), so
    that the caller allocates it: a numpy allocation of this size is backed by huge pages
    (numpy asks for them), a numba one is not, and with 4 kB pages the search front of a
    16 M-cell map misses the TLB on almost every cell. Returns (completed, limit)."""
    lmask = grid.lmask
    cost = grid.cost
    hw = grid.hw
    limit = np.inf
    if not fill_inf(dist, stop):
        return False, limit
    off = offsets(grid.wp)
    nr = _bucket_ring(hw, 1.0)
    ring_mask = nr - 1
    weighted = hw != 0.0
    tbl = _cost_table(hw)
    ring = [np.empty(1024, dtype=np.int64) for _ in range(nr)]
    size = np.zeros(nr, dtype=np.int64)
    dist[source] = 0.0
    ring[0][0] = source
    size[0] = 1
    bucket = 0
    pending = 1
    done = 0
    while pending > 0:
        if bucket > limit:
            # Cells not yet final are beyond the bound: their tentative distances are not
            # exact, so they become unknown. (An entry may be stale, its cell final in an
            # earlier bucket: that cell keeps its distance.)
            for t in range(nr):
                for i in range(size[t]):
                    v = ring[t][i]
                    if dist[v] >= bucket:
                        dist[v] = np.inf
            break
        b = bucket & ring_mask
        i = 0
        while i < size[b]:
            u = ring[b][i]
            i += 1
            du = dist[u]
            if int(du) != bucket:
                continue  # a stale entry: u improved into an earlier bucket
            done += 1
            if (done & 65535) == 0 and stop[0] != 0:
                return False, limit
            if u == until:
                limit = factor * du + margin
            bits = lmask[u]
            cu = np.int64(cost[u]) if weighted else 0
            for k in range(8):
                if (bits >> k) & 1 == 0:
                    continue
                v = u + off[k]
                nd = du + (tbl[k * 199 + cu + np.int64(cost[v])] if weighted else STEP[k])
                dv = dist[v]
                if nd < dv:
                    dist[v] = nd
                    t = int(nd)
                    if dv != np.inf and t == int(dv):
                        # v stays in the bucket it is filed under: that entry reads the
                        # lower distance when the bucket comes, a second would expand v twice
                        continue
                    t &= ring_mask
                    if size[t] == ring[t].shape[0]:
                        ring[t] = grow(ring[t], size[t] + 1)
                    ring[t][size[t]] = v
                    size[t] += 1
                    pending += 1
        pending -= size[b]
        size[b] = 0
        bucket += 1
    return True, limit


@nb.njit(**_JIT)
def geodesic_distances(
    grid: Grid, source: int, stop: np.ndarray, until: int, factor: float, margin: float
) -> tuple:
    """Exact shortest-path cost from `source` to every cell over the legal moves of
    `grid` (`move_cost`: lengths 1 and sqrt 2, weighted by the traversal cost when
    grid.hw > 0), +inf where unreachable; float64 (n,).

    Dinitz's bucket variant of Dijkstra: with buckets one unit wide (no move costs less
    than 1), no cell of a bucket can improve another of the same bucket, so each bucket
    is final once reached and needs no ordering inside. A move reaches at most
    sqrt 2 x (1 + 198 hw) units further, so a ring of that many buckets + 2 suffices (3
    without cost; rounded up to a power of two). Move costs are symmetric, so this is
    also the cost from every cell to `source`.

    With `until` >= 0 the search is bounded: once cell `until` is final at distance d, it
    stops past factor * d + margin, and every cell further away stays +inf (tentative
    distances included). Returns (dist, completed, limit): completed is False if
    `stop[0]` was raised (checked every 65536 cells); limit is the bound (inf if none).
    (`geodesic_fill` is the same search into an array the caller allocates.)
    """
    dist = np.empty(grid.lmask.shape[0], dtype=np.float64)
    complete, limit = geodesic_fill(dist, grid, source, stop, until, factor, margin)
    return dist, complete, limit


@nb.njit(inline="always", **_JIT)
def _octile(dr: int, dc: int) -> float:
    """The octile length of a (dr, dc) offset, as `heuristic(..., octile=True)`."""
    dr = abs(dr)
    dc = abs(dc)
    lo = min(dr, dc)
    return float(max(dr, dc) - lo) + SQRT2 * lo


@nb.njit(**_JIT)
def geodesic_band(
    dist: np.ndarray,
    out: np.ndarray,
    grid: Grid,
    source: int,
    target: int,
    stop: np.ndarray,
    slack: float,
    margin: float,
    max_closed: int,
) -> tuple:
    """The exact cost to `source` (the goal) on every cell that a path from `target` (the
    start) costing at most (1 + slack) x the optimum + margin can enter, and an
    admissible, consistent lower bound elsewhere; float32 into `out` (+inf on blocked
    cells). `dist` (float64, one per cell) is scratch. Both arrays are the caller's.

    A* from `source` towards `target` with h(c) = octile(c, target), which is admissible
    and consistent (a move costs at least its length), over f = g + h in buckets one
    unit wide. Unlike Dijkstra's keys, f may not grow along a move (a straight move
    towards the target adds 1 to g and takes 1 from h), so a cell can improve another of
    its own bucket: the current bucket is a FIFO that such a cell joins again (a closed
    cell re-opens). Once a bucket is empty, every cell whose exact f is below its end is
    closed with its exact g: f never decreases along a shortest path from the source, so
    all of such a path was expanded in that bucket or before. A cell c on a path from the
    target of cost C has g(c) + h(c) <= g(c) + d(c, target) <= C, so it is closed once
    the buckets pass C. The search stops once `target` is closed at cost D and the
    buckets pass L > (1 + slack) D + margin; then every cell that is not closed has
    g >= L - h, and its value is max(L - h(c), octile(c, source)) (lowered by a relative
    1e-9 against the rounding of the float64 sums), a lower bound. That bound is
    consistent too, also across the edge of the closed region (a closed c has
    g(c) < L - h(c) <= L - h(c') + |move|), so eq (9)'s d(i,j) + d(j,T) - d(i,T) stays
    >= 0 (up to the float32 rounding) on every move. If the search runs out of cells
    first, every cell that is not closed is unreachable (+inf) and the field is exact.

    Closed cells store -g in `dist` (-0.0 for the source), so no per-cell state array
    is needed. Returns (completed, limit, exhausted, closed): completed False if
    `stop[0]` was raised (checked every 65536 cells), limit = L (inf if exhausted),
    exhausted True if every value is exact, closed the number of cells with an exact
    value that the search closed. Once more than `max_closed` cells are closed the search
    gives up: (False, inf, False, -1), `out` not written (a caller that can compute the
    field otherwise does it then: `geodesic_sweep` costs less than closing a large share
    of a grid).
    """
    lmask = grid.lmask
    cost = grid.cost
    hw = grid.hw
    wp = grid.wp
    n = lmask.shape[0]
    if not fill_inf(dist, stop):
        return False, np.inf, False, 0
    off = offsets(wp)
    # f grows by at most the move cost + 1 step of h per relaxation
    nr = _bucket_ring(hw, 2.0)
    ring_mask = nr - 1
    weighted = hw != 0.0
    tbl = _cost_table(hw)
    tr = target // wp
    tc = target % wp
    inv_wp = 1.0 / wp
    ring = [np.empty(1024, dtype=np.int64) for _ in range(nr)]
    size = np.zeros(nr, dtype=np.int64)
    dist[source] = 0.0
    bucket = int(_octile(source // wp - tr, source % wp - tc))
    ring[bucket & ring_mask][0] = source
    size[bucket & ring_mask] = 1
    pending = 1
    done = 0
    stop_at = np.inf
    while pending > 0:
        if bucket > stop_at:
            break
        b = bucket & ring_mask
        i = 0
        while i < size[b]:
            u = ring[b][i]
            i += 1
            du = dist[u]
            # Closed (-g; -0.0 for the source): a stale or a repeated entry. An open cell
            # popped here is always filed under this bucket: each change of its bucket
            # files it again, and no key falls below the current bucket.
            if math.copysign(1.0, du) < 0.0:
                continue
            dist[u] = -du
            done += 1
            if done > max_closed:
                return False, np.inf, False, -1
            if (done & 65535) == 0 and stop[0] != 0:
                return False, np.inf, False, 0
            ru = int(u * inv_wp)  # u // wp without a division (exact after the fix-up)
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
                hv = _octile(ru + DR[k] - tr, cu_ + DC[k] - tc)
                t = int(nd + hv)
                dist[v] = nd
                if not was_closed and dv != np.inf and t == int(dv + hv):
                    continue  # already filed under this bucket and not expanded yet
                t &= ring_mask
                if size[t] == ring[t].shape[0]:
                    ring[t] = grow(ring[t], size[t] + 1)
                ring[t][size[t]] = v
                size[t] += 1
                pending += 1
        pending -= size[b]
        size[b] = 0
        bucket += 1
        if stop_at == np.inf and math.copysign(1.0, dist[target]) < 0.0:
            stop_at = -dist[target] * (1.0 + slack) + margin
    exhausted = pending == 0
    limit = np.inf if exhausted else float(bucket)
    sr = source // wp
    sc = source % wp
    free = grid.free
    diag = SQRT2 - 1.0
    # The bound is lowered by a relative 1e-9: the float64 sums of the exact values may
    # fall below the real costs by ~1e-12 (relative), and the bound must stay below them.
    shrink = 1.0 - 1e-9
    closed = 0
    for r in range(n // wp):
        base = r * wp
        at = float(abs(r - tr))
        ag = float(abs(r - sr))
        for c in range(wp):
            x = base + c
            d = dist[x]
            bt = float(abs(c - tc))
            bg = float(abs(c - sc))
            lb = max(limit - max(at, bt) - diag * min(at, bt), max(ag, bg) + diag * min(ag, bg))
            if d <= 0.0:  # closed (open cells have g >= 1, unseen ones +inf)
                out[x] = -d
                closed += 1
            elif free[x] == 0 or exhausted:
                out[x] = np.inf
            else:
                out[x] = lb * shrink
    return True, limit, exhausted, closed


@nb.njit(**_JIT)
def _sweep_row(
    dist: np.ndarray, grid: Grid, tbl: np.ndarray, r: int, down: bool, force: bool
) -> bool:
    """One row of `geodesic_sweep`: each cell of row r relaxed from the three cells of the
    row it is swept from (r - 1 going down, r + 1 going up); then, if a cell was lowered
    (or with `force`), along the row east-ward and west-ward. Returns whether a cell of
    the row was lowered. Move costs are `_cost_table`'s (STEP[k] unweighted), the values
    the bucket searches add, so that the sums are theirs."""
    lmask = grid.lmask
    cost = grid.cost
    wp = grid.wp
    weighted = grid.hw != 0.0
    base = r * wp
    # moves from the cell to the other row: N, NW, NE going down; S, SW, SE going up
    if down:
        ka, kb, kc, off = 0, 4, 5, -wp
    else:
        ka, kb, kc, off = 1, 6, 7, wp
    # (The move costs are read from the table in place: a helper taking the arrays, even
    # inlined, made numba count references in the loop, 10 x slower.)
    lowered = False
    inf = np.inf
    for c in range(1, wp - 1):
        v = base + c
        bits = lmask[v]
        if bits == 0:
            continue
        u = v + off
        cv = np.int64(cost[v]) if weighted else 0
        if weighted:
            a = dist[u] + tbl[ka * 199 + cv + np.int64(cost[u])] if (bits >> ka) & 1 else inf
            b = (
                dist[u - 1] + tbl[kb * 199 + cv + np.int64(cost[u - 1])]
                if (bits >> kb) & 1
                else inf
            )
            e = (
                dist[u + 1] + tbl[kc * 199 + cv + np.int64(cost[u + 1])]
                if (bits >> kc) & 1
                else inf
            )
        else:
            a = dist[u] + STEP[ka] if (bits >> ka) & 1 else inf
            b = dist[u - 1] + STEP[kb] if (bits >> kb) & 1 else inf
            e = dist[u + 1] + STEP[kc] if (bits >> kc) & 1 else inf
        m = min(a, b, e)
        if m < dist[v]:
            dist[v] = m
            lowered = True
    if not (lowered or force):
        return False
    # along the row: east-ward (from the west neighbour, move 2), then west-ward (move 3)
    prev = dist[base]  # the border: blocked, +inf
    for c in range(1, wp - 1):
        v = base + c
        dv = dist[v]
        if (lmask[v] >> 2) & 1:
            nd = prev + (
                tbl[2 * 199 + np.int64(cost[v - 1]) + np.int64(cost[v])] if weighted else 1.0
            )
            if nd < dv:
                dist[v] = nd
                dv = nd
                lowered = True
        prev = dv
    prev = dist[base + wp - 1]
    for c in range(wp - 2, 0, -1):
        v = base + c
        dv = dist[v]
        if (lmask[v] >> 3) & 1:
            nd = prev + (
                tbl[3 * 199 + np.int64(cost[v + 1]) + np.int64(cost[v])] if weighted else 1.0
            )
            if nd < dv:
                dist[v] = nd
                dv = nd
                lowered = True
        prev = dv
    return lowered


@nb.njit(**_JIT)
def geodesic_sweep(
    dist: np.ndarray, grid: Grid, source: int, stop: np.ndarray, max_rows: int
) -> tuple:
    """`geodesic_fill`'s exact field (the same float64 values) into `dist`, by sweeping
    the rows down and up in turn until a pass lowers no cell; (completed, converged,
    rows swept).

    Each sweep of a row relaxes its cells from the row before and along the row both
    ways (`_sweep_row`), so one pass down and one up settle every cell whose cheapest
    path, read from the source, turns back on its rows at most once; each further turn
    takes another pass. A row is swept again, in one direction, only if the row it
    reads from changed since its last sweep in that direction. What the passes compute
    is the least fixed point of d(v) = min over legal moves u -> v of d(u) + move_cost:
    each candidate is the same float64 sum (from `_cost_table`) that the bucket search
    adds, and that equation, whose move costs are >= 1, has one solution, so the values
    are `geodesic_fill`'s exactly.

    Rows read and write contiguous memory, so a sweep of a 16 M-cell map costs about a
    sixth of what the bucket search does per cell; open and warehouse-like maps settle in
    2-4 passes. A map whose paths wind (a maze) needs many: after `max_rows` row sweeps
    without converging the search gives up (converged False, `dist` holds upper bounds).
    completed is False if `stop[0]` was raised (checked every 64 row sweeps).
    """
    lmask = grid.lmask
    wp = grid.wp
    n = lmask.shape[0]
    rows = n // wp
    if not fill_inf(dist, stop):
        return False, False, 0
    tbl = _cost_table(grid.hw)
    dist[source] = 0.0
    # Row sweeps are counted (tick); per row, the tick of its last change and of its last
    # sweep down (reading row r - 1) and up (reading row r + 1). A sweep reads a row
    # before it only if that row changed since: otherwise it would lower nothing.
    changed_at = np.full(rows, -1, dtype=np.int64)
    down_at = np.full(rows, -1, dtype=np.int64)
    up_at = np.full(rows, -1, dtype=np.int64)
    sr = source // wp
    _sweep_row(dist, grid, tbl, sr, True, True)  # along the source's row, both ways
    changed_at[sr] = 0
    tick = 0
    quiet = 0  # passes in a row that lowered no cell: two (one each way) is the fixed point
    down = True
    while quiet < 2:
        lowered_any = False
        if down:
            r, end, step, at = 1, rows - 1, 1, down_at
        else:
            r, end, step, at = rows - 2, 0, -1, up_at
        while r != end:
            if changed_at[r - step] > at[r]:
                tick += 1
                if (tick & 63) == 0 and stop[0] != 0:
                    return False, False, tick
                if tick > max_rows:
                    return True, False, tick
                at[r] = tick
                if _sweep_row(dist, grid, tbl, r, down, False):
                    changed_at[r] = tick
                    lowered_any = True
            r += step
        quiet = 0 if lowered_any else quiet + 1
        down = not down
    return True, True, tick


@nb.njit(inline="always", **_JIT)
def visibility_weight(
    visibility: int, d_ij: float, h_i: float, h_j: float, eps: float, eta_j: float
) -> float:
    """eta_ij for the move from i to j of cost d_ij (`move_cost`); eq (8), eq (9), or the
    baselines' rules.

    h_i = d(i, T) and h_j = d(j, T) (read only by eq 8/9), eta_j = eta_field[j] (read
    only by VIS_FIELD). Scalars only, as every helper of the walk's inner loop: an array
    argument costs an atomic reference count increment and decrement per inlined call.
    """
    if visibility == VIS_EQ9:
        # d(i,j) + d(j,T) - d(i,T) >= 0 by the triangle inequality; eps > 0 keeps it finite.
        return 1.0 / (d_ij + h_j - h_i + eps)
    if visibility == VIS_EQ8:
        return 1.0 / (d_ij + h_j)
    if visibility == VIS_FIELD:
        return eta_j
    return 1.0 / d_ij


@nb.njit(inline="always", **_JIT)
def roulette(weights: np.ndarray, cnt: int, total: float, x: np.uint64) -> tuple:
    """eq (3) by roulette: candidate j with probability weights[j] / total, or uniformly
    if the weights are all 0 or not finite. Returns (pick, next random state)."""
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


@nb.njit(inline="always", **_JIT)
def step_back(n: int, steps: int) -> tuple:
    """Step 5, backtracking: a blocked ant pops its last cell and stands on the one before
    (one more step). The popped cell keeps its stamp, so it stays tabu: a proven dead end.
    Returns (path length, steps)."""
    return n - 1, steps + 1


@nb.njit(**_JIT)
def walk(
    grid: Grid,
    rules: Rules,
    hfield: np.ndarray,
    tau: np.ndarray,
    goal: int,
    max_steps: int,
    x: np.uint64,
    stamp: np.ndarray,
    b: int,
    path: np.ndarray,
    n: int,
    steps: int,
    entered: int,
    log: np.ndarray,
    n_log: int,
    stop: np.ndarray,
) -> tuple:
    """One ant towards goal, Steps 2-5, with tabu base `b` (see `Slot`), from the state
    (path[:n], steps, cells entered, log[:n_log], random state x) that `walk_ants` starts
    it in: path[:1] = [start], stamped b.

    Candidates are eq (1): legal, unvisited neighbours, picked by `roulette` on the eq (3)
    weights tau^alpha * eta^beta. A blocked ant backtracks (Step 5): it pops its path;
    the popped cell stays tabu, so it is a proven dead end. With merging (`Merging`),
    every forward move is logged as cur * 8 + k for path merging.

    Returns (outcome, n, steps, entered, n_log, x). WALK_FULL: `path` or `log` has no
    room for another move, and the caller calls again with larger buffers and the state
    returned, which goes on with the same walk. (Growing them here would rebind arrays in
    the loop, which costs numba an atomic reference count update on every step.)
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
        stamp[nxt] = b + n
        path[n] = nxt
        n += 1
        entered += 1
        steps += 1
        if record:
            log[n_log] = cur * 8 + kk[pick]
            n_log += 1


@nb.njit(**_JIT)
def cell_path_cost(path: np.ndarray, n: int, wp: int) -> float:
    """eq (7): the length of path[:n], the sum of its move lengths."""
    cost = 0.0
    for i in range(n - 1):
        d = abs(path[i + 1] - path[i])
        cost += 1.0 if (d == 1 or d == wp) else SQRT2
    return cost


@nb.njit(**_JIT)
def path_cost(grid: Grid, path: np.ndarray, n: int) -> float:
    """eq (7) with the traversal cost: the sum of `move_cost` along path[:n] (its length
    when grid.hw = 0). The L of eq (2)/(7) and of the deposits Q/L."""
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


@nb.njit(**_JIT)
def shortcut(
    grid: Grid, path: np.ndarray, n: int, stamp: np.ndarray, b: int, out: np.ndarray, o: int
) -> int:
    """Geometric optimisation (Step 6): from each cell jump to the farthest later path
    cell one legal move away. Never lengthens a path: a jump replaces >= 2 moves
    (length >= 2) by one move (length <= sqrt(2)). One greedy pass is a fixed point:
    every later cell of the result was a candidate when its predecessor jumped.
    With a traversal cost (grid.hw > 0) a jump is taken only if its move costs no more
    than the stretch of path it replaces, so the cost never rises either.

    `path[:n]` must be a simple path whose i-th cell has stamp b + i (see `Slot`).
    Writes the result to out[o:], which must have room for n cells; returns its length.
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


@nb.njit(**_JIT)
def claim_base(slot: Slot, span: int) -> int:
    """The tabu base for the next ant of `slot`, able to stamp `span` cells; when the int32
    stamps would overflow, they restart (cells ever entered keep a non-zero stamp)."""
    b = slot.base[0]
    if b + span + 1 > INT32_MAX:
        st = slot.stamp
        for c in range(st.shape[0]):
            if st[c] != 0:
                st[c] = 1
        b = 2
    return b


@nb.njit(**_JIT)
def walk_ants(
    grid: Grid,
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
    """
    m = a1 - a0
    record = rules.merging != MERGE_NONE
    raw_too = rules.deposit_paths == DEPOSIT_RAW_AND_OPTIMISED
    recs = np.zeros((m, N_REC), dtype=np.int64)
    costs = np.full(m, np.inf, dtype=np.float64)
    raw_costs = np.full(m, np.inf, dtype=np.float64)
    path = np.empty(min(span, 1024), dtype=np.int32)
    paths = np.empty(min(span, 1024), dtype=np.int32)
    n_paths = 0
    log = np.empty(1024 if record else 0, dtype=np.int64)
    n_log = np.int64(0)  # see _JIT
    for i in range(m):
        a = a0 + i
        b = claim_base(slot, span)
        log0 = n_log
        path[0] = start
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


@nb.njit(**_JIT)
def diffuse_deposit(
    grid: Grid,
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
def add_moves(
    moves: np.ndarray, log: np.ndarray, o: int, k: int, wp: int, touched: np.ndarray, nt: int
) -> int:
    """Add the logged moves log[o:o + k] (cur * 8 + move, see `walk`) to the move-union
    graph (bit m at the cell for move m, OPP[m] at its target); cells are listed in `touched` the
    first time they gain an edge. Returns the new count. One call for many moves: an
    inlined helper with array arguments costs an atomic reference count increment and
    decrement per call, which took 3.5 x as long as the moves themselves."""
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


@nb.njit(**_JIT)
def add_path_moves(
    grid: Grid, moves: np.ndarray, path: np.ndarray, n: int, touched: np.ndarray, nt: int
) -> tuple:
    """OR the moves of path[:n] into the move-union graph; returns (touched, nt)."""
    off = offsets(grid.wp)
    log = np.empty(max(n - 1, 0), dtype=np.int64)
    k = np.int64(0)  # see _JIT: a literal 0 would compile add_moves once more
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


@nb.njit(**_JIT)
def widen_union(grid: Grid, moves: np.ndarray, touched: np.ndarray, nt: int) -> tuple:
    """`Merging.NEIGHBOURHOOD`: grow the merge graph (cells touched[:nt] with their move
    bits in `moves`) to every cell within one legal move of it, with every legal move
    between two of its cells. The merged path is then the cheapest path within one cell
    of the ants' paths and the best path so far, not only along their moves: a path that
    runs one cell beside the optimum for a stretch, which no single move can repair and
    which ants in open space meet again and again, is repaired in the same iteration.
    The graph stays symmetric (legal moves are). Returns (touched, nt), grown."""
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


@nb.njit(inline="always", **_JIT)
def _merge_h(hf: float, v: int, wp: int, gr: int, gc: int) -> float:
    """The merge's A* heuristic at cell v, given hf = merge_h[v] (inf without a field; see
    `merge_paths`). Scalars only: an array argument costs an atomic reference count
    increment and decrement at every inlined call."""
    if hf < np.inf:
        return hf * (1.0 - 1e-6)
    return heuristic(v // wp, v % wp, gr, gc, np.bool_(True))


@nb.njit(**_JIT)
def _merge_search(
    grid: Grid,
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


@nb.njit(**_JIT)
def merge_paths(
    grid: Grid,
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


@nb.njit(**_JIT)
def apply_pheromone(
    col: Colony, rho: float, dlist: np.ndarray, n_dlist: int, free: np.ndarray
) -> None:
    """eq (4): tau <- (1 - rho) tau + sum of deposits; evaporation through the scale sigma."""
    tau = col.tau
    delta = col.delta
    sigma = col.sigma
    sigma[0] *= 1.0 - rho
    inv = 1.0 / sigma[0]
    for i in range(n_dlist):
        c = dlist[i]
        tau[c] += delta[c] * inv
        delta[c] = 0.0
    if sigma[0] < 1e-200:  # renormalise long before the stored values could overflow
        s = sigma[0]
        for c in range(tau.shape[0]):
            if free[c] != 0:
                tau[c] *= s
        sigma[0] = 1.0


@nb.njit(**_JIT)
def settle_iteration(
    grid: Grid,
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
    """
    wp = grid.wp
    stats = col.stats
    moves = col.moves
    m_ants = recs.shape[0]
    record = rules.merging != MERGE_NONE
    stats[STAT_ARRIVALS] = 0
    col.iteration_best[0] = np.inf
    nt = np.int64(0)  # see _JIT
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
        if rules.merging == MERGE_NEIGHBOURHOOD:
            touched, nt = widen_union(grid, moves, touched, nt)
        buf = grow(buf, 2 * nt + 2)
        m = merge_paths(grid, col, touched, nt, start, goal, buf, rules.merge_h)
    n_dl = np.int64(0)  # see _JIT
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
            for i in range(m):
                slot.stamp[buf[i]] = b + i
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
    apply_pheromone(col, sched.rho, dlist, n_dl, grid.free)
    if sched.step_factor > 0 and stats[STAT_SUCCESSES] > 0:
        # Adaptive step budget: once ants have arrived, a later ant that needs many times
        # the mean walk of the arrived ants is exhausting a pocket (a backtracking DFS of
        # a large dead-end region); it is counted as lost.
        mean_ok = stats[STAT_SUCCESS_STEPS] / stats[STAT_SUCCESSES]
        col.steps[0] = min(col.steps[1], max(64, int(sched.step_factor * mean_ok)))
    if col.best_cost[0] <= sched.optimal:
        return RUN_OPTIMAL, best, buf, dlist, touched
    if sched.stop_at_first and col.first[0] >= 0:
        return RUN_FIRST_SUCCESS, best, buf, dlist, touched
    return RUN_GO_ON, best, buf, dlist, touched


@nb.njit(**_JIT)
def reaches(lmask: np.ndarray, wp: int, source: int, target: int) -> bool:
    """Whether `target` can be reached from `source` by legal moves (a flood fill that
    stops at the target; 5 bytes a cell of scratch)."""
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


@nb.njit(**_JIT)
def bfs_steps(free: np.ndarray, wp: int, source: int, allow_cut: bool) -> np.ndarray:
    """Move count from `source` to every cell over legal moves (-1 = unreachable).

    The Two-stage ACO scent field (its "1-minus" rule: one unit less per pervasion step).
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


# --------------------------------------------------------------------------- costs


@nb.njit(**_JIT)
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


# --------------------------------------------------------------------------- chunks


@nb.njit(**_JIT)
def run_iterations(
    grid: Grid,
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
    """
    start, goal = query[Q_START], query[Q_GOAL]
    it0, n_iter, ants = query[Q_FIRST_ITERATION], query[Q_ITERATIONS], query[Q_ANTS]
    hist = np.empty(n_iter, dtype=np.float64)
    itb = np.empty(n_iter, dtype=np.float64)
    imp_paths = np.empty(0, dtype=np.int32)
    imp_off = np.zeros(n_iter + 1, dtype=np.int64)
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
