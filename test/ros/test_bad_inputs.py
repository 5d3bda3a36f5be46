"""Bad-input catalogue: each case against the running node over DDS.

Every case sends one bad input and expects its specific outcome (name and
code) on /diagnostics and one log line at the documented level (ERROR for
invalid input, WARN for an unreachable goal, INFO for a cancelled or a
successful plan). Then the node must still plan a good goal: a Success outcome
and a valid path. Every path received in the module goes through the shared
invariant checker (ehaco_lab.testing.invariants): no pose in an occupied or inflated cell, at
the start and the goal, none for a superseded goal or map.

The cases that need a node without a map or a start run first, each on a fresh
planner; the rest share one planner for the module.
"""

from __future__ import annotations

import math
import subprocess
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import pytest
from checks import moved_gap_values, plan_goal, wait_log
from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped
from nav_msgs.msg import OccupancyGrid
from nav_msgs.srv import GetPlan

from ehaco_lab.testing.dds import READY_TIMEOUT, WAIT, GridMap, planner_command, pose, start_planner
from ehaco_lab.testing.invariants import (
    FAST,
    Geometry,
    TrackedProbe,
    final_path,
    goal_match,
    scenario_values,
    to_pose2d,
)
from ehaco_ros.outcomes import Outcome

RADIUS = 0.1
BASE = GridMap(scenario_values())
START_CELL = (5, 3)
START = BASE.world(*START_CELL)
GOALS = [BASE.world(5, 40), BASE.world(36, 40)]  # the good goals, alternating
SLOW = {"iterations": 10_000_000, "time_budget": 60.0, "stop_at_optimum": False}
DEFAULTS = {**FAST, "robot_radius": RADIUS, "goal_tolerance": 0.5, "publish_intermediate": True}

#: every outcome name the catalogue expects, with Nav2's / our code (docs/NODE.md)
CODES = {
    "Success": 0,
    "StartOutsideMapBounds": 203,
    "GoalOutsideMapBounds": 204,
    "StartOccupied": 205,
    "GoalOccupied": 206,
    "NoValidPathCouldBeFound": 208,
    "PlannerCancelled": 250,
    "NoMap": 251,
    "NoStart": 252,
    "InvalidGoal": 253,
    "InvalidStart": 254,
    "InvalidMap": 255,
    "InvalidParameters": 256,
}
LEVEL = {"Success": 0, "PlannerCancelled": 1}  # /diagnostics level; ERROR (2) otherwise


# --- the catalogue ------------------------------------------------------------------


@dataclass
class Expect:
    """What a case expects: the outcome after `since` matching `match`, and its log line."""

    since: float
    match: dict[str, str]
    words: tuple[str, ...] = ()  # in the diagnostics message and the log line


@dataclass(frozen=True)
class Case:
    id: str
    outcome: str
    log: str  # the level of the node's log line
    run: Callable[[TrackedProbe], Expect]
    fresh: bool = False  # needs a planner without map / start


CASES: list[Case] = []


def case(id: str, outcome: str, log: str = "ERROR", fresh: bool = False):
    def deco(fn: Callable[[TrackedProbe], Expect]) -> Callable[[TrackedProbe], Expect]:
        CASES.append(Case(id, outcome, log, fn, fresh))
        return fn

    return deco


def goal_case(cell_or_xy, *words: str, yaw: float = 0.0) -> Callable[[TrackedProbe], Expect]:
    """A topic goal at a cell (row, col) of BASE or at world (x, y) (a float pair)."""

    def run(probe: TrackedProbe) -> Expect:
        if all(isinstance(v, int) for v in cell_or_xy):
            x, y = BASE.world(*cell_or_xy)
        else:
            x, y = cell_or_xy
        return Expect(probe.publish_goal(x, y, yaw), goal_match(x, y), words)

    return run


