"""The lifecycle, driven from outside through lifecycle_msgs services, as `ros2 lifecycle`
and nav2_lifecycle_manager drive it: unconfigured -> configure -> activate -> deactivate
-> activate -> cleanup -> configure, planning only while active."""

from __future__ import annotations

import time

import numpy as np
import pytest
from lifecycle_msgs.msg import Transition
from lifecycle_msgs.srv import ChangeState, GetState

from ehaco_lab.testing.dds import READY_TIMEOUT, GridMap, PlannerProcess, Probe, planner_command
from ehaco_lab.testing.dds import pose as pose_msg

H, W = 30, 50


def values() -> np.ndarray:
    v = np.zeros((H, W), dtype=np.int8)
    v[0:22, 25] = 100  # a wall with a gap in the top rows
    return v


MAP = GridMap(values(), resolution=0.25, origin=(0.0, 0.0, 0.0))
START, GOAL = MAP.world(3, 3), MAP.world(3, 35)
PARAMS = ("-p", "robot_radius:=0.0", "-p", "ants:=6", "-p", "iterations:=8")


class Lifecycle:
    """A client of the planner's lifecycle services."""

    def __init__(self, probe: Probe, name: str = "ehaco_planner") -> None:
        self.probe = probe
        self.get_client = probe.node.create_client(GetState, f"/{name}/get_state")
        self.change_client = probe.node.create_client(ChangeState, f"/{name}/change_state")

    def state(self) -> str:
        return self.probe.call(self.get_client, GetState.Request()).current_state.label

    def change(self, transition: int) -> bool:
        req = ChangeState.Request()
        req.transition.id = transition
        return self.probe.call(self.change_client, req, timeout=READY_TIMEOUT).success


@pytest.fixture(scope="module")
def planner():
    p = PlannerProcess(planner_command() + ["--ros-args", "-p", "autostart:=false", *PARAMS])
    try:
        p.wait_line("unconfigured (autostart is false)", READY_TIMEOUT)
    except BaseException:
        p.stop()
        raise
    yield p
    assert p.stop() == 0, p.output()


@pytest.fixture(scope="module")
def probe(planner):
    pr = Probe()
    yield pr
    pr.close()


@pytest.fixture(scope="module")
def life(probe):
    return Lifecycle(probe)


def _goal_gets(probe: Probe, outcome: str) -> float:
    t = probe.publish_goal(*GOAL)
    probe.wait_outcome(t, source="goal_pose", outcome=outcome)
    return t


def test_unconfigured_with_autostart_false_and_its_parameters_are_served(planner, probe, life):
    assert life.state() == "unconfigured"
    assert probe.get("autostart", "ants") == {"autostart": False, "ants": 6}
    assert "ready:" not in planner.output()


def test_configure_then_inactive_plans_nothing(planner, probe, life):
    assert life.change(Transition.TRANSITION_CONFIGURE)
    assert life.state() == "inactive"
    planner.wait_line("ready:", READY_TIMEOUT)  # the kernels compiled at configure
    probe.wait_matched()
    probe.publish_map(MAP.msg())
    probe.publish_start(*START)
    t = _goal_gets(probe, "PlannerInactive")
    assert probe.plan_service(pose_msg(*GOAL), pose_msg(*START)).poses == []
    probe.wait_outcome(t, source="make_plan", outcome="PlannerInactive")
    time.sleep(0.5)
    assert probe.paths_since(t) == []


def test_activate_plans_deactivate_stops_and_activate_plans_again(planner, probe, life):
    assert life.change(Transition.TRANSITION_ACTIVATE)
    assert life.state() == "active"
    t = _goal_gets(probe, "Success")
    probe.wait(lambda: probe.paths_since(t), what="a path while active")
    assert len(probe.plan_service(pose_msg(*GOAL), pose_msg(*START)).poses) >= 2

    assert life.change(Transition.TRANSITION_DEACTIVATE)
    assert life.state() == "inactive"
    t = _goal_gets(probe, "PlannerInactive")
    time.sleep(0.5)
    assert probe.paths_since(t) == []

    assert life.change(Transition.TRANSITION_ACTIVATE)
    t = _goal_gets(probe, "Success")
    probe.wait(lambda: probe.paths_since(t), what="a path once active again")


def test_cleanup_frees_the_map_and_configure_starts_over(planner, probe, life):
    assert life.change(Transition.TRANSITION_DEACTIVATE)
    n = len(planner.lines)
    assert life.change(Transition.TRANSITION_CLEANUP)
    assert life.state() == "unconfigured"
    assert life.change(Transition.TRANSITION_CONFIGURE)
    assert life.change(Transition.TRANSITION_ACTIVATE)
    # The map is latched by the probe, so it arrives again; the start does not.
    t = probe.publish_goal(*GOAL)
    got = probe.wait_outcome(t, source="goal_pose")
    assert got.outcome in ("NoStart", "NoMap"), got.values
    probe.publish_start(*START)
    planner.wait_line("map from map", 30.0, start=n)
    _goal_gets(probe, "Success")
    assert "Traceback" not in planner.output()


def test_deactivate_activate_every_2_s_during_a_50_hz_goal_flood(planner, probe, life):
    """No path arrives while the node is inactive, nothing crashes, and the last goal
    after the flood is planned."""
    assert life.state() == "active"
    goals = [MAP.world(3, 35), MAP.world(25, 45), MAP.world(27, 5), MAP.world(12, 40)]
    inactive: list[tuple[float, float]] = []  # (deactivated, activate requested)
    t0 = time.monotonic()
    next_toggle, active, k = t0 + 2.0, True, 0
    while time.monotonic() - t0 < 10.0:
        probe.publish_goal(*goals[k % len(goals)])
        k += 1
        if time.monotonic() >= next_toggle:
            if active:
                assert life.change(Transition.TRANSITION_DEACTIVATE)
                inactive.append((time.monotonic(), float("inf")))
            else:
                inactive[-1] = (inactive[-1][0], time.monotonic())
                assert life.change(Transition.TRANSITION_ACTIVATE)
            active = not active
            next_toggle += 2.0
        time.sleep(0.02)
    if not active:
        inactive[-1] = (inactive[-1][0], time.monotonic())
        assert life.change(Transition.TRANSITION_ACTIVATE)
    assert len(inactive) >= 2
    # 50 ms for a path published before the deactivation's answer to arrive
    late = [p.t for p in list(probe.paths) for a, b in inactive if a + 0.05 < p.t < b]
    assert late == [], f"{len(late)} paths arrived while inactive"
    outcomes = {o for o, _message in probe.outcomes_since(t0)}
    assert "PlannerInactive" in outcomes and "Success" in outcomes, outcomes
    assert outcomes <= {"Success", "PlannerCancelled", "PlannerInactive"}, outcomes
    t = _goal_gets(probe, "Success")
    probe.wait(lambda: probe.paths_since(t), what="a path after the flood")
    assert planner.alive() and "Traceback" not in planner.output()
