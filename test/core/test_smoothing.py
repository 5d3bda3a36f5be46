"""Line of sight, any-angle smoothing and resampling (ehaco_ros.core.smoothing)."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from ehaco_lab.testing.geometry import segment_clear
from ehaco_ros.core import ColonyParams, plan, reachable
from ehaco_ros.core.grid import cell_path_length, path_problem
from ehaco_ros.core.smoothing import (
    line_of_sight,
    polyline_length,
    resample,
    smooth_path,
)


def touches(a: tuple[int, int], b: tuple[int, int], cell: tuple[int, int]) -> bool:
    """Reference: does the closed segment between centres a, b meet the closed square of cell?

    Exact Liang-Barsky clipping with fractions; cell (r, c) is [r-1/2, r+1/2] x [c-1/2, c+1/2].
    """
    half = Fraction(1, 2)
    p0 = (Fraction(a[0]), Fraction(a[1]))
    d = (Fraction(b[0] - a[0]), Fraction(b[1] - a[1]))
    t0, t1 = Fraction(0), Fraction(1)
    for axis in (0, 1):
        lo, hi = cell[axis] - half, cell[axis] + half
        if d[axis] == 0:
            if not (lo <= p0[axis] <= hi):
                return False
            continue
        ta = (lo - p0[axis]) / d[axis]
        tb = (hi - p0[axis]) / d[axis]
        if ta > tb:
            ta, tb = tb, ta
        t0, t1 = max(t0, ta), min(t1, tb)
        if t0 > t1:
            return False
    return True


def reference_los(free: np.ndarray, a: tuple[int, int], b: tuple[int, int]) -> bool:
    h, w = free.shape
    for r in range(min(a[0], b[0]), max(a[0], b[0]) + 1):
        for c in range(min(a[1], b[1]), max(a[1], b[1]) + 1):
            if touches(a, b, (r, c)) and not free[r, c]:
                return False
    return bool(free[a] and free[b])


grids = st.integers(2, 9).flatmap(
    lambda h: st.integers(2, 9).flatmap(
        lambda w: st.tuples(
            st.lists(st.booleans(), min_size=h * w, max_size=h * w).map(
                lambda v: np.array(v, dtype=bool).reshape(h, w)
            ),
            st.tuples(st.integers(0, h - 1), st.integers(0, w - 1)),
            st.tuples(st.integers(0, h - 1), st.integers(0, w - 1)),
        )
    )
)


@settings(max_examples=400, deadline=None)
@given(grids)
def test_line_of_sight_matches_exact_supercover(case):
    free, a, b = case
    assert line_of_sight(free, a, b) == reference_los(free, a, b)
    assert line_of_sight(free, a, b) == line_of_sight(free, b, a)


def test_line_of_sight_needs_both_cells_at_a_corner():
    free = np.ones((2, 2), dtype=bool)
    assert line_of_sight(free, (0, 0), (1, 1))
    free[0, 1] = False  # the diagonal only grazes this cell at the shared corner
    assert not line_of_sight(free, (0, 0), (1, 1))
    free[0, 1] = True
    free[1, 0] = False
    assert not line_of_sight(free, (0, 0), (1, 1))


def test_line_of_sight_grazing_cells_on_a_steep_line():
    # (0,0) -> (2,1) is (r, c) = (2t, t): it crosses row edge 0.5 at c = 0.25, column
    # edge 0.5 at r = 1, row edge 1.5 at c = 0.75, so it touches (0,0), (1,0), (1,1),
    # (2,1) and neither (0,1) nor (2,0).
    free = np.ones((3, 2), dtype=bool)
    free[0, 1] = False
    free[2, 0] = False
    assert line_of_sight(free, (0, 0), (2, 1))
    free[1, 1] = False
    assert not line_of_sight(free, (0, 0), (2, 1))


def test_line_of_sight_off_map_or_blocked_ends():
    free = np.ones((3, 3), dtype=bool)
    assert not line_of_sight(free, (0, 0), (3, 0))
    assert not line_of_sight(free, (-1, 0), (2, 2))
    free[2, 2] = False
    assert not line_of_sight(free, (0, 0), (2, 2))
    assert line_of_sight(free, (1, 1), (1, 1))


def maze() -> np.ndarray:
    free = np.ones((30, 40), dtype=bool)
    free[5:25, 10] = False
    free[0:20, 20] = False
    free[10:30, 30] = False
    free[12, 12:18] = False
    return free


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_smooth_path_is_shorter_and_line_of_sight(seed):
    free = maze()
    r = plan(free, (0, 0), (29, 39), ColonyParams(seed=seed, iterations=10))
    assert r.success
    sm = smooth_path(free, r.path)
    assert tuple(sm[0]) == tuple(r.path[0]) and tuple(sm[-1]) == tuple(r.path[-1])
    assert polyline_length(sm) <= cell_path_length(r.path) + 1e-9
    cells = sm.astype(np.int64)
    for a, b in zip(cells[:-1], cells[1:], strict=True):
        assert line_of_sight(free, tuple(a), tuple(b))
    # an any-angle path on this maze is strictly shorter than the 8-connected one
    assert polyline_length(sm) < cell_path_length(r.path) - 1e-6


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**31 - 1), st.floats(0.05, 0.4))
def test_smooth_random_grid_invariants(seed, density):
    rng = np.random.default_rng(seed)
    free = rng.random((16, 16)) >= density
    free[0, 0] = free[15, 15] = True
    assume(bool(reachable(free, (0, 0))[15, 15]))
    r = plan(free, (0, 0), (15, 15), ColonyParams(seed=seed % 1000, iterations=3, ants=4))
    assert r.success
    assert path_problem(free, r.path, (0, 0), (15, 15)) is None
    sm = smooth_path(free, r.path)
    assert polyline_length(sm) <= cell_path_length(r.path) + 1e-9
    cells = sm.astype(np.int64)
    # every vertex is a cell of the input path, in order
    idx = [int(np.flatnonzero((r.path == c).all(axis=1))[0]) for c in cells]
    assert idx == sorted(idx) and idx[0] == 0 and idx[-1] == len(r.path) - 1
    for a, b in zip(cells[:-1], cells[1:], strict=True):
        assert segment_clear(free, a, b)  # the independent supercover
    dense = resample(sm, 1.0)
    steps = np.hypot(*np.diff(dense, axis=0).T)
    assert (steps <= 1.0 + 1e-9).all()
    for p in dense:  # every resampled point lies in a free cell
        assert free[int(np.floor(p[0] + 0.5)), int(np.floor(p[1] + 0.5))]


def test_smooth_keeps_short_paths_and_corner_cut_steps():
    free = np.ones((3, 3), dtype=bool)
    assert smooth_path(free, np.array([[0, 0]])).shape == (1, 2)
    assert smooth_path(free, np.empty((0, 2))).shape == (0, 2)
    free[0, 1] = free[1, 0] = False  # (0,0)->(1,1) squeezes between two blocked cells
    p = np.array([[0, 0], [1, 1], [2, 2]])
    sm = smooth_path(free, p)
    assert sm.tolist() == [[0, 0], [1, 1], [2, 2]]


def test_resample_spacing_and_vertices():
    pts = np.array([[0.0, 0.0], [0.0, 3.0], [4.0, 3.0], [4.0, 3.0]])
    out = resample(pts, 1.0)
    assert out[0].tolist() == [0.0, 0.0] and out[-1].tolist() == [4.0, 3.0]
    assert [0.0, 3.0] in out.tolist()  # the corner survives
    assert len(out) == 1 + 3 + 4
    out = resample(pts, 0.7)
    assert (np.hypot(*np.diff(out, axis=0).T) <= 0.7 + 1e-9).all()
    assert resample(pts[:1], 1.0).shape == (1, 2)
    with pytest.raises(ValueError):
        resample(pts, 0.0)
    with pytest.raises(ValueError):
        resample(pts, float("nan"))


def _walked_and_boxed(free, path, cost, cost_weight):
    """The kept vertices with every segment walked, and with the clear-box test (over the
    path's bounding box, and over the whole map as `clear_table` builds it once a map)."""
    from ehaco_ros.core import smoothing as S

    f = np.ascontiguousarray(free, dtype=np.bool_)
    c, w100 = S._cost_args(cost, cost_weight, f.shape)
    p = np.ascontiguousarray(path, dtype=np.int64)
    lo, hi = p.min(axis=0), p.max(axis=0)
    table = S._clear_blocks(f, c, w100 > 0.0, lo[0], lo[1], hi[0], hi[1])
    none = np.zeros((1, 1), dtype=np.int32)
    boxed = S._smooth_indices(f, p, c, w100, table, int(lo[0]), int(lo[1]))
    mapped = S._smooth_indices(f, p, c, w100, S.clear_table(f, cost, cost_weight), 0, 0)
    assert np.array_equal(boxed, mapped), "the map's table keeps what the box's keeps"
    return S._smooth_indices(f, p, c, w100, none, 0, 0), boxed


def _grid_walk(rng, steps: int, moves) -> np.ndarray:
    """A path of `steps` moves drawn from `moves`, from (1, 1)."""
    pts = [(1, 1)]
    for k in rng.integers(0, len(moves), steps):
        pts.append((pts[-1][0] + moves[k][0], pts[-1][1] + moves[k][1]))
    return np.array(pts, dtype=np.int64)


@settings(max_examples=80, deadline=None)
@given(st.integers(0, 2**31 - 1), st.sampled_from([0.0, 2.0]))
def test_the_clear_box_test_keeps_the_vertices_that_walking_every_segment_keeps(seed, weight):
    """Mixed walks, straight runs (where the integral equals the path's cost up to
    rounding) and plans, among scattered obstacles and costly cells."""
    rng = np.random.default_rng(seed)
    kind = seed % 3
    if kind == 2:
        free = rng.random((60, 60)) > 0.08
        free[0, 0] = free[59, 59] = True
        if not reachable(free, (0, 0))[59, 59]:
            return
        path = plan(free, (0, 0), (59, 59), ColonyParams(seed=seed % 100, iterations=2)).path
        cost = (rng.random(free.shape) < 0.05) * rng.integers(1, 99, free.shape)
    else:
        moves = [(1, 1)] if kind == 0 else [(1, 0), (0, 1), (1, 1)]
        path = _grid_walk(rng, int(rng.integers(50, 400)), moves)
        h, w = path.max(axis=0) + 2
        free = rng.random((h, w)) > 0.002
        cost = (rng.random((h, w)) < 0.002) * rng.integers(1, 99, (h, w))
        free[path[:, 0], path[:, 1]] = True
    walked, boxed = _walked_and_boxed(free, path, cost.astype(np.uint8), weight)
    assert np.array_equal(walked, boxed)


def test_a_long_straight_segment_is_decided_by_its_box():
    """A 3000-cell path across an open map: one segment, kept as the walk keeps it."""
    free = np.ones((1200, 3100), dtype=bool)
    path = np.array([(100 + i // 3, 50 + i) for i in range(3000)], dtype=np.int64)
    walked, boxed = _walked_and_boxed(free, path, np.zeros(free.shape, np.uint8), 2.0)
    assert np.array_equal(walked, boxed) and list(boxed) == [0, 2999]