def start_case(cell, *words: str) -> Callable[[TrackedProbe], Expect]:
    """A start at a cell of BASE; the next goal is refused because of it."""

    def run(probe: TrackedProbe) -> Expect:
        probe.publish_start(*BASE.world(*cell))
        time.sleep(0.5)  # start and goal are different topics: let the start land first
        x, y = GOALS[0]
        return Expect(probe.publish_goal(x, y), goal_match(x, y), words)

    return run


def register(id, outcome, run, log="ERROR") -> None:
    CASES.append(Case(id, outcome, log, run))


# goal / start geometry
register("goal_outside_map_right", "GoalOutsideMapBounds", goal_case((5, 75), "outside"))
register("goal_outside_map_below", "GoalOutsideMapBounds", goal_case((-3, 5), "outside"))
register("goal_huge_coordinates", "GoalOutsideMapBounds", goal_case((1.7e308, -1.7e308), "outside"))
register("start_outside_map", "StartOutsideMapBounds", start_case((5, -4), "outside"))
register("goal_in_obstacle", "GoalOccupied", goal_case((18, 14), "obstacle"))
register("start_in_obstacle", "StartOccupied", start_case((18, 14), "obstacle"))
register("goal_in_unknown", "GoalOccupied", goal_case((2, 56), "unknown"))
register("start_in_unknown", "StartOccupied", start_case((3, 52), "unknown"))
register(
    "goal_unreachable", "NoValidPathCouldBeFound", goal_case((34, 54), "not reachable"), log="WARN"
)


@case("goal_in_inflation_without_tolerance", "GoalOccupied")
def _goal_in_inflation_without_tolerance(probe: TrackedProbe) -> Expect:
    probe.set_ok(goal_tolerance=0.0)
    assert BASE.free(0.0)[5, 29] and not BASE.free(RADIUS)[5, 29]
    return goal_case((5, 29), "robot_radius")(probe)


@case("start_equals_goal", "Success", log="INFO")
def _start_equals_goal(probe: TrackedProbe) -> Expect:
    """Not an error: a one-pose path with the goal's orientation."""
    t = probe.publish_goal(*START, -2.0)
    o = probe.wait_outcome(t, **goal_match(*START))
    assert o.outcome == "Success", o.message
    path = final_path(probe, t, o)
    assert len(path.poses) == 1
    return Expect(t, goal_match(*START))


# malformed goal / start messages: refused at once, the current goal is kept
def bad_goal_msg(mutate: Callable[[PoseStamped], None], *words: str):
    def run(probe: TrackedProbe) -> Expect:
        g = pose(*GOALS[0])
        mutate(g)
        return Expect(probe.publish_goal_msg(g), {"source": "goal_pose"}, words)

    return run


def bad_start_msg(mutate: Callable[[PoseWithCovarianceStamped], None], *words: str):
    def run(probe: TrackedProbe) -> Expect:
        m = PoseWithCovarianceStamped()
        m.header.frame_id = "map"
        m.pose.pose = pose(*START).pose
        mutate(m)
        return Expect(probe.publish_start_msg(m), {"source": "initialpose"}, words)

    return run


def _set(path: str, value):
    def mutate(msg) -> None:
        *parents, last = path.split(".")
        obj = msg
        for p in parents:
            obj = getattr(obj, p)
        setattr(obj, last, value)

    return mutate


NAN, INF = float("nan"), float("inf")
register("goal_nan_x", "InvalidGoal", bad_goal_msg(_set("pose.position.x", NAN), "finite"))
register("goal_inf_y", "InvalidGoal", bad_goal_msg(_set("pose.position.y", -INF), "finite"))
register("goal_inf_z", "InvalidGoal", bad_goal_msg(_set("pose.position.z", INF), "finite"))
register(
    "goal_nan_orientation",
    "InvalidGoal",
    bad_goal_msg(_set("pose.orientation.z", NAN), "orientation"),
)
register(
    "goal_zero_quaternion",
    "InvalidGoal",
    bad_goal_msg(_set("pose.orientation.w", 0.0), "zero quaternion"),
)
register("start_nan_x", "InvalidStart", bad_start_msg(_set("pose.pose.position.x", NAN), "finite"))
register(
    "start_inf_orientation",
    "InvalidStart",
    bad_start_msg(_set("pose.pose.orientation.x", INF), "orientation"),
)


