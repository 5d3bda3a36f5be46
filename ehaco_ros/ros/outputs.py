"""The scheduler's outputs (`ehaco_ros.scheduler.Outputs`) as the planner node's
messages: paths, the pheromone map, outcomes on /diagnostics and in the log, the
map_yaml map's echo."""

from __future__ import annotations

import dataclasses
from typing import Any, Protocol

from nav_msgs.msg import OccupancyGrid
from rclpy.serialization import serialize_message

from ehaco_ros.mapgrid import MapGrid
from ehaco_ros.pipeline import Route
from ehaco_ros.ros import convert, diagnostics
from ehaco_ros.ros.qos import LATCHED
from ehaco_ros.safe_io import clean
from ehaco_ros.scheduler import RequestReport, Scheduler
from ehaco_ros.warmup import FirstUse

# why a kernel compiles after the warm-up, in the first-use lines
FIRST_USE = "not in numba's cache for this configuration or CPU"


class PlannerNodeParts(Protocol):
    """What the outputs use of the planner node (`ehaco_ros.ros.node.PlannerNode`): its
    publishers (None while unconfigured), scheduler, first-use compile check, clock and
    logger. Declared here so that the node imports the outputs and not the reverse."""

    _plan_pub: Any
    _pheromone_pub: Any
    _map_pub: Any
    _map_yaml_grid: MapGrid | None
    _scheduler: Scheduler | None
    _first_use: FirstUse | None

    def _now(self) -> Any: ...

    def _publish_outcome(self, report: RequestReport) -> None: ...

    def get_logger(self) -> Any:
        """The node's rclpy logger.

        Returns
        -------
        rclpy.impl.rcutils_logger.RcutilsLogger
        """

    def create_lifecycle_publisher(self, *args: Any, **kwargs: Any) -> Any:
        """`rclpy.lifecycle.LifecycleNode.create_lifecycle_publisher`.

        Parameters
        ----------
        *args, **kwargs
            The message type, topic and QoS.

        Returns
        -------
        rclpy.lifecycle.LifecyclePublisher
        """


