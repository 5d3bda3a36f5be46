"""The one scaling of cost_weight (`params.cost_per_percent`): the kernels' move cost and
the smoothing's line integral derive from it, with the numbers they had before (that the
two are one model is test_cost.py's test_polyline_cost_of_a_grid_move_is_the_kernels_move_cost)."""

from __future__ import annotations

import numpy as np
import pytest

from ehaco_ros.core.params import cost_per_percent
from ehaco_ros.core.prepared import PreparedGrid
from ehaco_ros.core.smoothing import _cost_args

WEIGHTS = [0.0, 0.5, 1.0, 2.0, 3.7, 37.5, 100.0]


@pytest.mark.parametrize("w", WEIGHTS)
def test_kernels_and_smoothing_take_their_weight_from_one_function(w):
    free = np.ones((2, 3), dtype=bool)
    cost = np.array([[10, 40, 0], [99, 0, 5]], dtype=np.uint8)
    grid = PreparedGrid(free, False, cost).weighted(w)
    # a move's cost is STEP x (1 + hw (p_u + p_v)): half the per-cell scaling, as before
    assert grid.hw == cost_per_percent(w) / 2.0 == w / 200.0
    assert _cost_args(cost, w, cost.shape)[1] == cost_per_percent(w) == w / 100.0
