"""The planner's scheduler: requests, workers, preemption and the time budget, without ROS.

The ROS node (`ehaco_ros.ros.node`) converts messages and hands the scheduler what
arrives: maps (`submit_map`, `install_map`), starts (`set_start`), topic goals
(`set_goal`) and service requests (`submit`, which never blocks: the request's
`on_done` is called exactly once with its report, and its `Ticket` cancels it). The
scheduler plans them with the pipeline (`ehaco_ros.pipeline`) and sends everything
back through a small `Outputs` protocol: build and publish a path, publish an
outcome, build and publish a pheromone map, announce a new map, log a line.

Threads:

* the **goal** worker plans topic goals, newest first: a new goal, a new map or a
  deactivation preempts the plan in progress through its cancel token, and a
  generation counter drops every result of a superseded goal; with
  ``planner_frequency`` > 0 it re-plans the current goal from the newest start;
* the **make_plan** worker plans service requests in order, from a bounded queue
  (`SERVICE_QUEUE`; beyond it a request is answered at once with PlannerBusy);
* the **deadline** thread answers a service request whose time budget has passed
  (queued, or planning longer than its budget + `DEADLINE_GRACE`) with
  PlannerTimedOut, so every request with a budget is answered by then even if a
  stage of its plan does not check the time; a request without a budget
  (time_budget 0) is answered when its plan ends, or cancelled by its ticket,
  `deactivate` or `stop`. The topic goal planning holds a ticket of its own that
  the same thread watches: past its budget + `DEADLINE_GRACE` it gets its one
  outcome (PlannerTimedOut, or PlannerCancelled when a new goal, map or
  deactivation has superseded it), and nothing of that plan is published after it;
  the next goal is planned once the stuck stage returns;
* the **map** worker converts and prepares maps (masks, legal moves) off the caller's
  thread; the newest map wins;
* the **warm-up** thread (`start`) runs the kernels' compilation; both planning workers
  wait for it, so requests that arrive meanwhile are planned once it ends, their time
  budget counted from then on.

Lifecycle: a scheduler plans only while active (`activate`, `deactivate`). While
inactive, a goal or a make_plan request gets the outcome PlannerInactive and nothing
is published; deactivating cancels the plans in progress and forgets the goal.

Every publish happens under the scheduler's lock, after checking that its request is
still current: once `set_goal` or `deactivate` has returned, no path of the superseded
goal can be published.
"""

from __future__ import annotations

import math
import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from ehaco_ros.core import CancelToken, InputError, ParamError, PlanResult
from ehaco_ros.core.colony import available_cores
from ehaco_ros.core.params import PheromoneField
from ehaco_ros.mapgrid import MapGrid, Pose2D, frame_problem
from ehaco_ros.outcomes import Outcome
from ehaco_ros.pipeline import (
    Pipeline,
    Planned,
    PlannerCancelled,
    PlanningError,
    Route,
    map_budget_problem,
    route,
)
from ehaco_ros.settings import Settings

MAP_RESTARTS = 10  # a make_plan request restarts on a map update at most this often
SERVICE_QUEUE = 32  # service requests that may wait behind the one planning
DEADLINE_GRACE = 0.5  # s past its time budget before a plan is answered PlannerTimedOut
TOPIC_SOURCES = ("goal_pose", "replan")  # the goal worker's; every other source is submitted


@dataclass
class Request:
    """One planning request: a goal, an optional explicit start, a tolerance in metres."""

    # "goal_pose" | "replan" (topic goals), "make_plan" or another service or action
    # (`Scheduler.submit`), or what a rejection came from
    source: str
    rid: str  # e.g. "goal#3", "goal#3/replan#2", "make_plan#2"
    goal: Pose2D | None
    start: Pose2D | None  # None: the current start when the plan begins
    tolerance: float | None  # None: the goal_tolerance parameter
    # when the request arrived (time.perf_counter()): the time budget counts from here
    received: float = field(default_factory=time.perf_counter)
    # a service request: a map update during its plan lets it finish on the map it began
    # on (as Nav2's planner server plans on its costmap as it was), instead of restarting
    # it on the new one
    keep_map: bool = False


