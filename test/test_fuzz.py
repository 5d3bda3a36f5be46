"""Property-based fuzzing (issue #5): the message converters, the node's grid helpers, the core.

Inputs are random and hostile: NaN, infinities, huge and negative numbers,
zero-size and mis-sized maps, random bytes for cells, start/goal cells off the
map or blocked, invalid colony parameters. The properties:

* the only exceptions are the documented input errors (`InputError`,
  `core.InputError` / `core.ParamError`), each with a one-line message;
* whatever is returned is consistent: a converted map has the declared shape
  and cell values, a pose is finite with a unit quaternion, a world point
  maps back to its cell, and every path the core returns is a valid
  start -> goal path (`core.grid.path_problem`), whose any-angle smoothing
  stays in free space.

No ROS middleware runs here (only the message classes), so this runs in CI
with the unit tests. `FUZZ_EXAMPLES` scales the number of examples (default 1).
"""

from __future__ import annotations

import array
import math
import os
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ehaco_ros.core import ColonyParams, InputError, ParamError, plan, reachable, smoothing
from ehaco_ros.core.grid import _inflate_offsets, disc_offsets, inflate, path_cost, path_problem
from ehaco_ros.core.params import ALGORITHMS, HEURISTICS

pytest.importorskip("nav_msgs.msg", reason="the ROS message packages are not installed")
from geometry_msgs.msg import Pose, Quaternion  # noqa: E402
from nav_msgs.msg import OccupancyGrid  # noqa: E402

from ehaco_ros.mapgrid import MapGrid  # noqa: E402
from ehaco_ros.pipeline import disc_mask  # noqa: E402
from ehaco_ros.ros import convert  # noqa: E402
from ehaco_ros.ros.node import PARAMETERS, Settings  # noqa: E402

SCALE = float(os.environ.get("FUZZ_EXAMPLES", "1"))


def fuzz(n: int):
    """Hypothesis settings: n examples (times FUZZ_EXAMPLES), no deadline (numba, load)."""
    return settings(
        max_examples=max(1, int(n * SCALE)),
        deadline=None,
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
    )


# --- strategies ---------------------------------------------------------------------

hostile = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -0.0, 1e-300, 5e-324, -1e-9, 1.7e308, -1.7e308, 3.4e38]),
)
metres = st.one_of(st.floats(-100.0, 100.0), st.sampled_from([1e6, -3e8, 1e12, 1e15]), hostile)
float32 = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True, width=32),
    st.sampled_from([0.0, -0.1, 1e-30, 1e-5, 0.05, 0.1, 3.4e38]),
)
quaternions = st.one_of(
    st.tuples(hostile, hostile, hostile, hostile),
    st.tuples(st.just(0.0), st.just(0.0), st.floats(-1, 1), st.floats(-1, 1)),
)


@st.composite
def occupancy_grids(draw) -> tuple[OccupancyGrid, int]:
    """A random OccupancyGrid (often malformed) and the length of the data it carries."""
    w = draw(st.one_of(st.integers(0, 12), st.sampled_from([20_000, 2**31, 2**32 - 1])))
    h = draw(st.one_of(st.integers(0, 12), st.sampled_from([20_000, 2**32 - 1])))
    exact = w * h <= 144 and draw(st.booleans() | st.just(True))
    n = w * h if exact else draw(st.integers(0, 150))
    data = draw(st.lists(st.integers(-128, 127), min_size=n, max_size=n))
    m = OccupancyGrid()
    m.header.frame_id = draw(st.sampled_from(["map", "/map", "", "odom"]))
    m.info.width, m.info.height = w, h
    m.info.resolution = draw(float32)
    o = m.info.origin
    o.position.x, o.position.y = draw(metres), draw(metres)
    o.position.z = draw(st.one_of(st.just(0.0), hostile))
    q = draw(st.one_of(st.just((0.0, 0.0, 0.0, 1.0)), quaternions))
    o.orientation.x, o.orientation.y, o.orientation.z, o.orientation.w = q
    # DDS delivers array.array('b'); a locally built message holds a list
    m.data = array.array("b", data) if draw(st.booleans()) else data
    return m, n


