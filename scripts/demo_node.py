#!/usr/bin/env python3
"""Demo of the ROS 2 node: plan across a bundled map over real DDS and save a picture.

    .venv/bin/python scripts/demo_node.py                 # TurtleBot3 world -> out/demo.png
    .venv/bin/python scripts/demo_node.py --out out/willow.png \\
        --map config/maps/willow-2010-02-18-0.10.yaml --start 10 45 --goal 40 10 0

It starts the installed `planner` executable (the console script next to this
Python, or --exe) as a subprocess with `map_yaml:=<map>`, on a private
ROS_DOMAIN_ID restricted to localhost. It then sends a start on `initialpose` and a goal
on `goal_pose` like RViz would, and waits for the outcome on /diagnostics, the final
`plan` and the `pheromone_map`. It prints a summary and draws map + pheromone + path
with matplotlib (Agg). The exit status is 0 on Success, 1 otherwise.
"""

from __future__ import annotations

import argparse
import math
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
DEFAULT_MAP = REPO / "config" / "maps" / "turtlebot3_world.yaml"


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument(
        "--map", default=str(DEFAULT_MAP), help="map_server YAML (default: %(default)s)"
    )
    ap.add_argument(
        "--start",
        nargs=2,
        type=float,
        default=(-2.0, -0.5),
        metavar=("X", "Y"),
        help="start in the map frame, m (default: -2.0 -0.5)",
    )
    ap.add_argument(
        "--goal",
        nargs=3,
        type=float,
        default=(1.8, 0.5, 0.0),
        metavar=("X", "Y", "YAW"),
        help="goal, m and rad (default: 1.8 0.5 0)",
    )
    ap.add_argument("--out", default="out/demo.png", help="PNG to write (default: %(default)s)")
    ap.add_argument(
        "--exe",
        default=None,
        help="planner executable (default: the `planner` script next to python)",
    )
    ap.add_argument(
        "-p",
        "--param",
        action="append",
        default=[],
        metavar="NAME:=VALUE",
        help="extra planner parameter, repeatable (e.g. -p smoothing:=true)",
    )
    ap.add_argument("--timeout", type=float, default=120.0, help="s to wait for each step")
    return ap.parse_args(argv)


def planner_exe(arg: str | None) -> str:
    if arg:
        return arg
    exe = Path(sys.executable).parent / "planner"
    if not exe.exists():
        sys.exit(f"error: {exe} not found; run scripts/setup.sh (pip install -e .) or pass --exe")
    return str(exe)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)

    import matplotlib

    matplotlib.use("Agg")
    import rclpy

    from ehaco_lab.testing.dds import isolate_dds

    # a ROS_DOMAIN_ID already set is kept; otherwise a private one (pid based)
    isolate_dds(int(os.environ["ROS_DOMAIN_ID"]) if os.environ.get("ROS_DOMAIN_ID") else None)

    map_yaml = str(Path(args.map).resolve())
    cmd = [planner_exe(args.exe), "--ros-args", "-p", f"map_yaml:={map_yaml}"]
    for p in args.param:
        cmd += ["-p", p]
    print(f"starting: {' '.join(cmd)}  (ROS_DOMAIN_ID={os.environ['ROS_DOMAIN_ID']})")
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    log: list[str] = []
    ready = threading.Event()

    def read() -> None:
        for line in proc.stdout:
            log.append(line.rstrip())
            print("  node | " + line.rstrip())
            if "ready:" in line:
                ready.set()
        ready.set()

    threading.Thread(target=read, daemon=True).start()
    rclpy.init(args=[sys.argv[0]])  # our own options are not ROS arguments
    client = None
    try:
        if not ready.wait(args.timeout) or proc.poll() is not None:
            print("error: the planner did not become ready", file=sys.stderr)
            return 1
        client = DemoClient()
        result = client.run(args.start, args.goal, args.timeout)
        if result is None:
            return 1
        outcome, path, pheromone, grid_msg, elapsed = result
        print()
        print(f"outcome   {outcome.get('outcome')}  ({outcome.get('message')})")
        if outcome.get("outcome") != "Success":
            return 1
        print(
            f"cost      {float(outcome['cost_m']):.3f} m  (path length "
            f"{float(outcome['path_length_m']):.3f} m)"
        )
        print(f"poses     {len(path.poses)}")
        print(
            f"time      {float(outcome['time_s']) * 1e3:.1f} ms in the node "
            f"({outcome['iterations']} iterations, {outcome['lost_ants']} lost ants); "
            f"goal -> final path received {elapsed * 1e3:.1f} ms"
        )
        out = Path(args.out)
        out.parent.mkdir(parents=True, exist_ok=True)
        draw(out, grid_msg, pheromone, path, args.start, args.goal, outcome)
        print(f"picture   {out}")
        return 0
    finally:
        if client is not None:
            client.close()
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
            try:
                proc.wait(15)
            except subprocess.TimeoutExpired:
                proc.kill()
        rclpy.try_shutdown()


