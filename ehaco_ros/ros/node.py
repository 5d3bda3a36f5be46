"""PlannerNode: the EH-ACO global planner as a ROS 2 lifecycle node, and `main()`.

A thin shell over the ROS-free scheduler (`ehaco_ros.scheduler`), which owns the
requests, the workers, preemption and the time budget. The node wires messages
(`ehaco_ros.ros.convert`; the scheduler's outputs in `ehaco_ros.ros.outputs`),
parameters (`ehaco_ros.settings`), the lifecycle and /diagnostics. Interface (names
relative, so they can be remapped; see docs/NODE.md):

* subscribes `map` (OccupancyGrid, reliable + transient local, depth 1),
  `goal_pose` (PoseStamped), `initialpose` and `robot_pose_topic` (default
  `amcl_pose`, both PoseWithCovarianceStamped; the newest start wins);
* publishes `plan` (Path), `pheromone_map` (OccupancyGrid, transient local),
  `/diagnostics` (one DiagnosticStatus per planning outcome, and the readiness
  status: WARN while the kernels load, then OK) and, with the `map_yaml` parameter,
  `map` (transient local);
* serves `make_plan` (nav_msgs/srv/GetPlan) with a coroutine callback: a call waits for
  its plan without holding an executor thread, so parameters, lifecycle transitions,
  maps and goals are answered however many calls wait (beyond the scheduler's queue a
  call is answered at once, PlannerBusy).

Lifecycle (as Nav2's servers; `autostart` true runs configure and activate at start):

* configure: read the parameters, create the endpoints, load map_yaml, and compile
  the configured kernels on the warm-up thread (requests that arrive meanwhile are
  planned once it ends: the `ready:` line and the readiness status OK);
* activate: the publishers publish and requests are planned;
* deactivate: the plan in progress is cancelled and nothing more is published; a goal
  gets the outcome PlannerInactive, make_plan an empty plan;
* cleanup: the endpoints, the map and its caches are freed;
* shutdown: as cleanup, from any state.
"""

from __future__ import annotations

import gc
import math
import signal
import sys
import threading
from collections.abc import Callable
from typing import Any

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped
from nav_msgs.msg import OccupancyGrid, Path
from nav_msgs.srv import GetPlan
from rcl_interfaces.msg import SetParametersResult
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup, ReentrantCallbackGroup
from rclpy.event_handler import (
    PublisherEventCallbacks,
    SubscriptionEventCallbacks,
    UnsupportedEventTypeError,
)
from rclpy.lifecycle import LifecycleNode, LifecycleState, TransitionCallbackReturn
from rclpy.parameter import Parameter
from rclpy.publisher import Publisher
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from rclpy.task import Future

from ehaco_ros import warmup
from ehaco_ros.core import InputError
from ehaco_ros.core.colony import available_cores
from ehaco_ros.mapgrid import MapGrid
from ehaco_ros.outcomes import Outcome
from ehaco_ros.pipeline import max_cells
from ehaco_ros.ros import convert, diagnostics, nav2
from ehaco_ros.ros.outputs import NodeOutputs
from ehaco_ros.ros.parameters import PARAMETERS, SPECS, Settings, descriptor
from ehaco_ros.ros.qos import LATCHED, SERVICE_QOS
from ehaco_ros.ros.spin import (
    end_process,
    limit_malloc_arenas,
    spin_until_stopped,
    stop_on_signals,
)
from ehaco_ros.safe_io import YAML_MAX_BYTES, check_regular, clean, short
from ehaco_ros.scheduler import (
    Request,
    RequestReport,
    Scheduler,
    Ticket,
    error_detail,
    map_problem,
    rejection,
)

NODE_NAME = "ehaco_planner"