@st.composite
def valid_grids(draw) -> MapGrid:
    """A map the node accepts: small, finite, planar, any yaw; cell values any int8."""
    h, w = draw(st.integers(1, 10)), draw(st.integers(1, 10))
    values = draw(st.lists(st.integers(-128, 127), min_size=h * w, max_size=h * w))
    m = OccupancyGrid()
    m.header.frame_id = "map"
    m.info.width, m.info.height = w, h
    m.info.resolution = draw(st.sampled_from([1e-4, 0.01, 0.05, 0.1, 0.25, 1.0, 10.0]))
    m.info.origin.position.x = draw(st.floats(-1e4, 1e4))
    m.info.origin.position.y = draw(st.floats(-1e4, 1e4))
    yaw = draw(st.floats(-math.pi, math.pi))
    m.info.origin.orientation = convert.quaternion_from_yaw(yaw)
    m.data = values
    return convert.grid_from_msg(m)


# --- message converters -------------------------------------------------------------


def one_line(e: Exception) -> None:
    assert str(e) and "\n" not in str(e), repr(e)


@fuzz(400)
@given(occupancy_grids())
def test_any_occupancy_grid_converts_exactly_or_is_refused(arg) -> None:
    m, n = arg
    try:
        g = convert.grid_from_msg(m)
    except InputError as e:
        one_line(e)
        return
    w, h = m.info.width, m.info.height
    assert n == w * h > 0
    assert g.shape == (h, w)
    assert np.array_equal(g.values.ravel(), np.array(list(m.data), dtype=np.int8))
    assert g.resolution == float(np.float32(m.info.resolution)) and g.resolution > 0
    assert math.isfinite(g.resolution)
    assert all(math.isfinite(v) for v in (g.origin_x, g.origin_y, g.origin_yaw))
    assert -math.pi <= g.origin_yaw <= math.pi
    assert g.frame_id == m.header.frame_id
    # the node's own output message converts back to the same map
    back = convert.grid_from_msg(convert.grid_to_msg(g, None))
    assert back.same_map(g)
    # every cell centre converts back to its cell (the poses of a published path)
    rc = np.argwhere(np.ones(g.shape, dtype=bool))
    for (r, c), (x, y) in zip(rc, g.cells_to_world(rc), strict=True):
        assert g.world_to_cell(x, y) == (r, c), (m.info.origin.position, g.resolution)


@fuzz(400)
@given(st.tuples(hostile, hostile, hostile), quaternions, st.sampled_from(["map", "", "odom"]))
def test_any_pose_converts_to_a_finite_planar_pose_or_is_refused(pos, quat, frame) -> None:
    p = Pose()
    p.position.x, p.position.y, p.position.z = pos
    p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w = quat
    try:
        q = convert.pose2d(p, frame, "goal")
    except InputError as e:
        one_line(e)
        assert "goal" in str(e)
        return
    assert all(math.isfinite(v) for v in (q.x, q.y, q.yaw)) and q.frame_id == frame
    o = q.orientation
    assert math.sqrt(o.x**2 + o.y**2 + o.z**2 + o.w**2) == pytest.approx(1.0, abs=1e-12)
    assert q.yaw == pytest.approx(convert.yaw_from_quaternion(o), abs=1e-12)


@fuzz(200)
@given(quaternions)
def test_normalized_gives_a_unit_quaternion_or_refuses(quat) -> None:
    try:
        q = convert.normalized(Quaternion(x=quat[0], y=quat[1], z=quat[2], w=quat[3]), "q")
    except InputError as e:
        one_line(e)
        return
    assert math.sqrt(q.x**2 + q.y**2 + q.z**2 + q.w**2) == pytest.approx(1.0, abs=1e-12)


@fuzz(300)
@given(valid_grids(), st.tuples(hostile, hostile), st.integers(-3, 12), st.integers(-3, 12))
def test_world_to_cell_never_raises_and_cell_centres_map_back(g, xy, row, col) -> None:
    cell = g.world_to_cell(*xy)  # any float, NaN and overflow included
    assert all(isinstance(v, int) for v in cell)
    # the centre of any cell (also off the map) maps back to that cell
    (x, y) = g.cells_to_world(np.array([[row, col]], dtype=float))[0]
    assert g.world_to_cell(x, y) == (row, col)
    # a point a little inside a cell's corner is still in that cell
    r = g.resolution
    lx, ly = (col + 0.01) * r, (row + 0.99) * r
    c, s = math.cos(g.origin_yaw), math.sin(g.origin_yaw)
    assert g.world_to_cell(g.origin_x + c * lx - s * ly, g.origin_y + s * lx + c * ly) == (
        row,
        col,
    )


