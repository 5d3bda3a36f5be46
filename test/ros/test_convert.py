"""Message <-> grid conversions, outcome codes and the parameter table (no DDS needed)."""

from __future__ import annotations

import array
import dataclasses
import math

import numpy as np
import pytest
import yaml
from geometry_msgs.msg import Pose, Quaternion
from hypothesis import given, settings
from hypothesis import strategies as st

from ehaco_lab.testing.dds import REPO, GridMap, angle_diff, yaw_of
from ehaco_ros.core import ColonyParams
from ehaco_ros.core.params import InputError
from ehaco_ros.mapgrid import MapGrid
from ehaco_ros.outcomes import Outcome, from_label
from ehaco_ros.ros import convert
from ehaco_ros.ros.parameters import PARAMETERS, SPECS, Settings
from ehaco_ros.settings import default_values


def grid(h=4, w=6, res=0.5, origin=(1.0, -2.0, 0.0), frame="map") -> MapGrid:
    v = np.arange(h * w, dtype=np.int64).reshape(h, w) % 101
    return MapGrid(v.astype(np.int8), res, origin[0], origin[1], origin[2], frame)


# --- maps ---------------------------------------------------------------------------


def test_occupancy_grid_row_0_is_the_origin_row():
    tm = GridMap(np.array([[0, 100, -1], [50, 0, 0]], dtype=np.int8), 0.5, (1.0, 2.0, 0.0))
    g = convert.grid_from_msg(tm.msg())
    assert g.values.tolist() == [[0, 100, -1], [50, 0, 0]]
    assert (g.height, g.width, g.resolution, g.frame_id) == (2, 3, 0.5, "map")
    # cell (0, 1) (value 100) touches the origin's row: y in [2.0, 2.5), x in [1.5, 2.0)
    assert g.world_to_cell(1.75, 2.25) == (0, 1)
    assert g.cells_to_world([[0, 1]]).tolist() == [[1.75, 2.25]]
    assert g.world_to_cell(0.99, 2.25) == (0, -1)  # off the map, left
    # array.array data (what rclpy delivers) and a plain list give the same grid
    m = tm.msg()
    m.data = array.array("b", [0, 100, -1, 50, 0, 0])
    assert np.array_equal(convert.grid_from_msg(m).values, g.values)


def test_map_image_is_flipped_once():
    top_first = np.array([[100, 100], [0, -1], [0, 0]], dtype=np.int8)  # row 0 = image top
    g = convert.grid_from_image(top_first, 0.1, (0.0, 0.0, 0.0))
    assert g.values.tolist() == [[0, 0], [0, -1], [100, 100]]
    msg = convert.grid_to_msg(g, convert.grid_to_msg(g, None).header.stamp)
    assert list(msg.data) == [0, 0, 0, -1, 100, 100]
    back = convert.grid_from_msg(msg)
    assert np.array_equal(back.values, g.values)
    # resolution is float32 on the wire: a round trip rounds it once, then is stable
    assert back.resolution == pytest.approx(0.1) and back.resolution != 0.1
    assert convert.grid_from_msg(convert.grid_to_msg(back, None)).same_map(back)


@pytest.mark.parametrize(
    "mutate, words",
    [
        (lambda m: setattr(m.info, "width", 0), "empty"),
        (lambda m: setattr(m, "data", list(m.data)[:-1]), "width*height"),
        (lambda m: setattr(m.info, "resolution", 0.0), "resolution"),
        (lambda m: setattr(m.info, "resolution", float("inf")), "resolution"),
        (lambda m: setattr(m.info.origin.position, "y", float("nan")), "origin"),
        (lambda m: setattr(m.info.origin.orientation, "w", 0.0), "zero quaternion"),
        (lambda m: setattr(m.info.origin.orientation, "y", 0.3), "roll/pitch"),
    ],
)
def test_bad_maps_give_one_line_reasons(mutate, words):
    m = GridMap(np.zeros((3, 4), dtype=np.int8)).msg()
    mutate(m)
    with pytest.raises(InputError) as e:
        convert.grid_from_msg(m)
    assert words in str(e.value) and "\n" not in str(e.value)


