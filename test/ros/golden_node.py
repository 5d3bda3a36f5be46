"""Golden outputs of the node: make_plan answers for fixed (parameters, query, seed)
configurations on the bundled TurtleBot3 map, stored in data/golden_node.json.

    .venv/bin/python test/ros/golden_node.py --write   # record (only for a meant change)

test_golden_node.py replays every stored query against the running executable and
checks each answer pose for pose, so a refactoring of the node shows that it changes
no path.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

from ehaco_lab.testing import dds

HERE = Path(__file__).resolve().parent

GOLDEN = HERE / "data" / "golden_node.json"
MAP = dds.REPO / "config" / "maps" / "turtlebot3_world.yaml"
NODE_ARGS = ("-p", f"map_yaml:={MAP}", "-p", "seed:=7", "-p", "time_budget:=0.0")
# (name, parameter changes, number of queries, tolerance, goal in an obstacle)
CONFIGS = (
    ("defaults", {}, 4, 0.0, False),
    ("euclidean", {"heuristic": "euclidean", "epsilon": 0.5}, 2, 0.0, False),
    ("smoothing", {"smoothing": True}, 2, 0.0, False),
    ("radius0-tolerance", {"robot_radius": 0.0}, 2, 0.5, True),
    ("two-stage", {"algorithm": "two-stage", "alpha": 4.0, "beta": 1.5}, 1, 0.0, False),
    ("merge-neighbours", {"merge_neighbours": True}, 2, 0.0, False),
)
# Recorded before the traversal cost, Nav2's unknown-space convention and the wider merge:
# cost_weight 0, smoothing off, unknown space inflated and merge_neighbours off must
# still give these.
DEFAULTS = {
    "smoothing": False,
    "cost_weight": 0.0,
    "robot_radius": 0.1,
    "heuristic": "geodesic",
    "epsilon": 0.05,
    "algorithm": "ehaco",
    "alpha": 1.0,
    "beta": 1.0,
    "inflate_unknown": True,
    "merge_neighbours": False,
}


def _queries(n: int, seed: int, in_obstacle: bool) -> list[list[float]]:
    """n (sx, sy, gx, gy) world points >= 1.5 m apart in the map's free space."""
    from ehaco_ros.core import reachable
    from ehaco_ros.core.grid import free_from_occupancy, inflate
    from ehaco_ros.maps import read_map_server_yaml
    from ehaco_ros.ros import convert

    m = read_map_server_yaml(MAP)
    grid = convert.grid_from_image(m.occupancy, m.resolution, m.origin)
    raw = free_from_occupancy(grid.values, 65, False)
    free = ~inflate(~raw, 0.1 / grid.resolution * (1 + 1e-6))
    cells = np.argwhere(free)
    rng = np.random.default_rng(seed)
    region = reachable(free, tuple(cells[len(cells) // 2]))
    pts = np.argwhere(region)
    blocked = np.argwhere(~raw)
    out = []
    while len(out) < n:
        s = pts[rng.integers(len(pts))]
        g = blocked[rng.integers(len(blocked))] if in_obstacle else pts[rng.integers(len(pts))]
        if in_obstacle and not (
            region[max(g[0] - 3, 0) : g[0] + 4, max(g[1] - 3, 0) : g[1] + 4].any()
        ):
            continue
        if math.dist(s, g) * grid.resolution < 1.5:
            continue
        (sx, sy), (gx, gy) = grid.cells_to_world(np.array([s, g], dtype=float))
        out.append([round(float(v), 6) for v in (sx, sy, gx, gy)])
    return out


def answer(probe: dds.Probe, q: list[float], tol: float) -> list[list[float]]:
    sx, sy, gx, gy = q
    path = probe.plan_service(dds.pose(gx, gy, 0.3), dds.pose(sx, sy), tol)
    return [
        [
            round(p.pose.position.x, 6),
            round(p.pose.position.y, 6),
            round(dds.yaw_of(p.pose.orientation), 6),
        ]
        for p in path.poses
    ]


def replay(stored: dict | None = None, own_context: bool = True) -> dict:
    """Run every configuration against a fresh planner; with `stored`, its queries."""
    import rclpy

    if own_context:
        dds.isolate_dds()
        rclpy.init()
    proc = dds.start_planner(*NODE_ARGS)
    probe = dds.Probe()
    out: dict = {}
    try:
        probe.wait_matched()
        for i, (name, changes, n, tol, in_obstacle) in enumerate(CONFIGS):
            probe.set_ok(**{**DEFAULTS, **changes})
            queries = stored[name]["queries"] if stored else _queries(n, 100 + i, in_obstacle)
            out[name] = {
                "queries": queries,
                "tolerance": tol,
                "paths": [answer(probe, q, tol) for q in queries],
            }
    finally:
        probe.close()
        proc.stop()
        if own_context:
            rclpy.try_shutdown()
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write", action="store_true")
    args = ap.parse_args()
    data = replay()
    empty = [(k, i) for k, v in data.items() for i, p in enumerate(v["paths"]) if not p]
    if empty:
        raise SystemExit(f"some queries gave no path: {empty}")
    if args.write:
        GOLDEN.write_text(json.dumps(data, indent=0) + "\n")
    print({k: [len(p) for p in v["paths"]] for k, v in data.items()})


if __name__ == "__main__":
    main()
