"""A first start with an empty numba cache: requests sent while the kernels compile are
planned once the node is ready, the node serves meanwhile, and its readiness status on
/diagnostics says WARN (what is loading) until it is ready, then OK. A cleanup while
the kernels compile leaves the node unconfigured and silent until it is configured
again; a stop while a kernel still compiles ends the process at once, with exit status 0.

The planner runs with NUMBA_CACHE_DIR set to a new empty directory, so it compiles its
kernels (many seconds); the goal, the start and a make_plan call go out as soon as
discovery has matched the planner's endpoints, long before its `ready:` line.
"""

from __future__ import annotations

import os
import time

import numpy as np
import pytest
import yaml
from checks import Lifecycle, check_path
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from lifecycle_msgs.msg import Transition
from nav_msgs.srv import GetPlan
from PIL import Image
from rclpy.qos import DurabilityPolicy, QoSProfile

from ehaco_lab.testing.dds import (
    READY_TIMEOUT,
    GridMap,
    PlannerProcess,
    Probe,
    planner_command,
    pose,
)

H, W = 30, 40
# A volatile subscriber that matches while the kernels load gets the WARN status within
# this: at the 1 Hz timer's tick alone, each of MATCH_SUBSCRIBERS would be half likely to
# (all five: 3 %), and a later subscriber starts right after a tick.
MATCH_WITHIN_S = 0.5
MATCH_SUBSCRIBERS = 5
# SIGINT this long after the ready line reaches the node while its deferred step
# compiles the chunk driver (2-3 s after a cache miss)
STOP_AFTER_READY_S = 1.0
STOPS = 2  # cold starts stopped so (each compiles for about 20 s)
IN_FLIGHT_S = 0.2  # a status published before a transition's answer may arrive after it
CHUNK_READY = "the chunk driver of small maps ready"


def values() -> np.ndarray:
    v = np.zeros((H, W), dtype=np.int8)
    v[15, 0:32] = 100  # a wall with a gap at its right end
    return v


MAP = GridMap(values(), resolution=0.25, origin=(0.0, 0.0, 0.0))
START, GOAL = MAP.world(3, 3), MAP.world(27, 3)


def write_map_yaml(folder) -> str:
    """MAP as a map_server YAML + PGM (image row 0 = the top = the last grid row)."""
    gray = np.where(MAP.values == 100, 0, 254).astype(np.uint8)
    Image.fromarray(np.flipud(gray), mode="L").save(folder / "cold.pgm")
    doc = {
        "image": "cold.pgm",
        "resolution": MAP.resolution,
        "origin": list(MAP.origin),
        "negate": 0,
        "occupied_thresh": 0.65,
        "free_thresh": 0.196,
    }
    (folder / "cold.yaml").write_text(yaml.safe_dump(doc))
    return str(folder / "cold.yaml")


def first_readiness(probe: Probe) -> tuple[float, bytes]:
    """(seconds from a new volatile /diagnostics subscription of `probe`'s node to its
    first readiness status, that status's level); the subscription is destroyed after."""
    got: list[tuple[float, bytes]] = []

    def on_diag(msg: DiagnosticArray) -> None:
        for st in msg.status:
            if st.name.endswith(": readiness"):
                got.append((time.monotonic(), st.level))

    t0 = time.monotonic()
    sub = probe.node.create_subscription(DiagnosticArray, "/diagnostics", on_diag, 10)
    try:
        probe.wait(lambda: got, 5.0, "a readiness status")
    finally:
        probe.node.destroy_subscription(sub)
    return got[0][0] - t0, got[0][1]


def cold_planner(folder) -> PlannerProcess:
    """The planner on MAP (map_yaml) with a new empty numba cache under `folder`."""
    cache = folder / "numba-cache"
    cache.mkdir()
    params = [f"map_yaml:={write_map_yaml(folder)}", "robot_radius:=0.0"]
    cmd = planner_command() + ["--ros-args"] + [w for p in params for w in ("-p", p)]
    return PlannerProcess(cmd, {**os.environ, "NUMBA_CACHE_DIR": str(cache)})


