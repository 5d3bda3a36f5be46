"""The planner node end to end: one real planner process for the module, real DDS.

The map (0.1 m cells, origin (-2, -1)): a wall at column 30 with a gap in the
top rows, a big block, an unknown corner and a closed pocket. The start is on
the left, the goal on the right, so every path goes through the gap.
"""

from __future__ import annotations

import math
import time

import numpy as np
import pytest
from checks import check_path

from ehaco_lab.testing.dds import (
    REPO,
    GridMap,
    Probe,
    pose,
    start_planner,
    yaw_of,
)
from ehaco_lab.testing.invariants import final_path, path_length, scenario_values

RADIUS = 0.1
H, W = 40, 60


def base_values() -> np.ndarray:
    """The shared scenario map, plus one cell with a value below occupied_threshold 65."""
    v = scenario_values(H, W)
    v[3, 12] = 55  # below occupied_threshold 65: free
    return v


BASE = GridMap(base_values())
START_CELL, GOAL_CELL = (5, 3), (5, 40)
START = BASE.world(*START_CELL)
GOAL = BASE.world(*GOAL_CELL)


@pytest.fixture(scope="module")
def planner():
    p = start_planner(
        "--params-file",
        str(REPO / "config" / "planner.yaml"),
        "-p",
        f"robot_radius:={RADIUS}",
        "-p",
        "time_budget:=5.0",
        # these tests check grid paths and their lengths: no traversal cost, no smoothing
        # (the shipped defaults are checked in test_costmap.py)
        "-p",
        "cost_weight:=0.0",
        "-p",
        "smoothing:=false",
    )
    yield p
    rc = p.stop()
    assert rc == 0, f"planner exited with {rc}:\n{p.output()}"


@pytest.fixture(scope="module")
def probe(planner):
    pr = Probe()
    pr.wait_matched()
    pr.publish_map(BASE.msg())
    pr.publish_start(*START)
    # DDS keeps each topic's order but not the order across topics: a goal may reach the
    # node before the map or the start sent ahead of it. Goals go until one is planned.
    deadline = time.monotonic() + 60
    while True:
        t = pr.publish_goal(*GOAL)
        o = pr.wait_outcome(t, source="goal_pose")
        if o.outcome not in ("NoStart", "NoMap") or time.monotonic() > deadline:
            break
        pr.publish_start(*START)
        time.sleep(0.5)
    assert o.outcome == "Success", o.message
    yield pr
    pr.close()


def fast(probe: Probe) -> None:
    probe.set_ok(iterations=30, ants=10, time_budget=5.0, seed=-1)


def slow(probe: Probe) -> None:
    """A plan that runs until preempted (or for 60 s)."""
    probe.set_ok(iterations=10_000_000, time_budget=60.0, stop_at_optimum=False)


def goal_plan(probe: Probe, goal=GOAL, yaw: float = 0.3, outcome: str = "Success", start=None):
    """Send a goal; return (outcome, final path or None, all paths since the goal)."""
    if start is not None:
        probe.publish_start(*start)
        time.sleep(0.2)
    t = probe.publish_goal(*goal, yaw)
    o = probe.wait_outcome(t, source="goal_pose", goal_x=f"{goal[0]:.6f}", goal_y=f"{goal[1]:.6f}")
    assert o.outcome == outcome, o.message
    if outcome != "Success":
        return o, None, probe.paths_since(t)
    path = final_path(probe, t, o)
    return o, path, probe.paths_since(t)


# --- the main job -------------------------------------------------------------------