@case("goal_in_another_frame", "InvalidGoal")
def _goal_in_another_frame(probe: TrackedProbe) -> Expect:
    x, y = GOALS[0]
    return Expect(probe.publish_goal(x, y, frame="odom"), goal_match(x, y), ("odom",))


@case("start_in_another_frame", "InvalidStart")
def _start_in_another_frame(probe: TrackedProbe) -> Expect:
    probe.publish_start(*START, frame="odom")
    time.sleep(0.5)
    x, y = GOALS[0]
    return Expect(probe.publish_goal(x, y), goal_match(x, y), ("odom",))


# maps: a malformed one is refused and the previous map stays in use
def bad_map(mutate: Callable[[OccupancyGrid], None], *words: str):
    def run(probe: TrackedProbe) -> Expect:
        msg = BASE.msg()
        mutate(msg)
        return Expect(probe.publish_map(msg), {"source": "map"}, words)

    return run


def _empty(m: OccupancyGrid) -> None:
    m.info.width = m.info.height = 0
    m.data = []


def _short(m: OccupancyGrid) -> None:
    m.data = m.data[:-7]


def _huge(m: OccupancyGrid) -> None:
    m.info.width = m.info.height = 20_000  # 4e8 cells declared, 2400 sent


def _huge_uint32(m: OccupancyGrid) -> None:
    m.info.width = m.info.height = 2**32 - 1  # width * height overflows 32 and 64-bit C ints


def _tilted(m: OccupancyGrid) -> None:
    m.info.origin.orientation.x = 0.5
    m.info.origin.orientation.w = math.sqrt(0.75)


register("map_empty", "InvalidMap", bad_map(_empty, "empty"))
register("map_data_length_mismatch", "InvalidMap", bad_map(_short, "width*height"))
register("map_huge_declared_20000x20000", "InvalidMap", bad_map(_huge, "width*height"))
register("map_huge_declared_uint32_max", "InvalidMap", bad_map(_huge_uint32, "width*height"))
register("map_zero_resolution", "InvalidMap", bad_map(_set("info.resolution", 0.0), "resolution"))
register(
    "map_negative_resolution", "InvalidMap", bad_map(_set("info.resolution", -0.1), "resolution")
)
register("map_nan_resolution", "InvalidMap", bad_map(_set("info.resolution", NAN), "resolution"))
register("map_inf_origin", "InvalidMap", bad_map(_set("info.origin.position.y", INF), "origin"))
register("map_tilted_origin", "InvalidMap", bad_map(_tilted, "roll/pitch"))


def map_then_goal(grid: GridMap, start, goal, *words: str):
    """A valid map that makes the next goal fail (or succeed); start and goal in world m."""

    def run(probe: TrackedProbe) -> Expect:
        probe.publish_map(grid.msg())
        probe.publish_start(*start)
        time.sleep(0.5)
        return Expect(probe.publish_goal(*goal), goal_match(*goal), words)

    return run


register(
    "map_all_occupied",
    "StartOccupied",
    map_then_goal(GridMap(np.full((40, 60), 100, np.int8)), START, GOALS[0], "obstacle"),
)
register(
    "map_all_unknown",
    "StartOccupied",
    map_then_goal(GridMap(np.full((40, 60), -1, np.int8)), START, GOALS[0], "unknown"),
)
register(
    "map_in_another_frame_than_the_goals",
    "InvalidGoal",
    map_then_goal(GridMap(scenario_values(), frame="world"), START, GOALS[0], "world"),
)
# (a valid map): 10 um cells make robot_radius 0.1 m 10000 cells. Before the fix in
# core.grid.inflate this stalled the goal worker for minutes and allocated gigabytes.
TINY = GridMap(scenario_values(), resolution=1e-5, origin=(0.0, 0.0, 0.0))
register(
    "map_tiny_resolution_huge_inflation",
    "Success",
    map_then_goal(TINY, TINY.world(5, 3), TINY.world(36, 5)),
    log="INFO",
)


