"""pytest setup for the ROS tests: an isolated DDS domain and one rclpy context per session.

The helpers live in harness.py (imported first: it sets ROS_DOMAIN_ID and
ROS_AUTOMATIC_DISCOVERY_RANGE before rclpy is initialised).
"""

import harness  # noqa: F401  (sets the DDS environment)
import pytest
import rclpy


@pytest.fixture(scope="session", autouse=True)
def ros_session():
    rclpy.init()
    yield
    rclpy.try_shutdown()
