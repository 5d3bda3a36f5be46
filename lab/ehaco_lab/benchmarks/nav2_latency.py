#!/usr/bin/env python3
"""Latency of the Nav2 action against make_plan, on the same node, queries and run.

    .venv/bin/python benchmarks/nav2_latency.py                 # warehouse, 20 queries
    .venv/bin/python benchmarks/nav2_latency.py --pairs 10 --maps turtlebot3_world
    .venv/bin/python benchmarks/nav2_latency.py --costmap 2000 --goals 20   # costmap at 1 Hz

The installed `planner` runs as a subprocess with `map_yaml:=<map>`, its default
parameters and the nav2_msgs test fixture (scripts/setup.sh builds it), on a private
ROS_DOMAIN_ID restricted to localhost. For each start / goal pair (drawn at random,
seeded, from the reachable free space, >= --min-dist apart) a client in this process
asks twice, with the start given explicitly:

* make_plan (nav_msgs/srv/GetPlan, tolerance = the node's goal_tolerance): time from
  the call to its answer;
* compute_path_to_pose (use_start true): time from sending the goal to its result
  (goal request, acceptance, result request and result: two round trips over DDS).

A goal's geodesic field is computed once and cached, so each pair is first planned
once by make_plan, untimed; then the two are timed on the cached field, in alternating
order, so that both measure the same planning work and differ by their front ends.
Every answer must be a path. Printed: the medians, min
and max of each, the median of the paired differences (action - make_plan), the
action's planning_time and the rest of its time (DDS both ways, the goal's acceptance,
the result request), and the
target (action median <= make_plan median + 10 ms) with PASS or MISS, and the same
bound on the median of the paired differences: the medians of the two samples move
with the queries' own spread (tens of ms between runs), which the same query's
difference does not carry. Nothing is asserted.

`--costmap N`: an N x N costmap (`map_is_costmap`, 5 cm cells, a wall with a gap, a
different cell each time so that no re-publication is ignored) is published on `map`
at `--hz` while `--goals` action goals are sent one after the other between far
corners. Printed: how many costmaps the node installed, each goal's outcome (a plan
interrupted by a map update is restarted on the new map, at most 10 times, then
PlannerCancelled), and the goal -> result times.
"""

from __future__ import annotations

import argparse
import math
import os
import signal
import statistics
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[3]
MAPS = {
    "turtlebot3_world": (REPO / "config/maps/turtlebot3_world.yaml", 2.0),
    "warehouse": (REPO / "config/maps/warehouse.yaml", 40.0),
}
TARGET_S = 0.010  # action median <= make_plan median + this


