"""The traversal cost (moves.PaddedGrid, core.grid.inflation_cost): every part of EH-ACO pays
length x (1 + cost_weight x c), and the weighted searches match scipy's Dijkstra."""

from __future__ import annotations

import math

import numba as nb
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.ndimage import distance_transform_edt

from ehaco_lab.oracle import distances_from, optimal_cost
from ehaco_lab.testing.kernels import every_move_colony
from ehaco_ros.core import ColonyParams, InputError, ParamError, plan
from ehaco_ros.core import grid as G
from ehaco_ros.core.merge import add_path_moves, merge_paths
from ehaco_ros.core.moves import distance_lookup, path_cost
from ehaco_ros.core.prepared import PreparedGrid, distance_map, to_cells
from ehaco_ros.core.smoothing import _segment_walk, line_of_sight, polyline_cost, smooth_path
from ehaco_ros.core.walk import shortcut

SETTINGS = settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
WEIGHTS = st.sampled_from([0.5, 1.0, 2.0, 5.0, 37.5])


@st.composite
def weighted_maps(draw) -> tuple[np.ndarray, np.ndarray, tuple[int, int]]:
    h = draw(st.integers(1, 20))
    w = draw(st.integers(1, 20))
    rng = np.random.default_rng(draw(st.integers(0, 2**31)))
    free = rng.random((h, w)) >= draw(st.floats(0.0, 0.5))
    cost = rng.integers(0, 100, (h, w)).astype(np.uint8)
    goal = (draw(st.integers(0, h - 1)), draw(st.integers(0, w - 1)))
    free[goal] = True
    return free, cost, goal


@nb.njit
def _path_cost(grid, path):
    return path_cost(grid, path, path.shape[0])


def weighted_cost(free, cost, weight, cells) -> float:
    """moves.path_cost of a (row, col) path (the L of eq 7 with the traversal cost)."""
    g = PreparedGrid(free, False, cost)
    idx = np.array([g.index(c) for c in cells], dtype=np.int32)
    return float(_path_cost(g.weighted(weight), idx))


def room_cost(shape=(90, 90)) -> tuple[np.ndarray, np.ndarray]:
    """A room with a wall in the middle and the inflation cost of its walls."""
    free = np.ones(shape, dtype=bool)
    free[[0, -1], :] = False
    free[:, [0, -1]] = False
    free[10:50, 44:46] = False
    cost = G.inflation_cost(~free, 0.05, 0.1, 0.55, 3.0)
    return free, cost


@SETTINGS
@given(weighted_maps(), WEIGHTS, st.booleans())
def test_weighted_geodesic_field_equals_scipy_weighted_dijkstra(problem, weight, cut):
    free, cost, goal = problem
    ours = distance_map(free, goal, cut, cost, weight)
    ref = distances_from(free, goal, cut, cost, weight)
    ref[~free] = np.inf
    ours = np.where(free, ours, np.inf)
    assert np.array_equal(np.isinf(ours), np.isinf(ref))
    fin = np.isfinite(ref)
    assert np.allclose(ours[fin], ref[fin], rtol=1e-12, atol=1e-9)


def test_weighted_field_is_never_below_the_unweighted_one_and_weight_0_is_the_length():
    free, cost = room_cost()
    plain = distance_map(free, (30, 5), False)
    assert np.array_equal(distance_map(free, (30, 5), False, cost, 0.0), plain)
    heavy = distance_map(free, (30, 5), False, cost, 5.0)
    fin = np.isfinite(plain)
    assert np.all(heavy[fin] >= plain[fin] - 1e-9)
    assert (heavy[fin] > plain[fin] + 1.0).sum() > 100  # the weight matters somewhere