finite = st.floats(-50, 50, allow_nan=False)


@settings(max_examples=200, deadline=None)
@given(
    st.integers(0, 39),
    st.integers(0, 59),
    st.floats(0.01, 2.0),
    finite,
    finite,
    st.floats(-math.pi, math.pi),
    st.floats(0.0, 0.999),
    st.floats(0.0, 0.999),
)
def test_world_cell_round_trip_with_yaw(row, col, res, ox, oy, yaw, fr, fc):
    g = MapGrid(np.zeros((40, 60), np.int8), res, ox, oy, yaw, "map")
    ((x, y),) = g.cells_to_world([[row, col]])
    assert g.world_to_cell(x, y) == (row, col)
    # any point strictly inside the cell maps to it
    ((x, y),) = g.cells_to_world(
        [[row - 0.5 + 0.0005 + fr * 0.999, col - 0.5 + 0.0005 + fc * 0.999]]
    )
    assert g.world_to_cell(x, y) == (row, col)
    # the cell's x axis is the origin's yaw
    (x0, y0), (x1, y1) = g.cells_to_world([[row, col], [row, col + 1]])
    assert angle_diff(math.atan2(y1 - y0, x1 - x0), yaw) < 1e-9


def test_yawed_origin_quarter_turn():
    g = grid(origin=(1.0, 2.0, math.pi / 2), res=1.0)
    # local +x (columns) is world +y, local +y (rows) is world -x
    assert g.cells_to_world([[0, 0]]) == pytest.approx(np.array([[0.5, 2.5]]))
    assert g.cells_to_world([[0, 3]]) == pytest.approx(np.array([[0.5, 5.5]]))
    assert g.cells_to_world([[2, 0]]) == pytest.approx(np.array([[-1.5, 2.5]]))
    assert g.world_to_cell(-1.5, 2.5) == (2, 0)


# --- pheromone ------------------------------------------------------------------------


def test_pheromone_scaling():
    tau = np.array([[0.5, 0.5, 2.0], [1.25, 9.0, 0.5]])
    free = np.array([[True, True, True], [True, False, True]])
    v = convert.pheromone_values(tau, free)
    assert v.dtype == np.int8
    assert v.tolist() == [[0, 0, 100], [50, 0, 0]]  # the blocked 9.0 is ignored and 0
    assert (convert.pheromone_values(np.ones((2, 2)), np.ones((2, 2), bool)) == 0).all()
    assert (convert.pheromone_values(tau, np.zeros_like(free)) == 0).all()
    g = grid(2, 3)
    m = convert.pheromone_msg(g, tau, free, None)
    assert (m.info.width, m.info.height, m.info.resolution) == (3, 2, 0.5)
    assert list(m.data) == [0, 0, 100, 50, 0, 0]


# --- poses and paths ------------------------------------------------------------------


def test_pose_validation_and_normalisation():
    p = Pose()
    p.position.x, p.position.y = 1.0, 2.0
    p.orientation = Quaternion(x=0.0, y=0.0, z=2.0, w=2.0)
    q = convert.pose2d(p, "map", "goal")
    assert (q.x, q.y) == (1.0, 2.0) and q.yaw == pytest.approx(math.pi / 2)
    assert math.hypot(q.orientation.z, q.orientation.w) == pytest.approx(1.0)
    for bad, words in (
        (dict(x=float("nan")), "position is not finite"),
        (dict(z=float("inf")), "position is not finite"),
    ):
        b = Pose()
        for k, v in bad.items():
            setattr(b.position, k, v)
        with pytest.raises(InputError, match=words):
            convert.pose2d(b, "map", "goal")
    b = Pose()
    b.orientation.w = 0.0
    with pytest.raises(InputError, match="zero quaternion"):
        convert.pose2d(b, "map", "goal")
    b.orientation.w = float("nan")
    with pytest.raises(InputError, match="not finite"):
        convert.pose2d(b, "map", "start")


def test_frames():
    assert convert.frame_problem("", "map", "goal") is None
    assert convert.frame_problem("/map", "map", "goal") is None
    assert "odom" in convert.frame_problem("odom", "map", "goal")


