"""core/prepared.py: the prepared grid, its geodesic field and the field cache."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ehaco_lab.oracle import distances_from, optimal_cost
from ehaco_ros.core import ColonyParams, plan
from ehaco_ros.core.grid import cell_path_length
from ehaco_ros.core.prepared import PreparedGrid, distance_map


@st.composite
def maps(draw) -> tuple[np.ndarray, tuple[int, int]]:
    h = draw(st.integers(1, 24))
    w = draw(st.integers(1, 24))
    density = draw(st.floats(0.0, 0.6))
    seed = draw(st.integers(0, 2**31))
    free = np.random.default_rng(seed).random((h, w)) >= density
    goal = (draw(st.integers(0, h - 1)), draw(st.integers(0, w - 1)))
    free[goal] = True
    return free, goal


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(maps(), st.booleans())
def test_geodesic_field_equals_scipy_dijkstra(problem, cut):
    free, goal = problem
    ours = distance_map(free, goal, cut)
    ref = distances_from(free, goal, cut)
    ref[~free] = np.inf  # scipy reports 0-degree blocked cells as unreachable too
    ours_free = np.where(free, ours, np.inf)
    assert np.array_equal(np.isinf(ours_free), np.isinf(ref))
    fin = np.isfinite(ref)
    assert np.allclose(ours_free[fin], ref[fin], rtol=0, atol=1e-9)


def test_geodesic_field_on_a_large_random_map_with_and_without_corner_cutting():
    rng = np.random.default_rng(4)
    free = rng.random((300, 260)) > 0.3
    free[0, 0] = True
    for cut in (False, True):
        ours = distance_map(free, (0, 0), cut)
        ref = distances_from(free, (0, 0), cut)
        fin = np.isfinite(ref) & free
        assert fin.sum() > 1000
        assert np.abs(ours[fin] - ref[fin]).max() < 1e-9
        assert np.all(np.isinf(ours[free & ~np.isfinite(ref)]))


def test_replans_to_the_same_goal_reuse_the_cached_field():
    free = np.ones((40, 40), dtype=bool)
    free[5:35, 20] = False
    grid = PreparedGrid(free)
    p = ColonyParams.geodesic(seed=1, iterations=3)
    a = plan(grid, (0, 0), (39, 39), p)
    assert grid.fields.computations == 1
    b = plan(grid, (2, 3), (39, 39), p)  # the robot moved, same goal: same field
    assert grid.fields.computations == 1
    assert a.success and b.success
    plan(grid, (0, 0), (10, 39), p)  # a new goal computes its own field
    assert grid.fields.computations == 2
    # the cached field gives the same result as a fresh one
    again = plan(PreparedGrid(free), (2, 3), (39, 39), p)
    assert np.array_equal(again.path, b.path) and again.cost == b.cost


def test_a_prepared_grid_with_another_move_rule_is_prepared_again():
    free = np.ones((12, 12), dtype=bool)
    free[3:9, 6] = False
    grid = PreparedGrid(free, allow_corner_cutting=False)
    p = ColonyParams.geodesic(seed=2, iterations=3, allow_corner_cutting=True)
    r = plan(grid, (0, 0), (11, 11), p)
    assert grid.fields.computations == 0  # the field of the other rule was not cached here
    assert r.success and r.cost == pytest.approx(optimal_cost(free, (0, 0), (11, 11), True))


def test_the_field_is_the_reachability_check():
    free = np.ones((10, 10), dtype=bool)
    free[:, 5] = False
    r = plan(free, (0, 0), (9, 9), ColonyParams.geodesic(seed=1))
    assert not r.success and r.stop_reason == "unreachable" and r.ant_steps == 0


def test_a_stopped_field_is_not_cached():
    free = np.ones((600, 600), dtype=bool)
    grid = PreparedGrid(free)
    stop = np.ones(1, dtype=np.uint8)
    assert grid.geodesic_field(grid.index((0, 0)), stop) is None
    assert grid.fields.computations == 0
    field = grid.geodesic_field(grid.index((0, 0)))
    assert field is not None and field.dtype == np.float32
    assert field[grid.index((599, 599))] == pytest.approx(599 * math.sqrt(2), rel=1e-6)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_geodesic_ehaco_reaches_the_optimum_on_a_trap_map(seed):
    from ehaco_lab.experiments import mapgen
    from ehaco_lab.experiments.common import corner_cells

    free = mapgen.complex_map(120, seed=seed)
    s, g = corner_cells(free)
    opt = optimal_cost(free, s, g)
    r = plan(free, s, g, ColonyParams.geodesic(seed=seed))
    assert r.success and cell_path_length(r.path) == pytest.approx(r.cost)
    assert r.cost <= opt * 1.01 + 1e-9


def test_a_raised_stop_ends_the_field_while_it_is_being_initialised():
    # more than one block (4 M cells) of distances: the stop flag is read between blocks,
    # before the search, so a deadline can end even the first touch of a large field
    from ehaco_ros.core.field import geodesic_distances as distances_kernel

    g = PreparedGrid(np.ones((2100, 2100), dtype=bool), False)
    stop = np.ones(1, dtype=np.uint8)
    _, complete, _ = distances_kernel(g.weighted(0.0), g.index((5, 5)), stop, -1, 1.0, 0.0)
    assert not complete
    stop[0] = 0
    dist, complete, _ = distances_kernel(g.weighted(0.0), g.index((5, 5)), stop, -1, 1.0, 0.0)
    assert complete and dist[g.index((5, 5))] == 0.0 and np.isfinite(dist[g.index((2099, 0))])


def test_fields_take_the_arrays_written_ahead_and_keep_their_scratch():
    from ehaco_ros.core.field import FIELD_SCRATCH, FIELD_VALUES
    from ehaco_ros.core.workspace import Workspace

    free = np.ones((40, 50), dtype=bool)
    free[5:35, 25] = False
    fresh = PreparedGrid(free)
    grid = PreparedGrid(free)
    ws = Workspace(grid.free_p)
    ws.prepare_arrays({FIELD_SCRATCH: np.float64, FIELD_VALUES: np.float32})
    scratch, values = ws._arrays[FIELD_SCRATCH][0], ws._arrays[FIELD_VALUES][0]
    for i, goal in enumerate(((0, 0), (39, 49), (20, 10))):
        a = grid.geodesic_field(grid.index(goal), workspace=ws)
        b = fresh.geodesic_field(fresh.index(goal))
        assert np.array_equal(a, b), "the same field as into new arrays"
        assert (a is values) == (i == 0), "the first field's values: the array written ahead"
    assert ws._arrays[FIELD_SCRATCH][0] is scratch, "the scratch serves every field"
    assert FIELD_VALUES not in ws._arrays, "values are taken once (the cache holds them)"
    # a stopped field (one stop check per 65536 cells) leaves its values array unused
    big = PreparedGrid(np.ones((600, 600), dtype=bool))
    big_ws = Workspace(big.free_p)
    big_ws.prepare_arrays({FIELD_VALUES: np.float32})
    left = big_ws._arrays[FIELD_VALUES][0]
    assert (
        big.geodesic_field(big.index((1, 1)), np.ones(1, dtype=np.uint8), None, 0.0, big_ws) is None
    )
    assert (
        big_ws._arrays[FIELD_VALUES][0] is left
        and big.geodesic_field(big.index((1, 1)), workspace=big_ws) is left
    )
