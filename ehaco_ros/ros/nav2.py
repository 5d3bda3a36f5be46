"""The node's Nav2 front end: what Nav2's planner server serves, in its place.

When `nav2_msgs` can be imported (a Nav2 install, or the test fixture of
test/fixtures/nav2_msgs), the node serves

* `compute_path_to_pose` (nav2_msgs/action/ComputePathToPose) and
  `compute_path_through_poses` (nav2_msgs/action/ComputePathThroughPoses), which
  bt_navigator's behaviour trees call, with Nav2's result codes (200-208, 300-309) and
  `planning_time`;
* `is_path_valid` (nav2_msgs/srv/IsPathValid): every pose of a path and the segments
  between them against the current map and mask.

The actions are a thin shell over the scheduler's non-blocking `submit`: an execute
callback is a coroutine awaiting an rclpy Future that the scheduler completes
(`PlannerNode.submit_request`), so a
plan in progress holds no executor thread. A new goal on an action replaces the one
being planned (that one is aborted), a cancel ends it at once (canceled), and while the
node is inactive goals are rejected. See docs/NODE.md ("Nav2") for the contract, row by
row against Nav2's planner server.
"""

from __future__ import annotations

import importlib
import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field

from builtin_interfaces.msg import Duration
from rclpy.callback_groups import ReentrantCallbackGroup

from ehaco_ros.core import InputError
from ehaco_ros.mapgrid import Pose2D, frame_problem
from ehaco_ros.outcomes import Outcome
from ehaco_ros.ros import convert
from ehaco_ros.scheduler import Request, RequestReport, Ticket, error_detail

ACTION_TO_POSE = "compute_path_to_pose"
ACTION_THROUGH_POSES = "compute_path_through_poses"
SERVICE_IS_PATH_VALID = "is_path_valid"

# Outcomes with a Nav2 code of their own; offsets from the action's UNKNOWN (200 / 300).
_NAV2_OFFSET = {
    Outcome.START_OUTSIDE_MAP: 3,
    Outcome.GOAL_OUTSIDE_MAP: 4,
    Outcome.START_OCCUPIED: 5,
    Outcome.GOAL_OCCUPIED: 6,
    Outcome.TIMEOUT: 7,
    Outcome.NO_VALID_PATH: 8,
    # no tf here: the start comes from a pose topic, and none has arrived (Nav2: the
    # robot's pose could not be looked up)
    Outcome.NO_START: 2,
}
INVALID_PLANNER = 1  # offset of INVALID_PLANNER
NO_VIAPOINTS_GIVEN = 9  # offset of ComputePathThroughPoses' NO_VIAPOINTS_GIVEN


def nav2_error(report: RequestReport, unknown: int) -> tuple[int, str]:
    """Nav2's error code and message of a report, for an action whose UNKNOWN is
    `unknown` (200 or 300).

    Parameters
    ----------
    report : RequestReport
        The scheduler's report of one plan.
    unknown : int
        The action's UNKNOWN code (its other codes follow it).

    Returns
    -------
    code : int
        0 on success; Nav2's code for the outcomes it has (START_OUTSIDE_MAP ...
        NO_VALID_PATH, TF_ERROR for no start pose yet), else UNKNOWN.
    message : str
        '' on success, else the outcome's name and its detail.
    """
    if report.outcome is Outcome.NONE:
        return 0, ""
    offset = _NAV2_OFFSET.get(report.outcome, 0)
    return unknown + offset, f"{report.outcome.label}: {report.detail}"


@dataclass(eq=False)
class _Slot:
    """The goal an action is planning: a newer one replaces it."""

    handle: object | None = None  # the rclpy ServerGoalHandle planning or about to
    ticket: Ticket | None = None  # its request in the scheduler
    lock: threading.Lock = field(default_factory=threading.Lock)

    def current(self, handle) -> bool:
        return self.handle is handle


