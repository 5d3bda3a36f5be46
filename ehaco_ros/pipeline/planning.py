"""The planning pipeline itself: `Pipeline`, one map's masks, traversal cost and prepared
grids, and its plans from a query to a `PipelineResult` path or a typed error.

Steps (`Pipeline.plan_cells`): the start and goal are checked against the map bounds;
the masks are built from the occupancy (threshold, unknown policy, inflation by the
robot radius; cached per option set), and, for a plan with a cost_weight, the
traversal cost (the costmap's own values and Nav2's inflation formula, `traversal_cost`);
a start inside the inflation only may escape through the raw-free cells within the
robot radius; a blocked or unreachable goal moves to the nearest reachable free cell
within the goal tolerance; the colony runs on a `PreparedGrid` kept per mask (so
geodesic fields are reused by re-plans) with the `Workspace` kept beside it (the working
arrays its plans hand on, some written ahead by `Pipeline.prepare`); its result becomes a
`PipelineResult` value or a typed error. Units: see the package's docstring.
"""

from __future__ import annotations

import math
import threading
import time
from collections import OrderedDict
from collections.abc import Callable

import numpy as np

from ehaco_ros.core import ColonyParams, ColonyResult, plan, smoothing
from ehaco_ros.core.colony import prepare_working_arrays
from ehaco_ros.core.grid import costmap_cost, inflate, inflation_cost
from ehaco_ros.core.prepared import PreparedGrid
from ehaco_ros.core.stops import budget_deadline
from ehaco_ros.core.workspace import Workspace
from ehaco_ros.mapgrid import MapGrid
from ehaco_ros.pipeline.errors import (
    GoalOccupied,
    GoalOutsideMapBounds,
    NoValidPathCouldBeFound,
    PlannerCancelled,
    PlannerTimedOut,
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
from ehaco_ros.pipeline.results import PipelineResult, route


def _mask_key(options: MaskOptions) -> tuple:
    """What the free masks of `options` depend on."""
    if options.costmap:
        return ("costmap", options.allow_unknown)
    return (
        options.occupied_threshold,
        options.allow_unknown,
        options.robot_radius,
        options.inflate_unknown,
    )


def _unreached(
    kept: tuple[PreparedGrid, Workspace],
    params: ColonyParams,
    target: Cell,
    start: Cell,
    cells: np.ndarray,
) -> np.ndarray:
    """Which of `cells` ((k, 2) (row, col)) lie in the region of `target`, a cell the start
    cannot reach: so the start cannot reach them either.

    Read from the target's geodesic field on the prepared grid of `kept`, which the failed
    plan has just computed and cached (a field that finds the start unreachable has
    covered the target's whole region, so it is exact); computed here, in the workspace of
    `kept`, if another plan's fields pushed it out.
    """
    prepared, workspace = kept
    field = prepared.field(
        prepared.index(target), None, prepared.index(start), params.cost_weight, workspace
    )
    idx = (cells[:, 0] + 1) * prepared.wp + (cells[:, 1] + 1)
    return np.isfinite(field.values[idx])


# The default options (frozen, so one instance serves every call).
DEFAULT_MASK_OPTIONS = MaskOptions()


class Pipeline:
    """Plans on one map: from a query to a `PipelineResult` path or a typed `PlanningError`.

    Thread-safe. The masks, the traversal cost and the prepared grids (legal moves,
    geodesic fields), each with the `Workspace` its plans hand their working arrays on in,
    are cached per option set, so re-plans on the same map reuse them.
    Cells are (row, col) of `MapGrid.values`; world points are (x, y) in the map's
    frame (metres), or (column, row) for a grid file.

    Parameters
    ----------
    grid : MapGrid
        The map.

    Attributes
    ----------
    grid : MapGrid
        The map it plans on.
    """

    # prepared grids kept, each with its workspace (the usual mask and one with a start
    # escape)
    _PREPARED_KEPT = 2

    def __init__(self, grid: MapGrid) -> None:
        self.grid = grid
        self._lock = threading.Lock()
        self._mask_key: tuple | None = None
        self._mask_val: tuple[np.ndarray, np.ndarray] | None = None
        self._cost_key: tuple | None = None
        self._cost_val: np.ndarray | None = None
        # a workspace per prepared mask, not one for all: its arrays hold values on one
        # mask's free cells (the pheromone's tau0), and plans alternating between the usual
        # mask and a start escape would otherwise rewrite them each time
        self._prepared: OrderedDict[tuple, tuple[PreparedGrid, Workspace]] = OrderedDict()
        self._tables: OrderedDict[tuple, np.ndarray] = OrderedDict()  # smoothing's, per mask

    def masks(self, options: MaskOptions) -> tuple[tuple, np.ndarray, np.ndarray]:
        """The free masks for these options (cached for the last option set).

        Parameters
        ----------
        options : MaskOptions

        Returns
        -------
        key : tuple
            Identifies the masks on this map.
        raw : ndarray of bool, shape (H, W)
            Free by the occupancy alone (threshold and unknown policy).
        free : ndarray of bool, shape (H, W)
            `raw` without the cells within robot_radius of an inflated obstacle.
        """
        key = _mask_key(options)
        with self._lock:
            if self._mask_key == key and self._mask_val is not None:
                return key, *self._mask_val
        if options.costmap:  # already inflated: inscribed (99) and lethal (100) block
            raw = self.grid.free_mask(COSTMAP_INSCRIBED, options.allow_unknown)
            free = raw
        else:
            raw = self.grid.free_mask(options.occupied_threshold, options.allow_unknown)
            grown = inflate(
                options.obstacles(self.grid.values, raw),
                radius_cells(options.robot_radius, self.grid.resolution),
            )
            free = raw & ~grown
        with self._lock:
            self._mask_key, self._mask_val = key, (raw, free)
        return key, raw, free

    def traversal_cost(self, options: MaskOptions) -> np.ndarray:
        """The traversal cost for these options, cached per map and option set.

        Parameters
        ----------
        options : MaskOptions

        Returns
        -------
        ndarray of uint8, shape (H, W)
            Percent 0..99: the larger of the map's own costmap values
            (1..occupied_threshold - 1) and Nav2's inflation of its obstacles
            (`core.grid.inflation_cost`, inscribed radius = robot_radius).
        """
        key = (*_mask_key(options), options.inflation_radius, options.cost_scaling_factor)
        with self._lock:
            if self._cost_key == key and self._cost_val is not None:
                return self._cost_val
        g = self.grid
        if options.costmap:  # the costmap's own cost, not inflated again
            cost = costmap_cost(g.values, COSTMAP_INSCRIBED)
            with self._lock:
                self._cost_key, self._cost_val = key, cost
            return cost
        _key, raw, _free = self.masks(options)
        cost = inflation_cost(
            options.obstacles(g.values, raw),
            g.resolution,
            options.robot_radius,
            options.inflation_radius,
            options.cost_scaling_factor,
        )
        np.maximum(cost, costmap_cost(g.values, options.occupied_threshold), out=cost)
        with self._lock:
            self._cost_key, self._cost_val = key, cost
        return cost

    def _with_cost(self, key: tuple, options: MaskOptions) -> tuple[tuple, np.ndarray]:
        """(mask key extended to identify the traversal cost, the traversal cost)."""
        cost = self.traversal_cost(options)
        return (*key, "cost", options.inflation_radius, options.cost_scaling_factor), cost

    def prepared(
        self, key: tuple, free: np.ndarray, allow_cut: bool, cost: np.ndarray | None = None
    ) -> tuple[PreparedGrid, Workspace]:
        """The prepared grid of a mask and traversal cost and the workspace of the plans
        on it, kept while they are in use.

        Re-plans reuse its legal moves and geodesic fields, and the working arrays the
        last plan gave back (or `prepare` wrote ahead); the two most recently used are
        kept.

        Parameters
        ----------
        key : tuple
            Identifies both `free` and `cost` (as `masks` and `PipelineResult.mask_key` do).
        free : ndarray of bool, shape (H, W)
        allow_cut : bool
            The move rule's corner cutting.
        cost : ndarray of uint8, shape (H, W), optional
            Traversal cost in percent.

        Returns
        -------
        grid : PreparedGrid
        workspace : Workspace
            Serves `grid` (`Workspace.serves`).
        """

        def make() -> tuple[PreparedGrid, Workspace]:
            grid = PreparedGrid(free, allow_cut, cost)
            return grid, Workspace(grid.free_p)

        return self._kept(self._prepared, (*key, allow_cut), make)

    def _kept(self, store: OrderedDict, key: tuple, make: Callable[[], object]):
        """store[key], made by `make()` outside the lock if missing; the _PREPARED_KEPT
        most recently used entries are kept."""
        with self._lock:
            value = store.get(key)
            if value is not None:
                store.move_to_end(key)
                return value
        value = make()
        with self._lock:
            store[key] = value
            while len(store) > self._PREPARED_KEPT:
                store.popitem(last=False)
        return value

    def smoothing_table(
        self, key: tuple, free: np.ndarray, cost: np.ndarray | None, cost_weight: float
    ) -> np.ndarray:
        """The clear-block table that smoothing reads (`core.smoothing.clear_table`), kept
        for the masks last used (as the prepared grids).

        Parameters
        ----------
        key : tuple
            Identifies `free` and `cost` (as `PipelineResult.mask_key`).
        free : ndarray of bool, shape (H, W)
        cost : ndarray of uint8, shape (H, W), or None
        cost_weight : float

        Returns
        -------
        ndarray of int32
        """
        key = (*key, float(cost_weight))
        return self._kept(self._tables, key, lambda: smoothing.clear_table(free, cost, cost_weight))

    def prepare(
        self,
        options: MaskOptions,
        allow_cut: bool,
        weighted: bool = False,
        colony: ColonyParams | None = None,
    ) -> None:
        """Do the per-map work now, so that plans on this map start from it.

        Parameters
        ----------
        options : MaskOptions
        allow_cut : bool
            The move rule's corner cutting.
        weighted : bool, optional
            Also compute the traversal cost (for plans with a cost_weight).
        colony : ColonyParams, optional
            Also allocate the working arrays of a plan with these parameters in the
            prepared grid's workspace (`colony.prepare_working_arrays`).
        """
        key, _raw, free = self.masks(options)
        cost = None
        if weighted:
            key, cost = self._with_cost(key, options)
        _grid, workspace = self.prepared(key, free, allow_cut, cost)
        if colony is not None:
            prepare_working_arrays(workspace, colony)

    def why_blocked(self, cell: Cell, options: MaskOptions, raw: np.ndarray | None = None) -> str:
        """Why a (row, col) cell is not free, as the end of a one-line message.

        Parameters
        ----------
        cell : tuple of int
            (row, col) on the map.
        options : MaskOptions
        raw : ndarray of bool, shape (H, W), optional
            The raw free mask: a cell free in it is blocked by the robot radius.

        Returns
        -------
        str
            e.g. "is in unknown space (allow_unknown is false)".
        """
        v = int(self.grid.values[cell])
        if v < 0 and not options.allow_unknown:
            return "is in unknown space (allow_unknown is false)"
        if raw is not None and raw[cell]:
            return (
                f"is within robot_radius {options.robot_radius:g} {self.grid.unit} of an obstacle"
            )
        if options.costmap:
            kind = "inscribed" if v == COSTMAP_INSCRIBED else "lethal"
            return f"is {kind} on the costmap (value {v}, map_is_costmap is true)"
        return f"is in an obstacle (value {v} >= occupied_threshold {options.occupied_threshold})"

    # Samples per cell along a segment checked by `invalid_poses`: a wall one cell thick
    # cannot fall between two samples.
    CHECK_SAMPLES_PER_CELL = 4

    def invalid_poses(self, points: np.ndarray, options: MaskOptions) -> np.ndarray:
        """The poses of a path that are not valid on this map with these options.

        A pose is invalid when it lies outside the map or on a cell that is not free in
        the planning mask (`masks`: an obstacle, within robot_radius of one, unknown
        without allow_unknown; with `options.costmap` inscribed or lethal), or when the
        segment from the pose before it crosses such a cell other than the two poses'
        own (sampled `CHECK_SAMPLES_PER_CELL` times a cell), or starts off the map: the
        segment's end pose names the crossing, so a wall between two free poses is
        found. Time and memory are bounded by the path's length on the map (samples
        are checked `CHECK_CHUNK` at a time; a segment off the map is not sampled).

        Parameters
        ----------
        points : array_like of float, shape (k, 2)
            The path's (x, y) in the map's frame, metres (for a grid file: column,
            row), first pose first.
        options : MaskOptions

        Returns
        -------
        ndarray of int64, shape (m,)
            The indices of the invalid poses, ascending; empty if the path is valid.
        """
        p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        if len(p) == 0:
            return np.zeros(0, dtype=np.int64)
        _key, _raw, free = self.masks(options)
        rc = self._world_to_points(p)
        cells, ok = self._cells_free(free, rc)
        bad = ~ok
        on_map = self._on_map(free.shape, cells)
        # a segment from off the map (or a non-finite pose) is not on the map either;
        # the others are at most the map's diagonal long, sampled in chunks of bounded size
        bad[1:] |= ~on_map[:-1]
        segs = np.flatnonzero(on_map[:-1] & on_map[1:])
        step = np.hypot(*(rc[segs + 1] - rc[segs]).T)
        n = np.maximum(1, np.ceil(step * self.CHECK_SAMPLES_PER_CELL)).astype(np.int64)
        ends = np.cumsum(n)
        lo = 0
        while lo < len(segs):
            hi = max(lo + 1, int(np.searchsorted(ends, ends[lo] - n[lo] + self.CHECK_CHUNK)))
            bad[segs[lo:hi] + 1] |= self._crossed(free, rc, cells, segs[lo:hi], n[lo:hi])
            lo = hi
        return np.flatnonzero(bad)

    CHECK_CHUNK = 1 << 20  # samples checked at once by `invalid_poses`

    def _crossed(
        self, free: np.ndarray, rc: np.ndarray, cells: np.ndarray, segs: np.ndarray, n
    ) -> np.ndarray:
        """Whether each segment segs[i] -> segs[i] + 1, sampled n[i] times, crosses a
        cell that is not free, other than its two poses' own."""
        seg = np.repeat(np.arange(len(segs)), n)  # the segment of each sample
        first = np.cumsum(n) - n
        t = (np.arange(int(n.sum())) - first[seg]) / n[seg]  # [0, 1) along it
        a, b = segs[seg], segs[seg] + 1
        s_cells, s_ok = self._cells_free(free, rc[a] + t[:, None] * (rc[b] - rc[a]))
        own = (s_cells == cells[a]).all(axis=1) | (s_cells == cells[b]).all(axis=1)
        crossed = np.zeros(len(segs), dtype=bool)
        np.logical_or.at(crossed, seg, ~s_ok & ~own)
        return crossed

    def _world_to_points(self, xy: np.ndarray) -> np.ndarray:
        """(x, y) world points (k, 2) as (row, col) cell coordinates, centres at
        integers (`MapGrid.world_to_point` for many points)."""
        g = self.grid
        dx, dy = xy[:, 0] - g.origin_x, xy[:, 1] - g.origin_y
        c, s = math.cos(g.origin_yaw), math.sin(g.origin_yaw)
        lx, ly = c * dx + s * dy, -s * dx + c * dy
        return np.stack([ly / g.resolution - 0.5, lx / g.resolution - 0.5], axis=1)

    @staticmethod
    def _on_map(shape: tuple[int, int], cells: np.ndarray) -> np.ndarray:
        """Whether cells (k, 2) of floats (NaN for a non-finite point) are on the map."""
        with np.errstate(invalid="ignore"):
            return (
                np.isfinite(cells).all(axis=1)
                & (cells[:, 0] >= 0)
                & (cells[:, 0] < shape[0])
                & (cells[:, 1] >= 0)
                & (cells[:, 1] < shape[1])
            )

    @classmethod
    def _cells_free(cls, free: np.ndarray, rc: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The cells containing (row, col) points (k, 2), as floats (NaN for a non-finite
        point), and whether each is on the map and free."""
        with np.errstate(invalid="ignore"):
            cells = np.floor(rc + 0.5)
        inside = cls._on_map(free.shape, cells)
        ok = np.zeros(len(rc), dtype=bool)
        r, q = cells[inside, 0].astype(np.int64), cells[inside, 1].astype(np.int64)
        ok[inside] = free[r, q]
        return cells, ok

    def plan_world(
        self,
        start: tuple[float, float],
        goal: tuple[float, float],
        params: ColonyParams,
        options: MaskOptions = DEFAULT_MASK_OPTIONS,
        goal_tolerance: float = 0.0,
        **kw,
    ) -> PipelineResult:
        """`plan_cells` for world points.

        Parameters
        ----------
        start, goal : tuple of float
            (x, y) in the map's frame, metres (for a grid file: column, row). The
            points are converted with `MapGrid.world_to_cell` and named in messages
            by their coordinates.
        params, options, goal_tolerance, **kw
            As `plan_cells`.

        Returns
        -------
        PipelineResult

        Raises
        ------
        PlanningError
            As `plan_cells`.
        """
        return self.plan_cells(
            self.grid.world_to_cell(*start),
            self.grid.world_to_cell(*goal),
            params,
            options,
            goal_tolerance,
            start_label=f"({start[0]:.3f}, {start[1]:.3f})",
            goal_label=f"({goal[0]:.3f}, {goal[1]:.3f})",
            **kw,
        )

    def plan_cells(
        self,
        start: Cell,
        goal: Cell,
        params: ColonyParams,
        options: MaskOptions = DEFAULT_MASK_OPTIONS,
        goal_tolerance: float = 0.0,
        *,
        start_label: str | None = None,
        goal_label: str | None = None,
        cancel: Callable[[], bool] | None = None,
        callback: Callable[[PipelineResult, int, np.ndarray | None, float], None] | None = None,
        initial_pheromone: Callable[[tuple], np.ndarray | None] | None = None,
        deadline: float | None = None,
        smooth: bool = False,
        callback_last: bool = True,
    ) -> PipelineResult:
        """Plan from `start` to `goal`: a `PipelineResult` with a path, or a PlanningError.

        Parameters
        ----------
        start, goal : tuple of int
            (row, col) cells of `MapGrid.values`; may lie off the map (an error).
        params : ColonyParams
            The colony's parameters (`cost_weight` > 0 plans with the traversal cost).
        options : MaskOptions, optional
            How occupancy becomes the masks and the cost; default `MaskOptions()`.
        goal_tolerance : float, optional
            Map units (m, or cells for a grid file): a goal that is blocked, or
            unreachable, moves to the nearest reachable free cell within it. Default 0.
        start_label, goal_label : str, optional
            Name the points in messages (default: their cells).
        cancel : callable, optional
            Returns True to end the plan (PlannerCancelled).
        callback : callable, optional
            ``callback(planned, iteration, path, cost)`` after every colony iteration,
            with the best (row, col) path so far (None before the first) and its cost
            in cells; not called inside the final path's smoothing reserve.
        initial_pheromone : callable, optional
            ``initial_pheromone(mask_key)`` may return an (H, W) warm-start field for
            the mask, or None.
        deadline : float, optional
            A `time.perf_counter()` value (the request's arrival + its time budget)
            bounding the whole plan, this setup included, passed to `colony.plan` as
            is. Default: `params.time_budget` from the colony's start, computed once.
        smooth : bool, optional
            The final path's published form (`PipelineResult.route`) is smoothed, as the
            node's `smoothing`. Default False.
        callback_last : bool, optional
            As `colony.plan`'s (False: none for the iteration that ends the run). Default True.

        Returns
        -------
        PipelineResult
            With `result` (the colony's) and `route` (the published (row, col) path).

        Raises
        ------
        PlanningError
            StartOutsideMapBounds, GoalOutsideMapBounds: a point off the map (no
            tolerance search for a goal off the map, as Nav2). StartOccupied: the
            occupancy itself blocks the start (inside the robot radius only, it escapes
            through the raw-free cells within the radius). GoalOccupied: the goal is
            blocked and no reachable free cell is within the tolerance. PlannerTimedOut:
            no path by the deadline. NoValidPathCouldBeFound: the goal is unreachable,
            or no ant reached it. PlannerCancelled: `cancel()` returned True.
        """
        start, goal, s_name, g_name = self._endpoints(start, goal, start_label, goal_label)
        planned, raw = self._planned(start, goal, options, params, smooth, s_name)
        occupied = self._goal_occupied(planned, g_name, goal_tolerance, options, raw)
        candidates = self._goal_candidates(planned, goal_tolerance, occupied)
        if cancel is not None and cancel():
            raise PlannerCancelled("cancelled before the colony started", planned)
        colony, kept, deadline = self._colony(
            planned, params, deadline, smooth, cancel, callback, initial_pheromone, callback_last
        )
        self._search(colony, kept, params, planned, candidates)
        return self._outcome(planned, params, smooth, deadline, occupied)

    def _endpoints(
        self, start: Cell, goal: Cell, start_label: str | None, goal_label: str | None
    ) -> tuple[Cell, Cell, str, str]:
        """The (row, col) start and goal as ints and their names in messages; the
        bounds errors of `plan_cells` for one off the map (as Nav2: no tolerance search
        for a goal off the map)."""
        start = (int(start[0]), int(start[1]))
        goal = (int(goal[0]), int(goal[1]))
        s_name = f"start {start_label or start}"
        g_name = f"goal {goal_label or goal}"
        if not self.grid.contains(start):
            raise StartOutsideMapBounds(f"{s_name} is outside the map")
        if not self.grid.contains(goal):
            raise GoalOutsideMapBounds(f"{g_name} is outside the map")
        return start, goal, s_name, g_name

    def _goal_occupied(
        self,
        planned: PipelineResult,
        g_name: str,
        goal_tolerance: float,
        options: MaskOptions,
        raw: np.ndarray,
    ) -> Callable[[], GoalOccupied]:
        """The GoalOccupied error of `planned`'s goal (named `g_name`; `raw` is the raw
        free mask), blocked with no reachable free cell within the tolerance (map
        units), made when it is raised."""

        def occupied() -> GoalOccupied:
            return GoalOccupied(
                f"{g_name} {self.why_blocked(planned.goal_cell, options, raw)}"
                f" and no reachable free cell is within {goal_tolerance:g} {self.grid.unit}",
                planned,
            )

        return occupied

    def _goal_candidates(
        self, planned: PipelineResult, goal_tolerance: float, occupied: Callable[[], GoalOccupied]
    ) -> np.ndarray | None:
        """The free (row, col) cells within `goal_tolerance` (map units) of the goal,
        nearest first, (k, 2); None without a tolerance. `occupied()` is raised for a
        blocked goal without any."""
        tol_cells = goal_tolerance / self.grid.resolution
        cells = (
            tolerance_cells(planned.free, planned.goal_cell, tol_cells) if tol_cells > 0 else None
        )
        if not planned.free[planned.goal_cell] and (cells is None or len(cells) == 0):
            raise occupied()
        return cells

    def _colony(
        self,
        planned: PipelineResult,
        params: ColonyParams,
        deadline: float | None,
        smooth: bool,
        cancel: Callable[[], bool] | None,
        callback: Callable[[PipelineResult, int, np.ndarray | None, float], None] | None,
        initial_pheromone: Callable[[tuple], np.ndarray | None] | None,
        callback_last: bool,
    ) -> tuple[Callable[[Cell], ColonyResult], tuple[PreparedGrid, Workspace], float]:
        """`colony.plan` from `planned`'s start to a target cell on the mask's
        PreparedGrid with its Workspace, with `plan_cells`' arguments and, for a smoothed
        plan, the smoothing reserve (no intermediate path inside it); the PreparedGrid and
        Workspace; the plan's deadline, the caller's unchanged or, without one,
        `params.time_budget` from now on, once the per-map work is done."""
        key = planned.mask_key
        kept = self.prepared(key, planned.free, params.allow_corner_cutting, planned.cost)
        prepared, workspace = kept
        initial = initial_pheromone(key) if initial_pheromone is not None else None
        if deadline is None:  # the caller has none (the CLI, the lab): the search's budget
            deadline = budget_deadline(params.time_budget, time.perf_counter())
        reserve = self._smoothing_reserve(deadline) if smooth else 0.0
        last_call = deadline - reserve if smooth else math.inf
        cb = None
        if callback is not None:

            def cb(iteration: int, path: np.ndarray | None, cost: float) -> None:
                # inside the smoothing reserve the final path is due: an intermediate one
                # would be smoothed for nothing, in the time the final one needs
                if time.perf_counter() < last_call:
                    callback(planned, iteration, path, cost)

        def colony(to: Cell) -> ColonyResult:
            return plan(
                prepared,
                planned.start_cell,
                to,
                params,
                callback=cb,
                cancel=cancel,
                initial_pheromone=initial,
                deadline=deadline,
                reserve=reserve,
                callback_last=callback_last,
                workspace=workspace,
            )

        return colony, kept, deadline

    @staticmethod
    def _search(
        colony: Callable[[Cell], ColonyResult],
        kept: tuple[PreparedGrid, Workspace],
        params: ColonyParams,
        planned: PipelineResult,
        candidates: np.ndarray | None,
    ) -> None:
        """Set `planned`'s result (the colony's) and target cell: the goal if free, else
        the nearest candidate of the goal tolerance; a target that proves unreachable
        drops with every other candidate of its region (`_unreached`, on the prepared
        grid and workspace `kept`) and the next is planned."""
        start, goal = planned.start_cell, planned.goal_cell
        target = goal
        if not planned.free[goal]:
            target = (int(candidates[0, 0]), int(candidates[0, 1]))
        result = colony(target)
        while result.stop_reason == "unreachable" and candidates is not None:
            gone = _unreached(kept, params, target, start, candidates)
            candidates = candidates[~gone]
            if len(candidates) == 0:
                break
            target = (int(candidates[0, 0]), int(candidates[0, 1]))
            result = colony(target)
        planned.result, planned.target_cell = result, target

    def _planned(
        self,
        start: Cell,
        goal: Cell,
        options: MaskOptions,
        params: ColonyParams,
        smooth: bool,
        s_name: str,
    ) -> tuple[PipelineResult, np.ndarray]:
        """A request's masks as a `PipelineResult` value: the free mask (with a start escape), its
        key, the traversal cost and, for a smoothed plan, the smoothing table; and the raw
        free mask. StartOccupied (named `s_name`) for a start in an obstacle. Cells are
        (row, col), both on the map."""
        key, raw, free = self.masks(options)
        if not raw[start]:
            raise StartOccupied(f"{s_name} {self.why_blocked(start, options)}")
        if not free[start]:
            # Inside the inflation only: let the robot out through the raw-free cells
            # within robot_radius of it (NavFn clears the robot's cell the same way).
            r = radius_cells(options.robot_radius, self.grid.resolution)
            free = free | (disc_mask(self.grid.shape, start, r) & raw)
            key = (*key, "escape", start)
        cost = None
        if params.cost_weight > 0:
            key, cost = self._with_cost(key, options)
        planned = PipelineResult(start, goal, free, key, cost=cost)
        if smooth:
            w = params.cost_weight
            planned.smoothing_table = self.smoothing_table(key, free, cost, w)
            planned.smoothing_weight = w
        return planned, raw

    # Smoothing a path takes up to ~5 ns x (H + W)^2 (a path of ~H + W cells whose every
    # vertex tries lines of sight along it): 0.04 s on the Nav2 warehouse, 0.3 s on a
    # 4000 x 4000 map. Once a smoothed plan has a path, its colony stops that much before
    # the time budget (at most a quarter of it), so that the final path is smoothed
    # within the budget.
    SMOOTH_S_PER_CELL2 = 5e-9

    def _smoothing_reserve(self, deadline: float) -> float:
        """Seconds kept for smoothing the final path before `deadline` (perf_counter
        seconds; inf: none, and no reserve), `colony.plan`'s `reserve`."""
        if not math.isfinite(deadline):
            return 0.0
        reserve = self.SMOOTH_S_PER_CELL2 * float(sum(self.grid.shape)) ** 2
        return min(reserve, 0.25 * max(0.0, deadline - time.perf_counter()))

    def _outcome(
        self,
        planned: PipelineResult,
        params: ColonyParams,
        smooth: bool,
        deadline: float,
        occupied: Callable[[], GoalOccupied],
    ) -> PipelineResult:
        """`planned` with its colony's result as `plan_cells` returns it (its route and
        detail), or the PlanningError of a plan without a path (`occupied()` for a
        blocked goal the colony found unreachable)."""
        r, g = planned.result, self.grid
        if r.stop_reason == "unreachable" and not planned.free[planned.goal_cell]:
            raise occupied()
        if r.stop_reason == "cancelled":
            raise PlannerCancelled("cancelled", planned)
        if r.success:
            # past the budget (a large map's last iteration or field overran it) the grid
            # path goes out without shortcuts (resampled as a smoothed one would be): a
            # valid path on time rather than a smoother one late
            planned.late = smooth and time.perf_counter() >= deadline
            w = params.cost_weight
            planned.route = route(planned, r.path, smooth, w, shortcut=not planned.late)
            shifted = ""
            if planned.target_cell != planned.goal_cell:
                shifted = f", goal moved to the nearest free cell {planned.target_cell}"
            u, res, path = g.unit, g.resolution, planned.route
            size = f"length {path.length * res:.2f} {u}"
            if params.cost_weight > 0:
                size += f", weighted cost {path.cost * res:.2f} {u}"
            late = ", not smoothed: the time budget ended first" if planned.late else ""
            planned.detail = f"{size}{shifted}{late} ({r.stop_reason})"
            return planned
        if r.stop_reason == "time_budget":
            raise PlannerTimedOut(
                f"no path within the time budget of {params.time_budget:g} s "
                f"({r.iterations} iterations)",
                planned,
            )
        if r.stop_reason == "unreachable":
            raise NoValidPathCouldBeFound("the goal is not reachable from the start", planned)
        raise NoValidPathCouldBeFound(
            f"no ant reached the goal in {r.iterations} iterations ({r.lost_ants} lost ants)",
            planned,
        )
