"""The certified stop (`stop_at_optimum`): the plan's lower bound, the tolerance that
covers the float32 field, and that the stop never ends a plan on a path that is not
optimal (against scipy's Dijkstra, weighted and unweighted, bounded and unbounded
fields, and swept ones)."""

import contextlib
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from ehaco_lab.oracle import distances_from, optimal_cost
from ehaco_ros.core import CancelToken, ColonyParams, plan
from ehaco_ros.core import field as F
from ehaco_ros.core import prepared as P
from ehaco_ros.core.colony import OPTIMAL_RTOL, lower_bound
from ehaco_ros.core.grid import inflation_cost
from test.core.hard_maps import Count, check_seeded

SETTINGS = settings(
    max_examples=80,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
)


@st.composite
def weighted_problems(draw):
    h = draw(st.integers(2, 18))
    w = draw(st.integers(2, 18))
    free = draw(arrays(np.bool_, (h, w), elements=st.sampled_from([True, True, True, False])))
    cells = np.argwhere(free)
    if len(cells) < 2:
        free[0, 0] = free[-1, -1] = True
        cells = np.argwhere(free)
    i = draw(st.integers(0, len(cells) - 1))
    j = draw(st.integers(0, len(cells) - 1))
    cost = None
    if draw(st.booleans()):
        cost = draw(arrays(np.uint8, (h, w), elements=st.integers(0, 99)))
    return free, tuple(int(v) for v in cells[i]), tuple(int(v) for v in cells[j]), cost


# How a plan's geodesic field is computed: the full bucket search (maps up to
# BOUNDED_FIELD_CELLS), and on larger maps the band, the sweeps where the band would close
# too much, and the exact fill after sweeps that would not settle (here: on every map).
FIELD_FORMS = ["full", "band", "swept", "filled after the sweeps"]


@contextlib.contextmanager
def field_form(form: str):
    """The prepared grids' field computations set to `form` (FIELD_FORMS) meanwhile."""
    names = ("BOUNDED_FIELD_CELLS", "BAND_MAX_CLOSED_SHARE", "SWEEP_MAX_PASSES")
    kept = {k: getattr(F, k) for k in names}
    over = {
        "full": {},
        "band": {"BOUNDED_FIELD_CELLS": 0, "BAND_MAX_CLOSED_SHARE": 8.0},
        "swept": {"BOUNDED_FIELD_CELLS": 0, "BAND_MAX_CLOSED_SHARE": 0.0},
        "filled after the sweeps": {
            "BOUNDED_FIELD_CELLS": 0,
            "BAND_MAX_CLOSED_SHARE": 0.0,
            "SWEEP_MAX_PASSES": 0,
        },
    }[form]
    for k, v in over.items():
        setattr(F, k, v)
    try:
        yield
    finally:
        for k, v in kept.items():
            setattr(F, k, v)


@SETTINGS
@given(
    weighted_problems(),
    st.integers(0, 2**31),
    st.booleans(),
    st.sampled_from([0.0, 2.0, 7.5]),
    st.sampled_from(FIELD_FORMS),
    st.sampled_from(["geodesic", "euclidean", "octile"]),
    st.booleans(),
)
def test_the_stop_never_ends_a_plan_on_a_path_that_is_not_optimal(
    problem, seed, cut, weight, form, heuristic, neighbours
):
    free, start, goal, cost = problem
    params = ColonyParams(
        seed=seed,
        ants=3,
        iterations=6,
        allow_corner_cutting=cut,
        heuristic=heuristic,
        cost_weight=weight,
        stop_at_optimum=True,
        merge_neighbours=neighbours,
    )
    with field_form(form):
        r = plan(free, start, goal, params, cost=cost)
    opt = optimal_cost(free, start, goal, cut, cost, weight)
    if math.isinf(opt):
        assert not r.success and r.stop_reason == "unreachable"
        return
    assert r.lower_bound <= opt * (1 + 1e-12), "the bound is a lower bound"
    if heuristic == "geodesic":
        assert opt <= r.lower_bound * (1 + OPTIMAL_RTOL), "the exact field is the optimum"
    assert r.success
    assert math.isclose(r.gap, r.cost / r.lower_bound - 1) if r.lower_bound > 0 else r.gap == 0
    if r.stop_reason == "optimal":
        # a fixed margin (float rounding only), not the code's own constant
        assert r.cost <= opt * (1 + 1e-9), "stopped on a path that is not optimal"
    elif heuristic == "geodesic":
        # an optimal path meets the exact bound, so a run that found one stopped there
        assert r.cost > opt * (1 + 1e-9) and r.iterations == params.iterations
    if start == goal:
        assert r.stop_reason == "optimal" and r.cost == 0.0 and r.lower_bound == 0.0


def test_the_stop_never_fires_on_a_path_that_is_not_optimal_on_hard_maps():
    """Dense obstacle fields, rooms with doors and corridors, with and without varied
    costs: hundreds of reachable plans whose first paths are often a little above the
    optimum (the cases a too wide tolerance would certify). The optimum is scipy's
    Dijkstra; the margin is float rounding (1e-9), not the code's OPTIMAL_RTOL."""
    count = Count()

    def check(pick, _cut, problem):
        free, start, goal, cost = problem
        # a weak colony (one ant, a flat heuristic, no merging) finds paths above the
        # optimum first, which a too wide tolerance would certify
        params = ColonyParams.geodesic(
            seed=pick.integer(0, 2**31),
            ants=1,
            iterations=8,
            beta=pick.choice([0.2, 1.0]),
            merging=pick.flip(),
            cost_weight=(weight := pick.choice([0.0, 2.0, 7.5])),
            stop_at_optimum=True,
        )
        with field_form(pick.choice(FIELD_FORMS)):
            r = plan(free, start, goal, params, cost=cost)
        opt = optimal_cost(free, start, goal, False, cost, weight)
        assert math.isfinite(opt) and r.success
        assert r.cost >= opt * (1 - 1e-9)
        above = [v for v in r.history if math.isfinite(v) and v > opt * (1 + 1e-9)]
        if r.stop_reason == "optimal":
            assert r.cost <= opt * (1 + 1e-9), "stopped on a path that is not optimal"
            count.add("stopped")
        else:
            assert r.iterations == params.iterations and r.cost > opt * (1 + 1e-9)
        if above:
            count.add("a path above the optimum first")
            if min(above) <= opt * 1.01:
                count.add("within 1 % above the optimum")
        count.add()

    check_seeded(check, 500, seed=1)  # fixed examples: the counts below are fixed
    count.require("stopped", 100)
    count.require("a path above the optimum first", 50)
    count.require("within 1 % above the optimum", 5)


