"""The planning pipeline: a MapGrid, a start, a goal and plain options in; a path out, or
a Nav2-style typed error. No ROS: the node and the file CLI both call it, so the same
map, query, options and seed give the same path from either.

Its parts, in the order a request meets them: `masks` (the options and the geometry
that turns occupancy into the free mask), `budget` (the memory a map and its plans
need, checked before any array of the map exists), `planning` (`Pipeline`, the plan
itself), `results` (`PipelineResult`, `Route`) and `errors` (the typed errors with Nav2's
names). Every public name is importable from here.

Units: distances (robot radius, inflation radius, goal tolerance) are in the map's
unit: metres for a metric map, cells for a grid file. Cells are (row, col) of
`MapGrid.values`.
"""

from ehaco_ros.pipeline.budget import (
    ANT_PATH_SPAN,
    BYTES_PER_ANT_STEP,
    BYTES_PER_CELL_INFLATE,
    BYTES_PER_CELL_INFLATE_KERNEL,
    BYTES_PER_CELL_MAP,
    BYTES_PER_CELL_PLAN,
    BYTES_PER_CELL_THREAD,
    BYTES_PER_TABLE_ENTRY,
    INFLATE_EXACT_REACH,
    MAX_REACH_CELLS,
    default_memory_budget_mb,
    map_budget_problem,
    max_cells,
    memory_problem,
    planning_bytes,
    reach_cells,
    reach_problem,
)
from ehaco_ros.pipeline.errors import (
    GoalOccupied,
    GoalOutsideMapBounds,
    NoValidPathCouldBeFound,
    PlannerCancelled,
    PlannerTimedOut,
    PlanningError,
    StartOccupied,
    StartOutsideMapBounds,
)
from ehaco_ros.pipeline.masks import (
    COSTMAP_INSCRIBED,
    Cell,
    MaskOptions,
    disc_mask,
    radius_cells,
    tolerance_cells,
)
from ehaco_ros.pipeline.planning import DEFAULT_MASK_OPTIONS, Pipeline
from ehaco_ros.pipeline.results import PipelineResult, Route, route

__all__ = [
    "ANT_PATH_SPAN",
    "BYTES_PER_ANT_STEP",
    "BYTES_PER_CELL_INFLATE",
    "BYTES_PER_CELL_INFLATE_KERNEL",
    "BYTES_PER_CELL_MAP",
    "BYTES_PER_CELL_PLAN",
    "BYTES_PER_CELL_THREAD",
    "BYTES_PER_TABLE_ENTRY",
    "COSTMAP_INSCRIBED",
    "DEFAULT_MASK_OPTIONS",
    "INFLATE_EXACT_REACH",
    "MAX_REACH_CELLS",
    "Cell",
    "GoalOccupied",
    "GoalOutsideMapBounds",
    "MaskOptions",
    "NoValidPathCouldBeFound",
    "Pipeline",
    "PipelineResult",
    "PlannerCancelled",
    "PlannerTimedOut",
    "PlanningError",
    "Route",
    "StartOccupied",
    "StartOutsideMapBounds",
    "default_memory_budget_mb",
    "disc_mask",
    "map_budget_problem",
    "max_cells",
    "memory_problem",
    "planning_bytes",
    "radius_cells",
    "reach_cells",
    "reach_problem",
    "route",
    "tolerance_cells",
]