@dataclass
class Report:
    """The record of one request: its outcome, and what the pipeline computed."""

    outcome: Outcome
    detail: str
    request: Request
    time_s: float = 0.0
    path: object | None = None  # the published path message (`Outputs.path_message`)
    path_cost: float = math.nan  # weighted cost of the published path, cells
    planned: Planned | None = None  # what the pipeline computed (masks, result)
    map_gen: int = 0
    grid: MapGrid | None = None

    @property
    def result(self) -> PlanResult | None:
        """The colony's result, if the colony ran."""
        return self.planned.result if self.planned is not None else None


class Outputs(Protocol):
    """What the scheduler sends out. The `publish_*` calls come with the scheduler's lock
    held, so they must not call back into the scheduler."""

    def path_message(self, report: Report, path: Route, pooled: bool) -> object:
        """The message of `path` for `report`'s request (no lock held: a message to
        publish is best serialized here). `pooled`: the goal worker publishes each message
        before it builds the next, so they may share storage."""

    def publish_path(self, msg: object) -> None:
        """Publish a path message (an intermediate or a final path of a topic goal)."""

    def publish_outcome(self, report: Report) -> None:
        """Publish the one outcome of `report`."""

    def log_outcome(self, report: Report) -> None:
        """The one log line of `report`."""

    def pheromone_message(self, report: Report) -> object:
        """The pheromone map of `report`'s plan (slow on large maps: no lock held), or
        None when there is no one to send it to."""

    def publish_pheromone(self, msg: object) -> None:
        """Publish a pheromone map message (None: nothing)."""

    def map_installed(self, grid: MapGrid, source: str) -> None:
        """`grid` from `source` ("map", "map_yaml") is now the map planned on."""

    def log(self, level: str, text: str) -> None:
        """One log line; level "info", "warning" or "error"."""


@dataclass(eq=False)
class Ticket:
    """A service request handed to `Scheduler.submit`: `cancel` it, or ask if it is `done`.

    Its `on_done` is called exactly once, with the request's report, whatever ends it:
    its plan (Success, a failure, PlannerTimedOut), `cancel`, `deactivate`, `stop`, or
    a full queue (PlannerBusy). It is called from a scheduler thread or, for a request
    answered at once, on the caller's thread before `submit` returns; it must not block.
    """

    request: Request
    on_done: Callable[[Report], None] = field(repr=False)
    scheduler: Scheduler | None = field(default=None, repr=False)
    budget: float = 0.0  # time_budget when submitted, s (0: none)
    report: Report | None = None  # set once answered
    token: CancelToken | None = field(default=None, repr=False)  # the plan in progress

    @property
    def done(self) -> bool:
        """True once the request is answered."""
        return self.report is not None

    def cancel(self, reason: str = "cancelled by the caller") -> None:
        """Cancel this request (queued or planning): it is answered PlannerCancelled with
        `reason` now, unless it was answered already."""
        if self.scheduler is not None:
            self.scheduler.cancel(self, reason)


class _Cancelled(Exception):
    pass


def error_detail(e: Exception) -> str:
    """The one-line reason of a refusal: an InputError's own text, any other exception
    (a bug) with its type's name."""
    return str(e) if isinstance(e, InputError) else f"{type(e).__name__}: {e}"


def rejection(source: str, outcome: Outcome, detail: str, rid: str = "") -> tuple[str, Report]:
    """The error line and the outcome of a message that cannot be used (`rid` defaults
    to `source`, the topic or service it came on)."""
    rid = rid or source
    report = Report(outcome, detail, Request(source, rid, None, None, None))
    return f"{rid} rejected: {outcome.label}: {detail}", report


def map_problem(settings: Settings, width: int, height: int, resolution: float = 1.0) -> str | None:
    """Why a map of width x height cells of `resolution` m cannot be planned on with
    `settings` (None: it can): `pipeline.map_budget_problem` with their radii, ants,
    threads and memory budget. Checked from the declared size, before anything is
    allocated."""
    c = settings.colony
    return map_budget_problem(
        width,
        height,
        resolution,
        c.threads or available_cores(),
        settings.memory_budget_mb,
        settings.robot_radius,
        settings.inflation_radius if c.cost_weight > 0 else None,
        c.ants,
    )


