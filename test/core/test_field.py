"""The geodesic field's forms: the exact full field, searched or swept, and the band field
of large grids (`PreparedGrid.field`, `field.geodesic_fill`, `field.geodesic_sweep`,
`field.geodesic_band`).

The band field is what grids of more than BOUNDED_FIELD_CELLS cells compute; the tests
lower that threshold so that small random maps take the same path.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ehaco_lab.oracle import distances_from, optimal_cost
from ehaco_ros.core import ColonyParams, plan
from ehaco_ros.core import field as F
from ehaco_ros.core.field import (
    Field,
    geodesic_band,
    geodesic_distances,
    geodesic_fill,
    geodesic_sweep,
)
from ehaco_ros.core.moves import STEP, offsets
from ehaco_ros.core.prepared import PreparedGrid
from ehaco_ros.core.workspace import Workspace


@pytest.fixture
def band_everywhere(monkeypatch: pytest.MonkeyPatch) -> None:
    """Every grid computes band fields for a start, as a grid of > 4 M cells does, and the
    band search never gives up for the sweeps."""
    monkeypatch.setattr(F, "BOUNDED_FIELD_CELLS", 0)
    monkeypatch.setattr(F, "BAND_MAX_CLOSED_SHARE", 8.0)
    monkeypatch.setattr(F, "BAND_MAX_RISE", math.inf)


@pytest.fixture
def sweeps_everywhere(monkeypatch: pytest.MonkeyPatch) -> None:
    """Every grid sweeps its fields for a start: the band search gives up at once."""
    monkeypatch.setattr(F, "BOUNDED_FIELD_CELLS", 0)
    monkeypatch.setattr(F, "BAND_MAX_CLOSED_SHARE", 0.0)


@st.composite
def problems(draw) -> tuple:
    h = draw(st.integers(1, 28))
    w = draw(st.integers(1, 28))
    density = draw(st.floats(0.0, 0.6))
    rng = np.random.default_rng(draw(st.integers(0, 2**31)))
    free = rng.random((h, w)) >= density
    goal = (draw(st.integers(0, h - 1)), draw(st.integers(0, w - 1)))
    start = (draw(st.integers(0, h - 1)), draw(st.integers(0, w - 1)))
    free[goal] = free[start] = True
    weighted = draw(st.booleans())
    cost = rng.integers(0, 100, (h, w)).astype(np.uint8) if weighted else None
    weight = draw(st.sampled_from([1.0, 2.0, 5.0])) if weighted else 0.0
    return free, start, goal, draw(st.booleans()), cost, weight


def inner(grid: PreparedGrid, values: np.ndarray) -> np.ndarray:
    h, w = grid.shape
    return values.reshape(h + 2, w + 2)[1:-1, 1:-1]


def inconsistency(grid: PreparedGrid, values: np.ndarray, weight: float) -> float:
    """max over legal moves u -> v of values[u] - cost(u, v) - values[v] (<= 0: consistent)."""
    kg = grid.weighted(weight)
    off = offsets(grid.wp)
    worst = -math.inf
    v64 = values.astype(np.float64)
    for k in range(8):
        u = np.flatnonzero((grid.lmask >> k) & 1)
        v = u + off[k]
        step = np.full(len(u), STEP[k])
        if kg.hw > 0:
            step *= 1.0 + kg.hw * (kg.cost[u].astype(np.float64) + kg.cost[v])
        fin = np.isfinite(v64[u])
        if fin.any():
            worst = max(worst, float(np.max(v64[u][fin] - step[fin] - v64[v][fin])))
    return worst


@pytest.fixture
def bounded_fills_everywhere(monkeypatch: pytest.MonkeyPatch) -> None:
    """Every grid fills its fields for a start as far as the band's bound: the band search
    gives up at once, and so do the sweeps."""
    monkeypatch.setattr(F, "BOUNDED_FIELD_CELLS", 0)
    monkeypatch.setattr(F, "BAND_MAX_CLOSED_SHARE", 0.0)
    monkeypatch.setattr(F, "SWEEP_MAX_PASSES", 0)


def check_near_optimal_exact(problem) -> tuple:
    """A field for a start (`PreparedGrid.field`) is exact on every cell of every path
    from the start within the band's slack and margin, a lower bound elsewhere, exact at
    the start and consistent; (the grid, the field, the exact distances, the start's)."""
    free, start, goal, cut, cost, weight = problem
    grid = PreparedGrid(free, cut, cost)
    f = grid.field(grid.index(goal), None, grid.index(start), weight)
    assert isinstance(f, Field) and f.values.dtype == np.float32 and f.exact_at_start
    ours = inner(grid, f.values)
    ref = distances_from(free, goal, cut, cost, weight)
    ref[~free] = np.inf
    ref32 = ref.astype(np.float32)
    # a lower bound everywhere, +inf on blocked cells, exact at the start
    assert np.all(ours[free] <= ref32[free])
    assert np.all(np.isinf(ours[~free]))
    assert ours[start] == ref32[start]
    # exact on every cell of every path from the start within the band's slack
    from_start = distances_from(free, start, cut, cost, weight)
    d = ref[start]
    near = free & (ref + from_start <= (1 + F.BAND_SLACK) * d + F.BAND_MARGIN - 1e-9)
    assert np.array_equal(ours[near], ref32[near])
    if f.exact:
        assert np.array_equal(ours[free], ref32[free])
    if not np.isfinite(d):  # unreachable: the search ran out of cells, every value exact
        assert f.exact
    # consistent: eq (9)'s d(i,j) + d(j,T) - d(i,T) >= 0 up to the float32 rounding
    scale = max(1.0, float(ref[np.isfinite(ref)].max(initial=1.0)))
    assert inconsistency(grid, f.values, weight) <= 1e-6 * scale
    return grid, f, ref, d


# the fixtures patch module constants for the whole test, every example alike
WITH_FIXTURES = settings(
    max_examples=200,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)


@WITH_FIXTURES
@given(problems())
def test_the_band_field_is_exact_where_a_near_optimal_path_goes_and_a_lower_bound_elsewhere(
    band_everywhere, problem
):
    check_near_optimal_exact(problem)


@WITH_FIXTURES
@given(problems())
def test_a_bounded_fill_is_exact_on_every_cell_within_the_bands_bound_and_a_lower_bound_else(
    bounded_fills_everywhere, problem
):
    grid, f, ref, d = check_near_optimal_exact(problem)
    free = problem[0]
    ours = inner(grid, f.values)
    # exact on the whole ball around the goal that the bound encloses
    ball = free & (ref <= (1 + F.BAND_SLACK) * d + F.BAND_MARGIN)
    assert np.array_equal(ours[ball], ref[ball].astype(np.float32))
    entry = next(iter(grid.fields.entries.values()))
    if f.exact:
        assert entry[1] == -1, "ran out of cells before the bound: a full field"
    else:
        assert entry[1] == F.BALL and entry[4] == np.count_nonzero(free & (ref < entry[2]))


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(problems())
def test_the_exact_field_equals_scipy_dijkstra(problem):
    free, _start, goal, cut, cost, weight = problem
    grid = PreparedGrid(free, cut, cost)
    f = grid.field(grid.index(goal), None, None, weight)
    assert f.exact and f.exact_at_start
    ours = inner(grid, f.values)
    ref = distances_from(free, goal, cut, cost, weight)
    ref[~free] = np.inf
    assert np.array_equal(np.isinf(ours), np.isinf(ref))
    fin = np.isfinite(ref)
    assert np.allclose(ours[fin], ref[fin], rtol=1e-6, atol=0)
    # the same search as field.geodesic_distances, into the caller's array
    kg = grid.weighted(weight)
    old, done, _ = geodesic_distances(kg, grid.index(goal), np.zeros(1, np.uint8), -1, 1.0, 0.0)
    assert done and np.array_equal(f.values, old.astype(np.float32))


def test_the_exact_field_equals_scipy_dijkstra_where_its_buckets_must_grow():
    """A wide front (a 300 x 300 map with obstacles and costs): buckets of hundreds of
    cells, so that the fill's ring grows between buckets (it starts with room for 1024
    entries per bucket)."""
    rng = np.random.default_rng(11)
    free = rng.random((300, 300)) >= 0.2
    cost = rng.integers(0, 100, (300, 300)).astype(np.uint8)
    goal = (150, 150)
    free[goal] = True
    grid = PreparedGrid(free, False, cost)
    kg, g = grid.weighted(2.0), grid.index(goal)
    stop = np.zeros(1, np.uint8)
    searched, swept = np.empty(grid.cells), np.empty(grid.cells)
    assert geodesic_fill(searched, kg, g, stop, -1, 1.0, 0.0)[0]
    assert geodesic_sweep(swept, kg, g, stop, 10**9)[1]
    assert np.array_equal(searched, swept), "the swept field: the same float64 values"
    ref = distances_from(free, goal, False, cost, 2.0)
    ref[~free] = np.inf
    ours = inner(grid, searched)
    fin = np.isfinite(ref)
    assert np.array_equal(np.isinf(ours), ~fin)
    assert np.allclose(ours[fin], ref[fin], rtol=1e-9, atol=0)
    assert fin.sum() > 60_000, "a wide front: most of the map reached"


def test_geodesic_field_returns_the_fields_values():
    free = np.ones((30, 30), dtype=bool)
    free[5:25, 12] = False
    grid = PreparedGrid(free)
    g = grid.index((29, 29))
    assert np.array_equal(grid.geodesic_field(g), grid.field(g).values)
    assert grid.fields.computations == 1


def test_a_band_field_serves_a_start_further_along_its_path_and_no_other(band_everywhere):
    free = np.ones((200, 200), dtype=bool)
    free[20:180, 100] = False
    grid = PreparedGrid(free)
    g = grid.index((199, 199))
    a = grid.field(g, None, grid.index((0, 0)))
    assert not a.exact and a.exact_at_start and grid.fields.computations == 1
    # the robot moved a little along its way: the same field, exact at the new start
    b = grid.field(g, None, grid.index((3, 3)))
    assert b.values is a.values and b.exact_at_start and grid.fields.computations == 1
    ref = distances_from(free, (199, 199))
    assert inner(grid, b.values)[3, 3] == np.float32(ref[3, 3])
    # a start far off the first one's band: computed again
    c = grid.field(g, None, grid.index((199, 0)))
    assert grid.fields.computations == 2 and c.exact_at_start
    assert inner(grid, c.values)[199, 0] == np.float32(ref[199, 0])
    # without a start the exact field is asked for: a band field does not serve it
    full = grid.field(g)
    assert full.exact and grid.fields.computations == 3
    assert np.allclose(inner(grid, full.values)[free], ref[free], rtol=1e-6)
    # and the exact field serves every start
    assert grid.field(g, None, grid.index((0, 0))).exact and grid.fields.computations == 3


def test_band_fields_leave_their_scratch_clean_for_the_next_one(band_everywhere):
    """A completed band search leaves its float64 scratch +inf on every cell, so the next
    band field on the grid skips the fill; each field equals the one on a fresh grid,
    also after an exact field left the scratch dirty."""
    rng = np.random.default_rng(4)
    free = rng.random((60, 70)) > 0.3
    cells = np.argwhere(free)
    grid = PreparedGrid(free)
    ws = Workspace(grid.free_p)
    for i in range(8):
        goal, start = (tuple(cells[j]) for j in rng.choice(len(cells), 2, replace=False))
        if i == 3:
            grid.field(grid.index(goal), workspace=ws)  # the exact fill: the scratch is left dirty
            assert ws._arrays[F.FIELD_SCRATCH][1] is None
            grid.fields.entries.clear()
        got = grid.field(grid.index(goal), None, grid.index(start), workspace=ws)
        want = PreparedGrid(free).field(PreparedGrid(free).index(goal), None, grid.index(start))
        assert np.array_equal(got.values, want.values)
        scratch, holds = ws._arrays[F.FIELD_SCRATCH]
        assert holds == np.inf and np.all(scratch == np.inf)
        grid.fields.entries.clear()  # every field computed


def test_a_stopped_band_field_is_none_and_not_cached(band_everywhere):
    grid = PreparedGrid(np.ones((2100, 2100), dtype=bool))  # more than one fill block
    stop = np.ones(1, dtype=np.uint8)
    assert grid.field(grid.index((0, 0)), stop, grid.index((2099, 2099))) is None
    assert grid.fields.computations == 0 and not grid.fields.entries


def test_an_unreachable_start_gives_an_exact_band_field(band_everywhere):
    free = np.ones((40, 40), dtype=bool)
    free[:, 20] = False
    grid = PreparedGrid(free)
    f = grid.field(grid.index((0, 39)), None, grid.index((0, 0)))
    assert f.exact and f.exact_at_start
    assert np.all(np.isinf(inner(grid, f.values)[:, :21]))
    r = plan(grid, (0, 0), (0, 39), ColonyParams.geodesic(seed=1))
    assert r.stop_reason == "unreachable"


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_geodesic_ehaco_on_band_fields_reaches_the_optimum(band_everywhere, seed):
    from ehaco_lab.experiments import mapgen
    from ehaco_lab.experiments.common import corner_cells

    free = mapgen.complex_map(120, seed=seed)
    s, g = corner_cells(free)
    opt = optimal_cost(free, s, g)
    grid = PreparedGrid(free)
    r = plan(grid, s, g, ColonyParams.geodesic(seed=seed))
    assert not grid.field(grid.index(g), None, grid.index(s)).exact
    assert r.success and r.cost <= opt * 1.01 + 1e-9


def test_field_warm_compiles_once_without_preparing_a_large_grid(band_everywhere):
    F.warm()
    assert F._warm.is_set()
    PreparedGrid(np.ones((3, 3), dtype=bool))  # would recurse if warming prepared a grid


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(problems())
def test_the_sweeps_give_the_bucket_searchs_field_bit_for_bit(problem):
    free, _start, goal, cut, cost, weight = problem
    grid = PreparedGrid(free, cut, cost)
    kg, g = grid.weighted(weight), grid.index(goal)
    stop = np.zeros(1, np.uint8)
    searched, swept = np.empty(grid.cells), np.empty(grid.cells)
    assert geodesic_fill(searched, kg, g, stop, -1, 1.0, 0.0)[0]
    done, settled, rows = geodesic_sweep(swept, kg, g, stop, 10**9)
    assert done and settled and rows >= 0
    assert np.array_equal(swept, searched)


def test_a_winding_map_needs_a_sweep_per_turn_and_the_sweeps_give_up_at_their_limit():
    """A corridor that turns back on its rows at every wall (down one column of rooms, up
    the next): one more pass per turn. (Turns along a row cost nothing: every sweep of a
    row runs along it both ways.)"""
    free = np.ones((30, 41), dtype=bool)
    for k, c in enumerate(range(4, 40, 4)):
        free[:, c] = False
        free[28 if k % 2 == 0 else 1, c] = True  # the way on, at alternate ends
    grid = PreparedGrid(free)
    kg, g = grid.weighted(0.0), grid.index((0, 0))
    rows = grid.shape[0] + 2
    stop = np.zeros(1, np.uint8)
    ref, swept = np.empty(grid.cells), np.empty(grid.cells)
    geodesic_fill(ref, kg, g, stop, -1, 1.0, 0.0)
    done, settled, n = geodesic_sweep(swept, kg, g, stop, 10**9)
    assert done and settled and np.array_equal(swept, ref)
    assert n > 5 * rows, "9 turns: many passes"
    done, settled, n = geodesic_sweep(swept, kg, g, stop, 2 * rows)
    assert done and not settled and n == 2 * rows + 1
    fin = np.isfinite(swept)
    assert np.all(swept[fin] >= ref[fin]), "given up: upper bounds (costs of real paths)"
    stop[0] = 1
    assert not geodesic_sweep(swept, kg, g, stop, 10**9)[0], "a raised stop ends it"


def test_a_band_that_would_close_too_much_is_swept_exact_and_serves_every_start(
    sweeps_everywhere,
):
    free = np.ones((200, 200), dtype=bool)
    free[100, :180] = False
    grid = PreparedGrid(free, False, np.zeros((200, 200), np.uint8))
    g = grid.index((199, 199))
    f = grid.field(g, None, grid.index((0, 0)), 2.0)
    assert f.exact and f.exact_at_start
    assert np.array_equal(f.values, PreparedGrid(free).field(g).values)
    again = grid.field(g, None, grid.index((0, 150)), 2.0)
    assert again.values is f.values and grid.fields.computations == 1, "exact: served to all"


def test_sweeps_that_do_not_settle_leave_the_field_to_the_exact_fill(
    sweeps_everywhere, monkeypatch: pytest.MonkeyPatch
):
    monkeypatch.setattr(F, "SWEEP_MAX_PASSES", 0)
    free = np.ones((200, 200), dtype=bool)
    free[100, :180] = False
    grid = PreparedGrid(free)
    g, s = grid.index((199, 199)), grid.index((0, 0))
    f = grid.field(g, None, s)
    exact = PreparedGrid(free).field(g).values
    assert f.exact and f.exact_at_start and np.array_equal(f.values, exact)
    again = grid.field(g, None, grid.index((0, 150)))
    assert again.values is f.values and grid.fields.computations == 1, "exact: served to all"


def winding_map() -> np.ndarray:
    """Columns of rooms joined at alternate ends: each way on turns back on its rows."""
    free = np.ones((30, 41), dtype=bool)
    for k, c in enumerate(range(4, 40, 4)):
        free[:, c] = False
        free[28 if k % 2 == 0 else 1, c] = True
    return free


def test_sweeps_give_up_after_one_pass_each_way_that_reached_too_few_cells():
    grid = PreparedGrid(winding_map())
    kg, g = grid.weighted(0.0), grid.index((0, 0))
    rows, stop = grid.shape[0] + 2, np.zeros(1, np.uint8)
    swept = np.empty(grid.cells)
    movable = int(np.count_nonzero(kg.lmask))
    done, settled, n = geodesic_sweep(swept, kg, g, stop, 10**9, 1.0, 10**9)
    assert done and not settled and n <= 2 * rows, "given up after two passes"
    reached = int(np.count_nonzero(np.isfinite(swept)))
    assert 0 < reached < movable
    done, settled, _ = geodesic_sweep(swept, kg, g, stop, 10**9, (reached - 0.5) / movable, 10**9)
    assert done and settled, "as many cells as it reaches: it sweeps on and settles"


def test_sweeps_give_up_within_their_first_passes_once_enough_rows_tell():
    grid = PreparedGrid(winding_map())
    kg, g = grid.weighted(0.0), grid.index((0, 0))
    stop = np.zeros(1, np.uint8)
    swept = np.empty(grid.cells)
    # each row of the first room column reaches 3 of its 37 cells with a legal move
    done, settled, n = geodesic_sweep(swept, kg, g, stop, 10**9, 0.5, 5)
    assert done and not settled and n == 4, "the source's row and 4 more: 5 rows"
    # a goal in a pocket whose rows reach little, on an open map: the first rows mislead
    free = np.ones((60, 60), dtype=bool)
    free[54, :6] = free[54:, 5] = False
    free[54, 2] = True
    grid = PreparedGrid(free)
    kg, g = grid.weighted(0.0), grid.index((59, 0))
    ref, swept = np.empty(grid.cells), np.empty(grid.cells)
    geodesic_fill(ref, kg, g, stop, -1, 1.0, 0.0)
    done, settled, n = geodesic_sweep(swept, kg, g, stop, 10**9, 0.5, 3)
    assert done and not settled and n == 2, "3 rows of the pocket: 5 of 60 cells each"
    done, settled, _ = geodesic_sweep(swept, kg, g, stop, 10**9, 0.5, 20)
    assert done and settled and np.array_equal(swept, ref), "20 rows: 77 % reached"


def test_a_winding_map_whose_band_gives_up_is_filled_exact(sweeps_everywhere):
    free = winding_map()
    grid = PreparedGrid(free)
    g, s = grid.index((0, 0)), grid.index((0, 40))
    f = grid.field(g, None, s)
    assert f.exact and np.array_equal(f.values, PreparedGrid(free).field(g).values)


def test_a_maze_whose_sweeps_do_not_settle_is_filled_as_far_as_the_bands_bound(
    sweeps_everywhere,
):
    """The winding map (its sweeps give up after an eighth of its rows), a start in its
    fourth column of rooms: the fill stops past the start's bound, the rooms further on
    get a lower bound, and the field serves a start nearer the goal, not one further."""
    free = winding_map()
    grid = PreparedGrid(free)
    g, s = grid.index((0, 0)), grid.index((15, 14))
    f = grid.field(g, None, s)
    exact = PreparedGrid(free).field(g).values
    assert not f.exact and f.exact_at_start and f.values[s] == exact[s]
    (entry,) = grid.fields.entries.values()
    _values, kind, limit, _, closed = entry
    assert kind == F.BALL and limit > float(exact[s]) + F.BAND_MARGIN
    claimed = np.isfinite(exact) & (exact < limit)
    assert np.array_equal(f.values[claimed], exact[claimed]) and closed == claimed.sum()
    assert 0 < closed < np.isfinite(exact).sum(), "the last rooms lie beyond the bound"
    fin = np.isfinite(exact)
    assert np.all(f.values[fin] <= exact[fin]) and np.all(f.values[~claimed & fin] >= limit - 1e-3)
    assert inconsistency(grid, f.values, 0.0) <= 1e-6 * float(exact[fin].max())
    nearer = grid.field(g, None, grid.index((15, 6)))
    assert nearer.values is f.values and grid.fields.computations == 1
    further = grid.field(g, None, grid.index((15, 38)))
    assert further.values is not f.values and grid.fields.computations == 2


def comb_map(h: int = 400, w: int = 401) -> np.ndarray:
    """`winding_map` larger: corridors 3 cells wide joined at alternate ends."""
    free = np.ones((h, w), dtype=bool)
    for k, c in enumerate(range(4, w - 1, 4)):
        free[:, c] = False
        free[h - 2 if k % 2 == 0 else 1, c] = True
    return free


def scattered_map(side: int = 600, seed: int = 7) -> np.ndarray:
    """Free, with side^2 / 2000 random 3..14-cell rectangles; the corners kept free."""
    rng = np.random.default_rng(seed)
    free = np.ones((side, side), dtype=bool)
    for _ in range(side * side // 2000):
        r, c = rng.integers(0, side, 2)
        h, w = rng.integers(3, 15, 2)
        free[r : r + h, c : c + w] = False
    free[:10, :10] = free[-10:, -10:] = True
    return free


def inflation_cost(free: np.ndarray) -> np.ndarray:
    """A traversal cost that falls off with the distance from the obstacles."""
    from scipy import ndimage

    d = ndimage.distance_transform_edt(free)
    return np.clip(99 * np.exp(-(d - 1) / 3), 0, 99).astype(np.uint8)


@pytest.mark.parametrize("weighted", [False, True])
def test_a_band_search_whose_paths_wind_gives_up_and_one_around_obstacles_does_not(weighted):
    """The rise test (`geodesic_band`'s max_rise): on a comb, whose way winds down and up
    every corridor, the bucket rises far faster than sqrt(closed) and the search gives up
    once it has closed rise_from cells; around scattered obstacles it completes with the
    same field as without the test, after closing more than rise_from cells."""
    stop = np.zeros(1, np.uint8)
    for free, start, goal, winds in (
        (comb_map(), (0, 400), (0, 0), True),
        (scattered_map(), (0, 0), (599, 300), False),
    ):
        grid = PreparedGrid(free, False, inflation_cost(free) if weighted else None)
        kg, n = grid.weighted(2.0 if weighted else 0.0), grid.cells
        s, g = grid.index(start), grid.index(goal)
        free_run = np.empty(n, np.float32)
        untested = geodesic_band(
            np.empty(n), free_run, kg, g, s, stop, 0.0, 16.0, n, False, math.inf, 1 << 16
        )
        assert untested[0] and untested[3] > 1 << 16, "the test is made"
        out = np.empty(n, np.float32)
        tested = geodesic_band(np.empty(n), out, kg, g, s, stop, 0.0, 16.0, n, False, 0.5, 1 << 16)
        if winds:
            assert tested == (False, math.inf, False, -1), "given up: the paths wind"
        else:
            assert tested == untested and np.array_equal(out, free_run)


def test_a_band_whose_paths_wind_gives_up_for_the_sweeps_and_the_fill(
    monkeypatch: pytest.MonkeyPatch,
):
    """Through the field's choice, the band never giving up for its closed share: the comb's
    band gives up for winding and its field is computed otherwise (swept or filled: here
    exact, the start being the farthest cell); the scattered map keeps its band field."""
    monkeypatch.setattr(F, "BOUNDED_FIELD_CELLS", 0)
    monkeypatch.setattr(F, "BAND_MAX_CLOSED_SHARE", 8.0)
    monkeypatch.setattr(F, "BAND_RISE_FROM", 1 << 16)
    free = comb_map()
    grid = PreparedGrid(free)
    g, s = grid.index((0, 0)), grid.index((0, 400))
    f = grid.field(g, None, s)
    exact = PreparedGrid(free).field(g).values
    assert f.exact and np.array_equal(f.values, exact)
    (entry,) = grid.fields.entries.values()
    assert entry[1] != s and entry[4] == -1, "not a band field: the band gave up"
    free = scattered_map()
    grid = PreparedGrid(free, False, inflation_cost(free))
    s = grid.index((0, 0))
    f = grid.field(grid.index((599, 300)), None, s, 2.0)
    (entry,) = grid.fields.entries.values()
    assert entry[1] == s and entry[4] > 1 << 16, "a band field, whose search made the test"


def test_a_band_closing_more_than_a_tenth_of_a_small_grid_completes(
    monkeypatch: pytest.MonkeyPatch,
):
    """The give-up share counts as of BAND_SHARE_MIN_CELLS cells at least: on the
    scattered map (362 k padded cells) the weighted band closes about a quarter of the
    cells and completes; counted of its own cells, it gives up at a tenth and the field
    is swept, with the same value at the start."""
    monkeypatch.setattr(F, "BOUNDED_FIELD_CELLS", 0)
    free = scattered_map()
    cost = inflation_cost(free)

    def field_for_start(min_cells: int) -> tuple:
        monkeypatch.setattr(F, "BAND_SHARE_MIN_CELLS", min_cells)
        grid = PreparedGrid(free, False, cost)
        s = grid.index((0, 0))
        f = grid.field(grid.index((599, 300)), None, s, 2.0)
        (entry,) = grid.fields.entries.values()
        return f, entry, s, grid.lmask.shape[0]

    f, entry, s, n = field_for_start(F.BAND_SHARE_MIN_CELLS)
    assert n < F.BAND_SHARE_MIN_CELLS
    assert entry[1] == s and entry[4] > F.BAND_MAX_CLOSED_SHARE * n, "a band, past a tenth"
    assert not f.exact and f.exact_at_start
    swept, entry, _, _ = field_for_start(0)
    assert swept.exact and entry[4] == -1, "gave up at a tenth: swept"
    assert swept.values[s] == f.values[s]
