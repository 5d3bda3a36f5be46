"""Concurrent make_plan clients: N client processes call the node's service at once.

    .venv/bin/python benchmarks/clients.py                     # 4 clients, 60 s
    .venv/bin/python benchmarks/clients.py --clients 8 --seconds 30 --map MAP.yaml

The installed `planner` runs as a subprocess with `map_yaml:=MAP` (default: the bundled
TurtleBot3 world) at its shipped defaults, on a private localhost DDS domain. The
reference, measured in this run first: one client alone, calling make_plan for
`--solo` calls in turn. Then N client processes (this script with `--client`) each call
make_plan in a loop for `--seconds` s, with random far start / goal pairs in the map's
largest region, and report every call's latency. Printed: calls made and answered
(a response arrived; with or without a path), the paths' outcome split, the latency
median and maximum against the solo median, and the planner's exit code. Exit code 0 if
every call was answered and the planner exited 0.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[3]
TB3 = REPO / "config/maps/turtlebot3_world.yaml"
CALL_TIMEOUT = 120.0  # safety net: a call unanswered this long counts as unanswered


def parse_args(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--map", type=Path, default=TB3, help="map_server YAML")
    ap.add_argument("--clients", type=int, default=4)
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--solo", type=int, default=20, help="calls of the solo reference")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--min-dist", type=float, default=2.0, help="start-goal distance, m")
    ap.add_argument("--client", type=int, default=None, help=argparse.SUPPRESS)
    return ap.parse_args(argv)


def queries(map_path: Path, n: int, seed: int, min_dist: float) -> list[tuple[tuple, tuple]]:
    """n (start, goal) pairs in world metres (x, y), at least `min_dist` m apart."""
    from ehaco_lab.testing import dds

    grid, _free, pairs = dds.map_queries(map_path, n, seed, 0.1, min_dist)
    return [tuple(map(tuple, grid.cells_to_world(np.array([s, g])))) for s, g in pairs]


def call_loop(probe, pairs, seconds: float | None, calls: int | None) -> list[dict]:
    """make_plan calls over `pairs` in turn, for `seconds` or `calls`; one record each."""
    from ehaco_lab.testing import dds

    out, k, t_end = [], 0, time.monotonic() + (seconds or 0.0)
    while (calls is not None and k < calls) or (seconds is not None and time.monotonic() < t_end):
        (sx, sy), (gx, gy) = pairs[k % len(pairs)]
        t = time.perf_counter()
        try:
            plan = probe.plan_service(dds.pose(gx, gy), dds.pose(sx, sy), 0.0)
            out.append({"s": time.perf_counter() - t, "answered": True, "poses": len(plan.poses)})
        except AssertionError:  # the harness's timeout: no answer
            out.append({"s": time.perf_counter() - t, "answered": False, "poses": 0})
        k += 1
    return out


def client_main(args) -> int:
    """One client process: calls for args.seconds, then one JSON line of records."""
    import rclpy

    from ehaco_lab.testing import dds

    dds.isolate_dds()  # EHACO_TEST_DOMAIN_ID from the parent: the planner's domain
    rclpy.init(args=[sys.argv[0]])
    probe = dds.Probe()
    try:
        probe.make_plan.wait_for_service(dds.WAIT)
        pairs = queries(args.map, 16, args.seed + 1000 * args.client, args.min_dist)
        records = call_loop(probe, pairs, args.seconds, None)
    finally:
        probe.close()
        rclpy.try_shutdown()
    print(json.dumps(records))
    return 0


def summary(name: str, records: list[dict], ref: float) -> str:
    lat = [r["s"] for r in records if r["answered"]]
    med, mx = statistics.median(lat), max(lat)
    paths = sum(1 for r in records if r["poses"] > 0)
    return (
        f"{name}: {len(records)} calls, {len(lat)} answered, {paths} with a path; latency "
        f"median {med:.3f} s ({med / ref:.2f} x solo), max {mx:.3f} s ({mx / ref:.2f} x solo)"
    )


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    if args.client is not None:
        return client_main(args)
    import rclpy

    from ehaco_lab.testing import dds

    domain = dds.isolate_dds()
    print(f"clients: {args.clients} processes x {args.seconds:g} s on {args.map.name}")
    rclpy.init(args=[sys.argv[0]])
    planner = dds.start_planner("-p", f"map_yaml:={args.map}", "-p", f"seed:={args.seed}")
    probe = dds.Probe()
    try:
        probe.make_plan.wait_for_service(dds.WAIT)
        solo = call_loop(probe, queries(args.map, 16, args.seed, args.min_dist), None, args.solo)
        ref = statistics.median(r["s"] for r in solo)
        print(summary("solo (reference)", solo, ref))
        env = dict(os.environ, EHACO_TEST_DOMAIN_ID=str(domain))
        cmd = [
            sys.executable,
            str(REPO / "benchmarks" / "clients.py"),
            "--map",
            str(args.map),
            "--seconds",
            str(args.seconds),
        ]
        cmd += ["--min-dist", str(args.min_dist)]
        procs = [
            subprocess.Popen(
                [*cmd, "--seed", str(args.seed), "--client", str(i)],
                stdout=subprocess.PIPE,
                text=True,
                env=env,
            )
            for i in range(args.clients)
        ]
        results = []
        for p in procs:
            stdout, _ = p.communicate(timeout=args.seconds + CALL_TIMEOUT + 60)
            results.append(json.loads(stdout.strip().splitlines()[-1]) if p.returncode == 0 else [])
    finally:
        probe.close()
        rc = planner.stop()
        rclpy.try_shutdown()
    every = [r for rs in results for r in rs]
    for i, rs in enumerate(results):
        print(summary(f"client {i}", rs, ref) if rs else f"client {i}: FAILED")
    print(summary(f"all {args.clients} clients", every, ref))
    problems = [ln for ln in planner.output().splitlines() if "Traceback" in ln]
    ok = all(results) and all(r["answered"] for r in every) and rc == 0 and not problems
    print(f"planner exit code {rc}; every call answered: {'yes' if ok else 'NO'}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
