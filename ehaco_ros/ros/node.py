"""PlannerNode: the EH-ACO global planner as a topic-driven ROS 2 node, and `main()`.

Thin shell: the node converts messages (ehaco_ros.ros.convert), holds state and
threads, and calls the core (ehaco_ros.core.plan). Interface (names relative,
so they can be remapped; see docs/NODE.md):

* subscribes `map` (OccupancyGrid, reliable + transient local, depth 1),
  `goal_pose` (PoseStamped), `initialpose` and `robot_pose_topic` (default
  `amcl_pose`, both PoseWithCovarianceStamped; the newest start wins);
* publishes `plan` (Path), `pheromone_map` (OccupancyGrid, transient local),
  `/diagnostics` (one DiagnosticStatus per planning outcome) and, with the
  `map_yaml` parameter, `map` (transient local);
* serves `make_plan` (nav_msgs/srv/GetPlan).

Threads: the executor only runs short callbacks. Topic goals are planned on
the "goal" worker thread (newest goal wins, a new goal or map preempts the plan
in progress through the core's `cancel` hook, a generation counter drops every
result for a superseded goal or map); `make_plan` requests are planned on a
second worker, in order, and their callback waits (in a reentrant group) for
the result while the other executor threads keep serving. At start-up the
"warmup" thread compiles the numba kernels of the configured path
(ehaco_ros.warmup) while the executor already serves; both workers wait for
it, so goals and make_plan calls that arrive meanwhile are planned once the
node is ready (its `ready:` line).
"""

from __future__ import annotations

import math
import queue
import signal
import sys
import threading
import time
from dataclasses import dataclass, field

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped
from nav_msgs.msg import OccupancyGrid, Path
from nav_msgs.srv import GetPlan
from rcl_interfaces.msg import (
    SetParametersResult,
)
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup, ReentrantCallbackGroup
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions

from ehaco_ros import warmup
from ehaco_ros.core import CancelToken, InputError, ParamError, PlanResult
from ehaco_ros.core.colony import available_cores
from ehaco_ros.mapgrid import MapGrid
from ehaco_ros.outcomes import Outcome
from ehaco_ros.pipeline import (
    Pipeline,
    Planned,
    PlannerCancelled,
    PlanningError,
    Route,
    memory_problem,
    route,
)
from ehaco_ros.ros import convert, diagnostics
from ehaco_ros.ros.convert import Pose2D
from ehaco_ros.ros.parameters import PARAMETERS, SPECS, Settings, descriptor

NODE_NAME = "ehaco_planner"
EXECUTOR_THREADS = 6  # >= 2 + the number of make_plan calls that may wait at once
MAKE_PLAN_QUEUE = 100  # make_plan requests DDS keeps until an executor thread takes them

# --- requests and reports ----------------------------------------------------------


@dataclass
class Request:
    """One planning request: a goal, an optional explicit start, a tolerance in metres."""

    source: str  # "goal_pose" | "make_plan"
    rid: str  # e.g. "goal#3", "make_plan#2"
    goal: Pose2D
    start: Pose2D | None  # None: the node's current start when the plan begins
    tolerance: float | None  # None: the goal_tolerance parameter
    # when the request arrived (time.perf_counter()): the time budget counts from here
    received: float = field(default_factory=time.perf_counter)


@dataclass
class Snapshot:
    grid: MapGrid | None
    map_gen: int
    start: Pose2D | None
    settings: Settings
    pipeline: Pipeline | None


@dataclass
class Report:
    outcome: Outcome
    detail: str
    request: Request
    time_s: float = 0.0
    path: Path | None = None
    path_cost: float = math.nan  # weighted cost of the published path, cells
    planned: Planned | None = None  # what the pipeline computed (masks, result)
    map_gen: int = 0
    grid: MapGrid | None = None

    @property
    def result(self) -> PlanResult | None:
        return self.planned.result if self.planned is not None else None


@dataclass(eq=False)
class _ServiceJob:
    request: Request
    done: threading.Event = field(default_factory=threading.Event)
    path: Path | None = None


class _Cancelled(Exception):
    pass


# --- the node ----------------------------------------------------------------------


