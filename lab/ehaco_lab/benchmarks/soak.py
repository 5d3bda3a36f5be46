#!/usr/bin/env python3
"""Soak (long form): 1000 consecutive plans on the TurtleBot3 map, memory growth.

    .venv/bin/python benchmarks/soak.py                  # 1000 plans, node defaults
    .venv/bin/python benchmarks/soak.py --plans 200 -p iterations:=10

The installed `planner` runs as a subprocess (ehaco_lab.testing.dds: private
ROS_DOMAIN_ID, localhost only) with `map_yaml:=config/maps/turtlebot3_world.yaml`
and its default parameters unless -p says otherwise. One client sends the plans
one after the other (ehaco_lab.testing.reliability `run_soak`): topic goals between
random reachable cells, a new start every 20 plans, every 10th plan a
make_plan call; every path passes the shared invariants (ehaco_lab.testing.invariants).
The node's VmRSS (/proc/PID/status) is read every 10 plans; the figures are
the RSS after the warm-up (plan 50) and at the end, the growth against the
20 MB target, the trend (least squares over the post-warm-up samples)
and plans/s. Exit code 0 when every plan succeeded, the invariants held and
the growth is below the target, else 1.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--plans", type=int, default=1000)
    ap.add_argument("--warmup", type=int, default=50)
    ap.add_argument("--target-mb", type=float, default=20.0)
    ap.add_argument("--seed", type=int, default=0, help="seed of the start/goal draw")
    ap.add_argument("-p", "--param", action="append", default=[], metavar="NAME:=VALUE")
    ap.add_argument("--rss-csv", default=None, help="write (plans, VmRSS kB) samples here")
    args = ap.parse_args(argv)

    from ehaco_lab.testing.reliability import TB3_YAML, planner_run, run_soak

    ros_args = ["-p", f"map_yaml:={TB3_YAML}"]
    for p in args.param:
        ros_args += ["-p", p]
    radius = next(
        (float(p.split(":=")[1]) for p in args.param if p.startswith("robot_radius:=")), 0.1
    )

    def progress(done: int, rep) -> None:
        if done % 100 == 0:
            print(f"  {done} plans, VmRSS {rep.rss_kb[-1][1] / 1024:.1f} MB", flush=True)

    with planner_run("soak", ros_args, radius) as run:
        rep = run_soak(
            run.planner,
            run.probe,
            args.plans,
            warmup=args.warmup,
            robot_radius=radius,
            seed=args.seed,
            progress=progress,
        )
    rc = run.rc
    print("\n".join(rep.lines(args.target_mb)))
    print(f"planner exit code: {rc}; load average after: {os.getloadavg()[0]:.2f}")
    if args.rss_csv:
        Path(args.rss_csv).write_text(
            "plans,vmrss_kb\n" + "".join(f"{n},{kb}\n" for n, kb in rep.rss_kb)
        )
    ok = (
        rep.successes == rep.plans
        and not rep.log_problems
        and rc == 0
        and rep.growth_mb < args.target_mb
    )
    for line in rep.log_problems[:10]:
        print("log: " + line)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
