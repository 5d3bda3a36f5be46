"""What the pipeline hands back: `PipelineResult` (one request's masks, the colony's result and
the published path) and `Route` (a path as the node publishes it, `route`). Cells are
(row, col) of `MapGrid.values`."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ehaco_ros.core import ColonyResult, smoothing
from ehaco_ros.pipeline.masks import Cell


@dataclass(frozen=True)
class Route:
    """A path as the node publishes it (frozen).

    Attributes
    ----------
    points : ndarray of float64, shape (k, 2)
        (row, col) cell coordinates, cell centres at integers, start first;
        `MapGrid.cells_to_world` turns them into (x, y) metres in the map frame.
    cost : float
        The polyline's weighted cost in cells (its length with no traversal cost).
    length : float
        The polyline's geometric length in cells.
    """

    points: np.ndarray
    cost: float
    length: float


def route(
    planned: PipelineResult,
    cells: np.ndarray,
    smooth: bool,
    cost_weight: float,
    shortcut: bool = True,
) -> Route:
    """The published form of a grid path of `planned`.

    Parameters
    ----------
    planned : PipelineResult
        The request's masks and traversal cost (`free`, `cost`).
    cells : ndarray of int, shape (n, 2)
        The grid path, (row, col) cells, start first.
    smooth : bool
        Smooth the path: any-angle shortcuts through its free cells that never raise
        its weighted cost, resampled at one cell (`core.smoothing`). False: the grid
        path itself.
    cost_weight : float
        The plan's traversal-cost weight (0 = length only).
    shortcut : bool, optional
        With `smooth`, take shortcuts (default); False resamples the grid path's own
        segments.

    Returns
    -------
    Route
        The points ((row, col) cell coordinates), their weighted cost and length in
        cells.
    """
    if smooth and len(cells) > 1:
        points = np.asarray(cells, dtype=np.float64)
        if shortcut:
            table = planned.smoothing_table if planned.smoothing_weight == cost_weight else None
            points = smoothing.smooth_path(planned.free, cells, planned.cost, cost_weight, table)
        points = smoothing.resample(points, 1.0)
    else:
        points = np.asarray(cells, dtype=np.float64).reshape(-1, 2)
    cost = smoothing.polyline_cost(points, planned.cost, cost_weight)
    return Route(points, cost, smoothing.polyline_length(points))


@dataclass
class PipelineResult:
    """What the pipeline computed for one request. Cells are (row, col) of
    `MapGrid.values`.

    Attributes
    ----------
    start_cell, goal_cell : tuple of int
        The requested start and goal cells.
    free : ndarray of bool, shape (H, W)
        The mask the colony planned on (inflated; with a start escape if the start was
        inside the inflation only).
    mask_key : tuple
        Identifies `free` (and the traversal cost) on this pipeline's map, e.g. for a
        warm-start pheromone field.
    cost : ndarray of uint8, shape (H, W), or None
        The traversal cost in percent the colony planned with; None without a
        cost_weight.
    target_cell : tuple of int or None
        The goal planned to: `goal_cell`, or the cell the goal tolerance moved it to.
    result : ColonyResult or None
        The colony's result, once it ran.
    route : Route or None
        The final path as published (see `route`), when the plan succeeded.
    late : bool
        The budget ended before the final path could be smoothed, so it went out with
        the grid path's own segments.
    detail : str
        A one-line summary for the log (length and cost in the map's unit, a moved
        goal, the stop reason).
    smoothing_table : ndarray of int32 or None
        `core.smoothing.clear_table` of `free` and `cost` for `smoothing_weight`, kept per
        mask by the pipeline (set for smoothed plans), so that smoothing a path reads no
        box of the map.
    smoothing_weight : float
        The cost weight of `smoothing_table`.
    """

    start_cell: Cell
    goal_cell: Cell
    free: np.ndarray  # bool (H, W): the mask the colony planned on
    mask_key: tuple  # identifies `free` on this pipeline's map
    cost: np.ndarray | None = None  # uint8 (H, W) traversal cost (percent) it planned with
    target_cell: Cell | None = None  # the goal planned to (moved by the tolerance)
    result: ColonyResult | None = None
    route: Route | None = None  # the final path as published (`route`)
    late: bool = False  # the budget ended before the final path could be smoothed
    detail: str = ""
    # the map's clear-block table for smoothing with this cost weight (smoothing.clear_table)
    smoothing_table: np.ndarray | None = None
    smoothing_weight: float = 0.0
