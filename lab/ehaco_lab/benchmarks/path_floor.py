#!/usr/bin/env python3
"""A make_plan server that does not plan: the floor of a client's make_plan time.

    python -m ehaco_lab.benchmarks.path_floor     # serves `path_floor` (nav_msgs/GetPlan)

It answers each request with a Path of `int(request.tolerance)` poses (a request field
reused as the count) in the frame "map", built as the planner builds its make_plan answer
(`convert.path_poses(...).msg(pool)`, poses filled into a pool). A client that times it
with the planner's pose count measures what a make_plan answer costs beyond planning:
the request and the answer through DDS, rclpy's conversions of the answer in the server
and in the client, and both executors. `benchmarks/obstacles.py` starts it. With
nav2_msgs importable it also serves `path_floor_action` (ComputePathToPose), whose result
is such a Path of `int(goal.planner_id)` poses, built new as the planner's action
result is: `benchmarks/nav2_latency.py` compares the two.
"""

from __future__ import annotations

import sys

import numpy as np

SERVICE = "path_floor"
ACTION = "path_floor_action"  # nav2_msgs/action/ComputePathToPose, when importable
READY = "path_floor: ready"


def main() -> int:
    import rclpy
    from nav_msgs.srv import GetPlan

    from ehaco_ros.mapgrid import MapGrid
    from ehaco_ros.ros import convert

    rclpy.init()
    node = rclpy.create_node("ehaco_path_floor")
    grid = MapGrid(np.zeros((2, 2), np.int8), 0.05, 0.0, 0.0, 0.0, "map")
    pool: list = []

    def path_of(count: float, into: list | None) -> object:
        """A Path of `count` poses (clamped to 0..10^6) along a line, filled into the
        pool `into` (as make_plan's answer is) or new (as an action's result is)."""
        k = max(0, min(int(count), 10**6))
        points = np.column_stack((np.arange(k) * 0.5, np.arange(k) * 0.25))  # any line
        stamp = node.get_clock().now().to_msg()
        return convert.path_poses(grid, points, None, stamp).msg(into)

    def answer(req, resp):
        resp.plan = path_of(req.tolerance, pool)
        return resp

    node.create_service(GetPlan, SERVICE, answer)
    try:  # with nav2_msgs (the test fixture): the same Path as an action's result
        from nav2_msgs.action import ComputePathToPose
        from rclpy.action import ActionServer

        def execute(handle):
            result = ComputePathToPose.Result()
            result.path = path_of(int(handle.request.planner_id or 0), None)
            handle.succeed()
            return result

        ActionServer(node, ComputePathToPose, ACTION, execute_callback=execute)
    except (ImportError, ValueError, RuntimeError):  # no nav2_msgs, or no type support
        pass
    print(READY, flush=True)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