@pytest.mark.parametrize("weight", [0.0, 2.0, 10.0])
def test_the_tolerance_covers_the_float32_field_on_a_large_weighted_map(weight):
    """Every cell of a 300 x 300 field (costs up to ~3000 cells): the bound taken from
    the float32 field is <= scipy's float64 optimum, and the optimum meets the stop."""
    rng = np.random.default_rng(4)
    free = rng.random((300, 300)) > 0.25
    free[0, 0] = True
    cost = inflation_cost(~free, 1.0, 0.5, 4.0, 0.7) if weight else None
    exact = distances_from(free, (0, 0), False, cost, weight)
    grid = P.PreparedGrid(free, False, cost)
    field = grid.geodesic_field(grid.index((0, 0)), cost_weight=weight)
    ok = np.isfinite(exact)
    assert np.array_equal(ok, np.isfinite(field.reshape(302, 302)[1:-1, 1:-1]))
    for cell in map(tuple, np.argwhere(ok)[::37]):
        lb = lower_bound(field, cell, (0, 0), grid.index(cell))
        d = exact[cell]
        assert lb <= d, f"bound {lb!r} above the optimum {d!r} at {cell}"
        assert d <= lb * (1 + OPTIMAL_RTOL), f"optimum {d!r} misses the stop {lb!r} at {cell}"
    assert exact[ok].max() > 500


def test_off_by_default_and_the_anytime_history_is_a_prefix():
    free = np.ones((40, 40), dtype=bool)
    free[5:35, 20] = False
    base = ColonyParams.geodesic(seed=3)
    assert not ColonyParams().stop_at_optimum and not base.stop_at_optimum
    full = plan(free, (0, 0), (39, 39), base)
    stop = plan(free, (0, 0), (39, 39), base.replace(stop_at_optimum=True))
    assert full.iterations == base.iterations and full.stop_reason == "completed"
    assert stop.stop_reason == "optimal" and stop.iterations < full.iterations
    k = stop.iterations
    assert np.array_equal(stop.history, full.history[:k]), "the same run, only shorter"
    # the full run may still swap in another optimal path, equal up to float rounding
    assert stop.cost == full.history[k - 1] == pytest.approx(full.cost, rel=1e-12)
    assert stop.gap < OPTIMAL_RTOL and full.gap < OPTIMAL_RTOL


def test_euclidean_plans_report_the_octile_bound_and_stop_only_on_it():
    free = np.ones((30, 30), dtype=bool)
    r = plan(free, (0, 0), (29, 10), ColonyParams(seed=1, stop_at_optimum=True))
    assert r.lower_bound == pytest.approx(19 + 10 * math.sqrt(2))
    assert r.stop_reason == "optimal" and r.gap < OPTIMAL_RTOL  # an open map: octile is exact
    free[2:28, 5] = False
    r = plan(free, (15, 0), (15, 29), ColonyParams(seed=1, stop_at_optimum=True))
    assert r.lower_bound == pytest.approx(29.0) and r.gap > 0.05
    assert r.stop_reason == "completed", "a bound below every path never stops the plan"


def test_a_plan_stopped_before_its_field_has_no_bound_and_one_stopped_later_has():
    free = np.ones((60, 60), dtype=bool)
    free[5:55, 30] = False
    r = plan(free, (0, 0), (59, 59), ColonyParams.geodesic(seed=1), deadline=0.0)
    assert r.stop_reason == "time_budget" and math.isnan(r.lower_bound) and r.gap == math.inf
    token = CancelToken()
    params = ColonyParams.geodesic(seed=1)
    r = plan(free, (0, 0), (59, 59), params, cancel=token, callback=lambda *_: token.cancel())
    assert r.stop_reason == "cancelled" and r.success
    assert r.lower_bound == pytest.approx(optimal_cost(free, (0, 0), (59, 59)), rel=1e-6)
    assert r.gap == pytest.approx(r.cost / r.lower_bound - 1)


@pytest.mark.parametrize("threads", [1, 2])
def test_the_walker_thread_form_stops_too(threads, monkeypatch):
    """Large maps walk on walker threads (not the chunked kernel): same stop, same path."""
    from ehaco_ros.core import walkers as walk_phase

    free = np.ones((50, 50), dtype=bool)
    free[10:40, 25] = False
    params = ColonyParams.geodesic(seed=5, threads=threads, stop_at_optimum=True)
    chunked = plan(free, (0, 0), (49, 49), params)
    monkeypatch.setattr(walk_phase, "INLINE_CELLS", 0)
    walkers = plan(free, (0, 0), (49, 49), params)
    assert walkers.stop_reason == chunked.stop_reason == "optimal"
    assert walkers.iterations == chunked.iterations
    assert np.array_equal(walkers.path, chunked.path)
