#!/usr/bin/env python3
"""Limits of the node on large maps: the time budget from the goal's arrival, peak memory
against the memory budget's estimate, and a refusal with recovery.

    .venv/bin/python benchmarks/limits.py                  # sides 1000, 4000, 10000
    .venv/bin/python benchmarks/limits.py --sides 1000 2000

For each side the installed `planner` runs as a subprocess (private ROS_DOMAIN_ID,
localhost only) with its shipped defaults (time_budget 2 s, geodesic, robot_radius 0.1)
and `max_memory_mb` raised so that the map is accepted. The client publishes a side x
side map (free, 0.05 m cells, a wall across the middle with a gap at one end), a start
near one corner and, once the node has installed the map, a goal near the opposite
corner, behind the wall. Printed per side, against references measured in the same run:
the outcome and its time after the goal against the budget (overrun = time - budget),
the node's peak resident memory (VmHWM of the planner process, /proc/PID/status)
against its resident memory before the map and the estimate that `max_memory_mb` is
checked against (`ehaco_ros.pipeline.planning_bytes`; it assumes two plans at once, one
runs here). Then, with max_memory_mb 1500, the largest side is refused as InvalidMap,
the node's VmHWM is printed, and a small map plans. Nothing is asserted. Also per side,
as a reference for the overrun: the time to allocate and fill one float64 array of
side x side cells in a fresh process: the first time, at once after freeing it, and
after 5 s idle.
"""

from __future__ import annotations

import argparse
import datetime
import time
from pathlib import Path

BUDGET_S = 2.0  # the node's shipped time_budget
REFUSE_MB = 1500


def vm(pid: int, key: str) -> int:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith(key + ":"):
            return int(line.split()[1]) * 1024
    return 0


_TOUCH_CHILD = """
import sys, time
import numpy as np
n = int(sys.argv[1])
out = []
for idle in (0.0, 0.0, 5.0):
    time.sleep(idle)
    t = time.perf_counter()
    a = np.empty(n)
    a.fill(1.0)
    out.append(time.perf_counter() - t)
    del a
print(*out)
"""


def first_touch_seconds(cells: int) -> tuple[float, float, float]:
    """Reference: seconds to allocate and fill one float64 array of `cells` in a fresh
    process: the first time, again at once after freeing it, and again after 5 s idle
    (the plan's pheromone and the field's distances are such arrays, first touched
    before any stop check can run)."""
    import subprocess
    import sys

    out = subprocess.run(
        [sys.executable, "-c", _TOUCH_CHILD, str(cells)], check=True, capture_output=True, text=True
    ).stdout.split()
    return float(out[0]), float(out[1]), float(out[2])


def first_goal_outcome(probe, since: float):
    """The first outcome of a topic goal after `since`."""

    def find():
        return [x for x in probe.outcomes if x.t >= since and x.values.get("source") == "goal_pose"]

    return probe.wait(find, 120)[0]


