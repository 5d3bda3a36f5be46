"""One request's plan, without ROS: the planner's own checks (map, start, frames), then the
planning pipeline (`ehaco_ros.pipeline`), written into the request's `RequestReport`.

The `Scheduler` takes a `Snapshot` of what a plan reads under its lock and calls
`plan_into` without it; everything the plan needs of the scheduler's later state is passed
in as a callable.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ehaco_ros.core import CancelToken
from ehaco_ros.core.colony import available_cores
from ehaco_ros.mapgrid import MapGrid, Pose2D, frame_problem
from ehaco_ros.outcomes import Outcome
from ehaco_ros.pipeline import (
    Pipeline,
    PipelineResult,
    PlannerCancelled,
    PlanningError,
    Route,
    map_budget_problem,
)
from ehaco_ros.scheduling.requests import TOPIC_SOURCES, Outputs, Request, RequestReport
from ehaco_ros.settings import Settings

# (map generation, mask key) and the pheromone of the last topic goal's plan
LastField = tuple[tuple, np.ndarray]
# called with the report, an improved path's cells (row, col) and its cost in cells
Improved = Callable[[RequestReport, np.ndarray, float], None]


class Cancelled(Exception):
    """The plan was cancelled (superseded, deactivated or stopping) before it ended."""


@dataclass
class Snapshot:
    """What one plan reads, taken under the lock when it begins."""

    grid: MapGrid | None
    map_gen: int
    start: Pose2D | None
    settings: Settings
    pipeline: Pipeline | None


def map_problem(settings: Settings, width: int, height: int, resolution: float = 1.0) -> str | None:
    """Why a map of this size cannot be planned on with `settings` (None: it can).

    `pipeline.map_budget_problem` with the settings' radii, ants, threads and memory
    budget, checked from the declared size before anything is allocated.

    Parameters
    ----------
    settings : Settings
        The planner's parameters.
    width, height : int
        The map's size in cells.
    resolution : float, optional
        Metres per cell (default 1.0, a grid file's cell).

    Returns
    -------
    str or None
        The one-line reason, or None when the map fits.
    """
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


def _query_problem(req: Request, snap: Snapshot) -> tuple[Outcome, str, Pose2D | None]:
    """The planner's own checks of a request against its snapshot: (NONE, "", start) when
    it can be planned, else the outcome and reason (NoMap, NoStart, a frame mismatch)."""
    grid = snap.grid
    if grid is None:
        return Outcome.NO_MAP, "no valid map received yet", None
    start = req.start if req.start is not None else snap.start
    if start is None:
        why = "no start pose yet: publish one on initialpose or the robot pose topic"
        return Outcome.NO_START, why, None
    for pose, what, code in (
        (req.goal, "goal", Outcome.INVALID_GOAL),
        (start, "start", Outcome.INVALID_START),
    ):
        problem = frame_problem(pose.frame_id, grid.frame_id, what)
        if problem:
            return code, problem, None
    return Outcome.NONE, "", start


def _warm_start(
    snap: Snapshot, last_field: Callable[[], LastField | None]
) -> Callable[[tuple], np.ndarray | None]:
    """The pipeline's `initial_pheromone`: the last plan's pheromone decayed towards tau0
    when `reuse_pheromone` is set and it was computed on the same map and masks."""
    s, grid = snap.settings, snap.grid

    def warm_start(key: tuple) -> np.ndarray | None:
        last = last_field()
        if s.reuse_pheromone and last is not None:
            last_key, prev = last
            if last_key == (snap.map_gen, key) and prev.shape == grid.shape:
                d = s.pheromone_decay
                return (1.0 - d) * prev.array() + d * s.colony.tau0
        return None

    return warm_start


def plan_into(
    report: RequestReport,
    snap: Snapshot,
    cancel: CancelToken,
    improved: Improved | None,
    deadline: float,
    last_field: Callable[[], LastField | None],
    outputs: Outputs,
) -> None:
    """Plan `report.request` on `snap`, writing the outcome, what was computed and the
    path message into `report`.

    Parameters
    ----------
    report : RequestReport
        The request's report (outcome UNKNOWN), filled in place.
    snap : Snapshot
        The map, start, settings and pipeline when the plan began.
    cancel : CancelToken
        Raised when the plan is superseded.
    improved : callable, optional
        Called on each improved path (topic goals' intermediate paths).
    deadline : float
        The plan's deadline (time.perf_counter(), s; inf: none), the scheduler's, passed
        to the pipeline unchanged.
    last_field : callable
        The last topic goal's (key, pheromone), read when the pipeline asks for it.
    outputs : Outputs
        Builds the path message (`Outputs.path_message`).

    Raises
    ------
    Cancelled
        When `cancel` was raised before the plan ended.
    """
    req, s = report.request, snap.settings
    outcome, detail, start = _query_problem(req, snap)
    if snap.grid is not None:
        report.grid, report.map_gen = snap.grid, snap.map_gen
    if outcome is not Outcome.NONE:
        report.outcome, report.detail = outcome, detail
        return

    def on_iteration(
        planned: PipelineResult, _it: int, path: np.ndarray | None, cost: float
    ) -> None:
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
            initial_pheromone=_warm_start(snap, last_field),
            deadline=deadline,
            smooth=s.smoothing,
            # the iteration that ends the run gives the final path, published at once
            callback_last=False,
        )
    except PlannerCancelled:
        raise Cancelled from None
    except PlanningError as e:
        report.outcome, report.detail, report.planned = e.outcome, str(e), e.planned
        return
    report.planned = planned
    report.outcome, report.detail = Outcome.NONE, planned.detail
    _set_path(report, planned.route, outputs)


def _set_path(report: RequestReport, path: Route, outputs: Outputs) -> None:
    report.path_cost = path.cost
    # a service answer is sent after the worker moves on: its own storage
    pooled = report.request.source in TOPIC_SOURCES
    report.path = outputs.path_message(report, path, pooled)
