#!/usr/bin/env python3
"""make_plan on generated obstacle maps, client side, against a C++ A* on the same weights.

    .venv/bin/python benchmarks/obstacles.py                     # 3 seeds, 100 pairs in all
    .venv/bin/python benchmarks/obstacles.py --seeds 1 --pairs 20 --size 1000

Per seed, a `--size` x `--size` map at `--resolution` m (`core.generate_obstacle_map`:
random squares and discs until 20 % of the cells are blocked) is written as a map_server
file, and the installed `planner` runs on it as a subprocess at its shipped defaults
with Nav2's global costmap parameters (robot_radius 0.22, inflation_radius 0.7,
cost_scaling_factor 3; `-p NAME:=VALUE` overrides), on a private localhost DDS domain.
The pairs (`--pairs` in all, split over the seeds) are drawn in the largest region of
the node's free mask, more than `--min-dist` m apart. Each pair is one make_plan call
timed in this client (the request sent to the response deserialised); next to it, the
plan's time inside the node (its outcome's `time_s`) and the poses of the answer, whose
deserialisation in a Python client is part of the client's time. The client subscribes
to no pheromone map (so the node builds none), as a client asking for plans would not.
After each call, the floor: a Path of as many poses from `path_floor`, a server in its
own process that does not plan, timed the same way; "beyond the floor" is the client's
time less it, what planning adds to a make_plan answer in a Python client. Of the floor,
the client's own share is printed too: rclpy deserialising each answer's Path from its
bytes in this process (`deserialize_message`, timed apart after the call).

The reference, measured in this run on the same pairs: pyastar2d's C++ A*
(`astar_path`, 8-connected, the call timed with its own flatten) on the node's traversal
cost as per-cell weights 1 + cost_weight x cost / 100, blocked cells infinite. It
charges the weight of the entered cell for a diagonal move as for a straight one, so its
paths are longer. Printed per seed and in all: the average, median and maximum time,
the average length (m), and the mean and maximum traversal cost (percent) at the path's
poses (the node's) or cells (the A*'s). Targets (PASS / MISS, nothing asserted):
average <= 0.06 s and <= 2.5 x pyastar2d's average, client side; the same bounds are
also checked for the time beyond the floor.
"""

from __future__ import annotations

import argparse
import math
import os
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

NAV2_COSTMAP = {"robot_radius": 0.22, "inflation_radius": 0.7, "cost_scaling_factor": 3.0}
TARGET_AVG_S, TARGET_VS_ASTAR = 0.06, 2.5


def parse_args(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--size", type=int, default=2000, help="map side, cells")
    ap.add_argument("--resolution", type=float, default=0.05, help="m per cell")
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3], help="map seeds")
    ap.add_argument("--pairs", type=int, default=100, help="make_plan calls in all")
    ap.add_argument("--min-dist", type=float, default=3.0, help="start-goal distance, m")
    ap.add_argument("--colony-seed", type=int, default=1, help="the planner's seed")
    ap.add_argument("-p", "--param", action="append", default=[], metavar="NAME:=VALUE")
    return ap.parse_args(argv)


def write_map(free: np.ndarray, resolution: float, folder: Path, name: str) -> Path:
    """`free` (row 0 = y 0) as a map_server YAML + PGM at the origin; the YAML's path."""
    import yaml
    from PIL import Image

    gray = np.where(free, 254, 0).astype(np.uint8)
    Image.fromarray(np.flipud(gray), mode="L").save(folder / f"{name}.pgm")
    doc = {
        "image": f"{name}.pgm",
        "resolution": resolution,
        "origin": [0.0, 0.0, 0.0],
        "negate": 0,
        "occupied_thresh": 0.65,
        "free_thresh": 0.196,
    }
    out = folder / f"{name}.yaml"
    out.write_text(yaml.safe_dump(doc))
    return out


def settings(overrides: list[str], seed: int):
    """The node's defaults with Nav2's costmap parameters, the seed and the overrides:
    (values by name, Settings)."""
    from ehaco_ros.settings import PARAMETERS, Settings

    values = {s.name: s.default for s in PARAMETERS}
    values.update(NAV2_COSTMAP, seed=seed)
    for p in overrides:
        k, v = p.split(":=", 1)
        d = values[k]
        values[k] = (v.lower() == "true") if isinstance(d, bool) else type(d)(v)
    return values, Settings.from_values(values)


def measure(cells: np.ndarray, cost: np.ndarray, resolution: float) -> tuple[float, float, float]:
    """(length m, mean cost, max cost) of a path of (row, col) points (float or int)."""
    pts = np.asarray(cells, dtype=np.float64)
    length = float(np.hypot(*np.diff(pts, axis=0).T).sum()) * resolution if len(pts) > 1 else 0.0
    rc = np.rint(pts).astype(np.int64)
    c = cost[rc[:, 0], rc[:, 1]].astype(np.float64)
    return length, float(c.mean()), float(c.max())


