"""The scheduler's state and its answers, without ROS: `SchedulerBase` holds everything
under the one lock, answers tickets (each exactly once), runs the deadline thread and
plans one request from a snapshot. `ehaco_ros.scheduler.Scheduler` adds the workers
(goal, make_plan, map, warm-up) and the entry points of maps, goals and requests.
"""

from __future__ import annotations

import math
import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import replace

from ehaco_ros.core import CancelToken, InputError, ParamError
from ehaco_ros.core.params import PheromoneField
from ehaco_ros.core.stops import budget_deadline
from ehaco_ros.mapgrid import MapGrid, Pose2D
from ehaco_ros.outcomes import Outcome
from ehaco_ros.pipeline import Pipeline
from ehaco_ros.scheduling.pacing import PheromonePacer
from ehaco_ros.scheduling.planning import Cancelled, Snapshot, plan_into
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

DEADLINE_GRACE = 0.5  # s past its time budget before a plan is answered PlannerTimedOut


class SchedulerBase:
    """The state of one planner's scheduler under its lock, the answers of its requests
    and their deadlines; see `ehaco_ros.scheduler.Scheduler`, which adds the workers.

    Parameters
    ----------
    settings : Settings
        The parameters of the first plans.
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
        self._chunks_ready = True  # False while the warm-up's deferred part runs
        self._map: MapGrid | None = None
        self._map_gen = 0
        self._pipeline: Pipeline | None = None  # plans on self._map, with its mask caches
        self._map_inbox: tuple[Callable[[], MapGrid], str] | None = None
        self._map_busy = False  # the map worker is converting and preparing a map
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
        self._pheromone = PheromonePacer(self._send_pheromone, self._out.log)

    def _send_pheromone(self, report: RequestReport, gen: int) -> None:
        """Build `report`'s pheromone map (off the lock) and publish it if its goal is
        still the current one (the `PheromonePacer`'s send)."""
        msg = self._out.pheromone_message(report)
        with self._lock:
            if self._current(gen):
                self._out.publish_pheromone(msg)

    # --- readiness ------------------------------------------------------------------

    def _warm_up(self, warm_up: Callable[[], Callable[[], None] | None] | None) -> None:
        rest = self._warm_step(warm_up) if warm_up is not None else None
        with self._cond:
            self._ready_at = time.perf_counter()
            self._ready = True
            self._chunks_ready = rest is None
            self._cond.notify_all()
        if rest is not None:  # the warm-up's deferred part, after ready: plans run meanwhile
            self._warm_step(rest)
            self._chunks_ready = True

    def _warm_step(self, step: Callable[[], object]) -> object:
        """`step()`'s result, or None with one error line if it raises (a bug: plans still
        compile what they need on first use)."""
        try:
            return step()
        except Exception as e:
            if self._live():
                self._out.log("error", f"kernel warm-up failed: {type(e).__name__}: {e}")
            return None

    def _token(self) -> CancelToken:
        """A new plan's cancel token: without chunks of iterations while the warm-up's
        deferred part (the chunk driver's compile) runs, so that no plan waits for it."""
        return CancelToken(chunked=self._chunks_ready)

    @property
    def ready(self) -> bool:
        """True once the warm-up has ended."""
        return self._ready

    def wait_ready(self, timeout: float | None = None) -> bool:
        """Block until the warm-up has ended, the scheduler stops or `timeout` passes.

        Parameters
        ----------
        timeout : float, optional
            The longest wait, s (None: no limit).

        Returns
        -------
        bool
            True once the warm-up has ended; False when the scheduler stops or the time runs
            out first.
        """
        deadline = None if timeout is None else time.monotonic() + timeout
        with self._cond:
            while not self._ready and not self._stopping:
                left = None if deadline is None else deadline - time.monotonic()
                if left is not None and left <= 0:
                    return False
                self._cond.wait(left)
            return not self._stopping

    @property
    def active(self) -> bool:
        """True while the scheduler plans (between `activate` and `deactivate`)."""
        return self._active

    # --- answers ----------------------------------------------------------------------

    def cancel(self, ticket: Ticket, reason: str) -> None:
        """Answer `ticket` PlannerCancelled now and cancel its plan if it is planning.

        Nothing happens when it is answered already.

        Parameters
        ----------
        ticket : Ticket
            A ticket of `submit`.
        reason : str
            The detail of the answer.
        """
        self._answer(ticket, RequestReport(Outcome.CANCELLED, reason, ticket.request))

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
            self._answer(
                ticket, RequestReport(Outcome.CANCELLED, reason, ticket.request), force=True
            )

    def _answer(self, ticket: Ticket, report: RequestReport, force: bool = False) -> None:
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
        """Report a message that cannot be used: one error line and one outcome.

        Parameters
        ----------
        source : str
            The topic or service it came on.
        outcome : Outcome
            Its outcome (e.g. InvalidMap, InvalidGoal).
        detail : str
            The one-line reason.
        rid : str, optional
            The request id in the line and the outcome (default: `source`).
        """
        line, report = rejection(source, outcome, detail, rid)
        self._out.log("error", line)
        with self._lock:
            self._publish_outcome(report)

    # --- the deadline thread ----------------------------------------------------------

    def _current(self, gen: int) -> bool:
        """The goal of generation `gen` is still the one to plan (caller holds the lock)."""
        return self._goal_gen == gen and self._active and self._live()

    def _goal_current(self, ticket: Ticket, gen: int) -> bool:
        """The plan of `ticket` may still publish (caller holds the lock): its goal is
        current and the deadline thread has not answered it."""
        return ticket.report is None and self._current(gen)

    def _plan_deadline(self, ticket: Ticket) -> float:
        """The deadline of `ticket`'s plan (time.perf_counter(); inf: none), the one the
        pipeline is given: its budget counts from its arrival or the warm-up's end,
        whichever is later (a request that waited for the warm-up is timed from its end
        on). Inf before the warm-up ends."""
        if not self._ready:
            return math.inf
        return budget_deadline(ticket.budget, max(ticket.request.received, self._ready_at))

    def _deadline(self, ticket: Ticket) -> float:
        """When `ticket` is answered PlannerTimedOut (time.perf_counter(); inf: never):
        its plan's deadline; the plan in progress gets `DEADLINE_GRACE` more to end by
        itself (with its best path)."""
        end = self._plan_deadline(ticket)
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

    def _overrun(self, ticket: Ticket) -> RequestReport:
        """The answer of `ticket` past its deadline (caller holds the lock):
        PlannerTimedOut, or PlannerCancelled for a topic goal superseded meanwhile (its
        plan did not stop when asked: it gets the outcome it would have had)."""
        if ticket is self._goal_ticket and not self._current(self._running_gen):
            return self._cancelled(RequestReport(Outcome.UNKNOWN, "", ticket.request))
        waited = time.perf_counter() - ticket.request.received
        why = f"no plan within the time budget of {ticket.budget:g} s (waited {waited:.2f} s)"
        return RequestReport(Outcome.TIMEOUT, why, ticket.request)

    # --- planning ---------------------------------------------------------------------

    def _snapshot(self) -> Snapshot:
        return Snapshot(self._map, self._map_gen, self._start, self._settings, self._pipeline)

    def _plan_request(self, ticket: Ticket, snap: Snapshot, cancel, improved) -> RequestReport:
        """Validate, convert, plan `ticket`'s request by its deadline. Pure apart from
        calling `improved` and reading state."""
        t0 = time.perf_counter()
        report = RequestReport(Outcome.UNKNOWN, "", ticket.request)
        deadline = self._plan_deadline(ticket)
        colony = snap.settings.colony
        if colony.time_budget != ticket.budget:
            # time_budget changed since the request was submitted: its deadline counts the
            # budget it came with, and so do the plan and its PlannerTimedOut message
            settings = replace(snap.settings, colony=colony.replace(time_budget=ticket.budget))
            snap = replace(snap, settings=settings)
        try:
            plan_into(report, snap, cancel, improved, deadline, lambda: self._last_field, self._out)
        except Cancelled:
            report = self._cancelled(report)
        except ParamError as e:
            report.outcome, report.detail = Outcome.INVALID_PARAMETERS, str(e)
        except InputError as e:
            report.outcome, report.detail = Outcome.UNKNOWN, str(e)
        except Exception as e:  # a bug: still one outcome and one log line
            report.outcome, report.detail = Outcome.UNKNOWN, f"{type(e).__name__}: {e}"
        report.time_s = time.perf_counter() - t0
        return report

    def _cancelled(self, report: RequestReport) -> RequestReport:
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

    # --- helpers ----------------------------------------------------------------------

    @staticmethod
    def _raise(token: CancelToken | None) -> None:
        """Cancel the plan of `token` (caller holds the lock)."""
        if token is not None:
            token.cancel()

    def _live(self) -> bool:
        return not self._stopping and self._alive()

    def _publish_outcome(self, report: RequestReport) -> None:
        """Publish one outcome (caller holds the lock)."""
        if self._live():
            self._out.publish_outcome(report)

    def _log_outcome(self, report: RequestReport) -> None:
        if self._live():
            self._out.log_outcome(report)
