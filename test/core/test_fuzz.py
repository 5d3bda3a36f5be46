"""Property-based fuzzing of the core (no ROS): the grid helpers and the planner.

Inputs are random and hostile: zero-size maps, any inflation radius, start/goal
cells off the map or blocked, invalid colony parameters, bad initial pheromone
fields. The properties:

* the only exceptions are the documented input errors (`core.InputError` /
  `core.ParamError`), each with a one-line message;
* inflation equals the exact offset disc for any radius;
* every path the core returns is a valid start -> goal path
  (`core.grid.path_problem`), whose any-angle smoothing stays in free space.

The message converters and the node's parameters are fuzzed in
test/ros/test_fuzz_messages.py. `FUZZ_EXAMPLES` scales the number of examples
(default 1).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from ehaco_ros.core import ColonyParams, InputError, ParamError, plan, reachable, smoothing
from ehaco_ros.core.grid import (
    _inflate_offsets,
    cell_path_length,
    disc_offsets,
    inflate,
    path_problem,
)
from ehaco_ros.core.params import ALGORITHMS, HEURISTICS
from ehaco_ros.pipeline import disc_mask
from test.fuzzing import fuzz, one_line

# --- grid helpers: inflation by any radius, discs larger than the map included -----


@fuzz(300)
@given(
    st.integers(1, 40),
    st.integers(1, 40),
    st.floats(0.0, 0.5),
    st.one_of(st.floats(0.0, 60.0), st.sampled_from([15.999, 16.0, 1e4, 1e12, math.inf])),
    st.integers(0, 2**32 - 1),
)
def test_inflation_equals_the_offset_disc_for_any_radius(h, w, density, radius, seed) -> None:
    rng = np.random.default_rng(seed)
    blocked = rng.random((h, w)) < density
    # the offset loop is exact but slow for big discs; a disc beyond the diagonal adds nothing
    ref = _inflate_offsets(blocked, min(radius, math.hypot(h, w) + 1))
    assert np.array_equal(inflate(blocked, radius), ref)
    centre = (int(rng.integers(-2, h + 2)), int(rng.integers(-2, w + 2)))
    disc = np.zeros((h, w), dtype=bool)
    for dr, dc in disc_offsets(min(radius, math.hypot(h, w) + 4)):
        r, c = centre[0] + dr, centre[1] + dc
        if 0 <= r < h and 0 <= c < w:
            disc[r, c] = True
    assert np.array_equal(disc_mask((h, w), centre, radius), disc)


# --- the core -----------------------------------------------------------------------


@st.composite
def colony_params(draw) -> ColonyParams:
    """Small, mostly valid colony parameters; sometimes one invalid value."""
    kw = dict(
        algorithm=draw(st.sampled_from(tuple(ALGORITHMS))),
        ants=draw(st.integers(1, 6)),
        iterations=draw(st.integers(1, 6)),
        alpha=draw(st.floats(0, 5)),
        beta=draw(st.floats(0, 5)),
        rho=draw(st.floats(0, 0.99)),
        heuristic=draw(st.sampled_from(HEURISTICS)),
        enhanced_visibility=draw(st.booleans()),
        diffusion=draw(st.booleans()),
        backtracking=draw(st.booleans()),
        merging=draw(st.booleans()),
        geometric=draw(st.booleans()),
        allow_corner_cutting=draw(st.booleans()),
        max_steps=draw(st.sampled_from([0, 1, 5, 1000])),
        time_budget=draw(st.sampled_from([0.0, 0.5])),
        stop_at_first_success=draw(st.booleans()),
        seed=draw(st.integers(0, 2**31)),
    )
    if draw(st.integers(0, 9)) == 0:  # one invalid value
        name, bad = draw(
            st.sampled_from(
                [
                    ("ants", 0),
                    ("iterations", -1),
                    ("rho", 1.0),
                    ("rho", math.nan),
                    ("alpha", -1.0),
                    ("q", 0.0),
                    ("tau0", math.inf),
                    ("epsilon", -0.5),
                    ("time_budget", math.nan),
                    ("algorithm", "dijkstra"),
                    ("heuristic", "manhattan"),
                    ("max_steps", -3),
                    ("ants", True),
                    ("seed", 1.5),
                ]
            )
        )
        kw[name] = bad
    return ColonyParams(**kw)


@st.composite
def free_grids(draw) -> np.ndarray:
    h, w = draw(st.integers(1, 9)), draw(st.integers(1, 9))
    density = draw(st.sampled_from([0.0, 0.1, 0.3, 0.5, 1.0]))
    seed = draw(st.integers(0, 2**32 - 1))
    return np.random.default_rng(seed).random((h, w)) >= density


cells = st.tuples(st.integers(-2, 10), st.integers(-2, 10))


@fuzz(300)
@given(free_grids(), cells, cells, colony_params(), st.sampled_from([None, "random", "bad"]))
def test_plan_raises_only_input_errors_and_returns_only_valid_paths(free, s, g, params, init):
    h, w = free.shape
    initial = None
    if init == "random":  # any floats, NaN and negatives included: bad cells get tau0
        rng = np.random.default_rng(h * 31 + w)
        initial = rng.normal(size=(h, w)) * 1e3
        initial[rng.random((h, w)) < 0.2] = math.nan
    elif init == "bad":
        initial = np.ones((h + 1, w))
    inside = [0 <= c[0] < h and 0 <= c[1] < w for c in (s, g)]
    usable = all(inside) and free[s] and free[g]
    try:
        params = params.validate()
    except ParamError as e:
        one_line(e)
        with pytest.raises(ParamError):
            plan(free, s, g, params)
        return
    try:
        r = plan(free, s, g, params, initial_pheromone=initial)
    except InputError as e:
        one_line(e)
        assert not usable or init == "bad", f"refused a usable query: {e}"
        return
    assert usable and init != "bad", "accepted an off-map / blocked endpoint or a bad field"
    reach = reachable(free, s, params.allow_corner_cutting)
    if r.success:
        why = path_problem(free, r.path, s, g, params.allow_corner_cutting)
        assert why is None, why
        assert r.cost == pytest.approx(cell_path_length(r.path))
        assert np.isfinite(r.pheromone).all()
        # the node's any-angle option: the smoothed path stays in free space, same ends
        pts = smoothing.smooth_path(free, r.path)
        assert tuple(pts[0]) == tuple(s) and tuple(pts[-1]) == tuple(g)
        for a, b in zip(pts[:-1], pts[1:], strict=True):
            a, b = (int(a[0]), int(a[1])), (int(b[0]), int(b[1]))
            if params.allow_corner_cutting and max(abs(a[0] - b[0]), abs(a[1] - b[1])) == 1:
                continue  # a diagonal move past a blocked corner, as the user allowed
            assert smoothing.line_of_sight(free, a, b), (a, b)
        assert smoothing.polyline_length(pts) <= r.cost + 1e-9
    else:
        assert len(r.path) == 0 and r.cost == math.inf
        if not reach[g]:
            assert r.stop_reason == "unreachable"
    if s == g:
        assert r.success and len(r.path) == 1