def measure_side(side: int, threads: int) -> None:
    """One side x side map: the planner's time from the goal to its outcome against the
    budget, and its peak memory against the memory estimate."""
    from ehaco_lab.testing import dds
    from ehaco_ros.pipeline import planning_bytes

    big_map_msg, world = dds.large_map_msg, dds.large_map_world
    est = planning_bytes(side * side, threads)
    mb = int(est / 2**20 * 1.2) + 1000
    proc = dds.start_planner("-p", f"max_memory_mb:={mb}")
    probe = dds.Probe()
    try:
        probe.wait_matched()
        base = vm(proc.proc.pid, "VmRSS")
        msg = big_map_msg(side, side)
        probe.publish_map(msg)
        del msg
        probe.publish_start(*world(5, 5))
        t_map = time.monotonic()
        proc.wait_line(f"map from map: {side}x{side}", 600)
        install = time.monotonic() - t_map
        t = probe.publish_goal(*world(side - 5, side - 5))
        o = first_goal_outcome(probe, t)
        took = o.t - t
        time.sleep(0.5)
        peak = vm(proc.proc.pid, "VmHWM")
        print(f"\n== {side} x {side} ({side * side / 1e6:.0f} M cells), max_memory_mb {mb}")
        print(
            f"   map published -> installed: {install:.2f} s (conversion and "
            f"per-map preparation, on the map worker)"
        )
        print(
            f"   goal -> outcome {o.outcome}: {took:.3f} s, budget {BUDGET_S:g} s, "
            f"overrun {took - BUDGET_S:+.3f} s (target <= +0.5 s: "
            f"{'PASS' if took <= BUDGET_S + 0.5 else 'MISS'}); "
            f"{o.message[:90]}"
        )
        if "time_s" in o.values:
            inside = o.num("time_s")
            print(
                f"   in the node {inside:.3f} s (request to answer built), "
                f"{o.values.get('poses', '0')} poses: goal -> outcome beyond the plan "
                f"{took - inside:.3f} s (target <= 0.05 s: "
                f"{'PASS' if took - inside <= 0.05 else 'MISS'})"
            )
        first, again, idle = first_touch_seconds(side * side)
        print(
            f"   reference: one {side * side * 8 / 2**20:.0f} MB float64 array in a "
            f"fresh process, allocated and filled: {first:.3f} s the first time, "
            f"{again:.3f} s again at once after freeing it, {idle:.3f} s after 5 s "
            f"idle"
        )
        print(
            f"   node RSS before the map {base / 2**20:.0f} MB, peak VmHWM "
            f"{peak / 2**20:.0f} MB: planning added {(peak - base) / 2**20:.0f} MB"
        )
        print(
            f"   estimate (two plans at once, {threads} walker threads each) "
            f"{est / 2**20:.0f} MB = {est / max(peak - base, 1):.2f} x measured; "
            f"for one plan {planning_bytes(side * side, threads, 1) / 2**20:.0f} MB"
        )
    finally:
        probe.close()
        proc.stop()


def refusal(side: int) -> None:
    """A side x side map with max_memory_mb REFUSE_MB: refused (InvalidMap) at a bounded
    peak memory, and the node plans on the next map."""
    from ehaco_lab.testing import dds

    big_map_msg, world = dds.large_map_msg, dds.large_map_world
    proc = dds.start_planner("-p", f"max_memory_mb:={REFUSE_MB}")
    probe = dds.Probe()
    try:
        probe.wait_matched()
        t = probe.publish_map(big_map_msg(side, side))
        o = probe.wait_outcome(t, outcome="InvalidMap", timeout=120)
        time.sleep(0.5)
        peak = vm(proc.proc.pid, "VmHWM")
        probe.publish_map(big_map_msg(200, 200))
        probe.publish_start(*world(5, 5))
        proc.wait_line("map from map: 200x200", 60)
        t2 = probe.publish_goal(*world(195, 195))
        o2 = probe.wait_outcome(t2, source="goal_pose", timeout=60)
        print(
            f"\n== refusal: {side} x {side} with max_memory_mb {REFUSE_MB}: {o.outcome}: "
            f"{o.message}"
        )
        print(
            f"   node peak VmHWM {peak / 2**20:.0f} MB (target < 2048 MB: "
            f"{'PASS' if peak < 2 * 2**30 else 'MISS'}); next map 200 x 200: {o2.outcome}"
        )
    finally:
        probe.close()
        proc.stop()


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sides", type=int, nargs="+", default=[1000, 4000, 10000])
    args = ap.parse_args(argv)

    import rclpy

    from ehaco_lab.testing import dds
    from ehaco_lab.testing.reliability import machine
    from ehaco_ros.core.colony import available_cores

    dds.isolate_dds()  # before rclpy.init: private domain, localhost only
    rclpy.init()

    print(f"limits: {datetime.datetime.now().isoformat(timespec='seconds')} on {machine()}")
    print("command: python benchmarks/limits.py " + " ".join(str(s) for s in args.sides))
    threads = available_cores()
    try:
        for side in args.sides:
            measure_side(side, threads)
        refusal(max(args.sides))
    finally:
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