@SETTINGS
@given(weighted_maps(), WEIGHTS, st.booleans())
def test_weighted_merge_over_every_move_is_scipy_weighted_optimum(problem, weight, field_h):
    """merge_paths over the graph of all legal moves (the union every ant could make) is
    the exact cheapest path of the grid, i.e. scipy's weighted Dijkstra, with the octile
    heuristic and with the weighted geodesic field as the heuristic (the colony's)."""
    free, cost, goal = problem
    cells = np.argwhere(free)
    start = tuple(int(v) for v in cells[len(cells) // 2])
    g = PreparedGrid(free, False, cost)
    kg = g.weighted(weight)
    col, touched = every_move_colony(g)
    if len(touched) == 0 or g.lmask[g.index(start)] == 0 or g.lmask[g.index(goal)] == 0:
        return
    moves = col.moves
    out = np.empty(len(touched) + 2, dtype=np.int32)
    h = g.geodesic_field(g.index(goal), None, None, weight) if field_h else np.empty(0, np.float32)
    m = merge_paths(kg, col, touched, len(touched), g.index(start), g.index(goal), out, h)
    ref = optimal_cost(free, start, goal, False, cost, weight)
    if not math.isfinite(ref):
        assert m == 0
        return
    path = to_cells(out[:m], free.shape[1])
    assert G.path_problem(free, path, start, goal) is None
    assert weighted_cost(free, cost, weight, path) == pytest.approx(ref, rel=1e-12)
    assert not moves.any() and not col.delta.any()  # the graph and distances are reset


@SETTINGS
@given(weighted_maps(), WEIGHTS, st.integers(0, 2**31))
def test_weighted_plans_are_valid_and_cost_at_least_the_optimum(problem, weight, seed):
    free, cost, goal = problem
    cells = np.argwhere(free)
    start = tuple(int(v) for v in cells[0])
    p = ColonyParams.geodesic(seed=seed, iterations=6, ants=4, cost_weight=weight)
    r = plan(free, start, goal, p, cost=cost)
    ref = optimal_cost(free, start, goal, False, cost, weight)
    assert r.success == math.isfinite(ref)
    if r.success:
        assert G.path_problem(free, r.path, start, goal) is None
        assert r.cost == pytest.approx(weighted_cost(free, cost, weight, r.path), rel=1e-12)
        assert r.cost >= ref - 1e-9
        assert r.length == pytest.approx(G.cell_path_length(r.path))


def test_cost_weight_0_gives_the_same_run_as_no_cost():
    free, cost = room_cost()
    for p in (ColonyParams(seed=5, iterations=8), ColonyParams.geodesic(seed=5, iterations=8)):
        a = plan(free, (30, 5), (30, 85), p)
        b = plan(free, (30, 5), (30, 85), p, cost=cost)
        assert np.array_equal(a.path, b.path) and a.cost == b.cost
        assert a.ant_steps == b.ant_steps and np.array_equal(a.pheromone, b.pheromone)


def test_a_weight_keeps_the_path_off_the_walls():
    free, cost = room_cost()
    d = distance_transform_edt(free)
    clear = {}
    for w in (0.0, 5.0):
        r = plan(free, (30, 5), (30, 85), ColonyParams.geodesic(seed=2, cost_weight=w), cost=cost)
        assert r.success
        clear[w] = float(d[tuple(r.path[5:-5].T)].min())
        assert r.cost == pytest.approx(
            optimal_cost(free, (30, 5), (30, 85), False, cost, w), rel=0.02
        )
    assert clear[0.0] <= 2.0  # the shortest path grazes the wall's end
    assert clear[5.0] >= 5.0  # the weighted one keeps 5 cells (0.25 m) and more


def test_weighted_shortcut_never_raises_the_cost():
    rng = np.random.default_rng(3)
    free = np.ones((30, 30), dtype=bool)
    cost = rng.integers(0, 100, (30, 30)).astype(np.uint8)
    g = PreparedGrid(free, False, cost)
    for weight in (0.0, 1.0, 10.0):
        kg = g.weighted(weight)
        for _trial in range(30):
            # a random simple walk of 4-neighbour moves
            r, c, seen, cells = 15, 15, set(), []
            for _ in range(60):
                if (r, c) in seen:
                    break
                seen.add((r, c))
                cells.append((r, c))
                dr, dc = [(0, 1), (1, 0), (0, -1), (-1, 0)][rng.integers(4)]
                r, c = min(29, max(0, r + dr)), min(29, max(0, c + dc))
            idx = np.array([g.index(x) for x in cells], dtype=np.int32)
            stamp = np.zeros(g.cells, dtype=np.int32)
            stamp[idx] = 1 + np.arange(len(idx), dtype=np.int32)
            out = np.empty(len(idx), dtype=np.int32)
            k = shortcut(kg, idx, len(idx), stamp, 1, out, 0)
            assert out[0] == idx[0] and out[k - 1] == idx[-1]
            assert _path_cost(kg, out[:k]) <= _path_cost(kg, idx) + 1e-12


@pytest.mark.parametrize("res", [0.05, 0.03, 0.1, 0.025, 0.07])
def test_inflation_cost_is_nav2s_formula_on_the_exact_distance(res):
    # 0.05 m puts the 0.55 m radius on a whole number of cells; at 0.03 m (the warehouse
    # map) and 0.1 m (Willow) it reaches past the last whole cell, where cells beyond the
    # radius once all got the cost of the first distance past that cell
    rng = np.random.default_rng(8)
    blocked = rng.random((120, 97)) > 0.997
    r_ins, r_inf, k = 0.1, 0.55, 3.0
    got = G.inflation_cost(blocked, res, r_ins, r_inf, k)
    d = distance_transform_edt(~blocked) * res
    v = np.floor(252 * np.exp(-k * (d - r_ins)))
    pct = np.where(v > 0, 1 + (97 * (v - 1)) // 251, 0)
    want = np.where(d <= r_ins + 1e-9, 99, np.where(d <= r_inf + 1e-9, pct, 0))
    want[blocked] = 0
    assert np.array_equal(got, want.astype(np.uint8))
    assert got.max() == 99 and (got[~blocked] == 0).sum() > 0
    assert (got[d > r_inf + 1e-9] == 0).all()


@pytest.mark.parametrize("r2", [0, 1, 2, 9, 10, 49, 55, 144, 150, 335])
def test_bounded_squared_distances_are_scipys_edt(r2):
    rng = np.random.default_rng(r2)
    blocked = rng.random((150, 41)) > 0.99
    table = np.arange(r2 + 2, dtype=np.int32)  # the identity: the kernel's d2 itself
    got = distance_lookup(blocked.view(np.uint8), r2, table)
    ref = np.round(distance_transform_edt(~blocked) ** 2).astype(np.int64)
    near = ref <= r2
    assert np.array_equal(got[near], ref[near])
    assert np.all(got[~near] == r2 + 1)


def test_costmap_values_become_costs_and_obstacles_do_not():
    values = np.array([[-1, 0, 1, 50], [64, 65, 99, 100]])
    assert G.costmap_cost(values, 65).tolist() == [[0, 0, 1, 50], [64, 0, 0, 0]]
    assert G.costmap_cost(values, 101).tolist() == [[0, 0, 1, 50], [64, 65, 99, 99]]


def test_smoothing_with_cost_never_raises_it_and_stays_in_free_cells():
    free, cost = room_cost()
    for w in (1.0, 5.0):
        r = plan(free, (30, 5), (30, 85), ColonyParams.geodesic(seed=4, cost_weight=w), cost=cost)
        pts = smooth_path(free, r.path, cost, w)
        assert len(pts) < len(r.path)
        assert polyline_cost(pts, cost, w) <= polyline_cost(r.path, cost, w) + 1e-9
        assert polyline_cost(r.path, cost, w) == pytest.approx(r.cost, rel=1e-12)
        top = int(cost[tuple(r.path.T)].max())
        for a, b in zip(pts[:-1], pts[1:], strict=True):
            assert line_of_sight(free, tuple(a.astype(int)), tuple(b.astype(int)))
            # no segment runs through a cell costlier than the grid path's costliest
            assert _segment_walk(cost, w / 100, *a, *b)[1] <= top
    # without a weight the smoothing is the plain line-of-sight one
    r = plan(free, (30, 5), (30, 85), ColonyParams.geodesic(seed=4))
    assert np.array_equal(smooth_path(free, r.path, cost, 0.0), smooth_path(free, r.path))


def test_polyline_cost_of_a_grid_move_is_the_kernels_move_cost():
    rng = np.random.default_rng(1)
    cost = rng.integers(0, 100, (6, 6)).astype(np.uint8)
    free = np.ones((6, 6), dtype=bool)
    for a, b in (((2, 2), (2, 3)), ((2, 2), (3, 3)), ((4, 1), (3, 2)), ((1, 1), (0, 1))):
        want = weighted_cost(free, cost, 3.0, [a, b])
        assert polyline_cost(np.array([a, b], float), cost, 3.0) == pytest.approx(want, 1e-12)
    # a long segment over uniform cost: length x (1 + w c)
    flat = np.full((6, 6), 40, dtype=np.uint8)
    pts = np.array([[0.0, 0.0], [5.0, 3.0]])
    assert polyline_cost(pts, flat, 2.0) == pytest.approx(math.hypot(5, 3) * 1.8)


def test_bad_costs_and_weights_are_one_line_errors():
    free = np.ones((4, 4), dtype=bool)
    with pytest.raises(InputError, match="shape"):
        PreparedGrid(free, False, np.zeros((3, 4), np.uint8))
    with pytest.raises(InputError, match="0..99"):
        PreparedGrid(free, False, np.full((4, 4), 100))
    with pytest.raises(InputError, match="integer percent"):
        PreparedGrid(free, False, np.full((4, 4), 0.5))
    for bad in (-1.0, math.nan, math.inf, 101.0, "2"):
        with pytest.raises(ParamError, match="cost_weight"):
            ColonyParams(cost_weight=bad).validate()


def test_a_merged_path_a_hair_above_the_optimum_is_merged_again_within_three_cells():
    """Two equally long routes from (4, 0) to (6, 29): diagonals first then row 6, or row
    4 then diagonals last. Rows 5-8 carry a 1 % cost, so with cost_weight 0.01 the first
    route costs 8e-5 (relative) more than the second. Given only the first route's moves,
    the one-cell widening cannot reach row 4; a certified optimum just below makes
    `merge_union` search within three cells of its path and find the second route."""
    from ehaco_lab.testing.kernels import bare_colony
    from ehaco_ros.core.settle import NEAR_OPTIMAL_RTOL, merge_union
    from ehaco_ros.core.variants import rules_for

    free = np.ones((12, 30), dtype=bool)
    cost = np.zeros((12, 30), dtype=np.uint8)
    cost[5:9, 2:28] = 1
    g = PreparedGrid(free, False, cost)
    weight = 0.01
    kg = g.weighted(weight)
    start, goal = (4, 0), (6, 29)
    first = [(4, 0), (5, 1)] + [(6, c) for c in range(2, 30)]
    second = [(4, c) for c in range(0, 28)] + [(5, 28), (6, 29)]
    wpath = np.array([g.index(c) for c in first], dtype=np.int32)
    moves = np.zeros(g.cells, dtype=np.uint8)
    touched = np.zeros(4, dtype=np.int32)
    touched, nt = add_path_moves(kg, moves, wpath, len(wpath), touched, np.int64(0))
    col = bare_colony(g.cells, moves)
    params = ColonyParams.geodesic(cost_weight=weight, merge_neighbours=True)
    rules = rules_for(params, g.free_p.astype(np.uint8), g.wp, g.index(goal))
    rules = rules._replace(merge_h=np.empty(0, np.float32))
    best = weighted_cost(free, cost, weight, np.array(second))
    worse = weighted_cost(free, cost, weight, np.array(first))
    assert best < worse <= best * (1 + NEAR_OPTIMAL_RTOL), (best, worse)
    buf = np.empty(4, dtype=np.int32)
    sg = (g.index(start), g.index(goal))
    # no certified optimum: the one-cell widening only (rows 5-7, all at 1 %), which
    # does not reach the second route
    m, *_ = merge_union(kg, col, rules, moves, touched, nt, *sg, buf, -1.0)
    assert m > 0
    kept = weighted_cost(free, cost, weight, to_cells(_[0][:m], free.shape[1]))
    assert best * (1 + 1e-6) < kept <= worse, (best, kept, worse)
    # with the optimum known: merged again within three cells, the second route's cost
    touched, nt = add_path_moves(kg, moves, wpath, len(wpath), touched, np.int64(0))
    m, buf, _t = merge_union(kg, col, rules, moves, touched, nt, *sg, buf, best * (1 + 1e-12))
    path = to_cells(buf[:m], free.shape[1])
    assert G.path_problem(free, path, start, goal) is None
    assert weighted_cost(free, cost, weight, path) == pytest.approx(best, rel=1e-12)
