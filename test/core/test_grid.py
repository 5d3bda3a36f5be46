import math

import numpy as np
import pytest

from ehaco_ros.core import InputError
from ehaco_ros.core.grid import (
    cell_path_length,
    check_endpoints,
    free_from_occupancy,
    inflate,
    is_legal_move,
    path_problem,
)
from test.conftest import text_grid


def test_occupancy_threshold_and_unknown():
    v = np.array([[0, 64, 65, 100, -1]])
    assert free_from_occupancy(v).tolist() == [[True, True, False, False, False]]
    assert free_from_occupancy(v, allow_unknown=True)[0, 4]
    assert not free_from_occupancy(v, occupied_threshold=50)[0, 1]


def test_corner_rule():
    free = text_grid(
        """
        .#
        ..
        """
    )
    assert not is_legal_move(free, (0, 0), (1, 1))
    assert is_legal_move(free, (0, 0), (1, 1), allow_corner_cutting=True)
    assert is_legal_move(free, (1, 0), (1, 1))
    assert not is_legal_move(free, (0, 0), (0, 1))
    assert not is_legal_move(free, (0, 0), (1, 2)), "two cells away is not one move"


def test_inflation_is_a_disc():
    blocked = np.zeros((9, 9), dtype=bool)
    blocked[4, 4] = True
    out = inflate(blocked, 2.0)
    assert out[4, 2] and out[2, 4] and out[3, 3]
    assert not out[2, 2], "corner at distance 2.83 is outside a radius-2 disc"
    assert out.sum() == 13
    assert (inflate(blocked, 0) == blocked).all()


def test_inflation_at_the_border_does_not_wrap():
    blocked = np.zeros((5, 5), dtype=bool)
    blocked[0, 0] = True
    out = inflate(blocked, 1.0)
    assert out.sum() == 3 and not out[4, 4] and not out[0, 4]


def test_path_cost_and_problems():
    free = np.ones((3, 3), dtype=bool)
    p = np.array([[0, 0], [1, 1], [1, 2], [2, 2]])
    assert cell_path_length(p) == pytest.approx(2 + math.sqrt(2))
    assert path_problem(free, p, (0, 0), (2, 2)) is None
    assert "not the goal" in path_problem(free, p, (0, 0), (2, 1))
    assert "not a legal move" in path_problem(free, np.array([[0, 0], [2, 2]]), (0, 0), (2, 2))
    free[1, 1] = False
    assert "not free" in path_problem(free, p, (0, 0), (2, 2))


@pytest.mark.parametrize(
    "start, goal, words",
    [
        ((5, 0), (0, 0), "start (row 5, col 0) is outside"),
        ((0, 0), (0, 1), "goal"),
        ((0, -1), (0, 0), "outside"),
    ],
)
def test_endpoint_errors_are_one_line(start, goal, words):
    free = np.array([[True, False], [True, True]])
    with pytest.raises(InputError) as e:
        check_endpoints(free, start, goal)
    assert words in str(e.value) and "\n" not in str(e.value)


@pytest.mark.parametrize("radius", [16.0, 17.3, 40.0, 250.0, 1000.0])
def test_a_large_inflation_is_the_exact_disc_whatever_the_path(monkeypatch, radius):
    """The distance-transform kernel (r <= INFLATE_KERNEL_REACH), the column-offset loop
    beyond it and scipy's exact Euclidean distance transform agree cell for cell."""
    from scipy.ndimage import distance_transform_edt

    from ehaco_ros.core import grid as G

    rng = np.random.default_rng(int(radius * 10))
    for shape in ((1, 300), (97, 131), (300, 40)):
        blocked = rng.random(shape) < 0.002
        blocked[shape[0] // 2, shape[1] // 2] = True
        fast = inflate(blocked, radius)
        monkeypatch.setattr(G, "INFLATE_KERNEL_REACH", -1.0)
        loop = inflate(blocked, radius)
        monkeypatch.undo()
        d2 = distance_transform_edt(~blocked) ** 2
        exact = d2 <= radius * radius + 1e-9
        assert fast.dtype == bool and fast.shape == shape
        assert np.array_equal(fast, loop) and np.array_equal(fast, exact)