class DemoClient:
    """A small rclpy node that talks to the planner like RViz and a navigation stack do."""

    def __init__(self) -> None:
        from diagnostic_msgs.msg import DiagnosticArray
        from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped
        from nav_msgs.msg import OccupancyGrid
        from nav_msgs.msg import Path as PathMsg
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.node import Node
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

        latched = QoSProfile(
            depth=1,
            reliability=ReliabilityPolicy.RELIABLE,
            durability=DurabilityPolicy.TRANSIENT_LOCAL,
        )
        self.node = Node(f"ehaco_demo_{os.getpid()}")
        self._cv = threading.Condition()
        self.paths: list[tuple[float, object]] = []
        self.outcomes: list[tuple[float, dict]] = []
        self.maps: list[object] = []
        self.pheromone: list[tuple[float, object]] = []
        n = self.node
        self.goal_pub = n.create_publisher(PoseStamped, "goal_pose", 10)
        self.start_pub = n.create_publisher(PoseWithCovarianceStamped, "initialpose", 10)
        self._subs = [
            n.create_subscription(PathMsg, "plan", lambda m: self._add(self.paths, m), 10),
            n.create_subscription(OccupancyGrid, "map", lambda m: self._add(self.maps, m), latched),
            n.create_subscription(
                OccupancyGrid, "pheromone_map", lambda m: self._add(self.pheromone, m), latched
            ),
            n.create_subscription(DiagnosticArray, "/diagnostics", self._diag, 10),
        ]
        self._types = (PoseStamped, PoseWithCovarianceStamped)
        self.executor = SingleThreadedExecutor()
        self.executor.add_node(n)
        threading.Thread(target=self.executor.spin, daemon=True).start()

    def _add(self, store: list, msg) -> None:
        with self._cv:
            store.append(msg if store is self.maps else (time.monotonic(), msg))
            self._cv.notify_all()

    def _diag(self, msg) -> None:
        with self._cv:
            for st in msg.status:
                if st.hardware_id == "ehaco_ros":
                    d = {kv.key: kv.value for kv in st.values}
                    d["message"] = st.message
                    self.outcomes.append((time.monotonic(), d))
            self._cv.notify_all()

    def wait(self, pred, timeout: float, what: str):
        deadline = time.monotonic() + timeout
        with self._cv:
            while not (v := pred()):
                left = deadline - time.monotonic()
                if left <= 0:
                    print(f"error: timed out waiting for {what}", file=sys.stderr)
                    return None
                self._cv.wait(min(left, 0.2))
            return v

    def run(self, start, goal, timeout: float):
        pose_t, start_t = self._types
        deadline = time.monotonic() + timeout
        while self.goal_pub.get_subscription_count() == 0 or (
            self.start_pub.get_subscription_count() == 0
        ):
            if time.monotonic() > deadline:
                print("error: the planner's subscriptions were not discovered", file=sys.stderr)
                return None
            time.sleep(0.05)
        grid_msg = self.wait(lambda: self.maps[-1] if self.maps else None, timeout, "the map")
        if grid_msg is None:
            return None
        s = start_t()
        s.header.frame_id = "map"
        s.pose.pose.position.x, s.pose.pose.position.y = start
        s.pose.pose.orientation.w = 1.0
        self.start_pub.publish(s)
        time.sleep(0.3)  # the start and the goal travel on different topics
        g = pose_t()
        g.header.frame_id = "map"
        g.pose.position.x, g.pose.position.y = goal[0], goal[1]
        g.pose.orientation.z, g.pose.orientation.w = math.sin(goal[2] / 2), math.cos(goal[2] / 2)
        t0 = time.monotonic()
        self.goal_pub.publish(g)
        gx, gy = f"{goal[0]:.6f}", f"{goal[1]:.6f}"
        found = self.wait(
            lambda: next(
                (
                    o
                    for t, o in self.outcomes
                    if t >= t0 and o.get("goal_x") == gx and o.get("goal_y") == gy
                ),
                None,
            ),
            timeout,
            "the outcome on /diagnostics",
        )
        if found is None:
            return None
        if found.get("outcome") != "Success":
            return found, None, None, grid_msg, 0.0
        n = int(found["poses"])
        final = self.wait(
            lambda: next(
                ((t, p) for t, p in reversed(self.paths) if t >= t0 and len(p.poses) == n), None
            ),
            timeout,
            "the final path",
        )
        ph = self.wait(
            lambda: next((m for t, m in reversed(self.pheromone) if t >= t0), None),
            timeout,
            "the pheromone map",
        )
        if final is None or ph is None:
            return None
        return found, final[1], ph, grid_msg, final[0] - t0

    def close(self) -> None:
        self.executor.shutdown(timeout_sec=2)
        self.node.destroy_node()