def test_path_poses_face_the_next_pose_and_end_with_the_goal_orientation():
    g = grid(res=0.5, origin=(0.0, 0.0, 0.0))
    goal_q = convert.quaternion_from_yaw(-1.0)
    pts = np.array([[0, 0], [0, 1], [1, 2], [1, 2], [2, 2]], dtype=float)
    path = convert.path_msg(g, pts, goal_q, None)
    assert path.header.frame_id == "map" and len(path.poses) == 5
    yaws = [yaw_of(p.pose.orientation) for p in path.poses]
    assert yaws[0] == pytest.approx(0.0)  # +col = +x
    assert yaws[1] == pytest.approx(math.pi / 4)
    assert yaws[2] == pytest.approx(math.pi / 4)  # zero-length step: previous heading
    assert yaws[3] == pytest.approx(math.pi / 2)  # +row = +y
    assert yaws[4] == pytest.approx(-1.0)
    assert (path.poses[0].pose.position.x, path.poses[0].pose.position.y) == (0.25, 0.25)
    assert convert.path_length_m(path) == pytest.approx(0.5 + 0.5 * math.sqrt(2) + 0.5)
    one = convert.path_msg(g, pts[:1], goal_q, None)
    assert len(one.poses) == 1 and yaw_of(one.poses[0].pose.orientation) == pytest.approx(-1.0)
    assert convert.path_msg(g, np.empty((0, 2)), goal_q, None).poses == []


def test_path_tangents_include_the_origin_yaw():
    g = grid(res=1.0, origin=(0.0, 0.0, 0.5))
    path = convert.path_msg(g, np.array([[0.0, 0.0], [0.0, 1.0]]), None, None)
    assert yaw_of(path.poses[0].pose.orientation) == pytest.approx(0.5)
    assert yaw_of(path.poses[1].pose.orientation) == pytest.approx(0.5)


# --- outcomes ---------------------------------------------------------------------------


def test_outcome_codes_follow_nav2():
    nav2 = {
        "NONE": 0,
        "UNKNOWN": 200,
        "START_OUTSIDE_MAP": 203,
        "GOAL_OUTSIDE_MAP": 204,
        "START_OCCUPIED": 205,
        "GOAL_OCCUPIED": 206,
        "TIMEOUT": 207,
        "NO_VALID_PATH": 208,
    }
    for name, code in nav2.items():
        assert Outcome[name] == code
    assert Outcome.GOAL_OCCUPIED.label == "GoalOccupied"
    assert Outcome.TIMEOUT.label == "PlannerTimedOut"
    assert Outcome.NO_VALID_PATH.label == "NoValidPathCouldBeFound"
    assert Outcome.START_OUTSIDE_MAP.label == "StartOutsideMapBounds"
    ours = [o for o in Outcome if o.name not in nav2]
    assert all(o >= 250 for o in ours)
    assert {o.label for o in ours} >= {"PlannerCancelled", "NoMap", "NoStart", "InvalidGoal"}
    assert all(from_label(o.label) is o for o in Outcome)
    assert len({o.label for o in Outcome}) == len(Outcome)


# --- the parameter table ------------------------------------------------------------------


def test_config_yaml_matches_the_declared_defaults():
    doc = yaml.safe_load((REPO / "config" / "planner.yaml").read_text())
    params = doc["/**"]["ros__parameters"]
    assert set(params) == set(SPECS)
    for name, value in params.items():
        d = SPECS[name].default
        assert type(value) is type(d), f"{name}: {value!r} in the YAML, default {d!r}"
        assert value == d, name


