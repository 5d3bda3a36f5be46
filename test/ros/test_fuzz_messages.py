"""Property-based fuzzing of the message side: the converters, the node's grid helpers
and its parameters.

Inputs are random and hostile: NaN, infinities, huge and negative numbers,
zero-size and mis-sized maps, random bytes for cells, any parameter value rclpy
lets through. The properties:

* the only exceptions are the documented input errors (`InputError`,
  `core.ParamError`), each with a one-line message;
* whatever is returned is consistent: a converted map has the declared shape
  and cell values, a pose is finite with a unit quaternion, a world point
  maps back to its cell, and accepted parameters arrive unchanged in Settings.

No ROS middleware runs here (only the message classes), but the message packages
must be installed; the core's fuzz tests are test/core/test_fuzz.py.
`FUZZ_EXAMPLES` scales the number of examples (default 1).
"""

from __future__ import annotations

import array
import math
import warnings

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from ehaco_ros.core import InputError, ParamError
from test.fuzzing import fuzz, hostile, one_line

pytest.importorskip("nav_msgs.msg", reason="the ROS message packages are not installed")
from geometry_msgs.msg import Pose, Quaternion  # noqa: E402
from nav_msgs.msg import OccupancyGrid  # noqa: E402

from ehaco_ros.mapgrid import MapGrid  # noqa: E402
from ehaco_ros.ros import convert  # noqa: E402
from ehaco_ros.ros.parameters import PARAMETERS, Settings  # noqa: E402

# --- strategies ---------------------------------------------------------------------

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


# --- the node's parameters ---------------------------------------------------------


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
    """What rclpy lets through (types and ranges) either builds Settings that hold exactly
    the values given, or is a ParamError."""
    values = {s.name: s.default for s in PARAMETERS}
    for s in data.draw(st.lists(st.sampled_from(PARAMETERS), max_size=8)):
        if not s.read_only and s.name != "map_yaml":
            values[s.name] = _param_value(s, data.draw)
    try:
        got = Settings.from_values(values)
    except ParamError as e:
        one_line(e)
        return
    for s in PARAMETERS:
        v = values[s.name]
        if s.choices:
            assert v in s.choices, f"accepted {s.name}={v!r}"
        if s.read_only:
            continue  # read at start-up only, not part of Settings
        if s.colony:
            have = getattr(got.colony, s.name)
            if s.name == "seed":  # a negative seed means a random one
                v = None if v < 0 else v
        else:
            have = getattr(got, s.name)
        assert have == v and type(have) is type(v), (s.name, have, v)