def draw(out: Path, grid_msg, pheromone, path, start, goal, outcome: dict) -> None:
    """Map (grey), pheromone (costmap-like colours where > 0), path, start and goal."""
    import matplotlib.pyplot as plt
    import numpy as np

    info = grid_msg.info
    h, w, res = info.height, info.width, info.resolution
    ox, oy = info.origin.position.x, info.origin.position.y
    occ = np.array(grid_msg.data, dtype=np.int16).reshape(h, w)  # row 0 = bottom (y = oy)
    ph = np.array(pheromone.data, dtype=np.int16).reshape(h, w)
    # crop to the known part of the map, plus a margin
    rows, cols = np.nonzero(occ >= 0)
    m = 10
    r0, r1 = max(0, rows.min() - m), min(h, rows.max() + m + 1)
    c0, c1 = max(0, cols.min() - m), min(w, cols.max() + m + 1)
    extent = (ox + c0 * res, ox + c1 * res, oy + r0 * res, oy + r1 * res)
    grey = np.where(occ < 0, 0.75, 1.0 - np.clip(occ, 0, 100) / 100.0)[r0:r1, c0:c1]
    fig, ax = plt.subplots(figsize=(7, 7 * (r1 - r0) / max(c1 - c0, 1) + 0.6), dpi=130)
    ax.imshow(
        grey, cmap="gray", vmin=0, vmax=1, origin="lower", extent=extent, interpolation="nearest"
    )
    field = np.ma.masked_where(ph[r0:r1, c0:c1] <= 0, ph[r0:r1, c0:c1])
    im = ax.imshow(
        field,
        cmap="turbo",
        vmin=1,
        vmax=100,
        alpha=0.6,
        origin="lower",
        extent=extent,
        interpolation="nearest",
    )
    fig.colorbar(im, ax=ax, fraction=0.046, pad=0.04, label="pheromone_map (0..100)")
    xy = np.array([(p.pose.position.x, p.pose.position.y) for p in path.poses])
    ax.plot(xy[:, 0], xy[:, 1], "-", color="black", lw=3.2)
    ax.plot(xy[:, 0], xy[:, 1], "-", color="white", lw=1.6, label="plan")
    ax.plot(*start, "o", color="lime", mec="black", ms=9, label="start")
    ax.plot(goal[0], goal[1], "*", color="red", mec="black", ms=14, label="goal")
    ax.arrow(
        goal[0],
        goal[1],
        0.35 * math.cos(goal[2]),
        0.35 * math.sin(goal[2]),
        width=0.03,
        color="red",
    )
    ax.set_xlabel("x [m] (map frame)")
    ax.set_ylabel("y [m]")
    ax.set_title(
        f"ehaco_ros planner node: {outcome['outcome']}, {float(outcome['cost_m']):.2f} m, "
        f"{len(path.poses)} poses, {float(outcome['time_s']) * 1e3:.0f} ms"
    )
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    fig.savefig(out, bbox_inches="tight")
    plt.close(fig)


if __name__ == "__main__":
    sys.exit(main())