def test_goal_topic_publishes_a_valid_path_pheromone_and_outcome(probe):
    fast(probe)
    t = time.monotonic()
    o, path, paths = goal_plan(probe, yaw=0.3)
    check_path(path, BASE, START, GOAL, 0.3, radius_m=RADIUS)
    # the path crosses the wall through the gap
    assert any(BASE.cell(p.pose.position.x, p.pose.position.y)[0] >= 31 for p in path.poses)
    # cost on /diagnostics is the path length in metres (8-connected, no smoothing)
    assert o.num("cost_m") == pytest.approx(path_length(path), abs=1e-6)
    assert o.num("cost_m") > math.dist(START, GOAL)
    assert o.level == 0
    for key in ("time_s", "iterations", "lost_ants", "successful_ants", "stop_reason"):
        assert key in o.values
    assert 1 <= o.num("iterations") <= 30
    # anytime: every published path is valid, and they only get better
    lengths = [path_length(p) for p in paths]
    for p in paths:
        check_path(p, BASE, START, GOAL, 0.3, radius_m=RADIUS)
    assert all(b <= a + 1e-9 for a, b in zip(lengths, lengths[1:], strict=False))
    # pheromone map: the map's geometry, values 0..100, obstacles 0, the path marked
    ph = probe.wait(lambda: [s.msg for s in probe.pheromone if s.t >= t], what="pheromone")[-1]
    assert ph.header.frame_id == "map"
    assert (ph.info.width, ph.info.height) == (W, H)
    assert ph.info.resolution == pytest.approx(BASE.resolution)
    assert (ph.info.origin.position.x, ph.info.origin.position.y) == (-2.0, -1.0)
    vals = np.array(ph.data, dtype=np.int16).reshape(H, W)
    assert vals.min() >= 0 and vals.max() == 100
    assert (vals[~BASE.free(RADIUS)] == 0).all()
    on_path = [BASE.cell(p.pose.position.x, p.pose.position.y) for p in path.poses]
    assert np.mean([vals[c] for c in on_path]) > vals[BASE.free(RADIUS)].mean()


def test_start_equals_goal_is_one_pose_with_goal_orientation(probe):
    fast(probe)
    o, path, _ = goal_plan(probe, goal=START, yaw=-2.0)
    assert len(path.poses) == 1
    assert yaw_of(path.poses[0].pose.orientation) == pytest.approx(-2.0)
    assert BASE.cell(path.poses[0].pose.position.x, path.poses[0].pose.position.y) == START_CELL


def test_start_inside_the_inflation_escapes(probe):
    fast(probe)
    start = BASE.world(5, 29)  # raw-free, next to the wall
    assert BASE.free(0)[5, 29] and not BASE.free(RADIUS)[5, 29]
    o, path, _ = goal_plan(probe, start=start, yaw=1.0)
    check_path(path, BASE, start, GOAL, 1.0, radius_m=RADIUS)
    probe.publish_start(*START)


def test_goal_tolerance_moves_a_goal_in_an_obstacle(probe):
    fast(probe)
    goal = BASE.world(17, 9)  # just inside the block's left edge
    o, path, _ = goal_plan(probe, goal=goal, yaw=0.5)
    check_path(path, BASE, START, goal, 0.5, radius_m=RADIUS, goal_tol_m=0.5)
    assert "nearest free cell" in o.message


def test_make_plan_service(probe):
    fast(probe)
    # explicit start (frame set): the path starts there, not at the current start
    s2 = BASE.world(36, 5)
    t = time.monotonic()
    path = probe.plan_service(pose(*GOAL, 0.7), pose(*s2))
    assert path.poses, probe.outcomes_since(t)
    check_path(path, BASE, s2, GOAL, 0.7, radius_m=RADIUS)
    # empty start frame: the current start
    path = probe.plan_service(pose(*GOAL, -0.7))
    check_path(path, BASE, START, GOAL, -0.7, radius_m=RADIUS)
    # tolerance: 0 = exact goal, refused inside the block; 0.5 m finds a free cell
    goal = BASE.world(17, 9)
    t = time.monotonic()
    assert probe.plan_service(pose(*goal), tol=0.0).poses == []
    o = probe.wait_outcome(t, source="make_plan", outcome="GoalOccupied")
    assert "obstacle" in o.message
    path = probe.plan_service(pose(*goal, 0.2), tol=0.5)
    check_path(path, BASE, START, goal, 0.2, radius_m=RADIUS, goal_tol_m=0.5)
    # a goal in another frame
    t = time.monotonic()
    assert probe.plan_service(pose(*GOAL, frame="odom")).poses == []
    o = probe.wait_outcome(t, source="make_plan", outcome="InvalidGoal")
    assert "odom" in o.message
    # a non-finite tolerance
    t = time.monotonic()
    assert probe.plan_service(pose(*GOAL), tol=float("nan")).poses == []
    probe.wait_outcome(t, source="make_plan", outcome="InvalidGoal")


