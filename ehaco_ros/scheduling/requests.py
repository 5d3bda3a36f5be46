"""What a planning request is and what answers it, without ROS: `Request`, its `RequestReport`,
the `Ticket` of a service request, and the `Outputs` protocol the scheduler talks out
through (`ehaco_ros.scheduler`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

from ehaco_ros.core import CancelToken, ColonyResult, InputError
from ehaco_ros.mapgrid import MapGrid, Pose2D
from ehaco_ros.outcomes import Outcome
from ehaco_ros.pipeline import PipelineResult, Route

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
class RequestReport:
    """The record of one request: its outcome, and what the pipeline computed."""

    outcome: Outcome
    detail: str
    request: Request
    time_s: float = 0.0
    path: object | None = None  # the published path message (`Outputs.path_message`)
    path_cost: float = math.nan  # weighted cost of the published path, cells
    planned: PipelineResult | None = None  # what the pipeline computed (masks, result)
    map_gen: int = 0
    grid: MapGrid | None = None

    @property
    def result(self) -> ColonyResult | None:
        """The colony's result, if the colony ran."""
        return self.planned.result if self.planned is not None else None


class Outputs(Protocol):
    """What the scheduler sends out. The `publish_*` calls come with the scheduler's lock
    held, so they must not call back into the scheduler."""

    def path_message(self, report: RequestReport, path: Route, pooled: bool) -> object:
        """Build the message of `path` for `report`'s request.

        Called without the lock: a message to publish is best serialized here.

        Parameters
        ----------
        report : RequestReport
            The request's report (its map and request).
        path : Route
            The path: (row, col) cell coordinates of `report.grid` (`Route.points`) and its cost.
        pooled : bool
            The goal worker publishes each message before it builds the next, so messages with
            `pooled` may share storage; a service answer's may not.

        Returns
        -------
        object
            The message (e.g. nav_msgs/Path).
        """

    def publish_path(self, msg: object) -> None:
        """Publish a path message (an intermediate or a final path of a topic goal).

        Parameters
        ----------
        msg : object
            A message of `path_message`.
        """

    def publish_outcome(self, report: RequestReport) -> None:
        """Publish the one outcome of `report`.

        Parameters
        ----------
        report : RequestReport
            The answered request.
        """

    def log_outcome(self, report: RequestReport) -> None:
        """Write the one log line of `report`.

        Parameters
        ----------
        report : RequestReport
            The answered request.
        """

    def pheromone_message(self, report: RequestReport) -> object:
        """Build the pheromone map of `report`'s plan (slow on large maps: no lock held).

        Parameters
        ----------
        report : RequestReport
            A topic goal's report whose colony ran.

        Returns
        -------
        object
            The message, or None when there is no one to send it to.
        """

    def publish_pheromone(self, msg: object) -> None:
        """Publish a pheromone map message.

        Parameters
        ----------
        msg : object
            A message of `pheromone_message` (None: nothing is published).
        """

    def map_installed(self, grid: MapGrid, source: str) -> None:
        """Announce that `grid` is now the map planned on.

        Parameters
        ----------
        grid : MapGrid
            The installed map.
        source : str
            Where it came from ("map", "map_yaml").
        """

    def log(self, level: str, text: str) -> None:
        """Write one log line.

        Parameters
        ----------
        level : {"info", "warning", "error"}
        text : str
            The line.
        """


class Canceller(Protocol):
    """Who answers a `Ticket`'s cancellation (the `Scheduler` that queued it)."""

    def cancel(self, ticket: Ticket, reason: str) -> None:
        """Answer `ticket` PlannerCancelled now (nothing if it is answered already).

        Parameters
        ----------
        ticket : Ticket
        reason : str
            The detail of the answer.
        """


@dataclass(eq=False)
class Ticket:
    """A service request handed to `Scheduler.submit`: `cancel` it, or ask if it is `done`.

    Its `on_done` is called exactly once, with the request's report, whatever ends it:
    its plan (Success, a failure, PlannerTimedOut), `cancel`, `deactivate`, `stop`, or
    a full queue (PlannerBusy). It is called from a scheduler thread or, for a request
    answered at once, on the caller's thread before `submit` returns; it must not block.
    """

    request: Request
    on_done: Callable[[RequestReport], None] = field(repr=False)
    scheduler: Canceller | None = field(default=None, repr=False)
    budget: float = 0.0  # time_budget when submitted, s (0: none)
    report: RequestReport | None = None  # set once answered
    token: CancelToken | None = field(default=None, repr=False)  # the plan in progress

    @property
    def done(self) -> bool:
        """True once the request is answered."""
        return self.report is not None

    def cancel(self, reason: str = "cancelled by the caller") -> None:
        """Cancel this request, queued or planning.

        It is answered PlannerCancelled now, unless it was answered already.

        Parameters
        ----------
        reason : str, optional
            The detail of the answer.
        """
        if self.scheduler is not None:
            self.scheduler.cancel(self, reason)


def error_detail(e: Exception) -> str:
    """The one-line reason of a refusal.

    Parameters
    ----------
    e : Exception
        What refused it.

    Returns
    -------
    str
        An InputError's own text; any other exception (a bug) with its type's name.
    """
    return str(e) if isinstance(e, InputError) else f"{type(e).__name__}: {e}"


def rejection(
    source: str, outcome: Outcome, detail: str, rid: str = ""
) -> tuple[str, RequestReport]:
    """The error line and the outcome of a message that cannot be used.

    Parameters
    ----------
    source : str
        The topic or service it came on.
    outcome : Outcome
    detail : str
        The one-line reason.
    rid : str, optional
        The request id (default: `source`).

    Returns
    -------
    tuple of (str, RequestReport)
        The log line "<rid> rejected: <outcome>: <detail>" and the report of the outcome.
    """
    rid = rid or source
    report = RequestReport(outcome, detail, Request(source, rid, None, None, None))
    return f"{rid} rejected: {outcome.label}: {detail}", report