def test_defaults_are_in_range_and_valid():
    values = default_values()
    s = Settings.from_values(values)
    for spec in PARAMETERS:
        if spec.lo is not None:
            assert spec.lo <= spec.default <= spec.hi, spec.name
        if spec.choices:
            assert spec.default in spec.choices
    # the colony defaults are ColonyParams.geodesic()'s (seed -1 = None; the node has a time
    # budget, a traversal cost and the certified stop)
    core = ColonyParams.geodesic()
    for f in dataclasses.fields(ColonyParams):
        if f.name in ("seed", "time_budget", "cost_weight", "stop_at_optimum", "merge_neighbours"):
            continue
        assert getattr(s.colony, f.name) == getattr(core, f.name), f.name
    assert s.colony.seed is None and s.colony.time_budget == 2.0
    assert s.colony.cost_weight == 2.0 and core.cost_weight == 0.0
    assert s.colony.stop_at_optimum and not core.stop_at_optimum
    assert s.colony.merge_neighbours and not core.merge_neighbours
    assert s.smoothing and (s.inflation_radius, s.cost_scaling_factor) == (0.55, 3.0)
    assert {f.name for f in dataclasses.fields(ColonyParams)} <= set(SPECS)


@pytest.mark.parametrize(
    "name, value", [("rho", 1.0), ("q", 0.0), ("algorithm", "x"), ("epsilon", 0.0)]
)
def test_settings_refuse_bad_values(name, value):
    values = default_values()
    values[name] = value
    with pytest.raises(ValueError, match=name):
        Settings.from_values(values)


# --- fuzz: any message is either converted or refused with a one-line InputError ---------

weird = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True, width=32), st.sampled_from([0.0, -0.0, 1e-30])
)


@settings(max_examples=300, deadline=None)
@given(
    st.integers(0, 6),
    st.integers(0, 6),
    st.integers(0, 40),
    weird,
    st.tuples(weird, weird, weird),
    st.tuples(weird, weird, weird, weird),
    st.integers(-128, 127),
)
def test_any_occupancy_grid_converts_or_is_refused(w, h, n, res, pos, quat, fill):
    from nav_msgs.msg import OccupancyGrid

    m = OccupancyGrid()
    m.info.width, m.info.height, m.info.resolution = w, h, res
    m.info.origin.position.x, m.info.origin.position.y, m.info.origin.position.z = pos
    o = m.info.origin.orientation
    o.x, o.y, o.z, o.w = quat
    m.data = [fill] * n
    try:
        g = convert.grid_from_msg(m)
    except InputError as e:
        assert str(e) and "\n" not in str(e)
        return
    assert g.shape == (h, w) and g.resolution > 0 and math.isfinite(g.resolution)
    assert math.isfinite(g.origin_x + g.origin_y + g.origin_yaw)


@settings(max_examples=300, deadline=None)
@given(st.tuples(weird, weird, weird), st.tuples(weird, weird, weird, weird))
def test_any_pose_converts_or_is_refused(pos, quat):
    p = Pose()
    p.position.x, p.position.y, p.position.z = pos
    p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w = quat
    try:
        q = convert.pose2d(p, "map", "goal")
    except InputError as e:
        assert str(e) and "\n" not in str(e)
        return
    assert math.isfinite(q.x + q.y + q.yaw)
    n = math.sqrt(
        sum(v * v for v in (q.orientation.x, q.orientation.y, q.orientation.z, q.orientation.w))
    )
    assert n == pytest.approx(1.0)


def test_huge_coordinates_map_off_the_map():
    g = grid(res=1e-3, origin=(-1e308, 1e308, 0.7))
    assert not g.contains(g.world_to_cell(1.7e308, -1.7e308))


def test_path_bytes_built_from_arrays_read_back_as_the_path_message():
    """convert.path_cdr: what rclpy's serializer writes for path_msg's Path (as many bytes,
    read back as that message), for frame ids of every length mod 8 and 0..6000 poses."""
    from builtin_interfaces.msg import Time
    from nav_msgs.msg import Path
    from rclpy.serialization import deserialize_message, serialize_message

    assert convert.path_serializer()
    rng = np.random.default_rng(3)
    pts = np.cumsum(rng.normal(size=(6000, 2)), axis=0)
    pts[10] = pts[9]  # a zero-length step keeps the previous yaw
    q = convert.quaternion_from_yaw(-2.0)
    for name in ("map", "odometry", "a_long_frame_id"):
        grid = MapGrid(np.zeros((8, 8), np.int8), 0.05, 1.5, -2.0, 0.7, name)
        for k in (0, 1, 3, 6000):
            stamp = Time(sec=12, nanosec=999)
            msg = convert.path_msg(grid, pts[:k], q, stamp)
            data = convert.path_cdr(grid, pts[:k], q, stamp)
            assert len(data) == len(serialize_message(msg))
            assert deserialize_message(data, Path) == msg
            out = convert.path_poses(grid, pts[:k], q, stamp, serialized=True)
            assert out.data == data and out.msg([]) == msg
            assert convert.pose_count(out) == k == convert.pose_count(msg)
            assert convert.path_length_m(out) == pytest.approx(convert.path_length_m(msg))


