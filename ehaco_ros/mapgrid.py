"""The one map model of the package: `MapGrid`, an occupancy grid with its geometry.

Numpy only (no ROS). The map readers (`ehaco_ros.maps`) produce it, the node's message
conversions (`ehaco_ros.ros.convert`) convert OccupancyGrid messages to and from it,
and the planning pipeline (`ehaco_ros.pipeline`) plans on it, so the file CLI and the
node see the same cells.

Conventions:

* `values` is int8 (H, W): -1 unknown, 0..100 occupancy in percent (other values are
  kept: < 0 reads as unknown, > 100 as occupied). Row 0 is the *first row of
  OccupancyGrid.data*, i.e. the row at the map origin (the bottom row in RViz, y =
  origin.y for an unrotated map); row index = y direction, column index = x
  direction of the map's own frame. map_server images (row 0 = top of the picture)
  are flipped once, in `MapGrid.from_image`.
* A cell (row, col) covers [col, col+1) x [row, row+1) * resolution in the map's own
  frame (the frame of the origin); its centre is at ((col + 0.5) * res, (row + 0.5) *
  res). The world point is origin + R(origin_yaw) * that local point (rotation about
  z only). `world_to_cell` and `cells_to_world` are the one pair of transforms.
* Grid files without a metric frame (Moving AI, text, .npy) become a MapGrid with
  `metric` False: resolution 1, origin 0, rows in file order, and their user points
  are cells (X = column, Y = row) rather than world points.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ehaco_ros.core.params import InputError


def same_frame(a: str, b: str) -> bool:
    """Whether two frame ids name the same frame, ignoring a leading '/' (as tf2 does).

    Parameters
    ----------
    a, b : str
        Frame ids.

    Returns
    -------
    bool
    """
    return a.lstrip("/") == b.lstrip("/")


def frame_problem(frame_id: str, map_frame: str, what: str) -> str | None:
    """None if a pose in `frame_id` can be used on the map (empty = the map frame), else
    the one-line reason naming `what` ("goal", "start").

    Parameters
    ----------
    frame_id : str
        The pose's frame ('' = the map frame).
    map_frame : str
        The map's frame.
    what : str
        What the pose is, for the message ("goal", "start").

    Returns
    -------
    str or None
        None if usable, else the reason.
    """
    if frame_id == "" or same_frame(frame_id, map_frame):
        return None
    return (
        f"{what} is in frame '{frame_id}' but the map is in '{map_frame}' "
        "(no tf2 here: send poses in the map frame)"
    )


@dataclass(frozen=True)
class Pose2D:
    """A planar pose: x, y in metres in frame `frame_id` ('' = the map's frame), yaw in
    radians; `orientation` is the sender's unit quaternion (a geometry_msgs Quaternion
    in the node), passed through to the last pose of the path."""

    x: float
    y: float
    yaw: float
    orientation: object
    frame_id: str


@dataclass(frozen=True)
class MapGrid:
    """An occupancy map and its geometry (frozen; see the module docstring).

    Cells are (row, col) of `values`, row 0 the origin row (OccupancyGrid.data order).
    World points are (x, y) in metres in frame `frame_id`; for a grid file (`metric`
    False) the "world" is the cells themselves (x = column, y = row).

    Attributes
    ----------
    values : ndarray of int8, shape (H, W)
        Occupancy: -1 unknown, 0..100 percent (< 0 reads as unknown, > 100 as
        occupied).
    resolution : float
        Metres per cell (1 for a grid file). OccupancyGrid carries it as float32, so
        a message's 0.05 is 0.05000000074505806 here.
    origin_x, origin_y : float
        World position of the corner of cell (0, 0) (its outer corner, not its
        centre), metres.
    origin_yaw : float
        Rotation of the grid about z, radians.
    frame_id : str
        The map's frame ("" for a grid file).
    metric : bool
        True for a map with a metric frame; False for a grid file.
    """

    values: np.ndarray
    resolution: float
    origin_x: float
    origin_y: float
    origin_yaw: float
    frame_id: str
    metric: bool = True

    @classmethod
    def from_image(
        cls,
        occupancy_top_first: np.ndarray,
        resolution: float,
        origin: tuple[float, float, float],
        frame_id: str = "map",
    ) -> MapGrid:
        """A MapGrid from a map_server-style array, whose row 0 is the top of the image.

        The rows are flipped once, so that row 0 of the result is the origin row.

        Parameters
        ----------
        occupancy_top_first : array_like of int, shape (H, W)
            Occupancy values (-1 unknown, 0..100 percent), row 0 = top of the image.
        resolution : float
            Metres per cell, > 0.
        origin : tuple of float
            (x, y, yaw) of the lower-left corner of the image (the corner of cell
            (0, 0) of the result), metres and radians, as map_server's `origin`.
        frame_id : str, optional
            Default "map".

        Returns
        -------
        MapGrid

        Raises
        ------
        InputError
            If the array is not a non-empty 2-D array, the resolution is not a
            positive finite number or the origin is not finite.
        """
        v = np.asarray(occupancy_top_first)
        if v.ndim != 2 or v.size == 0:
            raise InputError(f"map image must be a non-empty 2-D array, got shape {v.shape}")
        if not (math.isfinite(resolution) and resolution > 0):
            raise InputError(f"map resolution must be a positive number, got {resolution}")
        if not all(math.isfinite(t) for t in origin):
            raise InputError(f"map origin is not finite {tuple(origin)}")
        return cls(
            values=np.ascontiguousarray(np.flipud(v).astype(np.int8)),
            resolution=float(resolution),
            origin_x=float(origin[0]),
            origin_y=float(origin[1]),
            origin_yaw=float(origin[2]),
            frame_id=frame_id,
        )

    @classmethod
    def from_free(cls, free: np.ndarray) -> MapGrid:
        """A non-metric MapGrid from a grid file's free mask.

        Parameters
        ----------
        free : array_like of bool, shape (H, W)
            True = free, rows in file order.

        Returns
        -------
        MapGrid
            Values 0 (free) and 100 (blocked), resolution 1, origin 0, `metric` False:
            its world points are (column, row).
        """
        f = np.asarray(free, dtype=bool)
        values = np.where(f, 0, 100).astype(np.int8)
        return cls(values, 1.0, 0.0, 0.0, 0.0, "", metric=False)

    @property
    def height(self) -> int:
        """Rows (H)."""
        return int(self.values.shape[0])

    @property
    def width(self) -> int:
        """Columns (W)."""
        return int(self.values.shape[1])

    @property
    def shape(self) -> tuple[int, int]:
        """(H, W)."""
        return self.height, self.width

    @property
    def unit(self) -> str:
        """The unit of distances on this map: 'm', or 'cells' for grid files."""
        return "m" if self.metric else "cells"

    def contains(self, cell: tuple[int, int]) -> bool:
        """Whether a cell lies on the map.

        Parameters
        ----------
        cell : tuple of int
            (row, col), e.g. from `world_to_cell`.

        Returns
        -------
        bool
            0 <= row < H and 0 <= col < W.
        """
        return 0 <= cell[0] < self.height and 0 <= cell[1] < self.width

    def free_mask(self, occupied_threshold: int = 65, allow_unknown: bool = False) -> np.ndarray:
        """The cells free by their occupancy alone (no inflation).

        Parameters
        ----------
        occupied_threshold : int, optional
            A cell with value >= this (percent) is an obstacle. Default 65.
        allow_unknown : bool, optional
            Unknown cells (value < 0) are free too. Default False.

        Returns
        -------
        ndarray of bool, shape (H, W)
            True where 0 <= value < occupied_threshold, or value < 0 with
            `allow_unknown`.
        """
        v = self.values
        free = (v >= 0) & (v < occupied_threshold)
        if allow_unknown:
            free |= v < 0
        return free

    def world_to_cell(self, x: float, y: float) -> tuple[int, int]:
        """The cell that contains a world point.

        A cell (row, col) covers [col, col + 1) x [row, row + 1) x resolution in the
        map's own frame: in exact arithmetic a point on a boundary belongs to the cell
        with the larger index. In floating point a point exactly on a nominal boundary
        may fall on either side: a message's float32 0.05 is slightly more than 0.05,
        so a point k x 0.05 m from the origin falls in cell k - 1; 1e-6 m inside a
        cell is inside it.

        Parameters
        ----------
        x, y : float
            World point in the map's frame, metres (for a grid file: column, row).

        Returns
        -------
        tuple of int
            (row, col); it may lie off the map (see `contains`). (-1, -1) for
            coordinates too large to convert.
        """
        dx, dy = x - self.origin_x, y - self.origin_y
        c, s = math.cos(self.origin_yaw), math.sin(self.origin_yaw)
        lx, ly = c * dx + s * dy, -s * dx + c * dy
        r, q = ly / self.resolution, lx / self.resolution
        if not (math.isfinite(r) and math.isfinite(q)):  # overflow of huge coordinates
            return -1, -1
        return math.floor(r), math.floor(q)

    def world_to_point(self, x: float, y: float) -> tuple[float, float]:
        """The cell coordinates of a world point, the inverse of `cells_to_world`.

        Parameters
        ----------
        x, y : float
            World point in the map's frame, metres.

        Returns
        -------
        tuple of float
            (row, col) cell coordinates, integers at cell centres (so a cell's
            coordinates run from -0.5 to +0.5 around its index).
        """
        dx, dy = x - self.origin_x, y - self.origin_y
        c, s = math.cos(self.origin_yaw), math.sin(self.origin_yaw)
        lx, ly = c * dx + s * dy, -s * dx + c * dy
        return ly / self.resolution - 0.5, lx / self.resolution - 0.5

    def cells_to_world(self, points: np.ndarray) -> np.ndarray:
        """World points of cell coordinates.

        Parameters
        ----------
        points : array_like of float, shape (k, 2)
            (row, col) cell coordinates, integers at cell centres (grid paths and
            `Route.points`).

        Returns
        -------
        ndarray of float64, shape (k, 2)
            (x, y) in the map's frame, metres: origin + R(origin_yaw) x ((col + 0.5) x
            resolution, (row + 0.5) x resolution).
        """
        p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        lx = (p[:, 1] + 0.5) * self.resolution
        ly = (p[:, 0] + 0.5) * self.resolution
        c, s = math.cos(self.origin_yaw), math.sin(self.origin_yaw)
        return np.stack([self.origin_x + c * lx - s * ly, self.origin_y + s * lx + c * ly], 1)

    def same_geometry(self, other: MapGrid) -> bool:
        """Whether another map has this map's geometry; the values may differ.

        Parameters
        ----------
        other : MapGrid

        Returns
        -------
        bool
            Same shape, resolution, origin x and y, frame (ignoring a leading '/') and
            yaw within 1e-12 rad modulo a full turn.
        """
        # The yaw within 1e-12 rad, not exactly: it goes through a quaternion on the wire,
        # and for ~18 % of yawed map_yaml origins the node's own map, echoed back on `map`,
        # came back 1 ulp off and was taken as a map update (a spurious re-plan).
        return (
            self.shape == other.shape
            and self.resolution == other.resolution
            and (self.origin_x, self.origin_y) == (other.origin_x, other.origin_y)
            and abs(math.remainder(self.origin_yaw - other.origin_yaw, math.tau)) <= 1e-12
            and same_frame(self.frame_id, other.frame_id)
        )

    def same_map(self, other: MapGrid) -> bool:
        """Whether another map is this map: the same geometry, frame and values.

        Parameters
        ----------
        other : MapGrid

        Returns
        -------
        bool
        """
        return self.same_geometry(other) and np.array_equal(self.values, other.values)
