"""ehaco_ros: EH-ACO grid path planning (ROS-free core) and its ROS 2 node."""

__version__ = "0.1.0"
