"""Load, short form for CI: goals at 50 Hz for 4 s while the map changes at 2 Hz.

The map alternates between two versions (each one a real update that preempts
the plan in progress) and make_plan is called every 0.5 s meanwhile. The node
must stay responsive (every GetPlan answered within LOAD_BOUND_S, a safety
bound for a loaded CI machine, not a performance target), plan the last goal,
log no exception and keep its thread count bounded; every path it publishes
passes the shared invariants. The long form (20 s) is benchmarks/load.py, or
EHACO_LOAD_SECONDS=20 here.
"""

from __future__ import annotations

import os

import pytest

from ehaco_lab.testing.dds import start_planner
from ehaco_lab.testing.invariants import FAST, Geometry, TrackedProbe
from ehaco_lab.testing.reliability import run_load

SECONDS = float(os.environ.get("EHACO_LOAD_SECONDS", "4"))
LOAD_BOUND_S = float(os.environ.get("EHACO_LOAD_BOUND_S", "10"))
#: threads the node may add under load: its executor pool grows on demand up to 6
THREAD_SLACK = 8


@pytest.fixture(scope="module")
def planner():
    p = start_planner(
        "-p",
        "robot_radius:=0.1",
        "-p",
        f"iterations:={FAST['iterations']}",
        "-p",
        f"ants:={FAST['ants']}",
        "-p",
        f"time_budget:={FAST['time_budget']}",
    )
    yield p
    assert p.stop() == 0, p.output()


def test_goals_at_50_hz_with_map_updates_at_2_hz(planner) -> None:
    probe = TrackedProbe(Geometry(robot_radius=0.1))
    try:
        probe.wait_matched()
        rep = run_load(planner, probe, SECONDS, goal_hz=50.0, map_hz=2.0)
    finally:
        probe.close()
    print("\nload (short form):\n  " + "\n  ".join(rep.lines()))
    assert rep.goals_sent == int(SECONDS * 50)
    assert rep.maps_sent >= int(SECONDS * 2) - 1
    # responsive: every GetPlan during the burst answered, with a path, within the bound
    assert rep.service_calls >= 2
    assert max(rep.service_latency_s) <= LOAD_BOUND_S, rep.service_latency_s
    assert rep.service_empty == 0
    # the last goal gets its plan; nothing but successes and preemptions
    assert rep.last_goal_ok
    assert set(rep.outcomes) <= {"Success", "PlannerCancelled"}, rep.outcomes
    # nothing lost: every goal the node accepted got an outcome; a second one only from a
    # re-plan on a new map (replan_on_map_update), so at most one per map sent
    assert rep.goals_accepted > 0 and rep.goals_answered == rep.goals_accepted
    assert rep.duplicate_outcomes <= rep.maps_sent
    assert rep.plans_received > 0 and rep.paths_checked >= rep.plans_received
    # no exception, bounded threads
    assert rep.log_problems == []
    assert rep.threads_max <= rep.threads_before + THREAD_SLACK, rep.lines()
    assert rep.threads_after <= rep.threads_before + THREAD_SLACK