class PlannerNode(Node):
    """The planner node. Construct after rclpy.init(); spin with a MultiThreadedExecutor."""

    def __init__(self, **kwargs) -> None:
        super().__init__(NODE_NAME, **kwargs)
        self._lock = threading.Lock()  # guards all state below and every publish
        self._cond = threading.Condition(self._lock)
        self._stopping = False
        self._map: MapGrid | None = None
        self._map_gen = 0
        self._start: Pose2D | None = None
        self._goal: Request | None = None
        self._goal_gen = 0  # bumped by every new goal and map: supersedes the plan in progress
        # the cancel tokens of the plans in progress, raised when they are superseded
        self._goal_token: CancelToken | None = None
        self._service_token: CancelToken | None = None
        self._goal_seq = 0
        self._service_seq = 0
        self._pending = False
        self._goal_taken = False  # the worker has taken self._goal (it will get an outcome)
        # planner_frequency: (goal generation, re-plans made, time the next one is due)
        self._replan: tuple[int, int, float] | None = None
        self._goal_poses: list = []  # the goal worker's PoseStamped pool (convert.path_msg)
        self._running_gen: int | None = None
        self._preempt_reason = ""
        self._pipeline: Pipeline | None = None  # plans on self._map, with its mask caches
        self._map_inbox: OccupancyGrid | None = None  # the newest map for the map worker
        self._last_field: tuple[tuple, np.ndarray] | None = None  # (mask key, pheromone)
        self._map_yaml_loaded: tuple[str, MapGrid] | None = None
        self._map_pub = None
        # Set once the kernels of the configured path are compiled (`_warm_up`); the goal
        # and make_plan workers wait for it. Requests that arrived earlier get their time
        # budget from this moment on.
        self._ready = False
        self._ready_at = 0.0  # time.perf_counter() when the node became ready

        for s in PARAMETERS:
            self.declare_parameter(s.name, s.default, descriptor(s))
        self._settings = Settings.from_values(self._current_values())
        self.add_on_set_parameters_callback(self._validate_parameters)
        self.add_post_set_parameters_callback(self._apply_parameters)

        latched = QoSProfile(
            history=HistoryPolicy.KEEP_LAST,
            depth=1,
            reliability=ReliabilityPolicy.RELIABLE,
            durability=DurabilityPolicy.TRANSIENT_LOCAL,
        )
        self._latched = latched
        self._plan_pub = self.create_publisher(Path, "plan", 1)
        self._pheromone_pub = self.create_publisher(OccupancyGrid, "pheromone_map", latched)
        self._diag_pub = self.create_publisher(DiagnosticArray, "/diagnostics", 10)

        group = MutuallyExclusiveCallbackGroup()
        self.create_subscription(
            OccupancyGrid,
            "map",
            self._on_map,
            latched,
            callback_group=group,
            event_callbacks=self._qos_hint(
                "map", "reliable + transient local", ": publish the map reliable + transient local"
            ),
        )
        # No QoS event handlers on goal_pose, not even rclpy's default ones: an event handler
        # is a waitable that stays in the executor's wait set while a goal taken from the
        # wait set waits for an executor thread, and the DDS reader's unread data then wakes
        # the wait at once, again and again. The executor rebuilt its wait set in Python
        # some 1500 times a second, holding the GIL, and the thread that was to take the goal
        # got the GIL only at the interpreter's forced switch (5 ms): under a 50 Hz goal
        # burst DDS dropped up to 65 % of the goals (docs/RELIABILITY.md, bug 6).
        self.create_subscription(
            PoseStamped,
            "goal_pose",
            self._on_goal,
            10,
            callback_group=group,
            event_callbacks=SubscriptionEventCallbacks(use_default_callbacks=False),
        )
        self.create_subscription(
            PoseWithCovarianceStamped,
            "initialpose",
            lambda m: self._on_start(m, "initialpose"),
            10,
            callback_group=group,
        )
        pose_topic = str(self.get_parameter("robot_pose_topic").value)
        if pose_topic:
            tl = bool(self.get_parameter("robot_pose_transient_local").value)
            qos = QoSProfile(
                history=HistoryPolicy.KEEP_LAST,
                depth=1,
                reliability=ReliabilityPolicy.RELIABLE,
                durability=DurabilityPolicy.TRANSIENT_LOCAL if tl else DurabilityPolicy.VOLATILE,
            )
            hint = "reliable + " + ("transient local" if tl else "volatile")
            self.create_subscription(
                PoseWithCovarianceStamped,
                pose_topic,
                lambda m: self._on_start(m, pose_topic),
                qos,
                callback_group=group,
                event_callbacks=self._qos_hint(
                    pose_topic, hint, ": see the parameter robot_pose_transient_local"
                ),
            )
        # A deep request queue: the default service QoS keeps 10 requests, and a request is
        # only taken from it when an executor thread is free; with more than 10 calls at
        # once (6 threads each wait for their plan) the oldest would be dropped and their
        # callers wait forever.
        service_qos = QoSProfile(
            history=HistoryPolicy.KEEP_LAST,
            depth=MAKE_PLAN_QUEUE,
            reliability=ReliabilityPolicy.RELIABLE,
            durability=DurabilityPolicy.VOLATILE,
        )
        self.create_service(
            GetPlan,
            "make_plan",
            self._on_make_plan,
            qos_profile=service_qos,
            callback_group=ReentrantCallbackGroup(),
        )

        self._service_queue: queue.Queue[_ServiceJob | None] = queue.Queue()
        self._waiting_jobs: set[_ServiceJob] = set()
        self._goal_thread = threading.Thread(target=self._goal_loop, name="ehaco-goal", daemon=True)
        self._service_thread = threading.Thread(
            target=self._service_loop, name="ehaco-make-plan", daemon=True
        )
        self._map_thread = threading.Thread(target=self._map_loop, name="ehaco-map", daemon=True)
        self._goal_thread.start()
        self._service_thread.start()
        self._map_thread.start()

        if self._settings.map_yaml:
            try:
                self._install_map(self._load_map_yaml(self._settings.map_yaml), "map_yaml")
            except InputError as e:
                self._reject("map_yaml", Outcome.INVALID_MAP, str(e))
        self._ready_line = (
            f"ready: planning on '{self.resolve_topic_name('map')}', goals on "
            f"'{self.resolve_topic_name('goal_pose')}', start on "
            f"'{self.resolve_topic_name('initialpose')}'"
            + (f" and '{self.resolve_topic_name(pose_topic)}'" if pose_topic else "")
            + f", service '{self.resolve_service_name('make_plan')}'"
        )
        # Last: the kernels compile on their own thread while the executor serves.
        self._warm_thread = threading.Thread(target=self._warm_up, name="ehaco-warmup", daemon=True)
        self._warm_thread.start()

    # --- readiness ----------------------------------------------------------------

    def _warm_up(self) -> None:
        """Compile the kernels of the configured path (or load them from numba's cache),
        then let the workers plan. The first start after an install compiles them
        (benchmarks/cold_start.py); other configurations compile on first use."""
        with self._lock:
            settings = self._settings
        selection = warmup.Selection.of(settings.colony, settings.smoothing)
        self.get_logger().info(
            f"loading the numba kernels for {selection.describe()} (compiled on the first "
            "start, then loaded from numba's cache); goals and make_plan calls wait until ready"
        )
        try:
            summary = warmup.warm(settings.colony, settings.smoothing).summary()
            if self._live():
                self.get_logger().info(summary)
        except Exception as e:  # a bug: plans still compile what they need on first use
            if self._live():
                self.get_logger().error(f"kernel warm-up failed: {type(e).__name__}: {e}")
        with self._cond:
            self._ready_at = time.perf_counter()
            self._ready = True
            self._cond.notify_all()
        if self._live():
            self.get_logger().info(self._ready_line)

    def _wait_ready(self) -> bool:
        """Block until the node is ready (True) or stopping (False)."""
        with self._cond:
            while not self._ready and not self._stopping:
                self._cond.wait()
            return not self._stopping

    # --- parameters ---------------------------------------------------------------

    def _current_values(self) -> dict[str, object]:
        return {s.name: self.get_parameter(s.name).value for s in PARAMETERS}

    def _validate_parameters(self, params: list[Parameter]) -> SetParametersResult:
        """On-set: refuse (with a reason) any change that would make the settings invalid."""
        try:
            values = self._current_values()
            for p in params:
                if p.name in SPECS:
                    values[p.name] = p.value
            Settings.from_values(values)
            for p in params:
                if p.name == "map_yaml" and p.value:
                    self._map_yaml_loaded = (str(p.value), self._load_map_yaml(str(p.value)))
        except InputError as e:
            return SetParametersResult(successful=False, reason=str(e))
        except Exception as e:  # a type the checks above did not expect
            return SetParametersResult(successful=False, reason=f"{type(e).__name__}: {e}")
        return SetParametersResult(successful=True)

    def set_parameters_atomically(self, parameter_list: list[Parameter]) -> SetParametersResult:
        """rclpy's, plus one ERROR line and one InvalidParameters outcome per refused change.

        A refused change must show in the node's log and on /diagnostics, not only in
        the caller's SetParametersResult. Both parameter services (set_parameters, per
        parameter, and set_parameters_atomically) come through here, and so do refusals
        by the descriptors (range, type, read-only), which never reach the on-set
        callback.
        """
        names = ", ".join(f"{p.name}={p.value!r}" for p in parameter_list)
        ready = getattr(self, "_diag_pub", None) is not None  # not during construction
        try:
            result = super().set_parameters_atomically(parameter_list)
        except Exception as e:  # ParameterNotDeclaredException: the service answers it
            if ready:
                self._reject("parameters", Outcome.INVALID_PARAMETERS, f"{names}: {e}")
            raise
        if not result.successful and ready:
            self._reject("parameters", Outcome.INVALID_PARAMETERS, f"{names}: {result.reason}")
        return result

    def _apply_parameters(self, params: list[Parameter]) -> None:
        """Post-set: the next plan uses the new settings; a new map_yaml is loaded now."""
        try:
            settings = Settings.from_values(self._current_values())
            with self._lock:
                self._settings = settings
            for p in params:
                if p.name == "map_yaml" and p.value and self._map_yaml_loaded:
                    path, grid = self._map_yaml_loaded
                    self._map_yaml_loaded = None
                    if path == p.value:
                        self._install_map(grid, "map_yaml")
        except Exception as e:
            self.get_logger().error(f"applying parameters failed: {type(e).__name__}: {e}")

    # --- inputs -------------------------------------------------------------------

    def _qos_hint(self, topic: str, ours: str, fix: str = "") -> SubscriptionEventCallbacks:
        def cb(info) -> None:
            kind = getattr(info.last_policy_kind, "name", str(info.last_policy_kind))
            self.get_logger().warning(
                f"a publisher on '{self.resolve_topic_name(topic)}' offers QoS incompatible "
                f"with this subscription ({ours}; policy {kind.replace('RMW_QOS_POLICY_', '')})"
                f", no messages will arrive from it{fix}"
            )

        return SubscriptionEventCallbacks(incompatible_qos=cb, use_default_callbacks=False)

    def _load_map_yaml(self, path: str) -> MapGrid:
        from ehaco_ros.maps import read_map_yaml

        grid = read_map_yaml(path)
        s = self._settings
        problem = memory_problem(grid.width, grid.height, self._threads(s), s.memory_budget_mb)
        if problem:
            raise InputError(f"map_yaml {path}: {problem}")
        # What subscribers will see (the origin through a quaternion), so our echo is recognised.
        return convert.grid_from_msg(convert.grid_to_msg(grid, self._now()))

    def _on_map(self, msg: OccupancyGrid) -> None:
        """Check the map's size against the memory budget, then hand it to the map worker:
        converting and preparing a large map must not hold up the executor."""
        try:
            w, h, _res = convert.check_map_size(msg)
            with self._lock:
                settings = self._settings
            problem = memory_problem(w, h, self._threads(settings), settings.memory_budget_mb)
        except Exception as e:
            self._reject_map(e)
            return
        if problem:
            self._reject("map", Outcome.INVALID_MAP, problem)
            return
        with self._lock:
            self._map_inbox = msg  # the newest map wins; an older one not yet taken is dropped
            self._cond.notify_all()

    def _map_loop(self) -> None:
        """The map worker: convert, prepare (masks, legal moves) and install each map."""
        while True:
            with self._cond:
                while self._map_inbox is None and not self._stopping:
                    self._cond.wait()
                if self._stopping:
                    return
                msg, self._map_inbox = self._map_inbox, None
                settings = self._settings
            try:
                grid = convert.grid_from_msg(msg)
                del msg
                pipeline = Pipeline(grid)
                pipeline.prepare(
                    settings.mask_options(),
                    settings.colony.allow_corner_cutting,
                    settings.colony.cost_weight > 0,
                )
            except Exception as e:
                self._reject_map(e)
                continue
            self._install_map(grid, "map", pipeline)

    def _reject_map(self, e: Exception) -> None:
        """A map that cannot be used: its one-line reason (an unexpected error by name)."""
        detail = str(e) if isinstance(e, InputError) else f"{type(e).__name__}: {e}"
        self._reject("map", Outcome.INVALID_MAP, detail)

    @staticmethod
    def _threads(settings: Settings) -> int:
        return settings.colony.threads or available_cores()

    def _install_map(self, grid: MapGrid, source: str, pipeline: Pipeline | None = None) -> None:
        """Make `grid` the current map; preempt and re-plan the current goal as configured."""
        with self._lock:
            if self._map is not None and self._map.same_map(grid):
                return
            self._map = grid
            self._map_gen += 1
            self._raise(self._service_token)
            self._pipeline = pipeline or Pipeline(grid)  # the previous map's masks go now
            in_progress = self._running_gen is not None or self._pending
            self._goal_gen += 1
            self._raise(self._goal_token)
            self._preempt_reason = "superseded by a map update"
            if self._goal is not None and (in_progress or self._settings.replan_on_map_update):
                self._pending = True
                self._cond.notify_all()
            self.get_logger().info(
                f"map from {source}: {grid.width}x{grid.height} cells, "
                f"{grid.resolution:g} m/cell, origin ({grid.origin_x:g}, {grid.origin_y:g}, "
                f"yaw {grid.origin_yaw:g}), frame '{grid.frame_id}'"
            )
            if source == "map_yaml":
                if self._map_pub is None:
                    self._map_pub = self.create_publisher(OccupancyGrid, "map", self._latched)
                self._map_pub.publish(convert.grid_to_msg(grid, self._now()))

    def _on_goal(self, msg: PoseStamped) -> None:
        try:
            goal = convert.pose2d(msg.pose, msg.header.frame_id, "goal")
        except InputError as e:
            self._reject("goal_pose", Outcome.INVALID_GOAL, str(e))
            return
        except Exception as e:
            self._reject("goal_pose", Outcome.INVALID_GOAL, f"{type(e).__name__}: {e}")
            return
        dropped = None
        with self._lock:
            if self._goal is not None and not self._goal_taken:
                # A goal replaced before the worker took it still gets its outcome.
                dropped = Report(
                    Outcome.CANCELLED, "preempted by a new goal before its plan started", self._goal
                )
                self._publish_outcome(dropped)
            self._goal_seq += 1
            self._goal = Request("goal_pose", f"goal#{self._goal_seq}", goal, None, None)
            self._goal_taken = False
            self._goal_gen += 1
            self._raise(self._goal_token)
            self._preempt_reason = "preempted by a new goal"
            self._pending = True
            self._cond.notify_all()
        if dropped is not None:
            self._log_outcome(dropped)

    def _on_start(self, msg: PoseWithCovarianceStamped, source: str) -> None:
        try:
            start = convert.pose2d(msg.pose.pose, msg.header.frame_id, "start")
        except InputError as e:
            self._reject(source, Outcome.INVALID_START, str(e))
            return
        except Exception as e:
            self._reject(source, Outcome.INVALID_START, f"{type(e).__name__}: {e}")
            return
        with self._lock:
            self._start = start

    def _on_make_plan(self, req: GetPlan.Request, resp: GetPlan.Response) -> GetPlan.Response:
        try:
            resp.plan = self._serve(req)
        except Exception as e:
            self.get_logger().error(f"make_plan failed: {type(e).__name__}: {e}")
            resp.plan = convert.empty_path(self._map_frame(), self._now())
        return resp

    def _serve(self, req: GetPlan.Request) -> Path:
        with self._lock:
            self._service_seq += 1
            rid = f"make_plan#{self._service_seq}"
        empty = convert.empty_path(self._map_frame(), self._now())
        try:
            goal = convert.pose2d(req.goal.pose, req.goal.header.frame_id, "goal")
        except InputError as e:
            self._reject("make_plan", Outcome.INVALID_GOAL, str(e), rid)
            return empty
        start = None
        if req.start.header.frame_id:
            try:
                start = convert.pose2d(req.start.pose, req.start.header.frame_id, "start")
            except InputError as e:
                self._reject("make_plan", Outcome.INVALID_START, str(e), rid)
                return empty
        tol = float(req.tolerance)
        if not (math.isfinite(tol) and tol >= 0.0):
            why = f"tolerance must be a finite number >= 0, got {tol}"
            self._reject("make_plan", Outcome.INVALID_GOAL, why, rid)
            return empty
        job = _ServiceJob(Request("make_plan", rid, goal, start, tol))
        with self._lock:
            if self._stopping:
                return empty
            self._waiting_jobs.add(job)
        self._service_queue.put(job)
        job.done.wait()
        return job.path if job.path is not None else empty

    # --- workers ------------------------------------------------------------------

    def _snapshot(self) -> Snapshot:
        return Snapshot(self._map, self._map_gen, self._start, self._settings, self._pipeline)

    def _goal_loop(self) -> None:
        if not self._wait_ready():
            return
        while True:
            with self._cond:
                request = self._next_goal_request()
                if request is None:
                    return
                gen = self._goal_gen
                snap = self._snapshot()
                self._running_gen = gen
            report = None
            try:
                report = self._run_goal(request, snap, gen)
            except Exception as e:  # never let the worker die
                if self._live():
                    self.get_logger().error(f"{request.rid} failed: {type(e).__name__}: {e}")
            finally:
                with self._lock:
                    self._running_gen = None
                    self._schedule_replan(report, gen)

    def _next_goal_request(self) -> Request | None:
        """Wait (caller holds the lock) for a new goal or a due re-plan; None to stop."""
        while not self._stopping:
            if self._pending:
                self._pending = False
                self._goal_taken = True
                return self._goal
            if self._replan is not None and self._replan[0] == self._goal_gen:
                wait = self._replan[2] - time.perf_counter()
                if wait <= 0:
                    return self._replan_request()
                self._cond.wait(wait)
            else:
                self._cond.wait()
        return None

    def _replan_request(self) -> Request | None:
        """The due re-plan of the current goal from the newest start, or None (with a log
        line) when the start has come within goal_tolerance of the goal."""
        gen, k, _due = self._replan
        goal, start, s = self._goal, self._start, self._settings
        if s.planner_frequency <= 0:
            self._replan = None
            return self._next_goal_request()
        if start is not None and math.hypot(start.x - goal.goal.x, start.y - goal.goal.y) <= (
            s.goal_tolerance
        ):
            self._replan = None
            self.get_logger().info(
                f"{goal.rid}: the start is within goal_tolerance {s.goal_tolerance:g} m of the "
                "goal, re-planning stops"
            )
            return self._next_goal_request()
        self._replan = (gen, k + 1, math.inf)  # the next is scheduled when this one ends
        return Request("replan", f"{goal.rid}/replan#{k + 1}", goal.goal, None, None)

    # Outcomes that end re-planning: the goal cannot be reached from here on.
    _REPLAN_ENDS = (Outcome.NO_VALID_PATH, Outcome.GOAL_OCCUPIED, Outcome.GOAL_OUTSIDE_MAP)

    def _schedule_replan(self, report: Report | None, gen: int) -> None:
        """After a plan of the current goal (caller holds the lock): schedule its next
        re-plan at planner_frequency, counted from this plan's start."""
        hz = self._settings.planner_frequency
        if hz <= 0 or report is None or gen != self._goal_gen or self._stopping:
            self._replan = None
            return
        if report.outcome in self._REPLAN_ENDS or report.outcome is Outcome.CANCELLED:
            if self._replan is not None:
                self.get_logger().info(f"{report.request.rid}: re-planning stops")
            self._replan = None
            return
        k = self._replan[1] if self._replan is not None and self._replan[0] == gen else 0
        self._replan = (gen, k, report.request.received + 1.0 / hz)

    def _run_goal(self, request: Request, snap: Snapshot, gen: int) -> Report:
        settings = snap.settings
        best = [math.inf, -math.inf]  # best published cost, time of the last publish

        cancel = CancelToken()
        with self._lock:
            self._goal_token = cancel
            if self._stopping or self._goal_gen != gen:
                cancel.cancel()

        # A re-plan's intermediate paths would only interrupt the path the robot follows
        # with worse ones before the final one, ~50 ms each on a large map.
        intermediate = settings.publish_intermediate and request.source != "replan"
        smooth = settings.smoothing

        def improved(report: Report, path_cells: np.ndarray, cost: float) -> None:
            if not intermediate or cost >= best[0] - 1e-9:
                return
            now = time.monotonic()
            if now - best[1] < settings.intermediate_min_period:
                return
            best[0], best[1] = cost, now
            path = route(report.planned, path_cells, smooth, settings.colony.cost_weight)
            msg = self._path_msg(report, path)
            with self._lock:
                if self._goal_gen == gen and self._live():
                    self._plan_pub.publish(msg)

        report = self._plan_request(request, snap, cancel, improved)
        with self._lock:
            current = self._goal_gen == gen and self._live()
            if not current and report.outcome is not Outcome.CANCELLED:
                report = self._cancelled(report)
            if current and report.path is not None:
                self._plan_pub.publish(report.path)
            r = report.result
            # a plan that stopped before its colony began has no pheromone, shape (0, 0)
            fresh = r is not None and r.pheromone.size > 0
            if current and fresh:
                self._last_field = ((report.map_gen, report.planned.mask_key), r.pheromone)
            self._publish_outcome(report)
        self._log_outcome(report)
        # The pheromone map last: on a large map converting and sending it takes seconds,
        # which must not delay the path and the outcome (the time budget ends there).
        if current and fresh and settings.publish_pheromone:
            msg = convert.pheromone_msg(report.grid, r.pheromone, report.planned.free, self._now())
            with self._lock:
                if self._goal_gen == gen and self._live():
                    self._pheromone_pub.publish(msg)
        return report

    def _service_loop(self) -> None:
        self._wait_ready()  # stopping: the queue ends with None, every job is released
        while True:
            job = self._service_queue.get()
            if job is None:
                return
            try:
                report = None
                for _ in range(10):  # restart on a map update, at most 10 times
                    with self._lock:
                        if self._stopping:
                            break
                        snap = self._snapshot()
                    gen = snap.map_gen

                    cancel = CancelToken()
                    with self._lock:
                        self._service_token = cancel
                        if self._stopping or self._map_gen != gen:
                            cancel.cancel()

                    report = self._plan_request(job.request, snap, cancel, None)
                    if not (report.outcome is Outcome.CANCELLED and self._map_gen != gen):
                        break
                if report is not None:
                    job.path = report.path
                    with self._lock:
                        self._publish_outcome(report)
                    self._log_outcome(report)
            except Exception as e:
                if self._live():
                    self.get_logger().error(f"{job.request.rid} failed: {type(e).__name__}: {e}")
            finally:
                with self._lock:
                    self._waiting_jobs.discard(job)
                job.done.set()

    # --- planning -----------------------------------------------------------------

    def _plan_request(self, request: Request, snap: Snapshot, cancel, improved) -> Report:
        """Validate, convert, plan. Pure apart from calling `improved` and reading state."""
        t0 = time.perf_counter()
        report = Report(Outcome.UNKNOWN, "", request)
        try:
            self._plan_into(report, snap, cancel, improved)
        except _Cancelled:
            report = self._cancelled(report)
        except ParamError as e:
            report.outcome, report.detail = Outcome.INVALID_PARAMETERS, str(e)
        except InputError as e:
            report.outcome, report.detail = Outcome.UNKNOWN, str(e)
        except Exception as e:  # a bug: still one outcome and one log line
            report.outcome, report.detail = Outcome.UNKNOWN, f"{type(e).__name__}: {e}"
        report.time_s = time.perf_counter() - t0
        return report

    def _cancelled(self, report: Report) -> Report:
        report.outcome = Outcome.CANCELLED
        if self._stopping:
            report.detail = "the node is shutting down"
        elif report.request.source == "make_plan":
            report.detail = "the map kept changing"
        else:
            report.detail = self._preempt_reason or "superseded"
        report.path = None
        return report

    def _plan_into(self, report: Report, snap: Snapshot, cancel, improved) -> None:
        """The node's own checks (map, start, frames), then the planning pipeline."""
        req, grid, s = report.request, snap.grid, snap.settings
        if grid is None:
            report.outcome, report.detail = Outcome.NO_MAP, "no valid map received yet"
            return
        report.grid, report.map_gen = grid, snap.map_gen
        start = req.start if req.start is not None else snap.start
        if start is None:
            report.outcome = Outcome.NO_START
            report.detail = "no start pose yet: publish one on initialpose or the robot pose topic"
            return
        for pose, what, code in (
            (req.goal, "goal", Outcome.INVALID_GOAL),
            (start, "start", Outcome.INVALID_START),
        ):
            problem = convert.frame_problem(pose.frame_id, grid.frame_id, what)
            if problem:
                report.outcome, report.detail = code, problem
                return

        budget = s.colony.time_budget
        # a request that waited for the node to become ready is timed from then on
        deadline = max(req.received, self._ready_at) + budget if budget > 0 else None

        def warm_start(key: tuple) -> np.ndarray | None:
            if s.reuse_pheromone and self._last_field is not None:
                last_key, prev = self._last_field
                if last_key == (snap.map_gen, key) and prev.shape == grid.shape:
                    d = s.pheromone_decay
                    return (1.0 - d) * prev + d * s.colony.tau0
            return None

        def on_iteration(planned: Planned, _it: int, path: np.ndarray | None, cost: float) -> None:
            if path is not None:
                report.planned = planned
                improved(report, path, cost)

        try:
            planned = snap.pipeline.plan_world(
                (start.x, start.y),
                (req.goal.x, req.goal.y),
                s.colony,
                s.mask_options(),
                s.goal_tolerance if req.tolerance is None else req.tolerance,
                cancel=cancel,
                callback=on_iteration if improved is not None else None,
                initial_pheromone=warm_start,
                deadline=deadline,
                smooth=s.smoothing,
            )
        except PlannerCancelled:
            raise _Cancelled from None
        except PlanningError as e:
            report.outcome, report.detail, report.planned = e.outcome, str(e), e.planned
            return
        report.planned = planned
        report.outcome, report.detail = Outcome.NONE, planned.detail
        report.path = self._path_msg(report, planned.route)

    def _path_msg(self, report: Report, path: Route) -> Path:
        """The Path message of a route (`pipeline.route`) for `report`'s request."""
        report.path_cost = path.cost
        # The goal worker publishes each path before it builds the next, so its paths fill
        # one pool of poses; a make_plan answer is sent after its worker has moved on.
        pool = self._goal_poses if report.request.source != "make_plan" else None
        return convert.path_msg(
            report.grid, path.points, report.request.goal.orientation, self._now(), pool
        )

    # --- outputs ------------------------------------------------------------------

    @staticmethod
    def _raise(token: CancelToken | None) -> None:
        """Cancel the plan of `token` (caller holds the lock)."""
        if token is not None:
            token.cancel()

    def _live(self) -> bool:
        """False once shutting down (Ctrl-C shuts the context down before stop() runs)."""
        return not self._stopping and self.context.ok()

    def _now(self):
        return self.get_clock().now().to_msg()

    def _map_frame(self) -> str:
        grid = self._map
        return grid.frame_id if grid is not None else "map"

    def _reject(self, source: str, outcome: Outcome, detail: str, rid: str = "") -> None:
        """A message the node cannot use: one error line and one diagnostics status."""
        rid = rid or source
        self.get_logger().error(f"{rid} rejected: {outcome.label}: {detail}")
        report = Report(outcome, detail, Request(source, rid, None, None, None))  # type: ignore[arg-type]
        with self._lock:
            self._publish_outcome(report)

    def _publish_outcome(self, report: Report) -> None:
        """Publish one DiagnosticStatus for `report` (caller holds the lock)."""
        if self._live():
            self._diag_pub.publish(
                diagnostics.outcome_array(report, f"{self.get_name()}: plan", self._now())
            )

    def _log_outcome(self, report: Report) -> None:
        if self._live():
            diagnostics.log_outcome(self.get_logger(), report)

    # --- shutdown -----------------------------------------------------------------

    def stop(self) -> None:
        """Stop the workers (plans in progress are cancelled) and release waiting services."""
        with self._cond:
            self._stopping = True
            self._raise(self._goal_token)
            self._raise(self._service_token)
            self._cond.notify_all()
            jobs = list(self._waiting_jobs)
        self._service_queue.put(None)
        for job in jobs:
            job.done.set()
        for t in (self._goal_thread, self._service_thread, self._map_thread):
            if t.is_alive() and t is not threading.current_thread():
                t.join(timeout=5.0)

    def destroy_node(self) -> None:
        self.stop()
        super().destroy_node()


def main(args: list[str] | None = None) -> int:
    """Entry point of the `planner` executable (`ros2 run ehaco_ros planner`).

    SIGINT and SIGTERM ask for a clean stop, however many arrive: `ros2 launch` sends
    SIGINT to the whole process group on Ctrl-C and then one of its own, so rclpy's
    handler (which raises KeyboardInterrupt at each one, wherever the main thread is) is
    replaced by a flag that the spin loop checks every 0.1 s, and ignored once stopping.
    Exit status 0.
    """
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda _sig, _frame: stop.set())
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    node = executor = None
    try:
        node = PlannerNode()
        executor = MultiThreadedExecutor(num_threads=EXECUTOR_THREADS)
        executor.add_node(node)
        while not stop.is_set() and rclpy.ok():
            executor.spin_once(timeout_sec=0.1)
    except ExternalShutdownException:
        pass
    except Exception as e:
        print(f"{NODE_NAME}: {type(e).__name__}: {e}", file=sys.stderr)
        return 1
    finally:
        # Further signals are ignored from here on: at exit CPython resets Python-level
        # handlers to the default (which kills the process) but leaves SIG_IGN alone.
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, signal.SIG_IGN)
        if executor is not None:
            executor.shutdown()
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
