"""The floor server of benchmarks/obstacles.py (`ehaco_lab.benchmarks.path_floor`): over
DDS, a make_plan-like answer with as many poses as asked, built as the planner builds its
own, and nothing planned."""

from __future__ import annotations

import signal

import rclpy
from nav_msgs.srv import GetPlan
from rclpy.node import Node

from ehaco_lab.benchmarks import obstacles, path_floor
from ehaco_lab.testing.dds import WAIT


def test_path_floor_answers_with_as_many_poses_as_asked():
    server = obstacles.start_floor_server()
    node = Node("ehaco_test_path_floor_client")
    try:
        client = node.create_client(GetPlan, path_floor.SERVICE)
        assert client.wait_for_service(WAIT)
        for k in (0, 1, 1234):
            fut = client.call_async(GetPlan.Request(tolerance=float(k)))
            rclpy.spin_until_future_complete(node, fut, timeout_sec=WAIT)
            plan = fut.result().plan
            assert len(plan.poses) == k and plan.header.frame_id == "map"
            if k > 1:  # one line, each pose facing the next
                xs = [p.pose.position.x for p in plan.poses]
                assert xs == sorted(xs) and xs[0] < xs[-1]
                assert plan.poses[0].pose.orientation.z > 0
    finally:
        node.destroy_node()
        server.send_signal(signal.SIGINT)
        assert server.wait(15) == 0


def test_path_floor_with_nav2_msgs_serves_the_same_path_as_an_action_result():
    from rclpy.action import ActionClient

    from ehaco_lab.testing.nav2 import fixture_env, import_fixture

    to_pose = import_fixture()[0]
    server = obstacles.start_floor_server(fixture_env())
    node = Node("ehaco_test_path_floor_action_client")
    try:
        client = ActionClient(node, to_pose, path_floor.ACTION)
        assert client.wait_for_server(WAIT)
        sent = client.send_goal_async(to_pose.Goal(planner_id="321"))
        rclpy.spin_until_future_complete(node, sent, timeout_sec=WAIT)
        got = sent.result().get_result_async()
        rclpy.spin_until_future_complete(node, got, timeout_sec=WAIT)
        path = got.result().result.path
        assert len(path.poses) == 321 and path.header.frame_id == "map"
    finally:
        node.destroy_node()
        server.send_signal(signal.SIGINT)
        assert server.wait(15) == 0
