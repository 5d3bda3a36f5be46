"""OccupancyGrid <-> `MapGrid` (row 0 = the first row of the message's data, the origin
row: no flip), with the message's validation, and the pheromone field as an OccupancyGrid
with the map's geometry."""

from __future__ import annotations

import array
import math

import numpy as np
from nav_msgs.msg import OccupancyGrid

from ehaco_ros.core.params import InputError
from ehaco_ros.mapgrid import MapGrid
from ehaco_ros.ros.convert.poses import normalized, quaternion_from_yaw, yaw_from_quaternion
from ehaco_ros.safe_io import frame_id_problem

_PLANAR_TOL = 1e-4  # max |x|, |y| of a unit quaternion still taken as a pure yaw


def check_map_size(msg: OccupancyGrid) -> tuple[int, int, float]:
    """Check an OccupancyGrid's size without copying its data.

    Parameters
    ----------
    msg : nav_msgs.msg.OccupancyGrid

    Returns
    -------
    width, height : int
        Cells.
    resolution : float
        m/cell, rounded to float32 as on the wire.

    Raises
    ------
    InputError
        One line: a frame id that is too long or not printable, an empty map, a
        resolution that is not a positive finite number, or data whose length is not
        width x height.
    """
    problem = frame_id_problem(msg.header.frame_id, "map")
    if problem:
        raise InputError(problem)
    info = msg.info
    # resolution is float32 on the wire; round a locally built message the same way
    w, h, res = int(info.width), int(info.height), float(np.float32(info.resolution))
    if w <= 0 or h <= 0:
        raise InputError(f"map is empty ({w}x{h} cells)")
    if not (math.isfinite(res) and res > 0.0):
        raise InputError(f"map resolution must be a positive number, got {res}")
    n = len(msg.data)
    if n != w * h:
        raise InputError(f"map data has {n} values but width*height = {w}*{h} = {w * h}")
    return w, h, res


def grid_from_msg(msg: OccupancyGrid) -> MapGrid:
    """Validate an OccupancyGrid and convert it to the map model.

    Parameters
    ----------
    msg : nav_msgs.msg.OccupancyGrid

    Returns
    -------
    MapGrid
        Row 0 = the first row of `msg.data` (the origin row, no flip); resolution in
        m/cell (float32-rounded), the origin's x, y in metres and its yaw in radians in
        the header's frame.

    Raises
    ------
    InputError
        One line: a size problem (`check_map_size`), a non-finite origin or
        orientation, an origin with roll or pitch, or an origin so far from 0 that
        float64 cannot resolve a millionth of a cell.
    """
    info = msg.info
    w, h, res = check_map_size(msg)
    o = info.origin
    if not all(math.isfinite(t) for t in (o.position.x, o.position.y, o.position.z)):
        raise InputError("map origin position is not finite")
    try:
        q = normalized(o.orientation, "map origin")
    except InputError as e:
        raise InputError(str(e)) from None
    if abs(q.x) > _PLANAR_TOL or abs(q.y) > _PLANAR_TOL:
        raise InputError("map origin has roll/pitch; only a rotation about z is supported")
    # Far from 0, float64 cannot tell the cells apart (origin 1e15 m, 5 cm cells: half the
    # cell centres would convert back to other cells, so a published path could read as
    # passing through obstacles). Positions must resolve a millionth of a cell.
    extent = max(abs(o.position.x), abs(o.position.y)) + res * math.hypot(w, h)
    if not math.ulp(extent) <= res * 1e-6:
        raise InputError(
            f"map origin ({o.position.x:g}, {o.position.y:g}) is too far from 0 for "
            f"{res:g} m cells: float64 coordinates cannot resolve them"
        )
    if isinstance(msg.data, array.array):
        values = np.frombuffer(msg.data, dtype=np.int8).reshape(h, w).copy()
    else:
        values = np.asarray(msg.data, dtype=np.int8).reshape(h, w)
    return MapGrid(
        values=values,
        resolution=res,
        origin_x=float(o.position.x),
        origin_y=float(o.position.y),
        origin_yaw=yaw_from_quaternion(q),
        frame_id=msg.header.frame_id,
    )


def grid_from_image(
    occupancy_top_first: np.ndarray,
    resolution: float,
    origin: tuple[float, float, float],
    frame_id: str = "map",
) -> MapGrid:
    """A map_server-style array (row 0 = top of the image) as a MapGrid.

    Parameters
    ----------
    occupancy_top_first : ndarray of int, shape (H, W)
        -1 unknown, 0..100 percent, row 0 = top of the image.
    resolution : float
        m/cell.
    origin : tuple of float
        (x, y, yaw) of the image's lower-left corner in metres and radians.
    frame_id : str, optional
        Default "map".

    Returns
    -------
    MapGrid
        Rows flipped once (`MapGrid.from_image`).

    Raises
    ------
    InputError
        As `MapGrid.from_image`.
    """
    return MapGrid.from_image(occupancy_top_first, resolution, origin, frame_id)