def astar_reference(free, cost, pairs, cost_weight: float, resolution: float) -> list[dict]:
    """pyastar2d on the per-cell weights, one record per pair."""
    import pyastar2d

    weights = (1.0 + cost_weight * cost.astype(np.float32) / 100.0).astype(np.float32)
    weights[~free] = np.inf
    out = []
    for s, g in pairs:
        t0 = time.perf_counter()
        path = pyastar2d.astar_path(weights, s, g, allow_diagonal=True)
        dt = time.perf_counter() - t0
        out.append({"s": dt, "ok": path is not None, **_shape(path, cost, resolution)})
    return out


def _shape(points, cost, resolution) -> dict:
    if points is None or len(points) == 0:
        return {"length": math.nan, "mean_cost": math.nan, "max_cost": math.nan}
    length, mean, mx = measure(points, cost, resolution)
    return {"length": length, "mean_cost": mean, "max_cost": mx}


def _decode_time(plan) -> float:
    """s that rclpy takes in this process to deserialise `plan` (a nav_msgs/Path) from
    its CDR bytes: the client's own share of every make_plan answer's time."""
    from nav_msgs.msg import Path as PathMsg
    from rclpy.serialization import deserialize_message, serialize_message

    data = serialize_message(plan)
    t0 = time.perf_counter()
    deserialize_message(data, PathMsg)
    return time.perf_counter() - t0


def node_calls(probe, grid, cost, pairs, floor=None) -> list[dict]:
    """One make_plan call per pair, timed client side; one record each. With `floor` (a
    GetPlan client of `path_floor`), also the floor: a Path of as many poses from a
    server that does not plan, timed the same way."""
    from nav_msgs.srv import GetPlan

    from ehaco_lab.testing import dds

    out = []
    for s, g in pairs:
        (sx, sy), (gx, gy) = grid.cells_to_world(np.array([s, g]))
        since = time.monotonic()
        t0 = time.perf_counter()
        plan = probe.plan_service(dds.pose(gx, gy), dds.pose(sx, sy), 0.0)
        dt = time.perf_counter() - t0
        pts = None
        if plan.poses:
            pts = [grid.world_to_point(p.pose.position.x, p.pose.position.y) for p in plan.poses]
        # the outcome's time_s: the plan inside the node (request to answer built)
        late = probe.wait(lambda t=since: [x for x in probe.outcomes if x.t >= t], what="outcome")
        o = late[0]
        rec = {"s": dt, "node_s": o.num("time_s"), "poses": len(plan.poses)}
        rec["decode_s"] = _decode_time(plan)
        if floor is not None:
            t0 = time.perf_counter()
            probe.call(floor, GetPlan.Request(tolerance=float(len(plan.poses))))
            rec["floor_s"] = time.perf_counter() - t0
        out.append({**rec, "ok": pts is not None, **_shape(pts, cost, grid.resolution)})
    return out


def summary(name: str, recs: list[dict]) -> str:
    ok = [r for r in recs if r["ok"]]
    t = [r["s"] for r in recs]
    if not ok:
        return f"{name}: {len(recs)} calls, no path"
    inside = ""
    if "node_s" in recs[0]:
        node = [r["node_s"] for r in recs]
        inside = (
            f" (in the node avg {statistics.mean(node):.4f} s, median "
            f"{statistics.median(node):.4f} s; {statistics.mean(r['poses'] for r in recs):.0f} "
            "poses avg)"
        )
    if "floor_s" in recs[0]:
        floor = [r["floor_s"] for r in recs]
        inside += (
            f" [the same Paths from a server that does not plan: avg {statistics.mean(floor):.4f}"
            f" s, median {statistics.median(floor):.4f} s; of it, rclpy deserialising the Path"
            f" in this client: avg {statistics.mean(r['decode_s'] for r in recs):.4f} s]"
        )
    return (
        f"{name:<10} {len(ok):>3}/{len(recs):<3} paths; time avg {statistics.mean(t):.4f} s"
        f"{inside}, "
        f"median {statistics.median(t):.4f} s, max {max(t):.4f} s; length avg "
        f"{statistics.mean(r['length'] for r in ok):.2f} m; cost mean "
        f"{statistics.mean(r['mean_cost'] for r in ok):.2f}, max "
        f"{max(r['max_cost'] for r in ok):.1f}"
    )