def test_new_poses_written_in_slots_are_the_constructed_messages():
    """convert.new_poses (direct slot writes): equal to the generated constructors' poses,
    each its own message (changing one leaves the others), read back by rclpy as the same
    Path; and a Path built fresh equals one filled into a pool of older poses."""
    from builtin_interfaces.msg import Time
    from nav_msgs.msg import Path
    from rclpy.serialization import deserialize_message, serialize_message
    from std_msgs.msg import Header

    assert convert.fast_poses()
    rng = np.random.default_rng(5)
    xy, quat = rng.normal(size=(50, 2)) * 1e3, rng.normal(size=(50, 4))
    header = Header(frame_id="odom")
    written = convert.new_poses(header, xy, quat)
    built = convert.constructed_poses(header, xy, quat)
    assert written == built
    written[3].pose.position.x = 7.0
    assert [p.pose.position.x for p in written[:3] + written[4:]] == xy[
        [*range(3), *range(4, 50)], 0
    ].tolist()
    assert len({id(p.pose) for p in written}) == 50
    msg = Path(header=header, poses=built)
    assert deserialize_message(serialize_message(Path(header=header, poses=written)), Path) != msg
    written[3].pose.position.x = float(xy[3, 0])
    assert deserialize_message(serialize_message(Path(header=header, poses=written)), Path) == msg
    grid = MapGrid(np.zeros((8, 8), np.int8), 0.05, 1.5, -2.0, 0.7, "map")
    pts, stamp = np.cumsum(rng.normal(size=(40, 2)), axis=0), Time(sec=3)
    pool = convert.path_poses(grid, pts[::-1] * 2, None, stamp).msg([]).poses[:25]
    fresh = convert.path_poses(grid, pts, None, stamp).msg()
    assert convert.path_poses(grid, pts, None, stamp).msg(pool) == fresh and len(pool) == 40


def _pheromone_reference(pheromone, free):
    """pheromone_values as a whole-array formula (the form it replaced)."""
    tau = np.asarray(pheromone, dtype=np.float64)
    free = np.asarray(free, dtype=bool) & np.isfinite(tau)
    out = np.zeros(tau.shape, dtype=np.int8)
    if not free.any():
        return out
    lo, hi = float(tau[free].min()), float(tau[free].max())
    if not hi - lo > 1e-12 * max(abs(hi), 1e-300):
        return out
    span = hi / 2 - lo / 2
    out[free] = np.clip(np.rint((tau[free] / 2 - lo / 2) / span * 100.0), 0, 100).astype(np.int8)
    return out


@settings(max_examples=60, deadline=None)
@given(
    st.integers(1, 700),
    st.integers(1, 300),
    st.integers(0, 2**31 - 1),
    st.sampled_from([1.0, 1e-310, 1e308, 1e-3]),
)
def test_pheromone_values_in_blocks_match_the_whole_array_formula(h, w, seed, scale):
    rng = np.random.default_rng(seed)
    padded = rng.random((h + 2, w + 2)) * scale
    padded[rng.random(padded.shape) < 0.01] = np.inf
    padded[rng.random(padded.shape) < 0.01] = np.nan
    if seed % 3 == 0:
        padded *= -1
    tau = padded[1:-1, 1:-1]  # a view into the padded field, as a plan returns it
    free = rng.random((h, w)) > 0.2
    assert np.array_equal(convert.pheromone_values(tau, free), _pheromone_reference(tau, free))
