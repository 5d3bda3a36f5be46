"""ROS-free parts of the Nav2 front end: the path check behind is_path_valid
(`Pipeline.invalid_poses`), the costmap masks (`MaskOptions.costmap`) and the mapping of
the node's outcomes to Nav2's result codes (`nav2.nav2_error`)."""

from __future__ import annotations

import math
import time

import numpy as np

from ehaco_ros.mapgrid import MapGrid
from ehaco_ros.outcomes import Outcome
from ehaco_ros.pipeline import MaskOptions, Pipeline
from ehaco_ros.ros.nav2 import nav2_error
from ehaco_ros.scheduler import Request, RequestReport, Scheduler
from test.test_scheduler import Answers, Recorder, pose, settings
from test.test_scheduler import grid as wall_grid


def grid(values: np.ndarray, yaw: float = 0.0) -> MapGrid:
    v = values.astype(np.int8)
    return MapGrid(v, resolution=0.1, origin_x=1.0, origin_y=-2.0, origin_yaw=yaw, frame_id="map")


def world(g: MapGrid, cells) -> np.ndarray:
    return g.cells_to_world(np.asarray(cells, dtype=float))


def wall_map() -> np.ndarray:
    v = np.zeros((20, 30), dtype=np.int8)
    v[:, 15] = 100
    v[2, 2] = -1
    return v


def test_poses_and_segments_against_the_mask():
    for yaw in (0.0, 0.7):
        g = grid(wall_map(), yaw)
        p = Pipeline(g)
        opts = MaskOptions(robot_radius=0.1)
        ok = world(g, [(5, 3), (5, 8), (10, 12)])
        assert p.invalid_poses(ok, opts).tolist() == []
        # a pose within robot_radius of the wall, and one on it
        assert p.invalid_poses(world(g, [(5, 10), (5, 14), (5, 15)]), opts).tolist() == [1, 2]
        # two free poses with the wall between them: the segment names its end pose
        assert p.invalid_poses(world(g, [(5, 10), (12, 20), (12, 25)]), opts).tolist() == [1]
        # unknown, unless allowed; off the map; not finite
        assert p.invalid_poses(world(g, [(2, 2)]), opts).tolist() == [0]
        assert p.invalid_poses(world(g, [(2, 2)]), MaskOptions(allow_unknown=True)).tolist() == []
        off = np.vstack([world(g, [(5, 3)]), world(g, [(-3, 3)]), [[math.nan, 0.0]]])
        assert p.invalid_poses(off, opts).tolist() == [1, 2]
        # hostile coordinates: answered at once, the poses after them named
        far = np.vstack([world(g, [(5, 3)]), [[1e300, -1e300]], world(g, [(5, 4)])])
        assert p.invalid_poses(far, opts).tolist() == [1, 2]
        assert p.invalid_poses(np.zeros((0, 2)), opts).tolist() == []


def test_costmap_masks_use_its_own_values_without_inflation():
    v = np.zeros((10, 10), dtype=np.int8)
    v[5, :] = 100
    v[4, :] = 99
    v[3, :] = 98
    v[2, :] = 40
    v[0, 0] = -1
    p = Pipeline(grid(v))
    # a large robot_radius and a low threshold that a costmap must not use
    opts = MaskOptions(occupied_threshold=30, robot_radius=1.0, costmap=True)
    _key, raw, free = p.masks(opts)
    assert (free == raw).all()
    assert free[3].all() and free[2].all() and not free[4].any() and not free[5].any()
    assert not free[0, 0] and free[0, 1]
    cost = p.traversal_cost(opts)
    assert cost[3, 0] == 98 and cost[2, 0] == 40 and cost[1, 0] == 0 and cost[4, 0] == 0
    assert "inscribed on the costmap" in p.why_blocked((4, 0), opts)
    assert "lethal on the costmap" in p.why_blocked((5, 0), opts)
    # the same map as an occupancy map: thresholded at 30 and inflated by 1 m
    _key, _raw, free = p.masks(MaskOptions(occupied_threshold=30, robot_radius=1.0))
    assert not free.any()


def test_nav2_codes():
    req = Request("compute_path_to_pose", "x#1", None, None, None)
    cases = {
        Outcome.NONE: (0, 0),
        Outcome.START_OUTSIDE_MAP: (203, 303),
        Outcome.GOAL_OUTSIDE_MAP: (204, 304),
        Outcome.START_OCCUPIED: (205, 305),
        Outcome.GOAL_OCCUPIED: (206, 306),
        Outcome.TIMEOUT: (207, 307),
        Outcome.NO_VALID_PATH: (208, 308),
        Outcome.NO_START: (202, 302),
        Outcome.CANCELLED: (200, 300),
        Outcome.NO_MAP: (200, 300),
        Outcome.INVALID_GOAL: (200, 300),
    }
    for outcome, codes in cases.items():
        report = RequestReport(outcome, "why", req)
        got = (nav2_error(report, 200)[0], nav2_error(report, 300)[0])
        assert got == codes, outcome
        msg = nav2_error(report, 200)[1]
        assert msg == ("" if outcome is Outcome.NONE else f"{outcome.label}: why")


def test_a_map_update_lets_a_keep_map_request_finish_on_its_map():
    # long plans (no certified stop): the map update arrives while they run
    sched = Scheduler(settings(stop_at_optimum=False, iterations=800), Recorder())
    sched.start()
    sched.activate()
    try:
        sched.install_map(wall_grid(), "map")
        first_gen = 1
        answers = Answers()
        for rid, keep in (("keep#1", True), ("restart#1", False)):
            req = Request("compute_path_to_pose", rid, pose(3, 55), pose(3, 5), None, keep_map=keep)
            ticket = sched.submit(req, answers)
            deadline = time.monotonic() + 60.0  # safety net: until its plan has begun
            while ticket.token is None and time.monotonic() < deadline:
                time.sleep(0.001)
            changed = wall_grid()
            changed.values[0, 0] = 50  # another map: not ignored as a re-publication
            sched.install_map(changed, "map")
            report = answers.of(rid)
            assert report.outcome is Outcome.NONE, report.detail
            # kept: planned on the map it began on; not kept: restarted on the new one
            assert (report.map_gen == first_gen) is keep
            first_gen = report.map_gen if keep else sched._map_gen
    finally:
        sched.stop()