class NodeOutputs:
    """The scheduler's outputs (`ehaco_ros.scheduler.Outputs`) as this node's messages."""

    def __init__(self, node: PlannerNodeParts) -> None:
        self._node = node
        self._goal_poses: list = []  # the goal worker's PoseStamped pool (convert.path_msg)
        # the `plan` topic's paths are serialized from arrays (convert.path_cdr) where that
        # writes what rclpy would; else they are built as messages and serialized by rclpy
        self._cdr = convert.path_serializer()

    def path_message(self, report: RequestReport, path: Route, pooled: bool) -> convert.PathPoses:
        """The path as arrays (`convert.PathPoses`); a topic goal's (`pooled`) also
        serialized, here, off the scheduler's lock (`publish_path` sends the bytes). A
        make_plan answer or an action's result becomes a Path message in its callback.

        Parameters
        ----------
        report : RequestReport
            The request's report: its map, and the goal whose orientation the last pose
            takes (unless use_final_approach_orientation).
        path : Route
            (row, col) cell coordinates (`Route.points`).
        pooled : bool
            A topic goal's path: serialized here (`PathPoses.data`).

        Returns
        -------
        convert.PathPoses
            (x, y) metres in the map's frame, stamped now.
        """
        scheduler = self._node._scheduler
        # Nav2's use_final_approach_orientation: the last pose faces along the last segment
        approach = scheduler is not None and scheduler.settings.use_final_approach_orientation
        q = None if approach else report.request.goal.orientation
        grid, stamp = report.grid, self._node._now()
        out = convert.path_poses(grid, path.points, q, stamp, serialized=pooled and self._cdr)
        if pooled and not self._cdr:
            out = dataclasses.replace(out, data=serialize_message(out.msg(self._goal_poses)))
        return out

    def publish_path(self, msg: convert.PathPoses) -> None:
        """Send a topic goal's serialized path on `plan`.

        Parameters
        ----------
        msg : convert.PathPoses
            Of `path_message` with `pooled` (its `data`).
        """
        self._node._plan_pub.publish(msg.data)

    def publish_outcome(self, report: RequestReport) -> None:
        """The outcome's status on /diagnostics.

        Parameters
        ----------
        report : RequestReport
            The answered request.
        """
        self._node._publish_outcome(report)

    def log_outcome(self, report: RequestReport) -> None:
        """The outcome's log line, and one naming the kernels its plan compiled, if any.

        Parameters
        ----------
        report : RequestReport
            The answered request.
        """
        log = self._node.get_logger()
        diagnostics.log_outcome(log, report)
        names = self._first_uses()
        if names:
            log.info(
                f"{report.request.rid} compiled on first use ({FIRST_USE}): {names}; "
                f"the plan took {report.time_s:.2f} s with them"
            )

    def _first_uses(self) -> str:
        """The kernels compiled since the last check, as "name (count), ...", or ""."""
        first_use = self._node._first_use
        compiled = first_use.check() if first_use is not None else {}
        return ", ".join(f"{n} ({k})" for n, k in compiled.items())

    def pheromone_message(self, report: RequestReport) -> bytes | None:
        """The serialized pheromone map of `report`'s plan (built and serialized here, off
        the scheduler's lock), or None (nothing to send) when no one subscribes: on a
        16 M-cell map building it takes the goal worker about a second.

        Parameters
        ----------
        report : RequestReport
            As `Outputs.pheromone_message`.

        Returns
        -------
        bytes or None
            A serialized nav_msgs/OccupancyGrid, 0..100 (`convert.pheromone_values`).
        """
        pub = self._node._pheromone_pub
        if pub is None or pub.get_subscription_count() == 0:
            return None
        r, now = report.result, self._node._now()
        return serialize_message(
            convert.pheromone_msg(report.grid, r.pheromone, report.planned.free, now)
        )

    def publish_pheromone(self, msg: bytes | None) -> None:
        """Send the pheromone map on `pheromone_map`.

        Parameters
        ----------
        msg : bytes or None
            Of `pheromone_message`; None sends nothing.
        """
        if msg is not None:
            self._node._pheromone_pub.publish(msg)

    def map_installed(self, grid: MapGrid, source: str) -> None:
        """Log the new map; a map_yaml map is also published on `map` (latched).

        Parameters
        ----------
        grid : MapGrid
            The map planned on from now.
        source : str
            "map" (the topic) or "map_yaml" (the parameter's file).
        """
        node = self._node
        node.get_logger().info(
            f"map from {source}: {grid.width}x{grid.height} cells, "
            f"{grid.resolution:g} m/cell, origin ({grid.origin_x:g}, {grid.origin_y:g}, "
            f"yaw {grid.origin_yaw:g}), frame '{grid.frame_id}'"
        )
        # a large map's preparation compiles the band's and the sweep's kernels (on the
        # map worker) after a cache miss: named here, not in the next plan's line
        names = self._first_uses()
        if names:
            node.get_logger().info(
                f"map from {source}: its preparation compiled on first use ({FIRST_USE}): {names}"
            )
        if source == "map_yaml":
            if node._map_pub is None:
                node._map_pub = node.create_lifecycle_publisher(OccupancyGrid, "map", LATCHED)
                if node._scheduler is not None and node._scheduler.active:
                    node._map_pub.on_activate(None)  # created after activate enabled the rest
            node._map_yaml_grid = grid
            node._map_pub.publish(convert.grid_to_msg(grid, node._now()))

    def log(self, level: str, text: str) -> None:
        """One line in the node's log, control characters escaped (`safe_io.clean`).

        Parameters
        ----------
        level : str
            A logger method's name ("info", "error", ...).
        text : str
        """
        getattr(self._node.get_logger(), level)(clean(text))
