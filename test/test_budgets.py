"""The time and memory budgets hold: a plan ends within a margin of its time budget that
a 2x overshoot fails (PlannerTimedOut when no path was found in time), and the memory
estimate that the budget is checked against bounds the peak memory a plan adds (VmHWM
from /proc/PID/status, in a fresh process per map size), without overstating it more
than 2x."""

from __future__ import annotations

import json
import math
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

from ehaco_ros.core import CancelToken, ColonyParams, field, plan
from ehaco_ros.core.stops import budget_deadline
from ehaco_ros.mapgrid import MapGrid
from ehaco_ros.pipeline import MaskOptions, Pipeline, PlannerTimedOut

# a shared machine delays a plan's stop a little; a 2x overshoot never passes
SLACK = 1.6


def two_walls(n: int) -> np.ndarray:
    free = np.ones((n, n), dtype=bool)
    free[n // 8 :, n // 3] = False
    free[: n - n // 8, 2 * n // 3] = False
    return free


def test_the_deadline_of_a_time_budget():
    assert budget_deadline(0.5, 10.0) == 10.5
    assert budget_deadline(0.0, 10.0) == budget_deadline(-1.0, 10.0) == math.inf


def test_a_deadline_passed_down_is_used_unchanged():
    """Nothing below the caller recomputes its deadline: a budget far too short for
    the run does not end it when the caller's deadline is later."""
    free = two_walls(60)
    params = ColonyParams(seed=1, iterations=3, time_budget=1e-6)
    assert plan(free, (0, 0), (59, 59), params).stop_reason == "time_budget"
    r = plan(free, (0, 0), (59, 59), params, deadline=math.inf)
    assert r.stop_reason == "completed" and r.iterations == 3


def test_the_pipeline_computes_a_missing_deadline_once_and_passes_it_down(monkeypatch):
    import ehaco_ros.pipeline.planning as P

    seen = []

    def spy(*args, **kw):
        seen.append(kw["deadline"])
        return plan(*args, **kw)

    monkeypatch.setattr(P, "plan", spy)
    pipe = Pipeline(MapGrid.from_image(np.zeros((20, 20), np.int8), 0.05, (0.0, 0.0, 0.0)))
    params = ColonyParams.geodesic(seed=1, iterations=2, time_budget=5.0)
    given = time.perf_counter() + 100.0
    pipe.plan_cells((0, 0), (19, 19), params, deadline=given)
    t0 = time.perf_counter()
    pipe.plan_cells((0, 0), (19, 19), params, smooth=True)
    t1 = time.perf_counter()
    pipe.plan_cells((0, 0), (19, 19), params.replace(time_budget=0.0))
    assert seen[0] == given
    assert t0 + 5.0 <= seen[1] <= t1 + 5.0
    assert seen[2] == math.inf


@pytest.mark.parametrize("budget", [0.3, 0.6])
def test_the_time_budget_ends_the_colony_within_its_margin(budget):
    free = two_walls(150)
    plan(free, (0, 0), (149, 149), ColonyParams(seed=1, iterations=2))  # compiled
    params = ColonyParams(seed=1, iterations=10**6, time_budget=budget)
    token = CancelToken()
    net = threading.Timer(5 * budget, token.cancel)  # a safety net if the budget is ignored
    net.start()
    t0 = time.perf_counter()
    try:
        r = plan(free, (0, 0), (149, 149), params, cancel=token)
    finally:
        net.cancel()
    wall = time.perf_counter() - t0
    assert r.stop_reason == "time_budget" and r.success
    assert 0 < r.iterations < params.iterations
    assert budget * 0.95 <= wall <= budget * SLACK, f"{wall:.3f} s for a {budget} s budget"
    assert r.time_s <= wall


def test_a_plan_without_a_path_in_time_is_planner_timed_out_at_its_deadline():
    """A 4000 x 4000 map whose geodesic field alone takes longer than the budget (16 M
    cells in 0.2 s): the pipeline raises PlannerTimedOut within the margin of the
    request's deadline (its mask setup included)."""
    n, budget = 4000, 0.2
    small = Pipeline(MapGrid.from_image(np.zeros((20, 20), np.int8), 0.05, (0.0, 0.0, 0.0)))
    small.plan_cells((0, 0), (19, 19), ColonyParams.geodesic(seed=1, iterations=2))  # compiled
    field.warm()  # and the band, the sweep and the fill of large maps (a cold cache)
    values = np.where(two_walls(n), 0, 100).astype(np.int8)
    pipe = Pipeline(MapGrid.from_image(values, 0.05, (0.0, 0.0, 0.0)))
    params = ColonyParams.geodesic(seed=1, time_budget=budget)
    t0 = time.perf_counter()
    with pytest.raises(PlannerTimedOut, match="time budget"):
        pipe.plan_cells((0, 0), (n - 1, n - 1), params, MaskOptions(), deadline=t0 + budget)
    wall = time.perf_counter() - t0
    assert wall <= budget * SLACK, f"{wall:.3f} s for a {budget} s budget"


MEMORY_PROBE = r"""
import json, sys
import numpy as np
from ehaco_ros.mapgrid import MapGrid
from ehaco_ros.pipeline import Pipeline, planning_bytes
from ehaco_ros.settings import PARAMETERS, Settings

def hwm():
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) * 1024

s = Settings.from_values({p.name: p.default for p in PARAMETERS})  # the node's defaults
params = s.colony.replace(threads=1, seed=1, time_budget=0.0, iterations=3)

def run(n):
    v = np.zeros((n, n), dtype=np.int8)
    v[n // 10 : n - n // 10, n // 2] = 100
    pipe = Pipeline(MapGrid.from_image(v, 0.05, (0.0, 0.0, 0.0)))
    got = pipe.plan_cells((n // 2, n // 10), (n // 2, n - n // 10), params,
                          s.mask_options(), smooth=True)
    assert got.result.success

run(40)  # compiled and imported before the peak is read
n = int(sys.argv[1])
base = hwm()
run(n)
print(json.dumps({"added": hwm() - base, "estimate": planning_bytes(n * n, 1, 1)}))
"""


@pytest.mark.parametrize("side", [1000, 2000, 3000])
def test_the_memory_estimate_bounds_the_measured_peak(side):
    """One plan at the node's defaults (cost, geodesic field, smoothing), one walker
    thread: planning_bytes(cells, 1, 1) >= the VmHWM it adds >= half the estimate."""
    out = subprocess.run(
        [sys.executable, "-c", MEMORY_PROBE, str(side)],
        capture_output=True,
        text=True,
        timeout=300,
        check=True,
    )
    got = json.loads(out.stdout.strip().splitlines()[-1])
    added, estimate = got["added"], got["estimate"]
    assert added <= estimate, f"{side}^2: measured {added / 2**20:.0f} MiB > estimate"
    assert estimate <= 2.0 * added, f"{side}^2: estimate {estimate / 2**20:.0f} MiB > 2x"
