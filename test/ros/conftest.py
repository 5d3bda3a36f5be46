"""pytest setup for the ROS tests: an isolated DDS domain and one rclpy context per session.

The helpers live in ehaco_lab.testing (the harness, shared with the node benchmarks) and
checks.py (test-only assertions).
"""

import pytest
import rclpy

from ehaco_lab.testing.dds import isolate_dds


@pytest.fixture(scope="session", autouse=True)
def ros_session():
    isolate_dds()  # before rclpy.init: the middleware reads the environment then
    rclpy.init()
    yield
    rclpy.try_shutdown()