def _grid_msg(grid: MapGrid, values: np.ndarray, stamp) -> OccupancyGrid:
    msg = OccupancyGrid()
    msg.header.frame_id = grid.frame_id
    msg.header.stamp = stamp
    msg.info.map_load_time = stamp
    msg.info.resolution = float(grid.resolution)
    msg.info.width = grid.width
    msg.info.height = grid.height
    msg.info.origin.position.x = grid.origin_x
    msg.info.origin.position.y = grid.origin_y
    msg.info.origin.orientation = quaternion_from_yaw(grid.origin_yaw)
    msg.data = array.array("b", np.ascontiguousarray(values, dtype=np.int8).tobytes())
    return msg


def grid_to_msg(grid: MapGrid, stamp) -> OccupancyGrid:
    """A MapGrid as an OccupancyGrid.

    Parameters
    ----------
    grid : MapGrid
    stamp : builtin_interfaces.msg.Time
        The header's stamp and the map load time.

    Returns
    -------
    nav_msgs.msg.OccupancyGrid
        Data row 0 = grid row 0 (no flip), the grid's geometry and frame.
    """
    return _grid_msg(grid, grid.values, stamp)


def pheromone_values(pheromone: np.ndarray, free: np.ndarray) -> np.ndarray:
    """Pheromone (H, W) -> int8 0..100, min-max scaled over the free cells.

    The least-marked free cells (those still at the evaporated tau0) map to 0,
    which RViz's costmap colour scheme draws transparent; the strongest to 100.
    Blocked cells are 0. A flat field is all 0.

    Parameters
    ----------
    pheromone : ndarray of float, shape (H, W)
        The colony's field (`ColonyResult.pheromone`).
    free : ndarray of bool, shape (H, W)
        The cells to scale over; non-finite values count as blocked.

    Returns
    -------
    ndarray of int8, shape (H, W)
        0..100.
    """
    tau = np.asarray(pheromone, dtype=np.float64)
    free = np.asarray(free, dtype=bool)
    out = np.zeros(tau.shape, dtype=np.int8)
    if tau.ndim != 2 or tau.size == 0:
        return _pheromone_block(tau, free & np.isfinite(tau), out)
    # In blocks of rows that stay in the cache, with no boolean indexing over the map: on
    # a 16 M-cell map the whole-array form took seconds
    rows = max(1, _PHEROMONE_BLOCK // max(1, tau.shape[1]))
    blocks = [slice(r, r + rows) for r in range(0, tau.shape[0], rows)]
    lo, hi = np.inf, -np.inf
    for b in blocks:
        t = tau[b]
        use = free[b] & np.isfinite(t)
        lo = min(lo, float(np.where(use, t, np.inf).min()))
        hi = max(hi, float(np.where(use, t, -np.inf).max()))
    if not hi >= lo or not hi - lo > 1e-12 * max(abs(hi), 1e-300):
        return out
    for b in blocks:
        _scale_block(tau[b], free[b] & np.isfinite(tau[b]), out[b], lo, hi)
    return out


_PHEROMONE_BLOCK = 1 << 16  # cells per block of pheromone_values


def _pheromone_block(tau: np.ndarray, use: np.ndarray, out: np.ndarray) -> np.ndarray:
    """pheromone_values of an array that is not 2-D (or empty): in one block."""
    if use.any():
        lo, hi = float(tau[use].min()), float(tau[use].max())
        if hi - lo > 1e-12 * max(abs(hi), 1e-300):
            _scale_block(tau, use, out, lo, hi)
    return out


def _scale_block(tau: np.ndarray, use: np.ndarray, out: np.ndarray, lo: float, hi: float) -> None:
    """out[use] = tau[use] scaled from [lo, hi] to 0..100 (int8), in place."""
    # In halves, as a ratio, and only over the free (finite) cells: hi - lo overflows for
    # extreme finite values (-1e308 .. 1e308), 100 / (hi - lo) for subnormal ones, and the
    # NaN that would follow must not reach the int8 cast (undefined).
    span = hi / 2 - lo / 2  # > 0; the ratio below is in [0, 1] (100 / span could overflow)
    scaled = np.where(use, tau, lo)  # the other cells at lo: no NaN or inf in the sums
    np.divide(scaled, 2, out=scaled)
    np.subtract(scaled, lo / 2, out=scaled)
    np.divide(scaled, span, out=scaled)
    np.multiply(scaled, 100.0, out=scaled)
    np.rint(scaled, out=scaled)
    np.clip(scaled, 0, 100, out=scaled)
    np.copyto(out, scaled.astype(np.int8), where=use)


def pheromone_msg(grid: MapGrid, pheromone: np.ndarray, free: np.ndarray, stamp) -> OccupancyGrid:
    """The pheromone field as an OccupancyGrid with the map's geometry.

    Parameters
    ----------
    grid : MapGrid
        The map planned on.
    pheromone : ndarray of float, shape (H, W)
    free : ndarray of bool, shape (H, W)
        See `pheromone_values`.
    stamp : builtin_interfaces.msg.Time

    Returns
    -------
    nav_msgs.msg.OccupancyGrid
        Values 0..100 (`pheromone_values`).
    """
    return _grid_msg(grid, pheromone_values(pheromone, free), stamp)
