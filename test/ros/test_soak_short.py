"""Soak, short form for CI: 100 consecutive plans on the TurtleBot3 map.

The node loads config/maps/turtlebot3_world.yaml itself (map_yaml). Topic goals
(a new start every 20 plans) and every 10th plan a make_plan call; each plan
waits for its outcome, every path passes the shared invariants. The resident
memory (VmRSS of the node, /proc/PID/status) is read after plan WARMUP and at
the end; the growth is printed and bounded by the long form's 20 MB target (about
+4 MB with the node's malloc arena cap). The long form, 1000 plans, is
benchmarks/soak.py.
"""

from __future__ import annotations

import os

import pytest

from ehaco_lab.testing.dds import start_planner
from ehaco_lab.testing.invariants import Geometry, TrackedProbe
from ehaco_lab.testing.reliability import TB3_YAML, run_soak

PLANS = int(os.environ.get("EHACO_SOAK_PLANS", "100"))
WARMUP = 20
GROWTH_BOUND_MB = 20.0


@pytest.fixture(scope="module")
def planner():
    p = start_planner(
        "-p",
        f"map_yaml:={TB3_YAML}",
        "-p",
        "iterations:=10",
        "-p",
        "time_budget:=5.0",
        "-p",
        "seed:=1",  # fixed queries (seed 0) and colony seed: the same plans every run
    )
    yield p
    assert p.stop() == 0, p.output()


def test_consecutive_plans_on_the_turtlebot3_map(planner) -> None:
    probe = TrackedProbe(Geometry(robot_radius=0.1))
    try:
        probe.wait_matched()
        rep = run_soak(planner, probe, PLANS, warmup=WARMUP)
    finally:
        probe.close()
    print("\nsoak (short form):\n  " + "\n  ".join(rep.lines()))
    assert rep.successes == PLANS, rep.failures
    assert rep.paths_checked >= PLANS - rep.service_plans
    assert rep.log_problems == []
    assert rep.growth_mb < GROWTH_BOUND_MB, rep.rss_kb
    assert max(rep.threads) - min(rep.threads) <= 8, rep.threads