@case("map_replaced_during_a_plan", "PlannerCancelled", log="INFO")
def _map_replaced_during_a_plan(probe: TrackedProbe) -> Expect:
    """The plan on the old map is cancelled, the goal re-planned on the new one."""
    probe.set_ok(**SLOW)
    goal = BASE.world(30, 40)
    t0 = probe.publish_goal(*goal)
    probe.wait(lambda: probe.paths_since(t0), what="a first path on the old map")
    probe.set_ok(**FAST)  # the re-plan ends on its own
    map2 = GridMap(moved_gap_values())
    t1 = probe.publish_map(map2.msg())
    o = probe.wait_outcome(t1, outcome="Success", **goal_match(*goal))
    final_path(probe, t1, o)
    old = probe.wait_outcome(t0, **goal_match(*goal))
    probe.check_paths()  # the paths on map2 never go back to the old map
    return Expect(t0, {**goal_match(*goal), "request": old.values["request"]}, ("map",))


@case("invalid_map_during_a_plan", "InvalidMap")
def _invalid_map_during_a_plan(probe: TrackedProbe) -> Expect:
    """An invalid map neither cancels the plan in progress nor replaces the map."""
    probe.set_ok(iterations=10_000_000, time_budget=1.5, stop_at_optimum=False)
    goal = GOALS[1]
    t0 = probe.publish_goal(*goal)
    probe.wait(lambda: probe.paths_since(t0), what="a first path")
    msg = BASE.msg()
    _short(msg)
    t1 = probe.publish_map(msg)
    o = probe.wait_outcome(t0, **goal_match(*goal))
    assert o.outcome == "Success" and o.values["stop_reason"] == "time_budget", o.message
    return Expect(t1, {"source": "map"}, ("width*height",))


# parameters: refused with a reason, one log line and an InvalidParameters outcome
def bad_param(name: str, value, *words: str):
    def run(probe: TrackedProbe) -> Expect:
        before = probe.get(name)[name]
        t = time.monotonic()
        (result,) = probe.set(**{name: value})
        assert not result.successful
        for w in words:
            assert w.lower() in result.reason.lower(), result.reason
        assert probe.get(name)[name] == before
        return Expect(t, {"source": "parameters"}, (name, *words))

    return run


register("param_rho_1", "InvalidParameters", bad_param("rho", 1.0, "[0, 1)"))
register("param_ants_0", "InvalidParameters", bad_param("ants", 0, "range"))
register("param_iterations_too_many", "InvalidParameters", bad_param("iterations", 2**40, "range"))
register(
    "param_robot_radius_negative", "InvalidParameters", bad_param("robot_radius", -1.0, "range")
)
register("param_robot_radius_nan", "InvalidParameters", bad_param("robot_radius", NAN, "range"))
register("param_time_budget_inf", "InvalidParameters", bad_param("time_budget", INF, "range"))
register(
    "param_occupied_threshold_0", "InvalidParameters", bad_param("occupied_threshold", 0, "range")
)
register(
    "param_algorithm_unknown", "InvalidParameters", bad_param("algorithm", "dijkstra", "one of")
)
register("param_wrong_type", "InvalidParameters", bad_param("ants", "ten", "type"))
register(
    "param_heuristic_unknown", "InvalidParameters", bad_param("heuristic", "manhattan", "one of")
)
register("param_threads_negative", "InvalidParameters", bad_param("threads", -1, "range"))
register("param_threads_too_many", "InvalidParameters", bad_param("threads", 1000, "range"))
register("param_cost_weight_negative", "InvalidParameters", bad_param("cost_weight", -0.5, "range"))
register("param_cost_weight_nan", "InvalidParameters", bad_param("cost_weight", NAN, "range"))
register(
    "param_planner_frequency_negative",
    "InvalidParameters",
    bad_param("planner_frequency", -1.0, "range"),
)
register(
    "param_planner_frequency_too_high",
    "InvalidParameters",
    bad_param("planner_frequency", 500.0, "range"),
)
register(
    "param_stop_at_optimum_wrong_type",
    "InvalidParameters",
    bad_param("stop_at_optimum", "yes", "type"),
)
register(
    "param_cost_weight_too_big", "InvalidParameters", bad_param("cost_weight", 1000.0, "range")
)
register(
    "param_inflation_radius_negative",
    "InvalidParameters",
    bad_param("inflation_radius", -0.1, "range"),
)
register(
    "param_inflation_radius_inf", "InvalidParameters", bad_param("inflation_radius", INF, "range")
)
register(
    "param_cost_scaling_factor_negative",
    "InvalidParameters",
    bad_param("cost_scaling_factor", -3.0, "range"),
)
register(
    "param_cost_weight_wrong_type", "InvalidParameters", bad_param("cost_weight", "heavy", "type")
)
register("param_read_only", "InvalidParameters", bad_param("robot_pose_topic", "odom", "read-only"))


