"""A fresh planner: params file, life before the map and the start, map_yaml, start sources."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest
import yaml
from checks import check_path
from geometry_msgs.msg import PoseWithCovarianceStamped
from PIL import Image

from ehaco_lab.testing.dds import LATCHED, REPO, GridMap, Probe, pose, start_planner

H, W = 30, 50


def values() -> np.ndarray:
    v = np.zeros((H, W), dtype=np.int8)
    v[0:22, 25] = 100  # wall with a gap in the top rows
    v[0:6, 40:50] = -1  # unknown corner
    return v


# origin and resolution exactly representable in float32, so the YAML round trip is exact
MAP = GridMap(values(), resolution=0.25, origin=(-3.5, 1.25, 0.0))
START, GOAL = MAP.world(3, 3), MAP.world(3, 35)


def write_map_yaml(folder, grid: GridMap) -> str:
    """A map_server YAML + PGM whose image row 0 is the TOP (= the last grid row)."""
    gray = np.where(grid.values == 100, 0, np.where(grid.values == 0, 254, 128)).astype(np.uint8)
    Image.fromarray(np.flipud(gray), mode="L").save(folder / "lifecycle.pgm")
    doc = {
        "image": "lifecycle.pgm",
        "resolution": grid.resolution,
        "origin": list(grid.origin),
        "negate": 0,
        "occupied_thresh": 0.65,
        "free_thresh": 0.196,
    }
    (folder / "lifecycle.yaml").write_text(yaml.safe_dump(doc))
    return str(folder / "lifecycle.yaml")


@pytest.fixture(scope="module")
def planner(tmp_path_factory):
    folder = tmp_path_factory.mktemp("lifecycle")
    doc = yaml.safe_load((REPO / "config" / "planner.yaml").read_text())
    params = doc["/**"]["ros__parameters"]
    params.update(ants=7, robot_radius=0.0, iterations=20, alpha=1.5)
    (folder / "params.yaml").write_text(yaml.safe_dump(doc))
    p = start_planner("--params-file", str(folder / "params.yaml"))
    p.folder = folder
    yield p
    assert p.stop() == 0, p.output()


@pytest.fixture(scope="module")
def probe(planner):
    pr = Probe()
    pr.wait_matched()
    yield pr
    pr.close()


def test_params_file_is_loaded(probe):
    got = probe.get("ants", "robot_radius", "iterations", "alpha", "rho")
    assert got == {"ants": 7, "robot_radius": 0.0, "iterations": 20, "alpha": 1.5, "rho": 0.1}


def test_no_map_then_map_yaml_then_no_start_then_success(planner, probe):
    # 1. nothing yet: a goal and a service call get NoMap
    t = probe.publish_goal(*GOAL, 0.5)
    o = probe.wait_outcome(t, source="goal_pose", outcome="NoMap")
    assert o.level == 2
    assert probe.plan_service(pose(*GOAL)).poses == []
    probe.wait_outcome(t, source="make_plan", outcome="NoMap")
    # 2. a map_yaml that does not exist is refused with a reason naming it
    (result,) = probe.set(map_yaml="/nonexistent/map.yaml")
    assert not result.successful and "/nonexistent/map.yaml" in result.reason
    assert probe.get("map_yaml")["map_yaml"] == ""
    # 3. a real one: the node publishes it on `map` (row 0 = bottom) and re-plans the goal
    t = time.monotonic()
    probe.set_ok(map_yaml=write_map_yaml(planner.folder, MAP))
    m = probe.wait(lambda: [s.msg for s in probe.maps if s.t >= t], what="the map")[-1]
    assert (m.info.width, m.info.height) == (W, H)
    assert m.info.resolution == pytest.approx(0.25)
    assert (m.info.origin.position.x, m.info.origin.position.y) == (-3.5, 1.25)
    assert m.header.frame_id == "map"
    assert np.array_equal(np.array(m.data, dtype=np.int8).reshape(H, W), MAP.values)
    o = probe.wait_outcome(t, source="goal_pose", outcome="NoStart")
    assert "initialpose" in o.message
    # 4. a start, then a goal: success
    probe.publish_start(*START)
    time.sleep(0.3)
    t = probe.publish_goal(*GOAL, 0.5)
    o = probe.wait_outcome(t, source="goal_pose", outcome="Success")
    path = probe.wait(lambda: probe.paths_since(t), what="a path")[-1]
    check_path(path, MAP, START, GOAL, 0.5, any_angle=True)  # smoothing is on by default
    assert o.num("iterations") <= 20


def test_newest_start_wins_between_initialpose_and_amcl_pose(probe):
    amcl = probe.node.create_publisher(PoseWithCovarianceStamped, "amcl_pose", LATCHED)
    deadline = time.monotonic() + 30
    while amcl.get_subscription_count() == 0:
        assert time.monotonic() < deadline, "the planner does not subscribe amcl_pose"
        time.sleep(0.05)

    def plan_from(start) -> None:
        time.sleep(0.3)
        t = probe.publish_goal(*GOAL, -0.5)
        probe.wait_outcome(t, source="goal_pose", outcome="Success")
        path = probe.wait(lambda: probe.paths_since(t), what="a path")[-1]
        check_path(path, MAP, start, GOAL, -0.5, any_angle=True)

    a = MAP.world(25, 5)
    msg = PoseWithCovarianceStamped()
    msg.header.frame_id = "map"
    msg.pose.pose = pose(*a, 1.0).pose
    amcl.publish(msg)
    plan_from(a)
    b = MAP.world(10, 10)
    probe.publish_start(*b)
    plan_from(b)
    c = MAP.world(28, 2)
    msg.pose.pose = pose(*c).pose
    amcl.publish(msg)
    plan_from(c)
    probe.node.destroy_publisher(amcl)


def test_goal_in_unknown_is_refused_unless_allow_unknown(probe):
    probe.set_ok(goal_tolerance=0.0)
    goal = MAP.world(2, 47)
    t = probe.publish_goal(*goal)
    o = probe.wait_outcome(t, source="goal_pose", outcome="GoalOccupied")
    assert "unknown" in o.message
    probe.set_ok(allow_unknown=True)
    t = probe.publish_goal(*goal, math.pi)
    probe.wait_outcome(t, source="goal_pose", outcome="Success")
    path = probe.wait(lambda: probe.paths_since(t), what="a path")[-1]
    assert MAP.cell(path.poses[-1].pose.position.x, path.poses[-1].pose.position.y) == (2, 47)
    probe.set_ok(allow_unknown=False, goal_tolerance=0.5)


def test_incompatible_map_publisher_is_reported(planner, probe):
    from nav_msgs.msg import OccupancyGrid

    start = len(planner.lines)
    volatile = probe.node.create_publisher(OccupancyGrid, "map", 10)
    try:
        line = planner.wait_line("offers QoS incompatible", 30, start)
        assert "/map" in line and "DURABILITY" in line
    finally:
        probe.node.destroy_publisher(volatile)


@pytest.mark.parametrize("signals", [1, 2, 3])
def test_sigint_once_or_repeatedly_exits_0_without_a_traceback(signals):
    # Ctrl-C under `ros2 launch`: SIGINT to the process group, then launch's own SIGINT.
    import signal

    proc = start_planner()
    time.sleep(0.3)
    for i in range(signals):
        if i:
            time.sleep(0.05)
        proc.proc.send_signal(signal.SIGINT)
    proc.proc.wait(30)
    proc._reader.join(5)
    out = proc.output()
    assert proc.proc.returncode == 0, out[-2000:]
    assert "Traceback" not in out and "KeyboardInterrupt" not in out, out[-2000:]