# --- bad input: an outcome, and the node keeps answering ---------------------------


def assert_still_answers(probe: Probe) -> None:
    path = probe.plan_service(pose(*GOAL, 0.1), pose(*START))
    check_path(path, BASE, START, GOAL, 0.1, radius_m=RADIUS)


@pytest.mark.parametrize(
    "goal, outcome, words",
    [
        ((BASE.world(5, 75)), "GoalOutsideMapBounds", "outside"),
        ((BASE.world(-3, 5)), "GoalOutsideMapBounds", "outside"),
        ((1.7e308, -1.7e308), "GoalOutsideMapBounds", "outside"),
        ((BASE.world(18, 14)), "GoalOccupied", "obstacle"),  # deep in the block
        ((BASE.world(2, 56)), "GoalOccupied", "unknown"),
        ((BASE.world(34, 54)), "NoValidPathCouldBeFound", "not reachable"),  # the pocket
    ],
)
def test_bad_goals(probe, goal, outcome, words):
    fast(probe)
    o, _, paths = goal_plan(probe, goal=goal, outcome=outcome)
    assert words in o.message
    assert o.level == 2
    assert paths == []
    assert_still_answers(probe)


@pytest.mark.parametrize(
    "start, outcome",
    [
        ((BASE.world(5, -4)), "StartOutsideMapBounds"),
        ((BASE.world(18, 14)), "StartOccupied"),
        ((BASE.world(3, 52)), "StartOccupied"),  # unknown
    ],
)
def test_bad_starts(probe, start, outcome):
    fast(probe)
    o, _, paths = goal_plan(probe, start=start, outcome=outcome)
    assert paths == []
    probe.publish_start(*START)
    time.sleep(0.2)
    assert_still_answers(probe)


def test_malformed_goal_and_start_messages(probe):
    fast(probe)
    cases = [
        (lambda: probe.publish_goal(float("nan"), 0.0), "goal_pose", "InvalidGoal", "finite"),
        (lambda: probe.publish_goal(0.0, float("inf")), "goal_pose", "InvalidGoal", "finite"),
        (lambda: probe.publish_goal(*GOAL, frame="odom"), "goal_pose", "InvalidGoal", "odom"),
        (lambda: probe.publish_start(float("nan"), 0.0), "initialpose", "InvalidStart", "finite"),
    ]
    for send, source, outcome, words in cases:
        t = send()
        o = probe.wait_outcome(t, outcome=outcome, source=source)
        assert words in o.message
    # a zero quaternion
    g = pose(*GOAL)
    g.pose.orientation.w = 0.0
    t = time.monotonic()
    probe.goal_pub.publish(g)
    assert "zero quaternion" in probe.wait_outcome(t, outcome="InvalidGoal").message
    # a start in another frame is refused when a plan uses it
    t = probe.publish_start(*START, frame="odom")
    time.sleep(0.2)
    probe.publish_goal(*GOAL)
    assert "odom" in probe.wait_outcome(t, outcome="InvalidStart").message
    probe.publish_start(*START)
    time.sleep(0.2)
    assert_still_answers(probe)


def _bad_maps():
    empty = GridMap(np.zeros((0, 0), np.int8)).msg()
    short = BASE.msg()
    short.data = short.data[:-7]
    zero_res = BASE.msg()
    zero_res.info.resolution = 0.0
    neg_res = BASE.msg()
    neg_res.info.resolution = -0.1
    nan_res = BASE.msg()
    nan_res.info.resolution = float("nan")
    nan_origin = BASE.msg()
    nan_origin.info.origin.position.x = float("nan")
    tilted = BASE.msg()
    tilted.info.origin.orientation.x = 0.5
    tilted.info.origin.orientation.w = math.sqrt(0.75)
    return [
        (empty, "empty"),
        (short, "width*height"),
        (zero_res, "resolution"),
        (neg_res, "resolution"),
        (nan_res, "resolution"),
        (nan_origin, "origin"),
        (tilted, "roll/pitch"),
    ]