def parse_args(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--maps", nargs="+", default=["warehouse"], choices=list(MAPS))
    ap.add_argument("--pairs", type=int, default=40, help="queries per map (default %(default)s)")
    ap.add_argument("--seed", type=int, default=0, help="seed of the start/goal draw")
    ap.add_argument("--timeout", type=float, default=60.0)
    ap.add_argument("--costmap", type=int, default=0, metavar="N", help="N x N costmap mode")
    ap.add_argument("--hz", type=float, default=1.0, help="costmap rate (default %(default)s)")
    ap.add_argument("--goals", type=int, default=20, help="goals in costmap mode")
    return ap.parse_args(argv)


def main(argv=None) -> int:
    args = parse_args(argv)
    import rclpy

    from ehaco_lab.testing.dds import isolate_dds

    isolate_dds(int(os.environ["ROS_DOMAIN_ID"]) if os.environ.get("ROS_DOMAIN_ID") else None)
    print(
        f"ROS_DOMAIN_ID={os.environ['ROS_DOMAIN_ID']}; load average "
        f"{os.getloadavg()[0]:.2f}; {os.cpu_count()} CPUs"
    )
    print(pose_building())
    rclpy.init(args=[sys.argv[0]])
    try:
        if args.costmap:
            bench_costmap(args)
        else:
            for name in args.maps:
                bench_map(name, args)
    finally:
        rclpy.try_shutdown()
    print(f"load average after: {os.getloadavg()[0]:.2f}")
    return 0


def pose_building(k: int = 1500, runs: int = 5) -> str:
    """What a result's poses cost to make, in this process: `convert.new_poses` (written
    into the messages' slots) against the generated constructors, and a full pass of the
    garbage collector over this process's heap before and after `gc.freeze`."""
    import gc

    import numpy as np
    from std_msgs.msg import Header

    from ehaco_ros.ros import convert

    rng = np.random.default_rng(0)
    xy, quat, header = rng.normal(size=(k, 2)), rng.normal(size=(k, 4)), Header()

    def best(fn) -> float:
        times = []
        for _ in range(runs):
            t0 = time.perf_counter()
            fn()
            times.append(time.perf_counter() - t0)
        return min(times) * 1e3

    written = best(lambda: convert.new_poses(header, xy, quat))
    built = best(lambda: convert.constructed_poses(header, xy, quat))
    objects = len(gc.get_objects())
    full = best(gc.collect)
    gc.freeze()
    frozen = best(gc.collect)
    gc.unfreeze()
    return (
        f"{k} poses: written {written:.1f} ms, constructed {built:.1f} ms (best of {runs}); "
        f"a full collection over {objects} objects {full:.1f} ms, {frozen:.2f} ms once frozen"
    )


def bench_map(name: str, args) -> None:
    from nav_msgs.srv import GetPlan
    from rclpy.action import ActionClient

    from ehaco_lab.benchmarks import path_floor
    from ehaco_lab.benchmarks.obstacles import start_floor_server
    from ehaco_lab.testing.dds import Probe, map_queries, pose, start_planner
    from ehaco_lab.testing.nav2 import Nav2Client, fixture_env

    yaml_path, min_dist = MAPS[name]
    grid, _free, pairs = map_queries(yaml_path, args.pairs, args.seed, 0.1, min_dist)
    proc = start_planner("-p", f"map_yaml:={yaml_path}", "-p", "seed:=1", env=fixture_env())
    floor_server = start_floor_server(fixture_env())
    probe = Probe()
    try:
        probe.wait_matched()
        client = Nav2Client(probe)
        client.wait_servers()
        floor_service = probe.node.create_client(GetPlan, path_floor.SERVICE)
        floor_action = ActionClient(probe.node, client.to_pose_type, path_floor.ACTION)
        floor_action.wait_for_server(30)
        tol = float(probe.get("goal_tolerance")["goal_tolerance"])
        service, action, inside, floor = [], [], [], []

        def world(cell):
            x, y = grid.cells_to_world([cell])[0]
            return pose(x, y)

        for k, (s, g) in enumerate(pairs):
            start, goal = world(s), world(g)
            time_service(probe, goal, start, tol)  # the goal's geodesic field, not timed
            if k % 2 == 0:  # both on the cached field, in alternating order
                service.append(time_service(probe, goal, start, tol))
                action.append(time_action(client, goal, start, args.timeout, inside))
            else:
                action.append(time_action(client, goal, start, args.timeout, inside))
                service.append(time_service(probe, goal, start, tol))
            floor.append(time_floor(probe, client, floor_service, floor_action, last_poses[0]))
    except BaseException:
        print(f"the planner's last lines:\n{proc.output_unlocked()}", file=sys.stderr)
        raise
    finally:
        probe.close()
        proc.stop()
        floor_server.send_signal(signal.SIGINT)
        floor_server.wait(15)
    diffs = [a - b for a, b in zip(action, service, strict=True)]
    ms = 1e3
    print(f"{name}: {grid.width}x{grid.height} cells, {len(pairs)} queries")
    for label, xs in (("make_plan", service), ("compute_path_to_pose", action)):
        print(
            f"  {label:22s} median {statistics.median(xs) * ms:7.1f} ms "
            f"(min {min(xs) * ms:.1f}, max {max(xs) * ms:.1f})"
        )
    print(
        f"  paired difference (action - make_plan) median {statistics.median(diffs) * ms:+.1f} ms"
    )
    outside = [a - b for a, b in zip(action, inside, strict=True)]
    print(
        f"  action: planning_time median {statistics.median(inside) * ms:.1f} ms; the rest "
        f"(DDS, acceptance, result request) median {statistics.median(outside) * ms:.1f} ms"
    )
    floor_diff = [a - b for b, a in floor]
    print(
        f"  the same Paths from a server that does not plan: make_plan median "
        f"{statistics.median([b for b, _ in floor]) * ms:.1f} ms, the action median "
        f"{statistics.median([a for _, a in floor]) * ms:.1f} ms, paired difference median "
        f"{statistics.median(floor_diff) * ms:+.1f} ms (what rclpy's action costs beyond "
        "a service)"
    )
    ok = statistics.median(action) <= statistics.median(service) + TARGET_S
    verdict = "PASS" if ok else "MISS"
    print(f"  target: action median <= make_plan median + {TARGET_S * ms:g} ms: {verdict}")
    paired = "PASS" if statistics.median(diffs) <= TARGET_S else "MISS"
    print(f"  the same on the paired differences (median <= {TARGET_S * ms:g} ms): {paired}")
    assert all(math.isfinite(x) for x in service + action)


def bench_costmap(args) -> None:
    import threading

    from ehaco_lab.testing.dds import Probe, large_map_msg, large_map_world, pose, start_planner
    from ehaco_lab.testing.nav2 import Nav2Client, fixture_env

    n = args.costmap
    proc = start_planner("-p", "map_is_costmap:=true", "-p", "seed:=1", env=fixture_env())
    probe = Probe()
    stop = threading.Event()
    try:
        probe.wait_matched()
        client = Nav2Client(probe)
        client.wait_servers()
        msg = large_map_msg(n, n)
        mark = len(proc.lines)
        probe.publish_map(msg)
        proc.wait_line(f"map from map: {n}x{n}", args.timeout, start=mark)

        def republish() -> None:
            k = 0
            while not stop.wait(1.0 / args.hz):
                k += 1
                msg.data[k % n] = 50 if msg.data[k % n] == 0 else 0  # a changed costmap
                probe.publish_map(msg)

        publisher = threading.Thread(target=republish, daemon=True)
        mark = len(proc.lines)
        publisher.start()
        start, goal = pose(*large_map_world(5, 5)), pose(*large_map_world(n - 5, 5))
        times, outcomes = [], {}
        t0 = time.monotonic()
        for _ in range(args.goals):
            out = client.plan_to_pose(goal, start, timeout=args.timeout)
            key = "Success" if out.result.error_code == 0 else out.result.error_msg.split(":")[0]
            outcomes[key] = outcomes.get(key, 0) + 1
            times.append(out.t_done - out.t_sent)
        elapsed = time.monotonic() - t0
        stop.set()
        publisher.join(5)
        installs = sum("map from map:" in line for line in proc.lines[mark:])
    finally:
        stop.set()
        probe.close()
        proc.stop()
    ms = 1e3
    print(f"costmap {n}x{n} at {args.hz:g} Hz: {installs} costmaps installed in {elapsed:.1f} s")
    print(f"  {args.goals} goals: {outcomes}")
    print(
        f"  goal -> result median {statistics.median(times) * ms:.0f} ms "
        f"(min {min(times) * ms:.0f}, max {max(times) * ms:.0f})"
    )


last_poses = [0]  # the poses of the last make_plan answer


def time_service(probe, goal, start, tol: float) -> float:
    """Seconds from a make_plan call to its answer (a path)."""
    t = time.monotonic()
    path = probe.plan_service(goal, start, tol)
    took = time.monotonic() - t
    assert path.poses, "make_plan found no path"
    last_poses[0] = len(path.poses)
    return took


def time_floor(probe, client, service, action, poses: int) -> tuple[float, float]:
    """(make_plan, action) seconds for a Path of `poses` poses from `path_floor`, timed
    as `time_service` and `time_action` time the planner's."""
    from nav_msgs.srv import GetPlan

    t = time.monotonic()
    probe.call(service, GetPlan.Request(tolerance=float(poses)))
    took = time.monotonic() - t
    out = client.plan(action, client.to_pose_type.Goal(planner_id=str(poses)))
    assert out.accepted and len(out.result.path.poses) == poses
    return took, out.t_done - out.t_sent


def time_action(client, goal, start, timeout: float, inside: list | None = None) -> float:
    """Seconds from sending a compute_path_to_pose goal to its result (a path); the
    result's planning_time (the node's, from the goal's execution) goes to `inside`."""
    out = client.plan_to_pose(goal, start, timeout=timeout)
    assert out.accepted and out.result.error_code == 0, out.result.error_msg
    if inside is not None:
        t = out.result.planning_time
        inside.append(t.sec + t.nanosec * 1e-9)
    return out.t_done - out.t_sent


if __name__ == "__main__":
    sys.exit(main())
