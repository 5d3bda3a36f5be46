"""The rclpy shell around the planning core: message conversion, outcomes, the planner node.

`ehaco_ros.ros.convert` and `ehaco_ros.outcomes` need only the message
packages; `ehaco_ros.ros.node` needs rclpy. Nothing is imported here, so the
core stays importable without ROS.
"""