def test_bad_maps_are_rejected_and_the_old_map_is_kept(probe):
    fast(probe)
    for msg, words in _bad_maps():
        t = probe.publish_map(msg)
        o = probe.wait_outcome(t, outcome="InvalidMap")
        assert words in o.message, o.message
        assert_still_answers(probe)
    probe.publish_map(BASE.msg())


# --- parameters -----------------------------------------------------------------------


@pytest.mark.parametrize(
    "name, value, words",
    [
        ("rho", 1.0, "rho"),
        ("ants", 0, ""),  # out of the descriptor's range
        ("algorithm", "nope", "one of"),
        ("heuristic", "manhattan", "one of"),
        ("robot_radius", -1.0, ""),
        ("q", 0.0, "q"),
        ("ants", "ten", "type"),
        ("robot_pose_topic", "odom", "read-only"),
    ],
)
def test_invalid_parameter_is_refused_with_a_reason(probe, name, value, words):
    before = probe.get(name)[name]
    (result,) = probe.set(**{name: value})
    assert not result.successful
    assert result.reason and words.lower() in result.reason.lower(), result.reason
    assert probe.get(name)[name] == before


def test_parameters_apply_to_the_next_plan(probe):
    probe.set_ok(iterations=3, ants=4, time_budget=5.0)
    o, path, _ = goal_plan(probe, yaw=0.4)
    assert o.num("iterations") <= 3
    # without the certified stop, which ends a run whose first path is already optimal
    probe.set_ok(iterations=1, ants=2, stop_at_first_success=True, stop_at_optimum=False)
    try:
        o, path, _ = goal_plan(probe, yaw=0.4)
        assert o.values["stop_reason"] == "first_success"
    finally:
        probe.set_ok(stop_at_first_success=False, stop_at_optimum=True)


def test_the_node_stops_at_the_proven_optimum_and_reports_the_bound(probe):
    from ehaco_lab.oracle import optimal_cost

    probe.set_ok(iterations=50, ants=10, time_budget=5.0, seed=4, stop_at_first_success=False)
    assert probe.get("stop_at_optimum")["stop_at_optimum"] is True  # the node's default
    o, path, _ = goal_plan(probe, yaw=0.1)
    free = BASE.free(radius_m=RADIUS)
    opt = optimal_cost(free, BASE.cell(*START), BASE.cell(*GOAL)) * BASE.resolution
    assert o.values["stop_reason"] == "optimal" and o.num("iterations") < 50
    assert o.num("cost_m") == pytest.approx(opt, rel=1e-6)
    assert o.num("lower_bound_m") == pytest.approx(opt, rel=1e-6)
    assert 0 <= o.num("gap") < 1e-6
    probe.set_ok(stop_at_optimum=False)
    o, path, _ = goal_plan(probe, yaw=0.1)
    assert o.values["stop_reason"] == "completed" and o.num("iterations") == 50
    assert o.num("gap") < 1e-6  # the same optimum, 50 iterations later
    probe.set_ok(stop_at_optimum=True)


def test_a_live_iterations_change_applies_to_the_next_plan(probe):
    """Without the certified stop, a plan runs exactly `iterations`: each value set live
    is the next plan's count."""
    probe.set_ok(ants=4, time_budget=0.0, stop_at_optimum=False, stop_at_first_success=False)
    try:
        for n in (7, 12):
            probe.set_ok(iterations=n)
            o, _path, _ = goal_plan(probe, yaw=0.17 + n / 100)
            assert o.values["stop_reason"] == "completed" and o.num("iterations") == n
    finally:
        probe.set_ok(iterations=30, ants=10, time_budget=5.0, stop_at_optimum=True)