class Scheduler:
    """Plans the requests of one planner; see the module docstring.

    Parameters
    ----------
    settings : Settings
        The parameters of the first plans (`update_settings` replaces them).
    outputs : Outputs
        Where paths, outcomes, pheromone maps and log lines go.
    alive : callable, optional
        False once the process is shutting down (nothing more is sent then).
    """

    def __init__(
        self, settings: Settings, outputs: Outputs, alive: Callable[[], bool] = lambda: True
    ) -> None:
        self._out = outputs
        self._alive = alive
        self._lock = threading.Lock()  # guards all state below and every publish
        self._cond = threading.Condition(self._lock)
        self._settings = settings
        self._stopping = False
        self._active = False
        self._ready = False
        self._ready_at = 0.0  # time.perf_counter() when the warm-up ended
        self._map: MapGrid | None = None
        self._map_gen = 0
        self._pipeline: Pipeline | None = None  # plans on self._map, with its mask caches
        self._map_inbox: tuple[Callable[[], MapGrid], str] | None = None
        self._start: Pose2D | None = None
        self._goal: Request | None = None
        self._goal_gen = 0  # bumped by every new goal, map and deactivation
        self._goal_seq = 0
        self._service_seq = 0
        self._pending = False  # self._goal waits for the goal worker
        self._goal_taken = False  # the worker has taken self._goal (it will get an outcome)
        self._running_gen: int | None = None
        self._preempt_reason = ""
        # the cancel tokens of the plans in progress, raised when they are superseded
        self._goal_token: CancelToken | None = None
        self._service_token: CancelToken | None = None
        # planner_frequency: (goal generation, re-plans made, time the next one is due)
        self._replan: tuple[int, int, float] | None = None
        self._last_field: tuple[tuple, PheromoneField] | None = None  # (mask key, pheromone)
        self._queue: deque[Ticket] = deque()  # service requests waiting for the worker
        self._service_ticket: Ticket | None = None  # the service request planning
        # the topic goal planning: its outcome once answered, watched by the deadline thread
        self._goal_ticket: Ticket | None = None
        self._threads: list[threading.Thread] = []

    # --- life -------------------------------------------------------------------------

    def start(self, warm_up: Callable[[], None] | None = None) -> None:
        """Start the workers, and `warm_up` (e.g. compiling the kernels) on its own
        thread; plans begin once it returns (or raises: a failed warm-up is logged, and
        plans compile what they need on first use)."""
        for name, target in (
            ("ehaco-goal", self._goal_loop),
            ("ehaco-make-plan", self._service_loop),
            ("ehaco-map", self._map_loop),
            ("ehaco-deadline", self._deadline_loop),
        ):
            t = threading.Thread(target=target, name=name, daemon=True)
            self._threads.append(t)
            t.start()
        t = threading.Thread(target=self._warm_up, args=(warm_up,), name="ehaco-warmup")
        t.daemon = True
        t.start()

    def _warm_up(self, warm_up: Callable[[], None] | None) -> None:
        try:
            if warm_up is not None:
                warm_up()
        except Exception as e:  # a bug: plans still compile what they need on first use
            if self._live():
                self._out.log("error", f"kernel warm-up failed: {type(e).__name__}: {e}")
        with self._cond:
            self._ready_at = time.perf_counter()
            self._ready = True
            self._cond.notify_all()

    @property
    def ready(self) -> bool:
        """True once the warm-up has ended."""
        return self._ready

    def wait_ready(self, timeout: float | None = None) -> bool:
        """Block until the warm-up has ended (True), the scheduler stops or `timeout`
        seconds pass (False)."""
        deadline = None if timeout is None else time.monotonic() + timeout
        with self._cond:
            while not self._ready and not self._stopping:
                left = None if deadline is None else deadline - time.monotonic()
                if left is not None and left <= 0:
                    return False
                self._cond.wait(left)
            return not self._stopping

    def activate(self) -> None:
        """Plan the requests that arrive from now on."""
        with self._lock:
            self._active = True

    def deactivate(self) -> None:
        """Stop planning: cancel the plans in progress, forget the goal (a goal not yet
        taken by the worker gets its PlannerCancelled outcome) and publish nothing more."""
        dropped = None
        with self._lock:
            if not self._active:
                return
            self._active = False
            if self._goal is not None and self._pending and not self._goal_taken:
                dropped = Report(Outcome.CANCELLED, "the planner was deactivated", self._goal)
                self._publish_outcome(dropped)
            self._goal, self._pending, self._replan = None, False, None
            self._goal_gen += 1
            self._preempt_reason = "the planner was deactivated"
            self._raise(self._goal_token)
            self._raise(self._service_token)
            tickets = self._take_tickets()
            self._cond.notify_all()
        if dropped is not None:
            self._log_outcome(dropped)
        self._cancel_all(tickets, "the planner was deactivated")

    @property
    def active(self) -> bool:
        """True while the scheduler plans (between `activate` and `deactivate`)."""
        return self._active

    def stop(self, reason: str = "the node is shutting down") -> None:
        """Stop the workers (plans in progress are cancelled); every service request not
        yet answered is answered PlannerCancelled with `reason`."""
        with self._cond:
            self._stopping = True
            self._raise(self._goal_token)
            self._raise(self._service_token)
            tickets = self._take_tickets()
            self._cond.notify_all()
        self._cancel_all(tickets, reason)
        for t in self._threads:
            if t.is_alive() and t is not threading.current_thread():
                t.join(timeout=5.0)

    # --- settings and maps ------------------------------------------------------------

    @property
    def settings(self) -> Settings:
        """The settings the next plan uses."""
        return self._settings

    def update_settings(self, settings: Settings) -> None:
        """The next plan uses `settings`; the plan in progress keeps its own."""
        with self._lock:
            self._settings = settings

    @property
    def grid(self) -> MapGrid | None:
        """The map planned on, if any."""
        return self._map

    @property
    def pipeline(self) -> Pipeline | None:
        """The pipeline of the map planned on (its masks cached), if any: for checks of a
        path against the current map (`Pipeline.invalid_poses`)."""
        return self._pipeline

    def map_problem(self, width: int, height: int, resolution: float) -> str | None:
        """Why a map of this size and resolution cannot be planned on with the current
        settings (None: it can); see `map_problem`."""
        return map_problem(self._settings, width, height, resolution)

    def submit_map(self, make_grid: Callable[[], MapGrid], source: str) -> None:
        """Hand a map to the map worker, which calls `make_grid` (e.g. a message
        conversion), prepares it and installs it. The newest map wins; an older one not
        yet taken is dropped. A map that cannot be used gets an InvalidMap outcome."""
        with self._lock:
            self._map_inbox = (make_grid, source)
            self._cond.notify_all()

    def install_map(self, grid: MapGrid, source: str, pipeline: Pipeline | None = None) -> None:
        """Make `grid` the current map (unless it is the same map); preempt and re-plan
        the current goal as configured."""
        with self._lock:
            if self._map is not None and self._map.same_map(grid):
                return
            self._map = grid
            self._map_gen += 1
            ticket = self._service_ticket
            if ticket is None or not ticket.request.keep_map:
                self._raise(self._service_token)
            self._pipeline = pipeline or Pipeline(grid)  # the previous map's masks go now
            in_progress = self._running_gen is not None or self._pending
            self._goal_gen += 1
            self._raise(self._goal_token)
            self._preempt_reason = "superseded by a map update"
            if self._goal is not None and (in_progress or self._settings.replan_on_map_update):
                self._pending = True
                self._cond.notify_all()
            self._out.map_installed(grid, source)

    def _map_loop(self) -> None:
        while True:
            with self._cond:
                while self._map_inbox is None and not self._stopping:
                    self._cond.wait()
                if self._stopping:
                    return
                (make_grid, source), self._map_inbox = self._map_inbox, None
                settings = self._settings
            try:
                grid = make_grid()
                del make_grid  # the message it converted
                pipeline = Pipeline(grid)
                pipeline.prepare(
                    settings.mask_options(),
                    settings.colony.allow_corner_cutting,
                    settings.colony.cost_weight > 0,
                    settings.colony,
                )
            except Exception as e:
                self.reject(source, Outcome.INVALID_MAP, error_detail(e))
                continue
            self.install_map(grid, source, pipeline)

    def clear(self) -> None:
        """Forget the map, its caches, the start and the goal (cancelling their plans)."""
        with self._lock:
            self._map, self._pipeline, self._last_field = None, None, None
            self._map_inbox, self._start = None, None
            self._goal, self._pending, self._replan = None, False, None
            self._map_gen += 1
            self._goal_gen += 1
            self._raise(self._goal_token)
            self._raise(self._service_token)

    # --- requests ---------------------------------------------------------------------

    def set_start(self, start: Pose2D) -> None:
        """The start of the next plans that have none of their own."""
        with self._lock:
            self._start = start

    def set_goal(self, goal: Pose2D) -> None:
        """A new topic goal: it preempts the current one (whose plan is cancelled; a goal
        not yet taken by the worker gets its PlannerCancelled outcome)."""
        dropped = None
        with self._lock:
            self._goal_seq += 1
            rid = f"goal#{self._goal_seq}"
            if not self._active:
                request = Request("goal_pose", rid, goal, None, None)
                dropped = Report(Outcome.INACTIVE, "the planner is not active", request)
                self._publish_outcome(dropped)
            else:
                if self._goal is not None and not self._goal_taken:
                    dropped = Report(
                        Outcome.CANCELLED,
                        "preempted by a new goal before its plan started",
                        self._goal,
                    )
                    self._publish_outcome(dropped)
                self._goal = Request("goal_pose", rid, goal, None, None)
                self._goal_taken = False
                self._goal_gen += 1
                self._raise(self._goal_token)
                self._preempt_reason = "preempted by a new goal"
                self._pending = True
                self._cond.notify_all()
        if dropped is not None:
            self._log_outcome(dropped)

    def next_service_rid(self) -> str:
        """The id of the next make_plan request ("make_plan#N")."""
        with self._lock:
            self._service_seq += 1
            return f"make_plan#{self._service_seq}"

    def submit(self, request: Request, on_done: Callable[[Report], None]) -> Ticket:
        """Queue a service request (e.g. make_plan) for the make_plan worker; never blocks.

        `on_done(report)` is called exactly once (see `Ticket`): at once when the
        planner is inactive or stopping (PlannerInactive, PlannerCancelled) or when
        `SERVICE_QUEUE` requests already wait (PlannerBusy), otherwise when the request
        ends. Its outcome is published and logged before `on_done` is called.
        """
        ticket = Ticket(request, on_done, self, self._settings.colony.time_budget)
        refusal = None
        with self._cond:
            if self._stopping:
                refusal = Report(Outcome.CANCELLED, "the node is shutting down", request)
            elif not self._active:
                refusal = Report(Outcome.INACTIVE, "the planner is not active", request)
            elif len(self._queue) >= SERVICE_QUEUE:
                refusal = Report(
                    Outcome.BUSY,
                    f"{len(self._queue)} requests already wait for the planner "
                    f"(at most {SERVICE_QUEUE}); try again later",
                    request,
                )
            else:
                self._queue.append(ticket)
                self._cond.notify_all()
        if refusal is not None:
            self._answer(ticket, refusal, force=True)
        return ticket

    def cancel(self, ticket: Ticket, reason: str) -> None:
        """Answer `ticket` PlannerCancelled with `reason` now (nothing if answered
        already), and cancel its plan if it is planning."""
        self._answer(ticket, Report(Outcome.CANCELLED, reason, ticket.request))

    def _take_tickets(self) -> list[Ticket]:
        """Every service request not answered yet, the queue emptied (caller holds the
        lock)."""
        tickets = list(self._queue)
        self._queue.clear()
        if self._service_ticket is not None:
            tickets.append(self._service_ticket)
        return tickets

    def _cancel_all(self, tickets: list[Ticket], reason: str) -> None:
        for ticket in tickets:
            self._answer(ticket, Report(Outcome.CANCELLED, reason, ticket.request), force=True)

    def _answer(self, ticket: Ticket, report: Report, force: bool = False) -> None:
        """The one answer of `ticket`: publish and log its outcome, call its on_done. A
        later answer is dropped. `force`: publish while stopping too (a cleanup's
        cancellations still reach /diagnostics)."""
        with self._lock:
            if ticket.report is not None:
                return
            ticket.report = report
            if ticket in self._queue:
                self._queue.remove(ticket)
            self._raise(ticket.token)  # the plan in progress, if any (a done one ignores it)
            if self._live() or (force and self._alive()):
                self._out.publish_outcome(report)
            self._cond.notify_all()
        if self._live() or (force and self._alive()):
            self._out.log_outcome(report)
        try:
            ticket.on_done(report)
        except Exception as e:  # the caller's bug: the scheduler goes on
            self._out.log("error", f"{report.request.rid}: on_done failed: {error_detail(e)}")

    def reject(self, source: str, outcome: Outcome, detail: str, rid: str = "") -> None:
        """A message that cannot be used: one error line and one outcome."""
        line, report = rejection(source, outcome, detail, rid)
        self._out.log("error", line)
        with self._lock:
            self._publish_outcome(report)

    # --- the goal worker --------------------------------------------------------------

    def _goal_loop(self) -> None:
        if not self.wait_ready():
            return
        while True:
            with self._cond:
                request = self._next_goal_request()
                if request is None:
                    return
                gen = self._goal_gen
                snap = self._snapshot()
                self._running_gen = gen
                budget = snap.settings.colony.time_budget
                ticket = Ticket(request, lambda _report: None, self, budget)
                self._goal_ticket = ticket
                self._cond.notify_all()  # the deadline thread watches it from now on
            report = None
            try:
                report = self._run_goal(ticket, snap, gen)
            except Exception as e:  # never let the worker die
                if self._live():
                    self._out.log("error", f"{request.rid} failed: {type(e).__name__}: {e}")
            finally:
                with self._lock:
                    self._running_gen = None
                    self._goal_ticket = None
                    self._schedule_replan(report or ticket.report, gen)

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
        if s.planner_frequency <= 0 or goal is None:
            self._replan = None
            return self._next_goal_request()
        if start is not None and math.hypot(start.x - goal.goal.x, start.y - goal.goal.y) <= (
            s.goal_tolerance
        ):
            self._replan = None
            self._out.log(
                "info",
                f"{goal.rid}: the start is within goal_tolerance {s.goal_tolerance:g} m of the "
                "goal, re-planning stops",
            )
            return self._next_goal_request()
        self._replan = (gen, k + 1, math.inf)  # the next is scheduled when this one ends
        return Request("replan", f"{goal.rid}/replan#{k + 1}", goal.goal, None, None)

    # Outcomes that end re-planning: no new start can change them (the goal cannot be
    # reached, is in the wrong frame, there is no map, the parameters are refused), so
    # each gets one outcome, not one per period; a new goal or map starts again.
    _REPLAN_ENDS = (
        Outcome.NO_VALID_PATH,
        Outcome.GOAL_OCCUPIED,
        Outcome.GOAL_OUTSIDE_MAP,
        Outcome.INVALID_GOAL,
        Outcome.NO_MAP,
        Outcome.INVALID_PARAMETERS,
    )

    def _schedule_replan(self, report: Report | None, gen: int) -> None:
        """After a plan of the current goal (caller holds the lock): schedule its next
        re-plan at planner_frequency, counted from this plan's start."""
        hz = self._settings.planner_frequency
        if hz <= 0 or report is None or gen != self._goal_gen or self._stopping:
            self._replan = None
            return
        if report.outcome in self._REPLAN_ENDS or report.outcome is Outcome.CANCELLED:
            if self._replan is not None:
                self._out.log("info", f"{report.request.rid}: re-planning stops")
            self._replan = None
            return
        k = self._replan[1] if self._replan is not None and self._replan[0] == gen else 0
        self._replan = (gen, k, report.request.received + 1.0 / hz)

    def _current(self, gen: int) -> bool:
        """The goal of generation `gen` is still the one to plan (caller holds the lock)."""
        return self._goal_gen == gen and self._active and self._live()

    def _goal_current(self, ticket: Ticket, gen: int) -> bool:
        """The plan of `ticket` may still publish (caller holds the lock): its goal is
        current and the deadline thread has not answered it."""
        return ticket.report is None and self._current(gen)

    def _run_goal(self, ticket: Ticket, snap: _Snapshot, gen: int) -> Report:
        request, settings = ticket.request, snap.settings
        best = [math.inf, -math.inf]  # best published cost, time of the last publish

        cancel = CancelToken()
        with self._lock:
            self._goal_token = ticket.token = cancel
            if not self._current(gen):
                cancel.cancel()

        # A re-plan's intermediate paths would only interrupt the path the robot follows
        # with worse ones before the final one, ~50 ms each on a large map.
        intermediate = settings.publish_intermediate and request.source != "replan"

        def improved(report: Report, path_cells: np.ndarray, cost: float) -> None:
            if not intermediate or cost >= best[0] - 1e-9:
                return
            now = time.monotonic()
            if now - best[1] < settings.intermediate_min_period:
                return
            best[0], best[1] = cost, now
            path = route(
                report.planned, path_cells, settings.smoothing, settings.colony.cost_weight
            )
            msg = self._out.path_message(report, path, True)
            with self._lock:
                if self._goal_current(ticket, gen):
                    self._out.publish_path(msg)

        report = self._plan_request(request, snap, cancel, improved)
        with self._lock:
            if ticket.report is not None:
                # the deadline thread answered it (a stage overran the budget): its one
                # outcome is out, and nothing of this plan follows it
                return ticket.report
            ticket.report = report
            current = self._current(gen)
            if not current and report.outcome is not Outcome.CANCELLED:
                report = self._cancelled(report)
            if current and report.path is not None:
                self._out.publish_path(report.path)
            r = report.result
            # a plan that stopped before its colony began has no pheromone, shape (0, 0)
            fresh = r is not None and r.pheromone_field.size > 0
            if current and fresh:
                self._last_field = ((report.map_gen, report.planned.mask_key), r.pheromone_field)
            self._publish_outcome(report)
        self._log_outcome(report)
        # The pheromone map last: on a large map converting and sending it takes seconds,
        # which must not delay the path and the outcome (the time budget ends there).
        if current and fresh and settings.publish_pheromone:
            msg = self._out.pheromone_message(report)
            with self._lock:
                if self._current(gen):
                    self._out.publish_pheromone(msg)
        return report

    # --- the make_plan worker ---------------------------------------------------------

    def _service_loop(self) -> None:
        if not self.wait_ready():
            return  # stopping: `stop` answers every request
        while True:
            with self._cond:
                while not self._queue and not self._stopping:
                    self._cond.wait()
                if self._stopping:
                    return
                ticket = self._queue.popleft()
                self._service_ticket = ticket
            try:
                report = self._run_service(ticket)
            except Exception as e:  # a bug: still one answer
                report = Report(Outcome.UNKNOWN, f"{type(e).__name__}: {e}", ticket.request)
            finally:
                with self._lock:
                    self._service_ticket = None
            if report is not None:
                self._answer(ticket, report)

    def _run_service(self, ticket: Ticket) -> Report | None:
        """Plan a service request; restart it when the map changes under it. None when
        the scheduler stops (`stop` answers it)."""
        request, report = ticket.request, None
        for _ in range(MAP_RESTARTS):
            cancel = CancelToken()
            with self._lock:
                if self._stopping:
                    return None
                if ticket.done:
                    return None
                if not self._active:
                    return Report(Outcome.INACTIVE, "the planner is not active", request)
                snap = self._snapshot()
                self._service_token = ticket.token = cancel
            report = self._plan_request(request, snap, cancel, None)
            if not (report.outcome is Outcome.CANCELLED and self._map_gen != snap.map_gen):
                break
        return report

    # --- the deadline thread ----------------------------------------------------------

    def _deadline(self, ticket: Ticket) -> float:
        """When `ticket` is answered PlannerTimedOut (time.perf_counter(); inf: never).
        Its budget counts from its arrival or the warm-up's end, whichever is later, as
        the pipeline's own deadline; the plan in progress gets `DEADLINE_GRACE` more to
        end by itself (with its best path)."""
        if ticket.budget <= 0 or not self._ready:
            return math.inf
        end = max(ticket.request.received, self._ready_at) + ticket.budget
        planning = ticket is self._service_ticket or ticket is self._goal_ticket
        return end + DEADLINE_GRACE if planning else end

    def _deadline_loop(self) -> None:
        while True:
            expired = []
            with self._cond:
                if self._stopping:
                    return
                now = time.perf_counter()
                tickets = list(self._queue)
                for t in (self._service_ticket, self._goal_ticket):
                    if t is not None and not t.done:
                        tickets.append(t)
                due = math.inf
                for t in tickets:
                    d = self._deadline(t)
                    if d <= now:
                        expired.append((t, self._overrun(t)))
                    due = min(due, d)
                if not expired:
                    self._cond.wait(None if due == math.inf else due - now)
                    continue
            for t, report in expired:
                self._answer(t, report)

    def _overrun(self, ticket: Ticket) -> Report:
        """The answer of `ticket` past its deadline (caller holds the lock):
        PlannerTimedOut, or PlannerCancelled for a topic goal superseded meanwhile (its
        plan did not stop when asked: it gets the outcome it would have had)."""
        if ticket is self._goal_ticket and not self._current(self._running_gen):
            return self._cancelled(Report(Outcome.UNKNOWN, "", ticket.request))
        waited = time.perf_counter() - ticket.request.received
        why = f"no plan within the time budget of {ticket.budget:g} s (waited {waited:.2f} s)"
        return Report(Outcome.TIMEOUT, why, ticket.request)

    # --- planning ---------------------------------------------------------------------

    def _snapshot(self) -> _Snapshot:
        return _Snapshot(self._map, self._map_gen, self._start, self._settings, self._pipeline)

    def _plan_request(self, request: Request, snap: _Snapshot, cancel, improved) -> Report:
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
        if not self._live():
            report.detail = "the node is shutting down"
        elif not self._active:
            report.detail = "the planner was deactivated"
        elif report.request.source not in TOPIC_SOURCES:
            report.detail = "the map kept changing"
        else:
            report.detail = self._preempt_reason or "superseded"
        report.path = None
        return report

    def _plan_into(self, report: Report, snap: _Snapshot, cancel, improved) -> None:
        """The planner's own checks (map, start, frames), then the planning pipeline."""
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
            problem = frame_problem(pose.frame_id, grid.frame_id, what)
            if problem:
                report.outcome, report.detail = code, problem
                return

        budget = s.colony.time_budget
        # a request that waited for the warm-up is timed from its end on
        deadline = max(req.received, self._ready_at) + budget if budget > 0 else None

        def warm_start(key: tuple) -> np.ndarray | None:
            last = self._last_field
            if s.reuse_pheromone and last is not None:
                last_key, prev = last
                if last_key == (snap.map_gen, key) and prev.shape == grid.shape:
                    d = s.pheromone_decay
                    return (1.0 - d) * prev.array() + d * s.colony.tau0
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
                # the iteration that ends the run gives the final path, published at once
                callback_last=False,
            )
        except PlannerCancelled:
            raise _Cancelled from None
        except PlanningError as e:
            report.outcome, report.detail, report.planned = e.outcome, str(e), e.planned
            return
        report.planned = planned
        report.outcome, report.detail = Outcome.NONE, planned.detail
        self._set_path(report, planned.route)

    def _set_path(self, report: Report, path: Route) -> None:
        report.path_cost = path.cost
        # a service answer is sent after the worker moves on: its own storage
        pooled = report.request.source in TOPIC_SOURCES
        report.path = self._out.path_message(report, path, pooled)

    # --- helpers ----------------------------------------------------------------------

    @staticmethod
    def _raise(token: CancelToken | None) -> None:
        """Cancel the plan of `token` (caller holds the lock)."""
        if token is not None:
            token.cancel()

    def _live(self) -> bool:
        return not self._stopping and self._alive()

    def _publish_outcome(self, report: Report) -> None:
        """Publish one outcome (caller holds the lock)."""
        if self._live():
            self._out.publish_outcome(report)

    def _log_outcome(self, report: Report) -> None:
        if self._live():
            self._out.log_outcome(report)


@dataclass
class _Snapshot:
    """What one plan reads, taken under the lock when it begins."""

    grid: MapGrid | None
    map_gen: int
    start: Pose2D | None
    settings: Settings
    pipeline: Pipeline | None