class PlannerNode(LifecycleNode):
    """The planner node. Construct after rclpy.init(); spin with a MultiThreadedExecutor.

    With the parameter `autostart` (default true) it configures and activates itself;
    otherwise it waits, unconfigured, for lifecycle transitions.
    """

    def __init__(self, **kwargs) -> None:
        super().__init__(NODE_NAME, **kwargs)
        for s in PARAMETERS:
            self.declare_parameter(s.name, s.default, descriptor(s))
        self.add_on_set_parameters_callback(self._validate_parameters)
        self.add_post_set_parameters_callback(self._apply_parameters)
        self._scheduler: Scheduler | None = None  # from configure to cleanup
        # from configure to cleanup; not `_subscriptions`, rclpy's own list of every
        # subscription of the node, which that name would replace
        self._endpoint_subs: list = []
        self._service = None  # make_plan, from configure to cleanup
        self._nav2: nav2.Nav2FrontEnd | None = None  # Nav2's actions, from configure to cleanup
        self._map_pub = None
        self._map_yaml_grid: MapGrid | None = None  # the map_yaml map, published on activate
        # per executor thread, the PoseStamped that its make_plan answers are filled into
        self._make_plan_poses = threading.local()
        # Not a lifecycle publisher: a refused parameter or request gets its outcome in
        # every state, and PlannerInactive is an outcome.
        self._diag_pub = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        # the readiness state, and which scheduler it is of (`_warm_up`, `_release`)
        self._ready_lock = threading.RLock()
        self._ready_timer = None  # 1 Hz WARN status while the kernels load
        self._warm_step = ""
        self._ready_summary = ""  # the warm-up's summary once ready (the OK status's)
        self._ready_pub = self._create_readiness_publisher()
        self._first_use: warmup.FirstUse | None = None  # compiles after the warm-up
        self._configure_error: Exception | None = None
        if self.get_parameter("autostart").value:
            self.trigger_configure()
            if self._scheduler is None:  # at start-up, bad parameters end the process
                raise self._configure_error or RuntimeError("configure failed")
            self.trigger_activate()
        else:
            self.get_logger().info(
                "unconfigured (autostart is false): waiting for a lifecycle manager or "
                f"`ros2 lifecycle set {self.get_fully_qualified_name()} configure`"
            )

    # --- lifecycle ----------------------------------------------------------------

    def on_configure(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Endpoints, map_yaml, and the kernels compiling on the warm-up thread.

        Parameters
        ----------
        state : rclpy.lifecycle.LifecycleState
            The state the transition leaves.

        Returns
        -------
        rclpy.lifecycle.TransitionCallbackReturn
            SUCCESS; FAILURE for invalid parameters or a step that failed half-way (what
            it created is released): one InvalidParameters outcome, still unconfigured.
        """
        try:
            settings = Settings.from_values(self._current_values())
        except InputError as e:  # ParamError too: one line, and the node stays unconfigured
            self._configure_error = e
            self._reject("parameters", Outcome.INVALID_PARAMETERS, str(e))
            return TransitionCallbackReturn.FAILURE
        try:
            self._plan_pub = self.create_lifecycle_publisher(Path, "plan", 1)
            self._pheromone_pub = self.create_lifecycle_publisher(
                OccupancyGrid, "pheromone_map", LATCHED
            )
            self._scheduler = Scheduler(settings, NodeOutputs(self), self._alive)
            self._create_endpoints()
            # the first status already names what will compile
            selection = warmup.Selection.of(settings.colony, settings.smoothing)
            self._warm_step = f"starting ({selection.describe()})"
            self._ready_timer = self.create_timer(1.0, self._publish_readiness)
            self._publish_readiness()
            scheduler = self._scheduler
            scheduler.start(lambda: self._warm_up(settings, scheduler))
            if settings.map_yaml:  # read on the map worker: an InvalidMap outcome if unusable
                self._submit_map_yaml(self._scheduler, settings.map_yaml)
        except Exception as e:  # half-way: release what was created, so a retry starts clean
            self._configure_error = e
            self._release("configure failed")
            self._reject("parameters", Outcome.INVALID_PARAMETERS, f"configure failed: {e}")
            return TransitionCallbackReturn.FAILURE
        return super().on_configure(state)

    def on_activate(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Publish the map_yaml map, if any, and start planning.

        Parameters
        ----------
        state : LifecycleState

        Returns
        -------
        TransitionCallbackReturn
            rclpy's (SUCCESS once the lifecycle publishers are enabled).
        """
        ret = super().on_activate(state)  # the lifecycle publishers publish from here on
        if self._map_yaml_grid is not None:
            self._map_pub.publish(convert.grid_to_msg(self._map_yaml_grid, self._now()))
        self._scheduler.activate()
        self.get_logger().info("activated: planning")
        return ret

    def on_deactivate(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Cancel the plan in progress and stop publishing; goals get PlannerInactive.

        Parameters
        ----------
        state : LifecycleState

        Returns
        -------
        TransitionCallbackReturn
            rclpy's.
        """
        self._scheduler.deactivate()  # first: no plan publishes from here on
        self.get_logger().info("deactivated: goals get PlannerInactive until activated")
        return super().on_deactivate(state)

    def on_cleanup(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Free the endpoints, the map and its caches (waiting make_plan calls are
        answered PlannerCancelled).

        Parameters
        ----------
        state : LifecycleState

        Returns
        -------
        TransitionCallbackReturn
            rclpy's.
        """
        self._release("the planner was cleaned up")
        return super().on_cleanup(state)

    def on_shutdown(self, state: LifecycleState) -> TransitionCallbackReturn:
        """As `on_cleanup`, from any state.

        Parameters
        ----------
        state : LifecycleState

        Returns
        -------
        TransitionCallbackReturn
            rclpy's.
        """
        self._release()
        return super().on_shutdown(state)

    def _release(self, why: str = "the node is shutting down") -> None:
        """Stop the scheduler (make_plan calls waiting are answered PlannerCancelled with
        `why`) and free the map, its caches and the endpoints."""
        with self._ready_lock:  # a warm-up still running is of no scheduler now
            scheduler, self._scheduler = self._scheduler, None
            self._ready_summary = ""  # configure again to be ready again
        if self._ready_timer is not None:
            self.destroy_timer(self._ready_timer)
            self._ready_timer = None
        if scheduler is not None:
            scheduler.stop(why)
            scheduler.clear()
        for sub in self._endpoint_subs:
            self.destroy_subscription(sub)
        self._endpoint_subs = []
        if self._service is not None:
            self.destroy_service(self._service)
            self._service = None
        if self._nav2 is not None:
            self._nav2.destroy()
            self._nav2 = None
        for pub in (getattr(self, "_plan_pub", None), getattr(self, "_pheromone_pub", None)):
            if pub is not None:
                self.destroy_lifecycle_publisher(pub)
        if self._map_pub is not None:
            self.destroy_lifecycle_publisher(self._map_pub)
        self._plan_pub = self._pheromone_pub = self._map_pub = None
        self._map_yaml_grid = None

    def _warm_up(self, settings: Settings, scheduler: Scheduler) -> Callable[[], None] | None:
        """Compile the kernels of the configured path (or load them from numba's cache).
        The first start after an install compiles them (benchmarks/cold_start.py);
        other configurations compile on first use. The chunk driver of small maps is
        compiled (or loaded) after ready: the deferred part returned. A warm-up whose
        `scheduler` a cleanup released meanwhile ends without a word on readiness."""
        selection = warmup.Selection.of(settings.colony, settings.smoothing)
        self.get_logger().info(
            f"loading the numba kernels for {selection.describe()} (compiled on the first "
            "start, then loaded from numba's cache); goals and make_plan calls wait until ready"
        )

        def step(name: str) -> None:
            with self._ready_lock:
                if self._scheduler is scheduler:
                    self._warm_step = f"{name} ({selection.describe()})"

        report = warmup.warm(settings.colony, settings.smoothing, step, defer_chunks=True)
        summary, deferred = report.summary(), report.rest
        # compiles from now on are first uses, but for the deferred step's own
        pending = warmup.CHUNK_KERNELS if deferred is not None else ()
        first_use = warmup.FirstUse(pending)
        # What is alive now (modules, numba's kernels: ~10^5 objects) lives as long as
        # the process: frozen, the collector's full passes skip it, which otherwise
        # scan it all (tens of ms) at times set by the allocations of a plan's outputs.
        gc.collect()
        gc.freeze()
        with self._ready_lock:  # ready, unless a cleanup came first
            current = self._scheduler is scheduler
            if current:
                self._first_use = first_use
            if self._alive() and current:
                self.get_logger().info(summary)
                self.get_logger().info(self._ready_line())
                self._publish_readiness(summary)
            elif self._alive():
                self.get_logger().info(
                    f"{summary}; its configuration was released meanwhile (a cleanup or "
                    "a shutdown): not ready, no readiness status"
                )
        if deferred is None or not current:
            return deferred  # a released scheduler's deferred step only fills the cache

        def rest() -> None:
            deferred()  # adds its step, with its seconds, to the report
            first_use.release()
            if self._alive():
                self.get_logger().info(
                    f"numba kernels: the {warmup.CHUNK_DRIVER} of small maps ready "
                    f"{report.steps[-1][1]:.2f} s after ready; their plans run "
                    "several iterations per kernel call from now on"
                )

        return rest

    def _publish_readiness(self, ready: str = "") -> None:
        """The readiness status on /diagnostics: WARN with the warm-up's step until the
        warm-up ends (the 1 Hz timer), then once OK with `ready` (the warm-up's summary),
        after which the timer stops."""
        with self._ready_lock:
            if self._warm_step == "":
                # ready already: the OK status was the last one. The timer is cancelled
                # here, in its own callback on the executor's thread: cancelled from the
                # warm-up's thread, an executor that had found it due fails calling it
                # (RCLError "timer is canceled") and the node exits.
                if not ready and self._ready_timer is not None:
                    self._ready_timer.cancel()
                return
            if ready:
                self._warm_step, self._ready_summary = "", ready
            self._send_readiness(ready)

    def _create_readiness_publisher(self) -> Publisher:
        """The readiness status's publisher (docs/NODE.md): latched, so a late subscriber
        with transient-local durability still gets the last status (OK once ready); and,
        where the RMW has the publisher matched event, a volatile subscriber gets the
        current status when it matches."""
        matched = PublisherEventCallbacks(
            matched=self._on_readiness_matched, use_default_callbacks=False
        )
        try:
            return self.create_publisher(
                DiagnosticArray, "/diagnostics", LATCHED, event_callbacks=matched
            )
        except UnsupportedEventTypeError:  # an RMW without it: the 1 Hz status alone
            self.get_logger().info(
                "the RMW has no publisher matched event: the readiness status goes out "
                "once a second only"
            )
            return self.create_publisher(DiagnosticArray, "/diagnostics", LATCHED)

    def _on_readiness_matched(self, status: Any) -> None:
        """A new /diagnostics subscriber (`status`: rclpy's rmw_matched_status_t) of a
        configured node gets the current readiness status now: WARN while the kernels
        load (a volatile one would wait up to 1 s for the timer's tick), OK once ready (it
        would get none: the OK status is sent once). The timer alone cancels itself (see
        _publish_readiness)."""
        if status.total_count_change <= 0:  # no new match (an unmatch)
            return
        with self._ready_lock:
            if self._scheduler is None:  # unconfigured: no status to give
                return
            if self._warm_step:
                self._send_readiness()
            elif self._ready_summary:
                self._send_readiness(self._ready_summary)

    def _send_readiness(self, ready: str = "") -> None:
        """Publish the readiness status: OK with `ready` (the warm-up's summary) if
        given, else WARN with the warm-up's step. The caller holds _ready_lock."""
        if ready:
            message, ok = f"ready: {ready}", True
        else:
            message, ok = f"loading the numba kernels: {self._warm_step}", False
        name = f"{self.get_name()}: readiness"
        self._ready_pub.publish(diagnostics.readiness_array(name, ok, message, self._now()))

    def _ready_line(self) -> str:
        pose_topic = str(self.get_parameter("robot_pose_topic").value)
        return (
            f"ready: planning on '{self.resolve_topic_name('map')}', goals on "
            f"'{self.resolve_topic_name('goal_pose')}', start on "
            f"'{self.resolve_topic_name('initialpose')}'"
            + (f" and '{self.resolve_topic_name(pose_topic)}'" if pose_topic else "")
            + f", service '{self.resolve_service_name('make_plan')}'"
            + (f", Nav2 {self._nav2.names()}" if self._nav2 is not None else "")
        )

    def _create_endpoints(self) -> None:
        group = MutuallyExclusiveCallbackGroup()
        sub = self.create_subscription
        self._endpoint_subs = [
            sub(
                OccupancyGrid,
                "map",
                self._on_map,
                LATCHED,
                callback_group=group,
                event_callbacks=self._qos_hint(
                    "map",
                    "reliable + transient local",
                    ": publish the map reliable + transient local",
                ),
            ),
            # No QoS event handlers on goal_pose, not even rclpy's default ones: an event
            # handler is a waitable that stays in the executor's wait set while a goal taken
            # from the wait set waits for an executor thread, and the DDS reader's unread
            # data then wakes the wait at once, again and again. The executor rebuilt its
            # wait set in Python some 1500 times a second, holding the GIL, and under a
            # 50 Hz goal burst DDS dropped up to 65 % of the goals (docs/RELIABILITY.md,
            # bug 6).
            sub(
                PoseStamped,
                "goal_pose",
                self._on_goal,
                10,
                callback_group=group,
                event_callbacks=SubscriptionEventCallbacks(use_default_callbacks=False),
            ),
            sub(
                PoseWithCovarianceStamped,
                "initialpose",
                lambda m: self._on_start(m, "initialpose"),
                10,
                callback_group=group,
            ),
        ]
        pose_topic = str(self.get_parameter("robot_pose_topic").value)
        if pose_topic:
            tl = bool(self.get_parameter("robot_pose_transient_local").value)
            durability = DurabilityPolicy.TRANSIENT_LOCAL if tl else DurabilityPolicy.VOLATILE
            qos = QoSProfile(
                history=HistoryPolicy.KEEP_LAST,
                depth=1,
                reliability=ReliabilityPolicy.RELIABLE,
                durability=durability,
            )
            hint = "reliable + " + ("transient local" if tl else "volatile")
            self._endpoint_subs.append(
                sub(
                    PoseWithCovarianceStamped,
                    pose_topic,
                    lambda m: self._on_start(m, pose_topic),
                    qos,
                    callback_group=group,
                    event_callbacks=self._qos_hint(
                        pose_topic, hint, ": see the parameter robot_pose_transient_local"
                    ),
                )
            )
        try:
            self._nav2 = nav2.Nav2FrontEnd.create(self)
        except Exception as e:  # nav2_msgs missing or unusable: everything else works
            self.get_logger().info(f"Nav2 actions and is_path_valid are off: {error_detail(e)}")
        self._service = self.create_service(
            GetPlan,
            "make_plan",
            self._on_make_plan,
            qos_profile=SERVICE_QOS,
            callback_group=ReentrantCallbackGroup(),
        )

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
            settings = Settings.from_values(values)
            scheduler = self._scheduler
            grid = scheduler.grid if scheduler is not None else None
            if grid is not None:  # the current map must still fit (memory, reach)
                problem = map_problem(settings, grid.width, grid.height, grid.resolution)
                if problem:
                    raise InputError(f"on the current map: {problem}")
            for p in params:
                if p.name == "map_yaml" and p.value:
                    # a stat, never a read: the map worker reads the file
                    check_regular(str(p.value), "map_yaml", YAML_MAX_BYTES)
        except InputError as e:
            return SetParametersResult(successful=False, reason=clean(str(e), 500))
        except Exception as e:  # a type the checks above did not expect
            return SetParametersResult(successful=False, reason=clean(error_detail(e), 500))
        return SetParametersResult(successful=True)

    def set_parameters_atomically(self, parameter_list: list[Parameter]) -> SetParametersResult:
        """rclpy's, plus one ERROR line and one InvalidParameters outcome per refused change.

        A refused change must show in the node's log and on /diagnostics, not only in
        the caller's SetParametersResult. Both parameter services (set_parameters, per
        parameter, and set_parameters_atomically) come through here, and so do refusals
        by the descriptors (range, type, read-only), which never reach the on-set
        callback.

        Parameters
        ----------
        parameter_list : list of rclpy.parameter.Parameter
            The changes, applied all or none.

        Returns
        -------
        rcl_interfaces.msg.SetParametersResult
            rclpy's: successful, or the reason of the refusal.
        """
        names = ", ".join(f"{p.name}={short(p.value, 80)}" for p in parameter_list)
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
        """Post-set: the next plan uses the new settings; a new map_yaml goes to the map
        worker, which reads it off the executor."""
        scheduler = self._scheduler
        if scheduler is None:  # unconfigured: configure reads them
            return
        try:
            scheduler.update_settings(Settings.from_values(self._current_values()))
            for p in params:
                if p.name == "map_yaml" and p.value:
                    self._submit_map_yaml(scheduler, str(p.value))
        except Exception as e:
            self.get_logger().error(clean(f"applying parameters failed: {error_detail(e)}"))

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

    def _submit_map_yaml(self, scheduler: Scheduler, path: str) -> None:
        """Have the map worker read `path` (`_load_map_yaml`) and install it."""
        scheduler.submit_map(lambda: self._load_map_yaml(scheduler, path), "map_yaml")

    def _load_map_yaml(self, scheduler: Scheduler, path: str) -> MapGrid:
        """The map of a map_yaml file, on the map worker: the YAML read with its limits,
        the image refused from its header beyond what the memory budget allows."""
        from ehaco_ros.maps import read_map_yaml

        settings = scheduler.settings
        threads = settings.colony.threads or available_cores()
        grid = read_map_yaml(path, max_cells(threads, settings.memory_budget_mb))
        problem = scheduler.map_problem(grid.width, grid.height, grid.resolution)
        if problem:
            raise InputError(f"map_yaml {clean(path, 200)}: {problem}")
        # What subscribers will see (the origin through a quaternion), so our echo is recognised.
        return convert.grid_from_msg(convert.grid_to_msg(grid, self._now()))

    def _on_map(self, msg: OccupancyGrid) -> None:
        """Check the map's size against the memory budget, then hand it to the map worker:
        converting and preparing a large map must not hold up the executor."""
        scheduler = self._scheduler
        if scheduler is None:
            return
        try:
            w, h, res = convert.check_map_size(msg)
            problem = scheduler.map_problem(w, h, res)
        except Exception as e:
            self._reject("map", Outcome.INVALID_MAP, error_detail(e))
            return
        if problem:
            self._reject("map", Outcome.INVALID_MAP, problem)
            return
        scheduler.submit_map(lambda: convert.grid_from_msg(msg), "map")

    def _on_goal(self, msg: PoseStamped) -> None:
        scheduler = self._scheduler
        try:
            goal = convert.pose2d(msg.pose, msg.header.frame_id, "goal")
        except Exception as e:
            self._reject("goal_pose", Outcome.INVALID_GOAL, error_detail(e))
            return
        if scheduler is not None:
            scheduler.set_goal(goal)

    def _on_start(self, msg: PoseWithCovarianceStamped, source: str) -> None:
        scheduler = self._scheduler
        try:
            start = convert.pose2d(msg.pose.pose, msg.header.frame_id, "start")
        except Exception as e:
            self._reject(source, Outcome.INVALID_START, error_detail(e))
            return
        if scheduler is not None:
            scheduler.set_start(start)

    async def _on_make_plan(self, req: GetPlan.Request, resp: GetPlan.Response) -> GetPlan.Response:
        """A coroutine: it awaits its plan's report without holding an executor thread."""
        try:
            resp.plan = await self._serve(req)
        except Exception as e:
            self.get_logger().error(clean(f"make_plan failed: {type(e).__name__}: {e}"))
            resp.plan = convert.empty_path(self._map_frame(), self._now())
        return resp

    async def _serve(self, req: GetPlan.Request) -> Path:
        empty = convert.empty_path(self._map_frame(), self._now())
        scheduler = self._scheduler
        if scheduler is None:
            return empty
        rid = scheduler.next_service_rid()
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
        report = await self._report_of(scheduler, Request("make_plan", rid, goal, start, tol))
        if report.path is None:
            return empty
        # filled into this executor thread's poses: rclpy serializes the answer as soon as
        # this coroutine returns, before the thread runs anything else
        local = self._make_plan_poses
        if not hasattr(local, "poses"):
            local.poses = []
        return report.path.msg(local.poses)

    def _report_of(self, scheduler: Scheduler, request: Request) -> Future:
        """A Future of `request`'s report (`submit_request` without the ticket)."""
        return self.submit_request(scheduler, request)[0]

    def submit_request(self, scheduler: Scheduler, request: Request) -> tuple[Future, Ticket]:
        """Submit `request` to the scheduler: a Future of its report, completed from the
        scheduler's thread, for a coroutine callback to await, and its Ticket (to cancel
        it). The Future is always completed (`Scheduler.submit` answers every request).

        rclpy's Future takes a lock in set_result, and its done callback, run as a task
        of the executor, triggers the executor's guard condition: that wakes the wait
        set, and the waiting coroutine resumes (without a done callback nothing would
        wake it until some other event).

        Parameters
        ----------
        scheduler : Scheduler
            The node's (configured).
        request : Request

        Returns
        -------
        future : rclpy.task.Future
            Completed with the request's RequestReport.
        ticket : Ticket
        """
        future = Future(executor=self.executor)
        future.add_done_callback(lambda _f: None)
        return future, scheduler.submit(request, future.set_result)

    # --- outputs ------------------------------------------------------------------

    def _alive(self) -> bool:
        """False once shutting down (Ctrl-C shuts the context down before cleanup)."""
        return self.context.ok()

    def _now(self):
        return self.get_clock().now().to_msg()

    def _map_frame(self) -> str:
        scheduler = self._scheduler
        grid = scheduler.grid if scheduler is not None else None
        return grid.frame_id if grid is not None else "map"

    def _reject(self, source: str, outcome: Outcome, detail: str, rid: str = "") -> None:
        """A message the node cannot use: one error line and one diagnostics status (in
        every lifecycle state: the scheduler's `reject` exists only once configured)."""
        line, report = rejection(source, outcome, detail, rid)
        self.get_logger().error(clean(line))
        self._publish_outcome(report)

    def _publish_outcome(self, report: RequestReport) -> None:
        if self._alive():
            self._diag_pub.publish(
                diagnostics.outcome_array(report, f"{self.get_name()}: plan", self._now())
            )

    def destroy_node(self) -> None:
        """Release what configure created (as `on_shutdown`), then rclpy's destroy_node."""
        self._release()
        super().destroy_node()


def main(args: list[str] | None = None) -> int:
    """Entry point of the `planner` executable (`ros2 run ehaco_ros planner`): init,
    spin, shutdown. SIGINT and SIGTERM stop it cleanly, however many arrive: exit 0,
    at once, also while a kernel compiles (`end_process`).

    Parameters
    ----------
    args : list of str, optional
        The command line for rclpy.init (default: sys.argv).

    Returns
    -------
    int
        0, or 1 with one line on stderr when the node could not start or a callback
        raised out of the executor.
    """
    limit_malloc_arenas()  # before rclpy and the node start their threads
    stop = stop_on_signals()
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    node, code = None, 0
    try:
        node = PlannerNode()
        spin_until_stopped(node, stop)
    except Exception as e:
        print(f"{NODE_NAME}: {type(e).__name__}: {e}", file=sys.stderr)
        code = 1
    finally:
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, signal.SIG_IGN)
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return end_process(code)  # a compile still running: the process ends here


if __name__ == "__main__":
    sys.exit(main())