@case("param_robot_radius_at_its_maximum", "Success", log="INFO")
def _param_robot_radius_at_its_maximum(probe: TrackedProbe) -> Expect:
    """In range (100 m): everything is inflated, the start escape covers the map; no stall."""
    probe.set_ok(robot_radius=100.0)
    x, y = GOALS[1]
    return Expect(probe.publish_goal(x, y), goal_match(x, y))


# make_plan (GetPlan) requests
def service_case(goal: PoseStamped, start: PoseStamped | None = None, tol=0.0, *words: str):
    def run(probe: TrackedProbe) -> Expect:
        t = time.monotonic()
        assert probe.plan_checked(goal, start, tol).poses == []
        return Expect(t, {"source": "make_plan"}, words)

    return run


register(
    "make_plan_goal_in_another_frame",
    "InvalidGoal",
    service_case(pose(*GOALS[0], frame="odom"), None, 0.0, "odom"),
)
register(
    "make_plan_start_in_another_frame",
    "InvalidStart",
    service_case(pose(*GOALS[0]), pose(*START, frame="base_link"), 0.0, "base_link"),
)
register(
    "make_plan_nan_tolerance", "InvalidGoal", service_case(pose(*GOALS[0]), None, NAN, "tolerance")
)
register(
    "make_plan_negative_tolerance",
    "InvalidGoal",
    service_case(pose(*GOALS[0]), None, -1.0, "tolerance"),
)
register("make_plan_nan_goal", "InvalidGoal", service_case(pose(NAN, 0.0), None, 0.0, "finite"))
register(
    "make_plan_goal_outside_map",
    "GoalOutsideMapBounds",
    service_case(pose(*BASE.world(60, 5)), None, 0.0, "outside"),
)


@case("make_plan_burst_of_concurrent_calls", "Success", log="INFO")
def _make_plan_burst_of_concurrent_calls(probe: TrackedProbe) -> Expect:
    """20 calls at once: more than the node's 6 executor threads and than the default
    service queue of 10 (before the fix the extra requests were dropped, their callers
    never answered). Every one is answered with a valid path."""
    t = time.monotonic()
    reqs = []
    for i in range(20):
        r = GetPlan.Request()
        r.goal = pose(*GOALS[i % 2], 0.1 * i)
        r.start = pose(*START)
        reqs.append(r)
    futs = [probe.make_plan.call_async(r) for r in reqs]
    probe.wait(lambda: all(f.done() for f in futs), 4 * WAIT, "20 make_plan answers")
    for r, f in zip(reqs, futs, strict=True):
        path = f.result().plan
        assert path.poses, probe.outcomes_since(t)
        probe.tracker.check_service_path(path, None, to_pose2d(r.goal.pose, "map", "goal"), 0.0)
    return Expect(t, {"source": "make_plan"})


