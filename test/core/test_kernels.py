"""Unit tests of the core's small kernels, stage by stage (core/moves.py, rules.py,
rng.py, walk.py, settle.py, merge.py, field/): the move tables, the rule components
and named records, the random streams, the move model and path costs, the walk's
helpers, the deposit and evaporation, the merge's heap, and the run's Step 8
bookkeeping in settle_iteration."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ehaco_lab.testing.kernels import bare_colony
from ehaco_ros.core import colony
from ehaco_ros.core import rules as rules_module
from ehaco_ros.core.field.band import _octile
from ehaco_ros.core.field.fill import _bucket_ring, _cost_table, heuristic_field
from ehaco_ros.core.grid import MOVES
from ehaco_ros.core.jit import INT32_MAX, copy_into, grow
from ehaco_ros.core.merge import _heap_pop, _heap_push, add_moves, widen_union
from ehaco_ros.core.moves import (
    DC,
    DR,
    OPP,
    STEP,
    PaddedGrid,
    bfs_steps,
    cell_path_cost,
    heuristic,
    legal,
    legal_moves,
    move_cost,
    offsets,
    path_cost,
    reaches,
)
from ehaco_ros.core.prepared import PreparedGrid
from ehaco_ros.core.rng import ant_stream, next_uniform
from ehaco_ros.core.rules import (
    CAND_DESCENT,
    DEAD_END_BACKTRACK,
    DEPOSIT_DIFFUSE_MAX,
    DEPOSIT_PATH,
    DEPOSIT_RAW_AND_OPTIMISED,
    MERGE_NEIGHBOURHOOD,
    MERGE_NONE,
    N_QUERY,
    N_REC,
    N_STATS,
    OPTIMISE_SHORTCUT,
    RUN_FIRST_SUCCESS,
    RUN_GO_ON,
    RUN_INTERRUPTED,
    RUN_OPTIMAL,
    SPREAD_FORCE,
    STAT_ARRIVALS,
    STAT_LOST,
    STAT_SUCCESS_STEPS,
    STAT_SUCCESSES,
    VIS_EQ8,
    VIS_EQ9,
    VIS_FIELD,
    VIS_STEP,
    Candidates,
    Colony,
    DeadEnd,
    Deposit,
    DepositPaths,
    Merging,
    Optimise,
    Rules,
    Schedule,
    Slot,
    Spread,
    Visibility,
)
from ehaco_ros.core.settle import apply_pheromone, diffuse_deposit, settle_iteration
from ehaco_ros.core.walk import _pow, claim_base, roulette, step_back, visibility_weight, walk_ants

SQRT2 = math.sqrt(2.0)


def _grid(free: np.ndarray, cost_weight: float = 0.0, cost: np.ndarray | None = None) -> PaddedGrid:
    return PreparedGrid(free, False, cost).weighted(cost_weight)


def _idx(cell: tuple[int, int], w: int) -> int:
    return (cell[0] + 1) * (w + 2) + cell[1] + 1


# --------------------------------------------------------------------------- tables


def test_move_tables_follow_grid_moves():
    assert list(zip(DR.tolist(), DC.tolist(), strict=True)) == list(MOVES)
    for k in range(8):
        o = OPP[k]
        assert (DR[o], DC[o]) == (-DR[k], -DC[k])
        assert STEP[k] == pytest.approx(math.hypot(DR[k], DC[k]))
    wp = 7
    assert offsets(wp).tolist() == [dr * wp + dc for dr, dc in MOVES]


def test_rule_components_and_their_kernel_ints_agree():
    enums = (
        Visibility,
        Candidates,
        DeadEnd,
        Spread,
        Optimise,
        Deposit,
        DepositPaths,
        Merging,
    )
    for e in enums:
        assert [int(v) for v in e] == list(range(len(e))), e  # 0.. with no gap
    assert (VIS_EQ8, VIS_EQ9, VIS_FIELD, VIS_STEP) == tuple(Visibility)
    assert CAND_DESCENT == Candidates.DESCENT
    assert DEAD_END_BACKTRACK == DeadEnd.BACKTRACK
    assert SPREAD_FORCE == Spread.FORCE
    assert OPTIMISE_SHORTCUT == Optimise.SHORTCUT
    assert (DEPOSIT_PATH, DEPOSIT_DIFFUSE_MAX) == (Deposit.PATH, Deposit.DIFFUSE_MAX)
    assert DEPOSIT_RAW_AND_OPTIMISED == DepositPaths.RAW_AND_OPTIMISED
    assert (MERGE_NONE, MERGE_NEIGHBOURHOOD) == (Merging.NONE, Merging.NEIGHBOURHOOD)
    # one Rules field per component, in the enums' order
    assert Rules._fields[: len(enums)] == (
        "visibility",
        "candidates",
        "dead_end",
        "spread",
        "optimise",
        "deposit",
        "deposit_paths",
        "merging",
    )


@pytest.mark.parametrize(
    "prefix, count",
    [("REC_", N_REC), ("STAT_", N_STATS), ("Q_", N_QUERY)],
)
def test_named_columns_cover_their_records_once(prefix, count):
    cols = sorted(v for n, v in vars(rules_module).items() if n.startswith(prefix))
    assert cols == list(range(count))


def test_status_codes_are_distinct_and_all_have_a_stop_reason():
    codes = {n: v for n, v in vars(rules_module).items() if n.startswith("RUN_")}
    assert len(set(codes.values())) == len(codes) == 5
    assert set(colony._STATUS_REASON) == set(codes.values())
    assert colony._STATUS_REASON[RUN_GO_ON] is None
    assert colony._STATUS_REASON[RUN_OPTIMAL] == "optimal"
    walks = [v for n, v in vars(rules_module).items() if n.startswith("WALK_")]
    assert sorted(walks) == list(range(len(walks)))


# --------------------------------------------------------------------------- buffers, random


def test_grow_keeps_a_buffer_that_fits_and_copies_into_a_larger_one():
    buf = np.arange(5, dtype=np.int32)
    assert grow(buf, np.int64(5)) is buf
    big = grow(buf, np.int64(6))
    assert big.dtype == buf.dtype and big.shape[0] >= 64 and big[:5].tolist() == list(range(5))
    dst = np.zeros(6, dtype=np.int32)
    copy_into(dst, np.int64(2), buf, np.int64(1), np.int64(3))
    assert dst.tolist() == [0, 0, 1, 2, 3, 0]


def test_random_streams_depend_on_seed_iteration_and_ant_only():
    seed = np.uint64(12345)
    a = ant_stream(seed, np.int64(3), np.int64(4))
    assert a == ant_stream(seed, np.int64(3), np.int64(4)) and a != 0
    others = {ant_stream(seed, np.int64(3), np.int64(5)), ant_stream(seed, np.int64(4), 4)}
    others.add(ant_stream(np.uint64(12346), np.int64(3), np.int64(4)))
    assert a not in others and len(others) == 3
    x = a
    draws = []
    for _ in range(2000):
        # a uint64 comes back as a Python int, which would type as int64 next time
        x, u = next_uniform(np.uint64(x))
        draws.append(u)
    assert 0.0 <= min(draws) and max(draws) < 1.0
    assert abs(np.mean(draws) - 0.5) < 0.03  # uniform, roughly


def test_pow_special_cases_match_the_power():
    for e in (0.0, 1.0, 2.0, 2.1, 12.0):
        assert _pow(0.7, e) == pytest.approx(0.7**e, rel=1e-15)


# --------------------------------------------------------------------------- move model


def test_heuristics_euclidean_and_octile():
    assert heuristic(0, 0, 3, 4, False) == 5.0
    assert heuristic(0, 0, 3, 4, True) == pytest.approx(1 + 3 * SQRT2)
    assert _octile(-3, 4) == heuristic(0, 0, 3, 4, True)
    field = heuristic_field(5 * 6, 6, 6 + 1, True)
    assert field[6 + 1] == 0.0 and field[4 * 6 + 4] == pytest.approx(3 * SQRT2)


def test_move_cost_is_the_length_weighted_by_the_mean_cell_cost():
    cost = np.array([0, 40, 99], dtype=np.uint8)
    assert move_cost(0, 0, 1, cost, 0.0) == 1.0
    assert move_cost(4, 0, 1, cost, 0.0) == SQRT2
    hw = 2.0 / 200  # cost_weight 2
    assert move_cost(4, 1, 2, cost, hw) == pytest.approx(SQRT2 * (1 + hw * (40 + 99)))
    tbl = _cost_table(hw)
    assert tbl[4 * 199 + 139] == move_cost(4, 1, 2, cost, hw)  # the table is exact
    assert _cost_table(0.0).shape == (0,)


def test_bucket_ring_is_a_power_of_two_holding_the_costliest_move():
    for hw, spread in ((0.0, 1.0), (0.01, 1.0), (0.5, 2.0)):
        nr = _bucket_ring(hw, spread)
        assert nr & (nr - 1) == 0
        assert nr >= int(spread * SQRT2 * (1 + 198 * hw)) + 2


def test_legal_moves_without_corner_cutting():
    free = np.ones((3, 3), dtype=bool)
    free[0, 1] = False  # north of the centre
    p = PreparedGrid(free, False, None)
    c = _idx((1, 1), 3)
    free_p = p.free_p
    allowed = [k for k in range(8) if legal(free_p, c, k, 5, False)]
    assert allowed == [1, 2, 3, 6, 7]  # not N, and no NW/NE past the blocked N cell
    assert [k for k in range(8) if legal(free_p, c, k, 5, True)] == [1, 2, 3, 4, 5, 6, 7]
    mask = legal_moves(free_p, 5, False)
    assert mask[c] == sum(1 << k for k in allowed)
    assert mask[_idx((0, 1), 3)] == 0  # a blocked cell has no move


def test_path_costs_are_eq7_lengths():
    w = 4
    path = np.array([_idx(c, w) for c in ((0, 0), (1, 1), (1, 2), (2, 3))], dtype=np.int32)
    grid = _grid(np.ones((3, w), dtype=bool))
    assert cell_path_cost(path, np.int64(4), w + 2) == pytest.approx(2 * SQRT2 + 1)
    assert path_cost(grid, path, np.int64(4)) == cell_path_cost(path, np.int64(4), w + 2)
    weighted = _grid(np.ones((3, w), dtype=bool), 2.0, np.full((3, w), 50, dtype=np.uint8))
    # cost_weight 2 x the mean cost 0.5: every move costs twice its length
    assert path_cost(weighted, path, np.int64(4)) == pytest.approx((2 * SQRT2 + 1) * 2.0)


# --------------------------------------------------------------------------- walk helpers


def test_visibility_weight_of_each_rule():
    d, hi, hj, eps, eta = SQRT2, 5.0, 4.0, 0.5, 0.25
    assert visibility_weight(VIS_EQ8, d, hi, hj, eps, eta) == 1 / (d + hj)
    assert visibility_weight(VIS_EQ9, d, hi, hj, eps, eta) == 1 / (d + hj - hi + eps)
    assert visibility_weight(VIS_FIELD, d, hi, hj, eps, eta) == eta
    assert visibility_weight(VIS_STEP, d, hi, hj, eps, eta) == 1 / d


def test_roulette_picks_by_weight_or_uniformly():
    x = np.uint64(99)
    w = np.array([0.0, 3.0, 0.0], dtype=np.float64)
    for _ in range(50):
        pick, x = roulette(w, 3, 3.0, np.uint64(x))
        assert pick == 1
    zero = np.zeros(3, dtype=np.float64)
    picks = set()
    for _ in range(100):
        pick, x = roulette(zero, 3, 0.0, np.uint64(x))
        picks.add(pick)
    assert picks == {0, 1, 2}  # no weight: every candidate may be picked


def test_step_back_pops_one_cell_for_one_step():
    assert step_back(5, 10) == (4, 11)


def test_claim_base_restarts_stamps_before_int32_overflow():
    stamp = np.array([0, 7, 0, INT32_MAX - 1], dtype=np.int32)
    slot = Slot(stamp, np.array([100], dtype=np.int64), np.empty(0, dtype=np.int32))
    assert claim_base(slot, np.int64(10)) == 100
    slot.base[0] = INT32_MAX - 5
    assert claim_base(slot, np.int64(10)) == 2
    assert stamp.tolist() == [0, 1, 0, 1]  # entered cells stay entered, below every base


# --------------------------------------------------------------------------- deposits


def _rules(**kw: object) -> Rules:
    e_i = np.empty(0, dtype=np.int64)
    base = dict(
        visibility=VIS_EQ9,
        candidates=int(Candidates.TABU),
        dead_end=DEAD_END_BACKTRACK,
        spread=int(Spread.NONE),
        optimise=OPTIMISE_SHORTCUT,
        deposit=int(Deposit.DIFFUSE_SUM),
        deposit_paths=int(DepositPaths.OPTIMISED),
        merging=int(Merging.MOVE_UNION),
        alpha=1.0,
        beta=1.0,
        eps=0.5,
        q=1.0,
        spread_gamma=0.0,
        restrict=e_i,
        eta_field=np.empty(0, dtype=np.float64),
        force_dir=e_i,
        merge_h=np.empty(0, dtype=np.float32),
    )
    base.update(kw)
    return Rules(**base)


@pytest.mark.parametrize(
    "deposit, next_to_both",
    [(Deposit.PATH, 0.0), (Deposit.DIFFUSE_SUM, 1.0), (Deposit.DIFFUSE_MAX, 0.5)],
)
def test_deposit_rules_eq5_and_eq11(deposit, next_to_both):
    w = 5
    grid = _grid(np.ones((3, w), dtype=bool))
    col = bare_colony(grid.free.shape[0], combine_max=deposit == Deposit.DIFFUSE_MAX)
    path = np.array([_idx((1, 1), w), _idx((1, 2), w)], dtype=np.int32)
    dlist, nd = diffuse_deposit(
        grid,
        _rules(deposit=int(deposit)),
        col,
        path,
        np.int64(2),
        2.0,
        np.int64(1),
        np.empty(0, dtype=np.int32),
        np.int64(0),
    )
    on_path = 2.0 + (next_to_both if deposit == Deposit.DIFFUSE_SUM else 0.0)
    assert col.delta[path[0]] == on_path  # eq (10): 1 on the cell, 0.5 from its neighbour
    above_both = _idx((0, 1), w)  # next to both path cells
    assert col.delta[above_both] == 2.0 * next_to_both
    assert sorted(dlist[:nd].tolist()) == sorted(np.flatnonzero(col.delta).tolist())


def test_evaporation_scales_sigma_and_applies_the_deposits():
    col = bare_colony(4)
    col.delta[2] = 0.5
    col.delta[[1, 3]] = 0.25, 0.0  # a listed cell with no deposit stays as it was
    dl = np.array([2, 1, 3], dtype=np.int32)
    apply_pheromone(col, 0.5, dl, np.int64(3), np.ones(4, np.uint8), 1.0)
    true_tau = col.sigma[0] * col.tau
    assert true_tau.tolist() == [0.5, 0.75, 1.0, 0.5]  # eq (4): (1 - rho) tau + delta
    assert col.delta[2] == 0.0
    assert col.dirty[: col.n_dirty[0]].tolist() == [2, 1], "the cells that left tau0"
    col.delta[2] = 0.5  # again on a listed cell: listed once
    apply_pheromone(col, 0.5, dl[:1], np.int64(1), np.ones(4, np.uint8), 1.0)
    assert col.n_dirty[0] == 2
    col.sigma[0] = 1e-201  # far below any real run: renormalised
    apply_pheromone(col, 0.5, np.empty(0, np.int32), np.int64(0), np.ones(4, np.uint8), 1.0)
    assert col.sigma[0] == 1.0 and col.tau[0] == pytest.approx(0.5e-201, rel=1e-12, abs=0.0)
    assert col.n_dirty[0] == -1, "every free cell rewritten: no list"


def test_heap_pops_in_key_order():
    rng = np.random.default_rng(3)
    keys = rng.random(50)
    hk, hv = np.empty(50), np.empty(50, dtype=np.int64)
    size = np.int64(0)
    for i, k in enumerate(keys):
        size = _heap_push(hk, hv, size, k, np.int64(i))
    out = []
    while size > 0:
        out.append(int(hv[0]))
        size = _heap_pop(hk, hv, size)
    assert out == np.argsort(keys).tolist()


def test_add_moves_sets_both_directions_once_per_cell():
    wp = 5
    moves = np.zeros(25, dtype=np.uint8)
    touched = np.empty(8, dtype=np.int32)
    a = 2 * wp + 2
    log = np.array([a * 8 + 3, a * 8 + 7], dtype=np.int64)  # E and SE from a
    nt = add_moves(moves, log, np.int64(0), np.int64(2), wp, touched, np.int64(0))
    assert moves[a] == (1 << 3) | (1 << 7)
    assert moves[a + 1] == 1 << OPP[3] and moves[a + wp + 1] == 1 << OPP[7]
    assert sorted(touched[:nt].tolist()) == sorted([a, a + 1, a + wp + 1])


def _graph_edges(moves: np.ndarray, wp: int) -> set[tuple[int, int]]:
    off = offsets(wp)
    return {
        (u, u + int(off[k])) for u in np.flatnonzero(moves) for k in range(8) if moves[u] >> k & 1
    }


@pytest.mark.parametrize("cut", [False, True])
def test_widen_union_gives_every_legal_move_within_one_move_of_the_graph(cut):
    rng = np.random.default_rng(5)
    free = rng.random((12, 14)) > 0.3
    p = PreparedGrid(free, cut, None)
    wp = p.wp
    off = offsets(wp)
    # the graph: nine legal moves from random free cells (a move-union graph)
    moves = np.zeros(p.cells, dtype=np.uint8)
    cells = [int(c) for c in np.flatnonzero(p.free_p)]
    log = [u * 8 + k for u in rng.choice(cells, 6) for k in range(8) if p.lmask[u] >> k & 1][:9]
    touched = np.empty(32, dtype=np.int32)
    nt = add_moves(
        moves, np.array(log, np.int64), np.int64(0), np.int64(9), wp, touched, np.int64(0)
    )
    before = set(touched[:nt].tolist())
    grid = PaddedGrid(p.free_p, p.lmask, wp, np.empty(0, np.uint8), 0.0)
    touched, nt = widen_union(grid, moves, touched, nt)
    legal = {(u, u + int(off[k])) for u in range(p.cells) for k in range(8) if p.lmask[u] >> k & 1}
    ring = {v for (u, v) in legal if u in before} | before
    assert sorted(touched[:nt].tolist()) == sorted(ring), "each cell once, the ring included"
    assert _graph_edges(moves, wp) == {(u, v) for (u, v) in legal if u in ring and v in ring}
    assert nt > len(before)


def test_reachability_and_step_distances():
    free = np.ones((3, 5), dtype=bool)
    free[:, 2] = False  # a wall cuts the map in two
    p = PreparedGrid(free, False, None)
    s, g = _idx((0, 0), 5), _idx((2, 4), 5)
    assert not reaches(p.lmask, 7, s, g)
    assert reaches(p.lmask, 7, s, _idx((2, 1), 5))
    d = bfs_steps(p.free_p, 7, s, False)
    assert d[_idx((2, 1), 5)] == 2 and d[g] == -1


# --------------------------------------------------------------------------- Step 8


def _one_iteration(sched: Schedule, complete: bool = True) -> tuple[int, Colony]:
    """Walk and settle one iteration of 4 ants on an open 8 x 8 map."""
    free = np.ones((8, 8), dtype=bool)
    grid = _grid(free)
    n = grid.free.shape[0]
    start, goal = _idx((0, 0), 8), _idx((7, 7), 8)
    rules = _rules()
    col = bare_colony(n)
    slot = Slot(np.zeros(n, dtype=np.int32), np.ones(1, dtype=np.int64), np.empty(0, np.int32))
    hfield = heuristic_field(n, 10, goal, False)
    stop = np.zeros(1, dtype=np.uint8)
    walked = walk_ants(
        grid, rules, hfield, col.tau, start, goal, np.uint64(5), 0, 0, 4, 1000, 65, slot, stop
    )
    empty = np.empty(0, dtype=np.int32)
    bufs = (empty, empty, empty, empty)  # best, merge output, deposit and graph lists
    status, *_ = settle_iteration(
        grid, rules, col, slot, *walked, 1, 0, start, goal, complete, sched, *bufs
    )
    return int(status), col


def test_settle_keeps_the_first_arrival_and_the_step_budget():
    status, col = _one_iteration(Schedule(0.1, 4.0, -1.0, False, 1.0))
    assert status == RUN_GO_ON
    ok = col.stats[STAT_SUCCESSES]
    assert ok == col.stats[STAT_ARRIVALS] > 0 and col.stats[STAT_LOST] == 4 - ok
    assert col.first[0] == 0
    mean = col.stats[STAT_SUCCESS_STEPS] / ok
    assert col.steps[0] == min(1000, max(64, int(4.0 * mean)))
    _, off = _one_iteration(Schedule(0.1, 0.0, -1.0, False, 1.0))
    assert off.steps[0] == 1000  # factor 0: no adaptive budget


def test_settle_reports_the_runs_own_stops():
    assert _one_iteration(Schedule(0.1, 4.0, -1.0, True, 1.0))[0] == RUN_FIRST_SUCCESS
    assert _one_iteration(Schedule(0.1, 4.0, 1e9, True, 1.0))[0] == RUN_OPTIMAL  # first
    status, col = _one_iteration(Schedule(0.1, 4.0, 1e9, True, 1.0), complete=False)
    assert status == RUN_INTERRUPTED
    assert col.sigma[0] == 1.0 and col.steps[0] == 1000  # no evaporation, no new budget
    assert col.first[0] == 0  # its arrivals still count
