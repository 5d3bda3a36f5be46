#!/usr/bin/env python3
"""Load (long form): goals at 50 Hz for 20 s while the map changes at 2 Hz.

    .venv/bin/python benchmarks/load.py                   # 20 s, 50 Hz goals, 2 Hz maps
    .venv/bin/python benchmarks/load.py --seconds 60 --goal-hz 100

The installed `planner` runs as a subprocess (ehaco_lab.testing.dds: private
ROS_DOMAIN_ID, localhost only) on the 40 x 60 test map of the bad-input
catalogue, with a fast colony (30 iterations x 10 ants) unless -p says
otherwise. The client (ehaco_lab.testing.reliability `run_load`) publishes a goal
every 1/goal_hz s, cycling through 8 goals (the last one a goal of its own), a
new map every 1/map_hz s (alternating two versions, so each one is an update
that preempts the plan in progress), and calls make_plan every 0.5 s with an
explicit start while the burst lasts. Printed: goals sent, plans received,
outcomes, GetPlan latency (max, median) during the burst, the node's thread
count (min, max; /proc/PID/status), whether the last goal got its plan, and
exception lines in the node's log. Every path passes the shared invariants
(ehaco_lab.testing.invariants). Exit code 0 if all of that held (responsiveness
bound: --bound s per GetPlan), else 1.
"""

from __future__ import annotations

import argparse
import os
import sys


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seconds", type=float, default=20.0)
    ap.add_argument("--goal-hz", type=float, default=50.0)
    ap.add_argument("--map-hz", type=float, default=2.0)
    ap.add_argument(
        "--bound",
        type=float,
        default=1.0,
        help="max GetPlan latency during the burst, s (default %(default)s)",
    )
    ap.add_argument("-p", "--param", action="append", default=[], metavar="NAME:=VALUE")
    args = ap.parse_args(argv)

    from ehaco_lab.testing.invariants import FAST
    from ehaco_lab.testing.reliability import planner_run, run_load

    ros_args = ["-p", "robot_radius:=0.1"]
    for k in ("iterations", "ants", "time_budget"):
        ros_args += ["-p", f"{k}:={FAST[k]}"]
    for p in args.param:
        ros_args += ["-p", p]
    with planner_run("load", ros_args, 0.1) as run:
        rep = run_load(run.planner, run.probe, args.seconds, args.goal_hz, args.map_hz)
    rc = run.rc
    print("\n".join(rep.lines()))
    print(f"planner exit code: {rc}; load average after: {os.getloadavg()[0]:.2f}")
    for line in rep.log_problems[:10]:
        print("log: " + line)
    lat = max(rep.service_latency_s, default=float("inf"))
    expected = {"Success", "PlannerCancelled"}
    ok = (
        rep.last_goal_ok
        and not rep.log_problems
        and rc == 0
        and rep.service_empty == 0
        and lat <= args.bound
        and set(rep.outcomes) <= expected
    )
    print(f"held: {'yes' if ok else 'NO'} (GetPlan bound {args.bound:g} s)")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