@fuzz(200)
@given(
    valid_grids(),
    st.lists(st.tuples(st.floats(-2, 12), st.floats(-2, 12)), max_size=12),
    st.one_of(st.none(), st.floats(-math.pi, math.pi)),
)
def test_path_msg_keeps_every_point_and_the_goal_orientation(g, points, goal_yaw) -> None:
    q = None if goal_yaw is None else convert.quaternion_from_yaw(goal_yaw)
    msg = convert.path_msg(g, np.array(points, dtype=float).reshape(-1, 2), q, None)
    assert len(msg.poses) == len(points) and msg.header.frame_id == g.frame_id
    xy = g.cells_to_world(np.array(points, dtype=float).reshape(-1, 2))
    for p, (x, y) in zip(msg.poses, xy, strict=True):
        assert (p.pose.position.x, p.pose.position.y) == pytest.approx((x, y), abs=1e-9)
        o = p.pose.orientation
        assert math.sqrt(o.x**2 + o.y**2 + o.z**2 + o.w**2) == pytest.approx(1.0)
    if points and q is not None:
        assert msg.poses[-1].pose.orientation == q
    length = convert.path_length_m(msg)
    assert math.isfinite(length) and length >= 0


@fuzz(200)
@given(
    st.integers(1, 8),
    st.integers(1, 8),
    st.data(),
)
def test_pheromone_values_are_0_to_100_and_0_off_the_free_cells(h, w, data) -> None:
    tau = np.array(data.draw(st.lists(hostile, min_size=h * w, max_size=h * w))).reshape(h, w)
    free = np.array(data.draw(st.lists(st.booleans(), min_size=h * w, max_size=h * w)))
    free = free.reshape(h, w)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # overflow / NaN casts are bugs here, not noise
        v = convert.pheromone_values(tau, free)
    assert v.dtype == np.int8 and v.shape == (h, w)
    assert v.min() >= 0 and v.max() <= 100
    assert (v[~free] == 0).all()


@fuzz(100)
@given(st.text(max_size=6), st.text(max_size=6))
def test_frames_compare_without_raising(a, b) -> None:
    assert convert.same_frame(a, b) == convert.same_frame(b, a)
    problem = convert.frame_problem(a, b, "goal")
    assert problem is None or (a in problem and b in problem)
    assert (problem is None) == (a == "" or convert.same_frame(a, b))
    assert convert.frame_problem(b, b, "goal") is None


# --- grid helpers (issue #5 fix: large inflation discs) ------------------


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


def _param_value(spec, draw):
    if spec.choices:
        return draw(st.sampled_from([*spec.choices, "nope"]))
    d = spec.default
    if isinstance(d, bool):
        return draw(st.booleans())
    if isinstance(d, int):
        return draw(st.integers(int(spec.lo), int(min(spec.hi, 10**7))))
    if isinstance(d, float):
        lo, hi = spec.lo, spec.hi
        return draw(st.one_of(st.floats(lo, hi), st.sampled_from([lo, hi])))
    return d


@fuzz(300)
@given(st.data())
def test_settings_from_any_in_range_parameters_or_a_param_error(data) -> None:
    """What rclpy lets through (types and ranges) either builds Settings or is a ParamError."""
    values = {s.name: s.default for s in PARAMETERS}
    for s in data.draw(st.lists(st.sampled_from(PARAMETERS), max_size=8)):
        if not s.read_only and s.name != "map_yaml":
            values[s.name] = _param_value(s, data.draw)
    try:
        Settings.from_values(values)
    except ParamError as e:
        one_line(e)


# --- the core -----------------------------------------------------------------------


@st.composite
def colony_params(draw) -> ColonyParams:
    """Small, mostly valid colony parameters; sometimes one invalid value."""
    kw = dict(
        algorithm=draw(st.sampled_from(ALGORITHMS)),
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
        assert r.cost == pytest.approx(path_cost(r.path))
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
