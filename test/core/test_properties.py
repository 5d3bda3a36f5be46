"""Property tests: every returned path is valid; costs are bounded by the true optimum."""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from ehaco_lab.oracle import optimal_cost
from ehaco_lab.testing.geometry import grid_path_cost, grid_path_problem
from ehaco_ros.core import ColonyParams, plan
from ehaco_ros.core.grid import cell_path_length, path_problem
from ehaco_ros.core.prepared import PreparedGrid
from ehaco_ros.core.walk import shortcut
from test.core.hard_maps import Count, check_seeded

SETTINGS = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@st.composite
def problems(draw):
    h = draw(st.integers(1, 16))
    w = draw(st.integers(1, 16))
    free = draw(arrays(np.bool_, (h, w), elements=st.booleans()))
    cells = np.argwhere(free)
    if len(cells) == 0:
        free[0, 0] = True
        cells = np.argwhere(free)
    i = draw(st.integers(0, len(cells) - 1))
    j = draw(st.integers(0, len(cells) - 1))
    return free, tuple(int(v) for v in cells[i]), tuple(int(v) for v in cells[j])


@SETTINGS
@given(
    problems(),
    st.integers(0, 2**31),
    st.booleans(),
    st.sampled_from(["ehaco", "traditional"]),
    st.booleans(),
)
def test_paths_are_valid_and_never_beat_the_optimum(problem, seed, cut, variant, combine_max):
    free, start, goal = problem
    kw = dict(seed=seed, ants=3, iterations=4, allow_corner_cutting=cut)
    if variant == "traditional":
        params = ColonyParams.traditional(**kw)
    else:
        params = ColonyParams(diffusion_combine="max" if combine_max else "sum", **kw)
    r = plan(free, start, goal, params)
    opt = optimal_cost(free, start, goal, cut)
    if math.isinf(opt):
        assert not r.success and r.stop_reason == "unreachable"
        return
    if variant == "ehaco":
        assert r.success, "backtracking ants always reach a reachable goal"
    if r.success:
        assert path_problem(free, r.path, start, goal, cut) is None
        assert grid_path_problem(free, r.path, start, goal, cut) is None
        assert (
            r.cost == np.float64(cell_path_length(r.path))
            or abs(r.cost - cell_path_length(r.path)) < 1e-9
        )
        assert r.cost >= opt - 1e-9
        assert len({tuple(c) for c in r.path}) == len(r.path), "paths are simple"


def test_paths_on_hard_maps_are_valid_and_never_beat_the_optimum():
    """Dense obstacle fields, rooms with doors and corridors (test.core.hard_maps), every
    example reachable: the path is legal by the independent move rule and costs at least
    scipy's optimum."""
    count = Count()

    def check(pick, cut, problem):
        free, start, goal, _cost = problem
        seed, variant = pick.integer(0, 2**31), pick.choice(["ehaco", "traditional"])
        kw = dict(seed=seed, ants=3, iterations=4, allow_corner_cutting=cut)
        params = ColonyParams.traditional(**kw) if variant == "traditional" else ColonyParams(**kw)
        r = plan(free, start, goal, params)
        opt = optimal_cost(free, start, goal, cut)
        assert math.isfinite(opt)
        if variant == "ehaco":
            assert r.success, "backtracking ants always reach a reachable goal"
        if r.success:
            assert grid_path_problem(free, r.path, start, goal, cut) is None
            assert r.cost == pytest.approx(grid_path_cost(r.path), rel=1e-12)
            assert r.cost >= opt - 1e-9
            count.add()
            count.add("above the optimum" if r.cost > opt + 1e-9 else "optimal")

    check_seeded(check, 200, seed=1, cut=None)  # fixed examples: the counts below are fixed
    count.require("checked", 150)
    count.require("above the optimum", 20)
    count.require("optimal", 20)


@SETTINGS
@given(problems(), st.integers(0, 2**31), st.booleans())
def test_shortcut_never_lengthens_and_stays_legal(problem, seed, cut):
    free, start, goal = problem
    assume(math.isfinite(optimal_cost(free, start, goal, cut)))
    raw = plan(
        free,
        start,
        goal,
        ColonyParams(
            seed=seed,
            ants=1,
            iterations=1,
            merging=False,
            geometric=False,
            allow_corner_cutting=cut,
        ),
    )
    grid = PreparedGrid(free, cut)
    w = free.shape[1]
    wp = w + 2
    idx = np.array([grid.index(tuple(c)) for c in raw.path], dtype=np.int32)

    def shortened(path: np.ndarray, b: int) -> np.ndarray:
        # the kernels' tabu stamps: the i-th path cell of an ant with base b holds b + i
        stamp = np.zeros(grid.cells, dtype=np.int32)
        stamp[path] = b + np.arange(len(path))
        out = np.empty(len(path), dtype=np.int32)
        return out[: shortcut(grid.grid, path, len(path), stamp, b, out, 0)]

    out = shortened(idx, 5)
    m = len(out)
    cells = np.stack([out // wp - 1, out % wp - 1], axis=1)
    assert path_problem(free, cells, start, goal, cut) is None
    assert grid_path_problem(free, cells, start, goal, cut) is None
    assert grid_path_cost(cells) <= grid_path_cost(raw.path) + 1e-9
    again = len(shortened(out.copy(), 1))
    assert again == m, "one pass is a fixed point"


def test_default_ehaco_finds_the_optimum_on_small_random_maps():
    rng = np.random.default_rng(7)
    hits = total = 0
    while total < 30:
        free = rng.random((15, 15)) > 0.25
        free[0, 0] = free[14, 14] = True
        opt = optimal_cost(free, (0, 0), (14, 14))
        if math.isinf(opt):
            continue
        total += 1
        r = plan(free, (0, 0), (14, 14), ColonyParams(seed=total))
        assert r.cost >= opt - 1e-9
        hits += abs(r.cost - opt) < 1e-6
    assert hits >= 27, f"optimum reached on {hits}/30 maps"