def test_the_certified_stop_at_the_shipped_cost_weight_is_the_weighted_optimum(probe):
    """cost_weight 2 (the shipped value): the stop's cost is scipy's weighted optimum on
    the independent masks and Nav2 inflation cost (inflation_radius 0.55 m, factor 3)."""
    from ehaco_lab.oracle import optimal_cost
    from ehaco_lab.testing.geometry import nav2_cost, node_masks

    probe.set_ok(iterations=50, ants=10, time_budget=5.0, seed=4, cost_weight=2.0)
    try:
        o, _path, _ = goal_plan(probe, yaw=0.15)
    finally:
        probe.set_ok(cost_weight=0.0)
    _raw, free, sources = node_masks(BASE.values, BASE.resolution, robot_radius=RADIUS)
    cost = nav2_cost(BASE.values, sources, BASE.resolution, 65, RADIUS, 0.55, 3.0)
    opt = optimal_cost(free, START_CELL, GOAL_CELL, False, cost, 2.0) * BASE.resolution
    length = optimal_cost(free, START_CELL, GOAL_CELL) * BASE.resolution
    assert opt > length * 1.05, "the cost matters on this map"
    assert o.values["stop_reason"] == "optimal" and o.num("iterations") < 50
    assert o.num("cost_m") == pytest.approx(opt, rel=1e-6)
    assert o.num("lower_bound_m") == pytest.approx(opt, rel=1e-6)


# --- threads: never blocked, preemption, map updates --------------------------------


def test_executor_answers_while_planning_and_a_new_goal_preempts(probe):
    slow(probe)
    goal_a = BASE.world(36, 40)
    ta = probe.publish_goal(*goal_a, 1.0)
    probe.wait(lambda: probe.paths_since(ta), what="a first path for goal A")

    match_a = dict(source="goal_pose", goal_x=f"{goal_a[0]:.6f}", goal_y=f"{goal_a[1]:.6f}")

    def a_finished() -> bool:
        return any(
            all(o.values.get(k) == v for k, v in match_a.items())
            for o in probe.outcomes
            if o.t >= ta
        )

    # while A runs: parameters, the service, and a new goal are all served
    assert probe.get("iterations")["iterations"] == 10_000_000
    probe.set_ok(iterations=30, time_budget=5.0)  # for the next plan, not A
    path = probe.plan_service(pose(*GOAL, 0.2), pose(*START))
    check_path(path, BASE, START, GOAL, 0.2, radius_m=RADIUS)
    assert not a_finished(), "goal A should still be planning"
    tb = probe.publish_goal(*GOAL, -1.0)
    oa = probe.wait_outcome(ta, **match_a)
    assert oa.outcome == "PlannerCancelled" and "new goal" in oa.message
    assert oa.num("iterations") < 10_000_000
    ob = probe.wait_outcome(tb, source="goal_pose", goal_y=f"{GOAL[1]:.6f}", outcome="Success")
    assert ob.t >= oa.t
    final_path(probe, tb, ob)
    # after B's first path, no path for the superseded goal A
    since_b = probe.paths_since(tb)
    first_b = next(
        i
        for i, p in enumerate(since_b)
        if BASE.cell(p.poses[-1].pose.position.x, p.poses[-1].pose.position.y) == GOAL_CELL
    )
    for p in since_b[first_b:]:
        end = BASE.cell(p.poses[-1].pose.position.x, p.poses[-1].pose.position.y)
        assert end == GOAL_CELL, "a path for the superseded goal A was published"


def _map2_values() -> np.ndarray:
    """The gap moves: top rows closed, bottom rows 0..8 of the wall opened."""
    v = base_values()
    v[31:40, 30] = 100
    v[0:9, 30] = 0
    return v