def test_requests_sent_while_the_kernels_compile_are_planned_once_ready(tmp_path):
    planner = cold_planner(tmp_path)
    probe = Probe()
    try:
        # the subscriptions and the service come up before the kernels compile
        probe.wait_matched(READY_TIMEOUT)
        probe.publish_start(*START)
        t_goal = probe.publish_goal(*GOAL, 0.5)
        req = GetPlan.Request(start=pose(*START), goal=pose(*GOAL, -0.5), tolerance=0.0)
        call = probe.make_plan.call_async(req)
        assert "ready:" not in planner.output(), "needs a cold start: the node was ready"
        # the executor serves while the kernels compile
        assert probe.get("ants") == {"ants": 10}
        # the readiness status says what is loading (once a second, and on each match)
        warn = probe.wait(lambda: [o for o in probe.readiness if o.level == 1], READY_TIMEOUT)
        assert "ready:" not in planner.output(), "needs a cold start: the node became ready"
        assert warn[0].values == {"ready": "false"}, warn[0]
        assert warn[0].message.startswith("loading the numba kernels: "), warn[0].message
        assert "algorithm ehaco, heuristic geodesic" in warn[0].message, warn[0].message
        # a volatile subscriber gets the WARN status when it matches, not at the next tick
        for _ in range(MATCH_SUBSCRIBERS):
            seconds, level = first_readiness(probe)
            assert level == DiagnosticStatus.WARN and seconds < MATCH_WITHIN_S, planner.output()
        assert "ready:" not in planner.output(), "needs a cold start: the node became ready"

        ready = planner.wait_line("ready:", READY_TIMEOUT)
        o = probe.wait_outcome(t_goal, READY_TIMEOUT, source="goal_pose")
        assert o.outcome == "Success", o.message
        path = probe.wait(lambda: probe.paths_since(t_goal), what="a path")[-1]
        check_path(path, MAP, START, GOAL, 0.5, any_angle=True)
        probe.wait(call.done, READY_TIMEOUT, "the make_plan answer")
        check_path(call.result().plan, MAP, START, GOAL, -0.5, any_angle=True)
        o = probe.wait_outcome(t_goal, source="make_plan")
        assert o.outcome == "Success", o.message
        # one outcome per request: the goal waited for the node, it was not refused
        assert [x for x, _ in probe.outcomes_since(t_goal)] == ["Success", "Success"]
        # the warm-up says what it compiled, before the ready line
        lines = planner.output().splitlines()
        said = next(i for i, line in enumerate(lines) if "specialisations compiled" in line)
        assert said < lines.index(ready)
        assert "0 loaded from numba's cache" in lines[said], lines[said]
        assert "algorithm ehaco, heuristic geodesic, a traversal cost, smoothing" in lines[said]
        # then the readiness status is OK, and no WARN follows it
        ok = probe.wait(lambda: [o for o in probe.readiness if o.level == 0], READY_TIMEOUT)
        assert ok[0].values == {"ready": "true"} and ok[0].message.startswith("ready: ")
        assert probe.readiness[-1].level == 0, probe.readiness[-1]
        # a subscriber that comes later gets the OK status: with transient-local
        # durability the latched one (and the one sent on its match), volatile the one
        # sent on its match (no other follows: the OK status is sent once)
        late = []
        qos = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
        probe.node.create_subscription(DiagnosticArray, "/diagnostics", late.append, qos)
        probe.wait(lambda: [m for m in late if m.status[0].name.endswith(": readiness")])
        assert {m.status[0].level for m in late} == {DiagnosticStatus.OK}, late
        assert first_readiness(probe)[1] == DiagnosticStatus.OK
        # the chunk driver of small maps came after ready (its compile counts as the
        # warm-up's, not as a plan's first use), and a plan after it is planned with it
        assert "the chunk driver of small maps comes next" in lines[said], lines[said]
        planner.wait_line(CHUNK_READY, READY_TIMEOUT)
        t_after = probe.publish_goal(*GOAL, 0.5)
        o = probe.wait_outcome(t_after, READY_TIMEOUT, source="goal_pose")
        assert o.outcome == "Success", o.message
        assert "compiled on first use" not in planner.output(), planner.output()
    finally:
        probe.close()
        rc = planner.stop()
    assert rc == 0, planner.output()


@pytest.mark.parametrize("attempt", range(STOPS))
def test_a_stop_while_a_kernel_compiles_ends_the_node_at_once_with_status_0(tmp_path, attempt):
    # Finalising the interpreter under a compile in LLVM killed the node with SIGSEGV or
    # SIGABRT in half such stops or more (benchmarks/cold_start.py --parts stop; 2 of 4
    # runs of this test failed so): hence STOPS of them.
    cache = tmp_path / "numba-cache"
    cache.mkdir()
    planner = PlannerProcess(planner_command(), {**os.environ, "NUMBA_CACHE_DIR": str(cache)})
    try:
        planner.wait_line("ready:", READY_TIMEOUT)
        time.sleep(STOP_AFTER_READY_S)
        assert CHUNK_READY not in planner.output(), "needs a compile in progress at the stop"
    finally:
        t0 = time.monotonic()
        rc = planner.stop()
        seconds = time.monotonic() - t0
    assert rc == 0, planner.output()[-3000:]
    assert CHUNK_READY not in planner.output(), "the stop waited for the compile"
    assert seconds < 5.0, seconds  # a safety net: the stop takes a fraction of a second


def test_a_cleanup_while_the_kernels_compile_leaves_the_node_silent_until_configured(tmp_path):
    planner = cold_planner(tmp_path)
    probe = Probe()
    life = Lifecycle(probe)
    try:
        probe.wait(lambda: [o for o in probe.readiness if o.level == 1], READY_TIMEOUT)
        assert life.change(Transition.TRANSITION_DEACTIVATE)
        assert life.change(Transition.TRANSITION_CLEANUP)
        assert "ready:" not in planner.output(), "needs a cleanup while the kernels compile"
        # (a status sent before the cleanup may still be on its way for a moment)
        cleaned, lines = time.monotonic() + IN_FLIGHT_S, len(planner.lines)
        # the warm-up of the configuration cleaned up ends: it says so, not "ready"
        planner.wait_line("specialisations compiled", READY_TIMEOUT, start=lines)
        time.sleep(1.5)  # a readiness tick would have come
        since = [o for o in probe.readiness if o.t > cleaned]
        assert since == [], since
        assert "ready:" not in planner.output(), planner.output()
        assert life.state() == "unconfigured"
        # configured again, it gets ready (the kernels are compiled now) and plans
        assert life.change(Transition.TRANSITION_CONFIGURE)
        assert life.change(Transition.TRANSITION_ACTIVATE)
        planner.wait_line("ready:", READY_TIMEOUT, start=lines)
        probe.wait(lambda: [o for o in probe.readiness if o.t > cleaned and o.level == 0])
        req = GetPlan.Request(start=pose(*START), goal=pose(*GOAL), tolerance=0.0)
        check_path(probe.call(probe.make_plan, req).plan, MAP, START, GOAL, 0.0, any_angle=True)
    finally:
        probe.close()
        rc = planner.stop()
    assert rc == 0, planner.output()
