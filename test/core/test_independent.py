"""The smoothing and the line of sight against an independent geometry
(ehaco_lab.testing.geometry: Liang-Barsky clipping of each segment against each cell's
square, numpy only), on hard maps (test.core.hard_maps)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ehaco_lab.testing.geometry import (
    grid_path_cost,
    grid_path_problem,
    line_integral,
    segment_clear,
    segment_pieces,
)
from ehaco_ros.core import ColonyParams, plan
from ehaco_ros.core.smoothing import line_of_sight, polyline_cost, smooth_path
from test.core.hard_maps import Count, check_seeded

SETTINGS = dict(
    deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much]
)


def test_the_oracle_by_hand():
    """A diagonal move passes exactly through the corner: it meets the two side cells
    (length 0) and runs half in each end cell."""
    cells, lengths = segment_pieces((0, 0), (1, 1))
    got = {tuple(c): round(v, 12) for c, v in zip(cells.tolist(), lengths, strict=True)}
    half = round(math.sqrt(2) / 2, 12)
    assert got == {(0, 0): half, (1, 1): half, (0, 1): 0.0, (1, 0): 0.0}
    free = np.ones((3, 3), dtype=bool)
    free[0, 1] = False
    assert not segment_clear(free, (0, 0), (1, 1)), "grazing a blocked corner"
    assert segment_clear(free, (1, 0), (2, 1))
    # (0, 0) -> (2, 1) crosses the edge between (1, 0) and (1, 1) at its midpoint
    cells, lengths = segment_pieces((0, 0), (2, 1))
    assert {tuple(c) for c in cells[lengths > 0].tolist()} == {(0, 0), (1, 0), (1, 1), (2, 1)}
    cost = np.zeros((3, 3), dtype=np.uint8)
    cost[1, 1] = 50
    # the piece in (1, 1): rows 1..1.5 of the line c = r / 2, a quarter of its length
    assert line_integral([(0, 0), (2, 1)], cost, 2.0) == pytest.approx(math.hypot(2, 1) * 1.25)


@settings(max_examples=300, **SETTINGS)
@given(
    st.integers(0, 2**32 - 1),
    st.sampled_from([0.5, 2.0, 7.5, 37.5]),
    st.booleans(),
)
def test_polyline_cost_is_the_independent_line_integral(seed, weight, centres):
    """Segments between random points (or cell centres) of a 12 x 15 map of random costs:
    the planner's integral equals the clipped one to 1e-9 relative."""
    rng = np.random.default_rng(seed)
    cost = rng.integers(0, 100, (12, 15)).astype(np.uint8)
    pts = rng.uniform((0, 0), (11, 14), (rng.integers(2, 6), 2))
    if centres:
        pts = np.round(pts)
    else:
        pts += rng.uniform(-0.49, 0.49, pts.shape)
        pts = np.clip(pts, -0.49, (11.49, 14.49))
    want = line_integral(pts, cost, weight)
    assert polyline_cost(pts, cost, weight) == pytest.approx(want, rel=1e-9, abs=1e-12)


def test_line_of_sight_is_the_independent_supercover():
    """Every pair of cells on random dense maps, exact corner passes included: the
    planner's line of sight is clear exactly where every touched cell is free."""
    rng = np.random.default_rng(11)
    disagree, blocked = [], 0
    for _ in range(3):
        free = rng.random((8, 10)) > 0.25
        cells = [tuple(c) for c in np.argwhere(free).tolist()]
        for i, a in enumerate(cells):
            for b in cells[i + 1 :]:
                want = segment_clear(free, a, b)
                blocked += not want
                if line_of_sight(free, a, b) != want:
                    disagree.append((a, b, want))
    assert not disagree, f"{len(disagree)} pairs differ, e.g. {disagree[:3]}"
    assert blocked > 500  # the maps block many segments


def test_smoothing_never_raises_the_independent_cost_and_stays_in_free_cells():
    """On hard maps with varied costs: each smoothed segment touches only free cells (no
    corner clipped), its vertices are cells of the grid path, and the smoothed path's
    clipped line integral is at most the grid path's cost (the grid path's validity and
    cost also from the independent geometry)."""
    count = Count()

    def check(pick, _cut, problem):
        free, start, goal, cost = problem
        weight = pick.choice([0.0, 1.0, 2.0, 10.0])
        params = ColonyParams.geodesic(
            seed=pick.integer(0, 99), ants=4, iterations=4, cost_weight=weight
        )
        r = plan(free, start, goal, params, cost=cost)
        assert r.success
        assert grid_path_problem(free, r.path, start, goal) is None
        w = weight if cost is not None else 0.0
        grid_cost = grid_path_cost(r.path, cost, w)
        assert r.cost == pytest.approx(grid_cost, rel=1e-9)
        pts = smooth_path(free, r.path, cost, w)
        assert tuple(pts[0]) == start and tuple(pts[-1]) == goal
        on_path = {tuple(c) for c in r.path.tolist()}
        assert all(tuple(int(v) for v in p) in on_path for p in pts)
        for a, b in zip(pts[:-1], pts[1:], strict=True):
            assert segment_clear(free, a, b), f"segment {a}->{b} touches a blocked cell"
        smoothed = line_integral(pts, cost, w)
        assert smoothed <= grid_cost * (1 + 1e-9), "the smoothing raised the cost"
        if cost is not None and w > 0:
            top = int(cost[tuple(r.path.T)].max())
            for a, b in zip(pts[:-1], pts[1:], strict=True):
                cells, pieces = segment_pieces(a, b)
                inside = cells[pieces > 0]
                assert cost[inside[:, 0], inside[:, 1]].max() <= top
            count.add("weighted")
        count.add()
        if len(pts) < len(r.path) and smoothed < grid_cost - 1e-6:
            count.add("shortened")

    check_seeded(check, 250, seed=1, min_sep=5)  # fixed examples: the counts below are fixed
    count.require("weighted", 50)
    count.require("shortened", 100)