# bursts of topic goals
@case("burst_of_identical_goals", "Success", log="INFO")
def _burst_of_identical_goals(probe: TrackedProbe) -> Expect:
    """40 identical goals back to back: one outcome per accepted goal, the last a Success."""
    x, y = GOALS[1]
    t = time.monotonic()
    for _ in range(40):
        probe.publish_goal(x, y, 0.7)
    o = probe.wait_outcome(t, outcome="Success", **goal_match(x, y))
    time.sleep(1.0)  # stragglers
    burst = [q for q in probe.outcomes if q.t >= t and q.values.get("source") == "goal_pose"]
    rids = [int(q.values["request"].split("#")[1]) for q in burst]
    assert len(rids) == len(set(rids)), f"a request got two outcomes: {rids}"
    assert 1 <= len(burst) <= 40
    # every goal the node accepted got its outcome (DDS may drop some of a burst before)
    assert sorted(rids) == list(range(min(rids), max(rids) + 1)), f"goals lost: {sorted(rids)}"
    last = burst[rids.index(max(rids))]
    assert last.outcome == "Success", last.message
    assert all(q.outcome in ("Success", "PlannerCancelled") for q in burst), burst
    assert o.values["request"] in [q.values["request"] for q in burst]
    final_path(probe, t, last)
    return Expect(t, {**goal_match(x, y), "request": last.values["request"]})


@case("burst_of_malformed_goals", "InvalidGoal")
def _burst_of_malformed_goals(probe: TrackedProbe) -> Expect:
    """30 NaN goals in bursts of 5 (the goal topic keeps 10): each one refused, none lost."""
    t = time.monotonic()

    def refused() -> int:
        return len([q for q in probe.outcomes if q.t >= t and q.outcome == "InvalidGoal"])

    for k in range(6):
        for _ in range(5):
            probe.publish_goal(NAN, 0.0)
        probe.wait(lambda k=k: refused() >= 5 * (k + 1), what=f"{5 * (k + 1)} InvalidGoal")
    time.sleep(0.5)
    assert refused() == 30
    return Expect(t, {"source": "goal_pose"}, ("finite",))


# the fresh-node cases (each on its own planner, before the shared one starts)
@case("goal_before_any_map", "NoMap", fresh=True)
def _goal_before_any_map(probe: TrackedProbe) -> Expect:
    x, y = GOALS[0]
    return Expect(probe.publish_goal(x, y), goal_match(x, y), ("map",))


@case("make_plan_before_any_map", "NoMap", fresh=True)
def _make_plan_before_any_map(probe: TrackedProbe) -> Expect:
    t = time.monotonic()
    assert probe.plan_checked(pose(*GOALS[0]), pose(*START)).poses == []
    return Expect(t, {"source": "make_plan"}, ("map",))


@case("goal_before_any_start", "NoStart", fresh=True)
def _goal_before_any_start(probe: TrackedProbe) -> Expect:
    probe.publish_map(BASE.msg())
    time.sleep(0.5)
    x, y = GOALS[0]
    return Expect(probe.publish_goal(x, y), goal_match(x, y), ("start",))


FRESH = [c for c in CASES if c.fresh]
SHARED = [c for c in CASES if not c.fresh]


# --- running a case -----------------------------------------------------------------


@dataclass
class Tally:
    """Counts for the module's summary line (printed with -s / in the report)."""

    cases: int = 0
    paths: int = 0
    outcomes: dict[str, int] = field(default_factory=dict)


TALLY = Tally()


