"""MapGrid, the one map model: world <-> cell transforms at cell boundaries with the
float32 resolutions an OccupancyGrid carries, origin offsets and yaw, bounds, the free
mask's options, and the constructors' checks."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ehaco_ros.core.params import InputError
from ehaco_ros.mapgrid import MapGrid, same_frame

RES32 = float(np.float32(0.05))  # 0.05 as an OccupancyGrid carries it
INSIDE = 1e-6  # metres: well above the float rounding of a boundary, well below a cell


def grid(h=4, w=6, res=RES32, origin=(0.0, 0.0, 0.0), values=None) -> MapGrid:
    v = np.zeros((h, w), dtype=np.int8) if values is None else values
    return MapGrid.from_image(v, res, origin)


def test_float32_resolution_is_slightly_more_than_nominal():
    assert RES32 == 0.05000000074505806
    assert RES32 > 0.05


@pytest.mark.parametrize("origin", [(0.0, 0.0), (-10.0, -5.0), (3.25, -0.8), (1e4, 2e4)])
def test_points_just_inside_a_cell_boundary_are_in_that_cell(origin):
    g = grid(origin=(*origin, 0.0))
    ox, oy = origin
    for row in range(g.height):
        for col in range(g.width):
            lo_x, lo_y = ox + col * g.resolution, oy + row * g.resolution
            hi_x, hi_y = lo_x + g.resolution, lo_y + g.resolution
            for x, y in (
                (lo_x + INSIDE, lo_y + INSIDE),
                (hi_x - INSIDE, hi_y - INSIDE),
                (lo_x + INSIDE, hi_y - INSIDE),
            ):
                assert g.world_to_cell(x, y) == (row, col), (x, y)


def test_a_nominal_boundary_falls_in_the_lower_cell_with_a_float32_resolution():
    g = grid()
    # k x 0.05 m is a hair short of k x the stored (float32) resolution
    assert g.world_to_cell(0.1, 0.0) == (0, 1)
    assert g.world_to_cell(0.0, 0.15) == (2, 0)
    # the stored boundary itself belongs to the upper cell
    assert g.world_to_cell(2 * g.resolution, 3 * g.resolution) == (3, 2)


def test_the_origin_corner_is_cell_0_0_and_just_outside_it_is_off_the_map():
    g = grid(origin=(-10.0, -5.0, 0.0))
    assert g.world_to_cell(-10.0, -5.0) == (0, 0)
    assert g.world_to_cell(-10.0 - INSIDE, -5.0) == (0, -1)
    assert g.world_to_cell(-10.0, -5.0 - INSIDE) == (-1, 0)
    assert not g.contains(g.world_to_cell(-10.0 - INSIDE, -5.0))


def test_rows_run_along_y_and_columns_along_x():
    g = grid(h=4, w=6, origin=(1.0, 2.0, 0.0))
    r = g.resolution
    assert g.world_to_cell(1.0 + 5.5 * r, 2.0 + 0.5 * r) == (0, 5)
    assert g.world_to_cell(1.0 + 0.5 * r, 2.0 + 3.5 * r) == (3, 0)


@pytest.mark.parametrize("yaw", [0.0, 0.3, math.pi / 2, -2.0, math.pi])
def test_cell_centres_map_back_to_their_cells_with_any_origin_and_yaw(yaw):
    g = grid(h=5, w=7, origin=(-3.0, 4.5, yaw))
    cells = np.array([(r, c) for r in range(5) for c in range(7)])
    world = g.cells_to_world(cells)
    assert world.shape == (35, 2) and world.dtype == np.float64
    for (row, col), (x, y) in zip(cells, world, strict=True):
        assert g.world_to_cell(x, y) == (row, col)
        pr, pc = g.world_to_point(x, y)
        assert pr == pytest.approx(row, abs=1e-9) and pc == pytest.approx(col, abs=1e-9)


def test_cell_centres_are_half_a_cell_from_the_corner():
    g = grid(origin=(1.0, -2.0, 0.0))
    ((x, y),) = g.cells_to_world([(2, 3)])
    assert x == pytest.approx(1.0 + 3.5 * RES32) and y == pytest.approx(-2.0 + 2.5 * RES32)
    # a quarter turn: the grid's x axis is the world's y axis
    q = grid(origin=(0.0, 0.0, math.pi / 2))
    ((x, y),) = q.cells_to_world([(0, 3)])
    assert x == pytest.approx(-0.5 * RES32) and y == pytest.approx(3.5 * RES32)


def test_world_to_point_is_fractional_inside_a_cell():
    g = grid()
    r, c = g.world_to_point(0.0, 0.0)  # the corner of cell (0, 0): half a cell off its centre
    assert r == pytest.approx(-0.5) and c == pytest.approx(-0.5)


def test_bounds():
    g = grid(h=4, w=6)
    assert g.shape == (4, 6) and (g.height, g.width) == (4, 6)
    for cell in [(0, 0), (3, 5), (0, 5), (3, 0)]:
        assert g.contains(cell)
    for cell in [(-1, 0), (0, -1), (4, 0), (0, 6), (4, 6)]:
        assert not g.contains(cell)
    far = g.width * g.resolution + INSIDE
    assert not g.contains(g.world_to_cell(far, 0.0))


def test_huge_coordinates_give_an_off_map_cell_instead_of_raising():
    g = grid(res=1e-10)
    assert g.world_to_cell(1e308, 1e308) == (-1, -1)
    assert not g.contains(g.world_to_cell(1e308, 0.0))


def test_free_mask_threshold_and_unknown():
    values = np.array([[-1, 0, 64, 65, 100, 120, -5]], dtype=np.int8)
    g = grid(h=1, w=7, values=values)
    assert g.free_mask().tolist() == [[False, True, True, False, False, False, False]]
    assert g.free_mask(allow_unknown=True).tolist() == [
        [True, True, True, False, False, False, True]
    ]
    assert g.free_mask(occupied_threshold=65).tolist() == g.free_mask().tolist()
    assert g.free_mask(occupied_threshold=101).tolist() == [
        [False, True, True, True, True, False, False]
    ]
    assert g.free_mask(occupied_threshold=1).tolist() == [
        [False, True, False, False, False, False, False]
    ]
    assert g.free_mask().dtype == bool and g.free_mask().shape == g.shape


def test_from_image_flips_rows_so_row_0_is_the_origin_row():
    top_first = np.array([[100, 0, 0], [0, 0, -1]])
    g = MapGrid.from_image(top_first, 0.1, (0.0, 0.0, 0.0), frame_id="world")
    assert g.values.dtype == np.int8 and g.values.flags.c_contiguous
    assert g.values.tolist() == [[0, 0, -1], [100, 0, 0]]
    assert g.world_to_cell(0.05, 0.15) == (1, 0)  # the top-left pixel is the last row
    assert g.metric and g.unit == "m" and g.frame_id == "world"


@pytest.mark.parametrize(
    "image, res, origin, words",
    [
        (np.zeros((0, 3)), 0.05, (0.0, 0.0, 0.0), "non-empty 2-D"),
        (np.zeros(3), 0.05, (0.0, 0.0, 0.0), "non-empty 2-D"),
        (np.zeros((2, 2)), 0.0, (0.0, 0.0, 0.0), "resolution"),
        (np.zeros((2, 2)), -0.05, (0.0, 0.0, 0.0), "resolution"),
        (np.zeros((2, 2)), math.nan, (0.0, 0.0, 0.0), "resolution"),
        (np.zeros((2, 2)), 0.05, (0.0, math.inf, 0.0), "origin"),
        (np.zeros((2, 2)), 0.05, (0.0, 0.0, math.nan), "origin"),
    ],
)
def test_from_image_refuses_bad_geometry(image, res, origin, words):
    with pytest.raises(InputError, match=words):
        MapGrid.from_image(image, res, origin)


def test_from_free_is_a_non_metric_grid_whose_points_are_column_row():
    free = np.array([[True, False, True], [True, True, False]])
    g = MapGrid.from_free(free)
    assert not g.metric and g.unit == "cells" and g.resolution == 1.0
    assert g.values.tolist() == [[0, 100, 0], [0, 0, 100]]
    assert np.array_equal(g.free_mask(), free)
    assert g.world_to_cell(2, 1) == (1, 2)  # X = column, Y = row
    assert g.world_to_cell(2.99, 1.99) == (1, 2)


def test_same_geometry_and_same_map():
    a = grid(origin=(1.0, 2.0, 0.5))
    values = a.values.copy()
    values[0, 0] = 100
    b = MapGrid(values, a.resolution, 1.0, 2.0, 0.5 + 1e-13, "/map")
    assert a.same_geometry(b) and not a.same_map(b)
    assert a.same_map(MapGrid(a.values.copy(), a.resolution, 1.0, 2.0, 0.5, "map"))
    assert not a.same_geometry(MapGrid(a.values, 0.05, 1.0, 2.0, 0.5, "map"))  # float64 0.05
    assert not a.same_geometry(MapGrid(a.values, a.resolution, 1.0, 2.0, 0.5 + 1e-9, "map"))
    assert not a.same_geometry(MapGrid(a.values, a.resolution, 1.0, 2.0, 0.5, "odom"))
    turned = MapGrid(a.values, a.resolution, 1.0, 2.0, 0.5 + 2 * math.pi, "map")
    assert a.same_geometry(turned)  # yaw compared modulo a full turn


def test_same_frame_ignores_a_leading_slash_only():
    assert same_frame("/map", "map") and same_frame("map", "map")
    assert not same_frame("map", "odom") and not same_frame("map/", "map")
