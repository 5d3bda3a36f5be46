"""The planning pipeline: masks, traversal cost and Nav2's unknown-space convention."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ehaco_ros.core import ColonyParams
from ehaco_ros.mapgrid import MapGrid
from ehaco_ros.maps import load_map
from ehaco_ros.pipeline import GoalOccupied, MaskOptions, Pipeline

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
    from ehaco_ros.core.grid import path_cost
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
    assert late.length == pytest.approx(path_cost(cells)), "the grid path's own segments"
    # a plan that ends past its budget takes that form and says so (the pipeline's clock
    # jumps 10 s between the reserve and the end of the plan; the colony's is real)
    import ehaco_ros.pipeline as P

    class Clock:
        t = 0.0

        def perf_counter(self) -> float:
            self.t += 10.0
            return self.t

    monkeypatch.setattr(P, "time", Clock())
    late_plan = pipe.plan_cells(
        (5, 5), (35, 35), params.replace(time_budget=2.0), MaskOptions(), smooth=True
    )
    assert late_plan.late and "not smoothed: the time budget ended first" in late_plan.detail
    assert late_plan.route.length == pytest.approx(late_plan.result.length)