def test_map_update_replans_and_drops_results_on_the_old_map(planner, probe):
    slow(probe)
    goal = BASE.world(30, 40)
    t0 = probe.publish_goal(*goal, 0.0)
    probe.wait(lambda: probe.paths_since(t0), what="a first path on the old map")
    probe.set_ok(iterations=30, time_budget=5.0)  # the re-plan ends on its own
    map2 = GridMap(_map2_values())
    t1 = probe.publish_map(map2.msg())
    match = dict(source="goal_pose", goal_x=f"{goal[0]:.6f}", goal_y=f"{goal[1]:.6f}")
    o = probe.wait_outcome(t1, outcome="Success", **match)
    old = probe.wait_outcome(t0, **match)
    assert old.outcome == "PlannerCancelled" and "map" in old.message
    last = final_path(probe, t1, o)
    paths = probe.paths_since(t1)
    free2 = map2.free(0)

    def on_map2(p) -> bool:
        return all(free2[map2.cell(q.pose.position.x, q.pose.position.y)] for q in p.poses)

    first = next(i for i, p in enumerate(paths) if on_map2(p))
    for p in paths[first:]:
        check_path(p, map2, START, goal, 0.0, radius_m=RADIUS)
    check_path(last, map2, START, goal, 0.0, radius_m=RADIUS)
    # with replan_on_map_update false, a new map does not start a plan: once the map is
    # installed and a later goal's outcome is in, no outcome came for the current goal
    probe.set_ok(replan_on_map_update=False)
    mark = len(planner.lines)
    t2 = probe.publish_map(BASE.msg())
    planner.wait_line("map from map", 30, start=mark)
    probe.set_ok(replan_on_map_update=True)
    o, path, _ = goal_plan(probe, goal=goal, yaw=0.0)
    check_path(path, BASE, START, goal, 0.0, radius_m=RADIUS)
    between = [x for x in probe.outcomes if t2 <= x.t < o.t]
    assert between == [], [(x.outcome, x.message) for x in between]


# --- options --------------------------------------------------------------------------


def test_smoothing_gives_a_shorter_any_angle_path(probe):
    fast(probe)
    probe.set_ok(seed=5)
    o, grid_path, _ = goal_plan(probe, yaw=0.9)
    probe.set_ok(smoothing=True)
    try:
        o2, path, paths = goal_plan(probe, yaw=0.9)
    finally:
        probe.set_ok(smoothing=False, seed=-1)
    check_path(path, BASE, START, GOAL, 0.9, radius_m=RADIUS, any_angle=True)
    assert path_length(path) <= path_length(grid_path) + 1e-6
    for p in paths:
        check_path(p, BASE, START, GOAL, 0.9, radius_m=RADIUS, any_angle=True)


def _pheromone_after(probe: Probe, yaw: float) -> np.ndarray:
    t = time.monotonic()
    goal_plan(probe, yaw=yaw)
    ph = probe.wait(lambda: [s.msg for s in probe.pheromone if s.t >= t], what="pheromone")
    return np.array(ph[-1].data, dtype=np.int16)


def test_pheromone_reuse_warm_starts_the_next_plan(probe):
    probe.set_ok(seed=11, iterations=5, ants=6, time_budget=0.0, reuse_pheromone=False)
    try:
        p1 = _pheromone_after(probe, 0.1)
        p2 = _pheromone_after(probe, 0.2)
        assert np.array_equal(p1, p2), "a fixed seed without reuse must repeat the field"
        probe.set_ok(reuse_pheromone=True, pheromone_decay=0.0)
        p3 = _pheromone_after(probe, 0.3)
        assert not np.array_equal(p2, p3), "the warm start should change the field"
    finally:
        probe.set_ok(seed=-1, reuse_pheromone=False, time_budget=5.0)


def test_yawed_map_origin(planner, probe):
    fast(probe)
    yawed = GridMap(base_values(), origin=(1.0, 2.0, math.pi / 2))
    mark = len(planner.lines)
    t = probe.publish_map(yawed.msg())
    start, goal = yawed.world(*START_CELL), yawed.world(*GOAL_CELL)
    try:
        # the goal must meet the yawed map: wait for its install, not a fixed time
        planner.wait_line("map from map", 30, start=mark)
        probe.publish_start(*start)
        time.sleep(0.3)
        o, path, _ = goal_plan(probe, goal=goal, yaw=2.5)
        assert o.t > t
        check_path(path, yawed, start, goal, 2.5, radius_m=RADIUS)
        # the plan's pheromone map (published after its outcome; one from a plan on the
        # previous map may still arrive after the yawed map was sent) carries the yawed origin
        ph = probe.wait(lambda: [s.msg for s in probe.pheromone if s.t >= o.t], what="pheromone")
        assert yaw_of(ph[-1].info.origin.orientation) == pytest.approx(math.pi / 2)
    finally:
        mark = len(planner.lines)
        probe.publish_map(BASE.msg())
        planner.wait_line("map from map", 30, start=mark)
        probe.publish_start(*START)
        time.sleep(0.3)