class Nav2FrontEnd:
    """The two actions and the service on `node` (a PlannerNode), from configure to
    cleanup.

    Parameters
    ----------
    node : PlannerNode
        The node; its scheduler, settings, clock and logger are used.
    interfaces : tuple
        (ComputePathToPose, ComputePathThroughPoses, IsPathValid) from nav2_msgs.
    """

    def __init__(self, node, interfaces: tuple) -> None:
        from rclpy.action import ActionServer

        self._node = node
        self._to_pose, self._through, self._is_valid = interfaces
        self._slots = {ACTION_TO_POSE: _Slot(), ACTION_THROUGH_POSES: _Slot()}
        self._canceling: set[bytes] = set()  # goals whose cancel was accepted (`_goal_key`)
        self._early: dict[bytes, tuple] = {}  # `_start_to_pose` of accepted goals, by key
        self._seq = 0
        self._seq_lock = threading.Lock()
        group = ReentrantCallbackGroup()
        self._servers = [
            ActionServer(
                node,
                action_type,
                name,
                execute_callback=execute,
                goal_callback=self._goal_callback,
                handle_accepted_callback=self._accepted(name),
                cancel_callback=self._cancel_callback,
                callback_group=group,
            )
            for action_type, name, execute in (
                (self._to_pose, ACTION_TO_POSE, self._execute_to_pose),
                (self._through, ACTION_THROUGH_POSES, self._execute_through_poses),
            )
        ]
        self._service = node.create_service(
            self._is_valid, SERVICE_IS_PATH_VALID, self._on_is_path_valid, callback_group=group
        )

    @classmethod
    def create(cls, node) -> Nav2FrontEnd:
        """The front end on `node`: its two action servers and its service.

        Parameters
        ----------
        node : rclpy.node.Node
            The planner node (its scheduler answers the requests).

        Returns
        -------
        Nav2FrontEnd

        Raises
        ------
        InputError
            nav2_msgs cannot be imported (no Nav2 install nor the test fixture), or its
            type support cannot be loaded; the message says which.
        """
        try:
            action = importlib.import_module("nav2_msgs.action")
            srv = importlib.import_module("nav2_msgs.srv")
            interfaces = (action.ComputePathToPose, action.ComputePathThroughPoses)
            interfaces += (srv.IsPathValid,)
        except (ImportError, AttributeError) as e:
            raise InputError(f"nav2_msgs cannot be imported ({type(e).__name__}: {e})") from None
        try:
            return cls(node, interfaces)
        except (ValueError, RuntimeError) as e:  # rclpy: the type support did not load
            first = str(e).splitlines()[0] if str(e) else type(e).__name__
            raise InputError(f"nav2_msgs' type support cannot be loaded ({first})") from None

    def names(self) -> str:
        """The resolved names of the actions and the service, for the node's ready line.

        Returns
        -------
        str
        """
        n = self._node
        return (
            f"actions '{n.resolve_topic_name(ACTION_TO_POSE)}', "
            f"'{n.resolve_topic_name(ACTION_THROUGH_POSES)}', service "
            f"'{n.resolve_service_name(SERVICE_IS_PATH_VALID)}'"
        )

    def destroy(self) -> None:
        """Cancel the goals in progress and destroy the servers (cleanup, shutdown)."""
        for slot in self._slots.values():
            with slot.lock:
                ticket, slot.handle, slot.ticket = slot.ticket, None, None
            if ticket is not None:
                ticket.cancel("the planner was cleaned up")
        self._early.clear()
        for server in self._servers:
            server.destroy()
        self._servers = []
        self._node.destroy_service(self._service)

    # --- goals ------------------------------------------------------------------------

    def _goal_callback(self, _goal):
        from rclpy.action import GoalResponse

        scheduler = self._node._scheduler
        if scheduler is None or not scheduler.active:
            self._node.get_logger().warning(
                "a Nav2 planning goal was rejected: the planner is not active"
            )
            return GoalResponse.REJECT
        return GoalResponse.ACCEPT

    def _cancel_callback(self, handle):
        from rclpy.action import CancelResponse

        # rclpy marks the goal canceling when this returns; `_finish` waits for that
        self._canceling.add(_goal_key(handle))
        for slot in self._slots.values():
            with slot.lock:
                ticket = slot.ticket if slot.current(handle) else None
            if ticket is not None:
                ticket.cancel("the goal was canceled")
        return CancelResponse.ACCEPT

    def _accepted(self, name: str) -> Callable:
        slot = self._slots[name]

        def accepted(handle) -> None:
            # a new goal replaces the one being planned, at once (its plan is cancelled)
            with slot.lock:
                old, slot.handle, slot.ticket = slot.ticket, handle, None
            if old is not None:
                old.cancel("preempted by a new goal")
            if name == ACTION_TO_POSE:
                # planning starts now, not once the executor runs the execute callback
                # (a task it schedules next): the plan overlaps that and the client's
                # result request
                self._early[_goal_key(handle)] = self._start_to_pose(handle)
            handle.execute()

        return accepted

    def _next_rid(self, name: str) -> str:
        with self._seq_lock:
            self._seq += 1
            return f"{name}#{self._seq}"

    async def _plan(self, name: str, handle, rid: str, goal: Pose2D, start) -> RequestReport:
        """Plan one request of `handle`'s goal and return its report (PlannerCancelled
        if the goal was replaced or canceled before its request was submitted)."""
        return await self._planned(name, self._submit(name, handle, rid, goal, start))

    def _submit(self, name: str, handle, rid: str, goal: Pose2D, start) -> tuple:
        """Submit one request of `handle`'s goal: (its Future, its Ticket), or (its
        RequestReport, None) when it is not planned (not configured, preempted, canceled)."""
        node, slot = self._node, self._slots[name]
        # as the planner server, which plans on its costmap as it is: a costmap update
        # does not restart a plan in progress (the next goal plans on the new one)
        request = Request(name, rid, goal, start, None, keep_map=True)
        scheduler = node._scheduler
        if scheduler is None:
            return RequestReport(Outcome.INACTIVE, "the planner is not configured", request), None
        with slot.lock:
            if not slot.current(handle):
                return RequestReport(Outcome.CANCELLED, "preempted by a new goal", request), None
            if _goal_key(handle) in self._canceling:
                return RequestReport(Outcome.CANCELLED, "the goal was canceled", request), None
            future, ticket = node.submit_request(scheduler, request)
            slot.ticket = ticket
        return future, ticket

    async def _planned(self, name: str, submitted: tuple) -> RequestReport:
        """The report of a `_submit`ted request, once planned."""
        pending, ticket = submitted
        if ticket is None:
            return pending
        report = await pending
        slot = self._slots[name]
        with slot.lock:
            if slot.ticket is ticket:
                slot.ticket = None
        return report

    def _pose(self, goal_msg, what: str) -> tuple[Pose2D | None, str]:
        """The planar pose of a PoseStamped, or None and the one-line reason."""
        try:
            return convert.pose2d(goal_msg.pose, goal_msg.header.frame_id, what), ""
        except InputError as e:
            return None, str(e)

    def _start_of(self, request) -> tuple[Pose2D | None, str]:
        """The request's start (None: the node's newest start pose) or a reason."""
        if not request.use_start:
            return None, ""
        start, why = self._pose(request.start, "start")
        return start, why

    def _planner_id_problem(self, planner_id: str) -> str:
        own = self._node._scheduler.settings.planner_id if self._node._scheduler else ""
        if planner_id in ("", own):
            return ""
        return f"planner_id '{planner_id}' is not this planner's ('{own}', parameter planner_id)"

    def _finish(self, handle, result, t0: float, unknown: int, name: str, code: int, msg: str):
        """End `handle`: canceled (its cancel was accepted), succeeded, or aborted with
        `code` and `msg` (a success replaced by a newer goal is aborted too)."""
        result.planning_time = _duration(time.perf_counter() - t0)
        result.error_code, result.error_msg = code, msg
        slot = self._slots[name]
        with slot.lock:
            replaced = not slot.current(handle)
            if not replaced:
                slot.handle = None
        if _goal_key(handle) in self._canceling:
            self._canceling.discard(_goal_key(handle))
            # rclpy marks the goal canceling right after the cancel callback returns;
            # this plan's end may come a moment before that
            deadline = time.monotonic() + 1.0
            while not handle.is_cancel_requested and time.monotonic() < deadline:
                time.sleep(0.0005)
            if handle.is_cancel_requested:
                return _end(handle.canceled, result)
        if code == 0 and not replaced:
            return _end(handle.succeed, result)
        if code == 0:
            result.error_code = unknown
            result.error_msg = "PlannerCancelled: preempted by a new goal"
        return _end(handle.abort, result)

    def _start_to_pose(self, handle) -> tuple:
        """A compute_path_to_pose goal checked and, if it holds, submitted: (t0, its
        `_submit` pair or None, the error code and message if it does not hold)."""
        t0 = time.perf_counter()
        req, unknown = handle.request, self._to_pose.Result.UNKNOWN
        why = self._planner_id_problem(req.planner_id)
        if why:
            return t0, None, unknown + INVALID_PLANNER, why
        goal, why_goal = self._pose(req.goal, "goal")
        start, why_start = self._start_of(req)
        if goal is None or why_start:
            outcome = "InvalidGoal" if goal is None else "InvalidStart"
            return t0, None, unknown, f"{outcome}: {why_goal or why_start}"
        rid = self._next_rid(ACTION_TO_POSE)
        return t0, self._submit(ACTION_TO_POSE, handle, rid, goal, start), 0, ""

    async def _execute_to_pose(self, handle):
        # started when the goal was accepted (`_accepted`), or now
        started = self._early.pop(_goal_key(handle), None) or self._start_to_pose(handle)
        t0, submitted, code, msg = started
        result, unknown = self._to_pose.Result(), self._to_pose.Result.UNKNOWN
        result.path.header.frame_id = self._node._map_frame()
        if submitted is None:
            return self._finish(handle, result, t0, unknown, ACTION_TO_POSE, code, msg)
        report = await self._planned(ACTION_TO_POSE, submitted)
        code, msg = nav2_error(report, unknown)
        if report.path is not None:
            result.path = report.path.msg()
        return self._finish(handle, result, t0, unknown, ACTION_TO_POSE, code, msg)

    async def _execute_through_poses(self, handle):
        t0 = time.perf_counter()
        name = ACTION_THROUGH_POSES
        req, result = handle.request, self._through.Result()
        unknown = self._through.Result.UNKNOWN
        result.path.header.frame_id = self._node._map_frame()
        why = self._planner_id_problem(req.planner_id)
        if why:
            return self._finish(handle, result, t0, unknown, name, unknown + INVALID_PLANNER, why)
        if len(req.goals) == 0:
            code = unknown + NO_VIAPOINTS_GIVEN
            return self._finish(handle, result, t0, unknown, name, code, "no goals given")
        start, why_start = self._start_of(req)
        if why_start:
            return self._finish(
                handle, result, t0, unknown, name, unknown, f"InvalidStart: {why_start}"
            )
        legs = len(req.goals)
        rid = self._next_rid(name)
        poses: list = []
        for k, goal_msg in enumerate(req.goals):
            leg = f"leg {k + 1} of {legs}"
            goal, why_goal = self._pose(goal_msg, f"goals[{k}]")
            if goal is None:
                return self._finish(
                    handle, result, t0, unknown, name, unknown, f"{leg}: InvalidGoal: {why_goal}"
                )
            report = await self._plan(name, handle, f"{rid}/leg#{k + 1}", goal, start)
            code, msg = nav2_error(report, unknown)
            if code != 0:
                return self._finish(handle, result, t0, unknown, name, code, f"{leg}: {msg}")
            leg_path = report.path.msg()
            leg_poses = list(leg_path.poses)
            # the legs join at the previous leg's last pose, which is not repeated
            poses.extend(leg_poses[1:] if poses else leg_poses)
            result.path.header = leg_path.header
            last = leg_poses[-1]
            start = Pose2D(
                last.pose.position.x,
                last.pose.position.y,
                0.0,
                last.pose.orientation,
                last.header.frame_id,
            )
        result.path.poses = poses
        return self._finish(handle, result, t0, unknown, name, 0, "")

    # --- is_path_valid ----------------------------------------------------------------

    def _on_is_path_valid(self, request, response):
        import numpy as np

        scheduler = self._node._scheduler
        pipeline = scheduler.pipeline if scheduler is not None else None
        path = request.path
        response.is_valid = False
        if pipeline is None or not path.poses:
            return response
        try:
            grid = pipeline.grid
            for i, p in enumerate(path.poses):
                problem = frame_problem(
                    p.header.frame_id or path.header.frame_id, grid.frame_id, f"pose {i}"
                )
                if problem:
                    raise InputError(problem)
            xy = np.array([(p.pose.position.x, p.pose.position.y) for p in path.poses])
            bad = pipeline.invalid_poses(xy, scheduler.settings.mask_options())
        except Exception as e:
            self._node.get_logger().error(f"is_path_valid: {error_detail(e)}")
            return response
        response.invalid_pose_indices = [int(i) for i in bad]
        response.is_valid = len(bad) == 0
        return response


def _goal_key(handle) -> bytes:
    """A goal's id as a set key (rclpy's goal handles are not hashable)."""
    return bytes(handle.goal_id.uuid)


def _end(transition: Callable[[], None], result):
    """Move a goal to its terminal state and return its result; a goal whose server was
    destroyed meanwhile (cleanup) has no state left to move."""
    try:
        transition()
    except Exception:
        pass
    return result


def _duration(seconds: float) -> Duration:
    s = max(0.0, seconds)
    whole = math.floor(s)
    return Duration(sec=int(whole), nanosec=min(999_999_999, int((s - whole) * 1e9)))
