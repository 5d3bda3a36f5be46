"""The planning pipeline: masks, traversal cost and Nav2's unknown-space convention."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest

from ehaco_ros.core import ColonyParams
from ehaco_ros.mapgrid import MapGrid
from ehaco_ros.maps import load_map
from ehaco_ros.pipeline import GoalOccupied, MaskOptions, NoValidPathCouldBeFound, Pipeline

REPO = Path(__file__).resolve().parents[1]
WILLOW = REPO / "config" / "maps" / "willow-2010-02-18-0.10.yaml"


def strip_map() -> MapGrid:
    """20 x 30 cells of 0.1 m: unknown columns 0..9, an occupied block at rows 0..4 of
    columns 20..29, free elsewhere."""
    v = np.zeros((20, 30), dtype=np.int8)
    v[:, :10] = -1
    v[:5, 20:] = 100
    return MapGrid(v, 0.1, 0.0, 0.0, 0.0, "map")


@pytest.mark.parametrize("inflate_unknown", [False, True])
def test_unknown_space_is_blocked_but_inflated_only_on_request(inflate_unknown):
    pipe = Pipeline(strip_map())
    opts = MaskOptions(robot_radius=0.25, inflate_unknown=inflate_unknown)
    _key, raw, free = pipe.masks(opts)
    assert not raw[:, :10].any() and not free[:, :10].any(), "unknown stays blocked"
    # beside the unknown strip: free unless unknown is inflated (Nav2's default: not)
    if inflate_unknown:
        assert not free[10, 10:12].any() and free[10, 12]  # 2.5 cells from the strip
    else:
        assert free[10, 10:13].all()
    # known obstacles are inflated either way: 0.25 m = 2.5 cells below the block
    assert not free[5:7, 25].any() and free[7, 25]
    cost = pipe.traversal_cost(opts)
    assert (cost[10, 10] > 0) == inflate_unknown
    assert cost[8, 25] > 0


def test_a_goal_near_unknown_space_on_willow_is_planned_as_nav2_would():
    """0.78 m from the nearest occupied cell and 0.22 m from a grey region: refused before
    (unknown space inflated like an obstacle), planned now; inflate_unknown restores the
    old behaviour."""
    grid = load_map(WILLOW).grid
    pipe = Pipeline(grid)
    params = ColonyParams.geodesic(seed=1, iterations=5, stop_at_optimum=True)
    start, goal = (17.25, 59.4), (27.55, 1.2)
    planned = pipe.plan_world(start, goal, params, MaskOptions(robot_radius=0.25))
    assert planned.result.success
    with pytest.raises(GoalOccupied, match="within robot_radius 0.25 m of an obstacle"):
        pipe.plan_world(start, goal, params, MaskOptions(robot_radius=0.25, inflate_unknown=True))


def test_a_plan_past_its_budget_publishes_the_grid_path_resampled_unshortcut(monkeypatch):
    from ehaco_ros.core.grid import cell_path_length
    from ehaco_ros.pipeline import route

    v = np.zeros((40, 40), dtype=np.int8)
    v[10:30, 20] = 100
    pipe = Pipeline(MapGrid(v, 0.1, 0.0, 0.0, 0.0, "map"))
    params = ColonyParams.geodesic(seed=1, stop_at_optimum=True)
    planned = pipe.plan_cells((5, 5), (35, 35), params, MaskOptions(), smooth=True)
    assert not planned.late and planned.route.length < planned.result.length
    cells = planned.result.path
    late = route(planned, cells, True, 0.0, shortcut=False)
    steps = np.hypot(*np.diff(late.points, axis=0).T)
    assert steps.max() <= 1.0 + 1e-9, "resampled at one cell, as a smoothed path"
    assert late.length == pytest.approx(cell_path_length(cells)), "the grid path's own segments"
    # a plan that ends past its budget takes that form and says so (the pipeline's clock
    # jumps 10 s at each reading after the first, which sets the deadline the colony
    # gets: the colony's clock is real)
    import ehaco_ros.pipeline.planning as P

    class Clock:
        jumps = 0

        def perf_counter(self) -> float:
            self.jumps += 1
            return time.perf_counter() + 10.0 * (self.jumps - 1)

    monkeypatch.setattr(P, "time", Clock())
    late_plan = pipe.plan_cells(
        (5, 5), (35, 35), params.replace(time_budget=2.0), MaskOptions(), smooth=True
    )
    assert late_plan.late and "not smoothed: the time budget ended first" in late_plan.detail
    assert late_plan.route.length == pytest.approx(late_plan.result.length)


# --- the goal tolerance: a search bounded by the tolerance, reachability from the fields


def pockets_map() -> MapGrid:
    """40 x 40 cells of 1 m: a wall across row 20 (no gap) and, below it, a closed pocket:
    a ring of 8 free cells (rows 30..32, columns 30..32, around the blocked (31, 31))
    that no start outside can reach."""
    v = np.zeros((40, 40), dtype=np.int8)
    v[20, :] = 100
    v[29, 29:34] = v[33, 29:34] = 100
    v[29:34, 29] = v[29:34, 33] = 100
    v[31, 31] = 100
    return MapGrid(v, 1.0, 0.0, 0.0, 0.0, "map")


def old_target(pipe, start, goal, tol):
    """The nearest free cell reachable from the start within `tol` cells, found as the
    pipeline did before: a search from the start over the whole map (the reference)."""
    from ehaco_ros.core import nearest_free, reachable

    _key, _raw, free = pipe.masks(MaskOptions())
    return nearest_free(reachable(free, start), goal, tol)


GEO = ColonyParams.geodesic(seed=1, iterations=3, stop_at_optimum=True)


@pytest.mark.parametrize(
    ("goal", "tol"),
    [
        ((31, 31), 4.0),  # in the pocket: the nearest outside it, past the pocket's wall
        ((33, 31), 1.5),  # on the pocket's wall: its inside is nearer than the outside
        ((20, 5), 1.0),  # on the wall: the cell below it (the start's side), not above
    ],
)
def test_the_goal_tolerance_moves_a_goal_to_the_nearest_reachable_free_cell(goal, tol):
    pipe = Pipeline(pockets_map())
    start = (36, 3)
    want = old_target(pipe, start, goal, tol)
    planned = pipe.plan_cells(start, goal, GEO, MaskOptions(), tol)
    assert want is not None and planned.target_cell == want
    assert planned.result.success and tuple(planned.result.path[-1]) == want


def test_a_goal_whose_tolerance_holds_only_unreachable_cells_is_occupied():
    pipe = Pipeline(pockets_map())
    with pytest.raises(GoalOccupied, match="no reachable free cell is within 1.5"):
        pipe.plan_cells((36, 3), (31, 31), GEO, MaskOptions(), 1.5)
    # with no free cell at all within the tolerance, no colony runs
    with pytest.raises(GoalOccupied) as e:
        pipe.plan_cells((36, 3), (20, 5), GEO, MaskOptions(), 0.5)
    assert e.value.planned.result is None


def test_a_free_unreachable_goal_moves_within_the_tolerance_or_stays_unreachable():
    pipe = Pipeline(pockets_map())
    start = (36, 3)
    planned = pipe.plan_cells(start, (30, 30), GEO, MaskOptions(), 2.0)
    assert planned.target_cell == old_target(pipe, start, (30, 30), 2.0) == (28, 30)
    with pytest.raises(NoValidPathCouldBeFound):
        pipe.plan_cells(start, (30, 30), GEO, MaskOptions(), 1.0)


def test_the_goal_tolerance_searches_no_whole_map(monkeypatch):
    """A goal in an obstacle with a reachable free cell within the tolerance: no search
    from the start (the BFS that the tolerance used to run over the whole map)."""
    from ehaco_ros.core import prepared

    pipe = Pipeline(pockets_map())
    pipe.plan_cells((36, 3), (25, 5), GEO, MaskOptions(), 0.0)  # compiled, cached masks

    def whole_map(*_a, **_k):
        raise AssertionError("a search over the whole map")

    monkeypatch.setattr(prepared, "bfs_steps", whole_map)  # `reachable`'s search
    planned = pipe.plan_cells((36, 3), (20, 5), GEO, MaskOptions(), 1.0)
    assert planned.target_cell == (21, 5)


@pytest.mark.parametrize("seed", [1, 2, 3, 4])
def test_the_goal_tolerance_agrees_with_the_whole_map_search_on_random_maps(seed):
    rng = np.random.default_rng(seed)
    v = np.where(rng.random((48, 48)) < 0.42, 100, 0).astype(np.int8)
    pipe = Pipeline(MapGrid(v, 1.0, 0.0, 0.0, 0.0, "map"))
    _key, _raw, free = pipe.masks(MaskOptions())
    cells = np.argwhere(free)
    for _ in range(6):
        start = tuple(int(x) for x in cells[rng.integers(len(cells))])
        goal = (int(rng.integers(48)), int(rng.integers(48)))
        tol = float(rng.uniform(0.5, 6.0))
        want = old_target(pipe, start, goal, tol)
        if want is None:
            with pytest.raises((GoalOccupied, NoValidPathCouldBeFound)):
                pipe.plan_cells(start, goal, GEO, MaskOptions(), tol)
            continue
        planned = pipe.plan_cells(start, goal, GEO, MaskOptions(), tol)
        assert planned.target_cell == want


def test_the_pipeline_keeps_a_workspace_beside_each_prepared_grid_and_plans_in_it():
    """The pipeline owns the working arrays: one Workspace per prepared mask, kept with
    its PreparedGrid; `prepare` writes the first plan's arrays into it ahead, the plan
    takes them and gives them back there, and a start-escape mask gets its own."""
    from ehaco_ros.core.field import FIELD_VALUES
    from ehaco_ros.core.prepared import PHEROMONE

    pipe = Pipeline(pockets_map())
    opts = MaskOptions()
    pipe.prepare(opts, GEO.allow_corner_cutting, colony=GEO)
    key, _raw, free = pipe.masks(opts)
    grid, ws = pipe.prepared(key, free, GEO.allow_corner_cutting)
    assert ws.serves(grid.free_p) and not hasattr(grid, "workspace")
    spare, tau = ws._spare[1], ws._arrays[PHEROMONE][0]
    values = ws._arrays[FIELD_VALUES][0]
    assert spare.clean, "written ahead, not used yet"
    planned = pipe.plan_cells((36, 3), (38, 38), GEO, opts)
    assert planned.result.success
    assert ws._spare[1].delta is spare.delta and not ws._spare[1].clean, "taken, given back"
    assert ws._arrays[PHEROMONE][0] is tau, "the pheromone given back reset, for the next plan"
    assert next(iter(grid.fields.entries.values()))[0] is values, "the field's values"
    assert pipe.prepared(key, free, GEO.allow_corner_cutting) == (grid, ws), "kept together"
    # a start inside a wall's inflation only plans on an escape mask with its own workspace
    escape = pipe.plan_cells((21, 5), (38, 38), GEO, MaskOptions(robot_radius=1.5))
    assert escape.result.success and "escape" in escape.mask_key
    other = pipe._prepared[(*escape.mask_key, GEO.allow_corner_cutting)]
    assert other[0] is not grid and other[1] is not ws and other[1].serves(other[0].free_p)


@pytest.mark.parametrize("given", [True, False])
def test_one_deadline_reaches_the_colony_of_every_target_unchanged(monkeypatch, given):
    """One time budget: the caller's deadline (the scheduler's), or without one the
    pipeline's, computed once after the per-map work, is the deadline of every colony
    run of the goal tolerance's search; nothing below recomputes it."""
    from ehaco_ros.core import colony
    from ehaco_ros.core.stops import budget_deadline
    from ehaco_ros.pipeline import planning

    computed, got = [], []

    def counted(budget: float, t0: float) -> float:
        computed.append(budget_deadline(budget, t0))
        return computed[-1]

    def spy(*args, **kw):
        got.append(kw["deadline"])
        return colony.plan(*args, **kw)

    monkeypatch.setattr(planning, "budget_deadline", counted)
    monkeypatch.setattr(colony, "budget_deadline", counted)
    monkeypatch.setattr(planning, "plan", spy)
    pipe = Pipeline(pockets_map())
    params = GEO.replace(time_budget=30.0)
    deadline = time.perf_counter() + 20.0 if given else None
    # a goal in the pocket: its first targets are unreachable, one colony run each
    planned = pipe.plan_cells((36, 3), (31, 31), params, MaskOptions(), 4.0, deadline=deadline)
    assert planned.result.success and len(got) >= 2, got
    assert len(computed) == (0 if given else 1), "computed once, by the call that has none"
    want = deadline if given else computed[0]
    assert got == [want] * len(got)
