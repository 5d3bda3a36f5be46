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
from collections.abc import Callable

import numpy as np

from ehaco_ros.mapgrid import MapGrid, Pose2D
from ehaco_ros.outcomes import Outcome
from ehaco_ros.pipeline import Pipeline, route
from ehaco_ros.scheduling.base import DEADLINE_GRACE, SchedulerBase
from ehaco_ros.scheduling.planning import Snapshot, map_problem
from ehaco_ros.scheduling.requests import (
    TOPIC_SOURCES,
    Outputs,
    Request,
    RequestReport,
    Ticket,
    error_detail,
    rejection,
)
from ehaco_ros.settings import Settings

__all__ = [
    "DEADLINE_GRACE",
    "MAP_RESTARTS",
    "SERVICE_QUEUE",
    "TOPIC_SOURCES",
    "Outputs",
    "RequestReport",
    "Request",
    "Scheduler",
    "Ticket",
    "error_detail",
    "map_problem",
    "rejection",
]

MAP_RESTARTS = 10  # a make_plan request restarts on a map update at most this often
SERVICE_QUEUE = 32  # service requests that may wait behind the one planning


class Scheduler(SchedulerBase):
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

    # --- life -------------------------------------------------------------------------

    def start(self, warm_up: Callable[[], Callable[[], None] | None] | None = None) -> None:
        """Start the workers, and `warm_up` on its own thread.

        Plans begin once `warm_up` returns (or raises: a failed warm-up is logged, and plans
        compile what they need on first use); requests that arrive meanwhile wait for it.
        A callable that `warm_up` returns is the warm-up's deferred part (the chunk
        driver, loaded from numba's cache or, after a miss, compiled): it runs next on the
        same thread, while plans run without chunks of iterations
        (`CancelToken(chunked=False)`).

        Parameters
        ----------
        warm_up : callable, optional
            Called once with no arguments, e.g. compiling the kernels (None: nothing to
            warm); returns None or the deferred part.
        """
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
                dropped = RequestReport(
                    Outcome.CANCELLED, "the planner was deactivated", self._goal
                )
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

    def stop(self, reason: str = "the node is shutting down") -> None:
        """Stop the workers; the plans in progress are cancelled.

        Every service request not yet answered is answered PlannerCancelled. The worker threads
        are joined (up to 5 s each).

        Parameters
        ----------
        reason : str, optional
            The detail of those answers.
        """
        self._pheromone.close()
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
        """Use `settings` from the next plan on; the plan in progress keeps its own.

        Parameters
        ----------
        settings : Settings
            The planner's parameters.
        """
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
        """Why a map of this size cannot be planned on with the current settings.

        Parameters
        ----------
        width, height : int
            The map's size in cells.
        resolution : float
            Metres per cell.

        Returns
        -------
        str or None
            The one-line reason, or None when it can (`scheduling.planning.map_problem`).
        """
        return map_problem(self._settings, width, height, resolution)

    def submit_map(self, make_grid: Callable[[], MapGrid], source: str) -> None:
        """Hand a map to the map worker, which converts, prepares and installs it.

        The newest map wins; an older one not yet taken is dropped. A map that cannot be used
        gets an InvalidMap outcome.

        Parameters
        ----------
        make_grid : callable
            Called on the map worker with no arguments; returns the `MapGrid` (e.g. a message
            conversion). Its exceptions become the InvalidMap outcome's detail.
        source : str
            Where the map came from ("map", "map_yaml"), for the outcome and
            `Outputs.map_installed`.
        """
        with self._lock:
            self._map_inbox = (make_grid, source)
            self._cond.notify_all()

    def install_map(self, grid: MapGrid, source: str, pipeline: Pipeline | None = None) -> None:
        """Make `grid` the current map, unless it is the same map as the current one.

        Preempts the plan of the current goal and re-plans it as configured
        (``replan_on_map_update``); a service request planning restarts on the new map unless
        it keeps its map (`Request.keep_map`).

        Parameters
        ----------
        grid : MapGrid
            The new map.
        source : str
            Where it came from ("map", "map_yaml").
        pipeline : Pipeline, optional
            A pipeline already prepared on `grid` (None: a new one).
        """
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
                self._map_busy = True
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
            else:
                self.install_map(grid, source, pipeline)
            finally:
                with self._cond:
                    self._map_busy = False
                    self._cond.notify_all()  # make_plan calls waiting for a first map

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
        """Set the start of the next plans that have none of their own.

        Parameters
        ----------
        start : Pose2D
            Metres and radians in its frame (checked against the map's frame when planned).
        """
        with self._lock:
            self._start = start

    def set_goal(self, goal: Pose2D) -> None:
        """Plan a new topic goal; it preempts the current one.

        The current goal's plan is cancelled; a goal not yet taken by the worker gets its
        PlannerCancelled outcome. While inactive the goal gets PlannerInactive.

        Parameters
        ----------
        goal : Pose2D
            Metres and radians in its frame.
        """
        dropped = None
        with self._lock:
            self._goal_seq += 1
            rid = f"goal#{self._goal_seq}"
            if not self._active:
                request = Request("goal_pose", rid, goal, None, None)
                dropped = RequestReport(Outcome.INACTIVE, "the planner is not active", request)
                self._publish_outcome(dropped)
            else:
                if self._goal is not None and not self._goal_taken:
                    dropped = RequestReport(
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
        """Number the next make_plan request.

        Returns
        -------
        str
            "make_plan#N", N counting from 1.
        """
        with self._lock:
            self._service_seq += 1
            return f"make_plan#{self._service_seq}"

    def submit(self, request: Request, on_done: Callable[[RequestReport], None]) -> Ticket:
        """Queue a service request (e.g. make_plan) for the make_plan worker; never blocks.

        `on_done(report)` is called exactly once (see `Ticket`): at once when the planner is
        inactive or stopping (PlannerInactive, PlannerCancelled) or when `SERVICE_QUEUE`
        requests already wait (PlannerBusy), otherwise when the request ends. Its outcome is
        published and logged before `on_done` is called.

        Parameters
        ----------
        request : Request
            The goal, optional start and tolerance (metres).
        on_done : callable
            Called with the request's `RequestReport`; must not block.

        Returns
        -------
        Ticket
            Cancels the request or tells whether it is answered; its time budget is the
            ``time_budget`` parameter when submitted.
        """
        ticket = Ticket(request, on_done, self, self._settings.colony.time_budget)
        refusal = None
        with self._cond:
            if self._stopping:
                refusal = RequestReport(Outcome.CANCELLED, "the node is shutting down", request)
            elif not self._active:
                refusal = RequestReport(Outcome.INACTIVE, "the planner is not active", request)
            elif len(self._queue) >= SERVICE_QUEUE:
                refusal = RequestReport(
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

    def _schedule_replan(self, report: RequestReport | None, gen: int) -> None:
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

    def _run_goal(self, ticket: Ticket, snap: Snapshot, gen: int) -> RequestReport:
        request, settings = ticket.request, snap.settings
        best = [math.inf, -math.inf]  # best published cost, time of the last publish

        cancel = self._token()
        with self._lock:
            self._goal_token = ticket.token = cancel
            if not self._current(gen):
                cancel.cancel()

        # A re-plan's intermediate paths would only interrupt the path the robot follows
        # with worse ones before the final one, ~50 ms each on a large map.
        intermediate = settings.publish_intermediate and request.source != "replan"

        def improved(report: RequestReport, path_cells: np.ndarray, cost: float) -> None:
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

        report = self._plan_request(ticket, snap, cancel, improved)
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
            self._pheromone.offer(report, gen, settings.pheromone_max_rate)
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
                report = RequestReport(Outcome.UNKNOWN, f"{type(e).__name__}: {e}", ticket.request)
            finally:
                with self._lock:
                    self._service_ticket = None
            if report is not None:
                self._answer(ticket, report)

    def _wait_first_map(self, ticket: Ticket) -> None:
        """Wait (caller holds the lock) while the map worker converts and prepares the
        first map, as Nav2's planner server waits for its costmap: a make_plan call sent
        just after the node's start plans on the map it was given (map_yaml, or one just
        received) instead of answering NoMap. The wait ends with the map's install or its
        refusal, the request's answer (its deadline, a cancel, a deactivation) or a stop."""
        while (
            self._map is None
            and (self._map_busy or self._map_inbox is not None)
            and self._active
            and not ticket.done
            and not self._stopping
        ):
            self._cond.wait()

    def _run_service(self, ticket: Ticket) -> RequestReport | None:
        """Plan a service request; restart it when the map changes under it. None when
        the scheduler stops (`stop` answers it)."""
        request, report = ticket.request, None
        for _ in range(MAP_RESTARTS):
            cancel = self._token()
            with self._cond:
                self._wait_first_map(ticket)
                if self._stopping:
                    return None
                if ticket.done:
                    return None
                if not self._active:
                    return RequestReport(Outcome.INACTIVE, "the planner is not active", request)
                snap = self._snapshot()
                self._service_token = ticket.token = cancel
            report = self._plan_request(ticket, snap, cancel, None)
            if not (report.outcome is Outcome.CANCELLED and self._map_gen != snap.map_gen):
                break
        return report