def bench_seed(seed: int, n: int, args, folder: Path) -> tuple[list[dict], list[dict]]:
    """(the node's records, pyastar2d's) on the map of `seed`."""
    from nav_msgs.srv import GetPlan

    from ehaco_lab.benchmarks import path_floor
    from ehaco_lab.benchmarks.core import generate_obstacle_map
    from ehaco_lab.testing import dds
    from ehaco_ros.pipeline import Pipeline

    free, _attempts = generate_obstacle_map(args.size, seed, 0.2)
    yaml_path = write_map(free, args.resolution, folder, f"obstacles_{seed}")
    values, s = settings(args.param, args.colony_seed)
    grid, mask, pairs = dds.map_queries(
        yaml_path, n, seed, s.robot_radius, args.min_dist, s.occupied_threshold
    )
    cost = Pipeline(grid).traversal_cost(s.mask_options())
    ref = astar_reference(mask, cost, pairs, s.colony.cost_weight, grid.resolution)
    ros_args = [a for k, v in values.items() if k in NAV2_COSTMAP for a in ("-p", f"{k}:={v}")]
    for p in args.param:
        ros_args += ["-p", p]
    planner = dds.start_planner(
        "-p", f"map_yaml:={yaml_path}", "-p", f"seed:={args.colony_seed}", *ros_args
    )
    probe = dds.Probe(pheromone=False)  # a client asking for plans, as Nav2's would
    floor = probe.node.create_client(GetPlan, path_floor.SERVICE)
    try:
        probe.make_plan.wait_for_service(dds.WAIT)
        node = node_calls(probe, grid, cost, pairs[:1], floor)  # DDS and the first plan
        node = node_calls(probe, grid, cost, pairs, floor)
    finally:
        probe.close()
        planner.stop()
    print(f"seed {seed}: {args.size}^2 at {args.resolution:g} m, {n} pairs")
    print("  " + summary("ehaco_ros", node))
    print("  " + summary("pyastar2d", ref))
    return node, ref


def start_floor_server(env: dict[str, str] | None = None) -> subprocess.Popen:
    """`path_floor` in a process of its own (on this process's DDS domain, with `env`,
    else this process's environment), once ready."""
    from ehaco_lab.benchmarks import path_floor

    base = dict(os.environ if env is None else env)
    path = os.pathsep.join(p for p in (*sys.path, base.get("PYTHONPATH", "")) if p)
    proc = subprocess.Popen(
        [sys.executable, "-m", "ehaco_lab.benchmarks.path_floor"],
        stdout=subprocess.PIPE,
        text=True,
        env={**base, "PYTHONPATH": path},
    )
    if proc.stdout.readline().strip() != path_floor.READY:
        proc.kill()
        raise RuntimeError("path_floor did not start")
    return proc


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    import rclpy

    from ehaco_lab.testing import dds

    dds.isolate_dds()
    print(
        f"obstacles: load average {os.getloadavg()[0]:.2f}; {os.cpu_count()} CPUs; "
        f"Nav2 costmap {NAV2_COSTMAP}; overrides {args.param or 'none'}"
    )
    rclpy.init(args=[sys.argv[0]])
    folder = Path(tempfile.mkdtemp(prefix="ehaco-obstacles-"))
    node, ref = [], []
    floor_server = start_floor_server()
    try:
        k = len(args.seeds)
        for i, seed in enumerate(args.seeds):
            n = args.pairs // k + (1 if i < args.pairs % k else 0)
            a, b = bench_seed(seed, n, args, folder)
            node += a
            ref += b
    finally:
        floor_server.send_signal(signal.SIGINT)
        floor_server.wait(15)
        rclpy.try_shutdown()
        shutil.rmtree(folder, ignore_errors=True)
    print("all seeds:")
    print("  " + summary("ehaco_ros", node))
    print("  " + summary("pyastar2d", ref))
    avg = statistics.mean(r["s"] for r in node)
    ref_avg = statistics.mean(r["s"] for r in ref)
    print(
        f"target average <= {TARGET_AVG_S:g} s: {avg:.4f} s "
        f"{'PASS' if avg <= TARGET_AVG_S else 'MISS'}"
    )
    print(
        f"target average <= {TARGET_VS_ASTAR:g} x pyastar2d ({ref_avg:.4f} s): "
        f"{avg / ref_avg:.2f} x {'PASS' if avg <= TARGET_VS_ASTAR * ref_avg else 'MISS'}"
    )
    beyond = statistics.mean(r["s"] - r["floor_s"] for r in node)
    within = beyond <= TARGET_AVG_S, beyond <= TARGET_VS_ASTAR * ref_avg
    print(
        "beyond the floor (client time - the same Path from a server that does not plan): "
        f"avg {beyond:.4f} s = {beyond / ref_avg:.2f} x pyastar2d; <= {TARGET_AVG_S:g} s "
        f"{'yes' if within[0] else 'no'}, <= {TARGET_VS_ASTAR:g} x {'yes' if within[1] else 'no'}"
    )
    print(f"load average after: {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