def run_case(c: Case, planner, probe: TrackedProbe, good: int) -> None:
    mark = len(planner.lines)
    exp = c.run(probe)
    o = probe.wait_outcome(exp.since, outcome=c.outcome, **exp.match)
    assert o.values["code"] == str(CODES[c.outcome]) == str(int(Outcome[_enum(c.outcome)]))
    assert o.level == LEVEL.get(c.outcome, 2), (o.level, o.message)
    msg = o.message.lower()
    for w in exp.words:
        assert w.lower() in msg, o.message
    wait_log(planner, mark, c.log, c.outcome, o.values["request"] + " ", *exp.words)
    TALLY.cases += 1
    TALLY.outcomes[c.outcome] = TALLY.outcomes.get(c.outcome, 0) + 1
    # the node still plans the next good goal
    reset(probe)
    x, y = GOALS[good % 2]
    # The reset's map and start travel on their own topics: under load they may reach the
    # node after the good goal, which then meets the case's state again (the case's own
    # outcome). Up to 10 s of that is transport, not the node: the goal is sent again.
    deadline = time.monotonic() + 10.0
    while time.monotonic() < deadline:
        t = probe.publish_goal(x, y, 0.25 * good)
        o = probe.wait_outcome(t, 60.0, **goal_match(x, y))
        if o.outcome != c.outcome or c.outcome == "Success":
            break
        time.sleep(0.5)
    plan_goal(probe, x, y, 0.25 * good)
    TALLY.paths = probe.tracker.checked
    assert planner.alive()


def _enum(label: str) -> str:
    return next(o.name for o in Outcome if o.label == label)


def reset(probe: TrackedProbe) -> None:
    """Back to the module's map, start and parameters (each a no-op when unchanged)."""
    probe.set_ok(**DEFAULTS)
    probe.publish_map(BASE.msg())
    probe.publish_start(*START)
    time.sleep(0.5)


def no_exceptions(planner) -> None:
    out = planner.output()
    for bad in ("Traceback", " failed: ", "Unknown: ", "Exception"):
        assert bad not in out, f"{bad!r} in the planner's output:\n{out[-3000:]}"


def planner_args() -> tuple[str, ...]:
    return (
        "-p",
        f"robot_radius:={RADIUS}",
        "-p",
        f"iterations:={FAST['iterations']}",
        "-p",
        f"time_budget:={FAST['time_budget']}",
    )


@pytest.mark.parametrize("c", FRESH, ids=[c.id for c in FRESH])
def test_fresh_node(c: Case) -> None:
    planner = start_planner(*planner_args())
    probe = TrackedProbe(Geometry(robot_radius=RADIUS))
    try:
        probe.wait_matched()
        run_case(c, planner, probe, 0)
        no_exceptions(planner)
    finally:
        probe.close()
        rc = planner.stop()
    assert rc == 0, planner.output()


@pytest.fixture(scope="module")
def planner():
    p = start_planner(*planner_args())
    yield p
    rc = p.stop()
    no_exceptions(p)
    assert rc == 0, f"planner exited with {rc}:\n{p.output()}"


@pytest.fixture(scope="module")
def probe(planner):
    pr = TrackedProbe(Geometry(robot_radius=RADIUS))
    pr.wait_matched()
    reset(pr)
    plan_goal(pr, *GOALS[0])
    yield pr
    pr.check_paths()
    print(
        f"\nbad-input catalogue: {TALLY.cases} cases passed, {pr.tracker.checked} paths "
        f"checked, outcomes {TALLY.outcomes}"
    )
    pr.close()


@pytest.mark.parametrize("c", SHARED, ids=[c.id for c in SHARED])
def test_bad_input(c: Case, planner, probe: TrackedProbe) -> None:
    run_case(c, planner, probe, SHARED.index(c) + 1)


@pytest.mark.parametrize(
    "arg, words",
    [("ants:=0", "ants out of range"), ("rho:=1.0", "rho"), ("algorithm:=dijkstra", "one of")],
)
def test_out_of_range_parameter_at_start_up_exits_with_a_reason(arg: str, words: str) -> None:
    """Not over DDS: the node refuses to start (exit code 1) with one line naming it."""
    out = subprocess.run(
        [*planner_command(), "--ros-args", "-p", arg],
        capture_output=True,
        text=True,
        timeout=READY_TIMEOUT,
    )
    assert out.returncode == 1, out
    assert words in out.stderr and "Traceback" not in out.stderr, out.stderr


def test_catalogue_has_at_least_25_cases() -> None:
    assert len(CASES) >= 25, len(CASES)
    assert len({c.id for c in CASES}) == len(CASES)
