"""Every message <-> grid conversion of the node, plus message validation.

The map model and its conventions (row 0 = the origin row, cell centres, the one
pair of cell <-> world transforms) are `ehaco_ros.mapgrid.MapGrid`'s; messages are
converted to and from it here, with no flip between a message and the core.

Float points (r, c) in *cell coordinates* are cell centres at integer values,
as in ehaco_ros.core.smoothing. Every validator returns or raises one-line reasons
(`InputError`).
"""

from __future__ import annotations

import array
import functools
import math
import struct
from dataclasses import dataclass, replace

import numpy as np
from geometry_msgs.msg import Point, Pose, PoseStamped, Quaternion
from nav_msgs.msg import OccupancyGrid, Path
from std_msgs.msg import Header

from ehaco_ros.core.params import InputError
from ehaco_ros.mapgrid import MapGrid, Pose2D
from ehaco_ros.mapgrid import frame_problem as frame_problem  # re-exported
from ehaco_ros.mapgrid import same_frame as same_frame  # re-exported
from ehaco_ros.safe_io import frame_id_problem

_PLANAR_TOL = 1e-4  # max |x|, |y| of a unit quaternion still taken as a pure yaw


# --- quaternions and poses -------------------------------------------------------


def quaternion_from_yaw(yaw: float) -> Quaternion:
    """The unit quaternion of a rotation about z.

    Parameters
    ----------
    yaw : float
        Radians.

    Returns
    -------
    geometry_msgs.msg.Quaternion
        (0, 0, sin(yaw / 2), cos(yaw / 2)).
    """
    return Quaternion(x=0.0, y=0.0, z=math.sin(yaw / 2.0), w=math.cos(yaw / 2.0))


def yaw_from_quaternion(q: Quaternion) -> float:
    """The yaw of a quaternion; roll and pitch are ignored.

    Parameters
    ----------
    q : geometry_msgs.msg.Quaternion
        A unit quaternion (see `normalized`).

    Returns
    -------
    float
        Rotation about z in radians, in [-pi, pi].
    """
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def normalized(q: Quaternion, what: str) -> Quaternion:
    """A quaternion scaled to unit length.

    Parameters
    ----------
    q : geometry_msgs.msg.Quaternion
    what : str
        Names the pose in the error message (e.g. "goal").

    Returns
    -------
    geometry_msgs.msg.Quaternion
        Unit length (huge components are scaled without overflow).

    Raises
    ------
    InputError
        If a component is not finite, or every component is below 1e-9 (a zero
        quaternion).
    """
    v = (q.x, q.y, q.z, q.w)
    if not all(math.isfinite(t) for t in v):
        raise InputError(f"{what} orientation is not finite {v}")
    big = max(abs(t) for t in v)
    if big < 1e-9:
        raise InputError(f"{what} orientation is a zero quaternion")
    v = tuple(t / big for t in v)  # scaled first, so huge components cannot overflow
    n = math.sqrt(sum(t * t for t in v))
    return Quaternion(x=v[0] / n, y=v[1] / n, z=v[2] / n, w=v[3] / n)


def pose2d(pose: Pose, frame_id: str, what: str) -> Pose2D:
    """Validate a geometry_msgs/Pose and make it planar.

    Parameters
    ----------
    pose : geometry_msgs.msg.Pose
    frame_id : str
        The frame of the message's header.
    what : str
        Names the pose in error messages (e.g. "goal", "start").

    Returns
    -------
    Pose2D
        x, y in metres (z dropped), the yaw and the normalised orientation.

    Raises
    ------
    InputError
        If the frame id is too long or not printable (`safe_io.frame_id_problem`), the
        position is not finite or the quaternion is not usable (`normalized`).
    """
    problem = frame_id_problem(frame_id, what)
    if problem:
        raise InputError(problem)
    p = pose.position
    if not all(math.isfinite(t) for t in (p.x, p.y, p.z)):
        raise InputError(f"{what} position is not finite ({p.x}, {p.y}, {p.z})")
    q = normalized(pose.orientation, what)
    return Pose2D(float(p.x), float(p.y), yaw_from_quaternion(q), q, frame_id)


# --- maps --------------------------------------------------------------------------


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


# --- paths -------------------------------------------------------------------------


def path_arrays(
    grid: MapGrid, points: np.ndarray, goal_orientation: Quaternion | None
) -> tuple[np.ndarray, np.ndarray]:
    """The poses of a Path as arrays: positions and orientations in the map frame.

    Every pose faces the next one (tangent yaw, in the map frame); the last pose
    carries `goal_orientation` (or the last tangent if None). A one-point path is
    that point with the goal orientation. Zero-length steps reuse the previous yaw
    (the steps before the first non-zero one take its yaw).

    Parameters
    ----------
    grid : MapGrid
        The map; its transform turns cells into metres.
    points : ndarray of float, shape (k, 2)
        (row, col) cell coordinates, cell centres at integers.
    goal_orientation : geometry_msgs.msg.Quaternion or None
        The last pose's orientation.

    Returns
    -------
    xy : ndarray of float64, shape (k, 2)
        (x, y) metres in the map frame.
    quat : ndarray of float64, shape (k, 4)
        (x, y, z, w) of each pose's orientation.
    """
    xy = grid.cells_to_world(points)
    k = len(xy)
    yaws = np.zeros(k)
    if k > 1:
        d = np.diff(xy, axis=0)
        raw = np.arctan2(d[:, 1], d[:, 0])
        moving = np.hypot(d[:, 0], d[:, 1]) > 0
        if moving.any():
            # the yaw of the last moving step at or before each step
            last = np.maximum.accumulate(np.where(moving, np.arange(k - 1), -1))
            last[last < 0] = int(np.argmax(moving))
            yaws[: k - 1] = raw[last]
            yaws[k - 1] = yaws[k - 2]
    quat = np.zeros((k, 4))
    quat[:, 2], quat[:, 3] = np.sin(yaws / 2.0), np.cos(yaws / 2.0)
    if k and goal_orientation is not None:
        q = goal_orientation
        quat[-1] = (float(q.x), float(q.y), float(q.z), float(q.w))
    elif k:
        quat[-1, :2] = 0.0
    return xy, quat


def path_msg(
    grid: MapGrid,
    points: np.ndarray,
    goal_orientation: Quaternion | None,
    stamp,
    pool: list[PoseStamped] | None = None,
) -> Path:
    """Cell-coordinate points (k, 2) -> nav_msgs/Path in the map frame.

    The poses are `path_arrays'`; `path_poses(...).msg(pool)`, see `PathPoses.msg` for
    `pool`.

    Parameters
    ----------
    grid : MapGrid
        The map; its frame is the path's.
    points : ndarray of float, shape (k, 2)
        (row, col) cell coordinates, cell centres at integers (`Route.points` or a grid
        path).
    goal_orientation : geometry_msgs.msg.Quaternion or None
        The last pose's orientation.
    stamp : builtin_interfaces.msg.Time
    pool : list of PoseStamped, optional
        Messages to fill.

    Returns
    -------
    nav_msgs.msg.Path
        k poses at (x, y) metres in the map frame, z 0; empty for k = 0.
    """
    return path_poses(grid, points, goal_orientation, stamp).msg(pool)


@dataclass(frozen=True)
class PathPoses:
    """A nav_msgs/Path as arrays: its header and its poses (`path_arrays`), and, for a
    publisher, the serialized message. The outcome's figures (pose count, length) read
    the arrays; no Python object per pose exists until `msg` builds them.

    Attributes
    ----------
    frame_id : str
    stamp : builtin_interfaces.msg.Time
    xy : ndarray of float64, shape (k, 2)
        The poses' (x, y), metres in the map frame.
    quat : ndarray of float64, shape (k, 4)
        Their orientations (x, y, z, w).
    data : bytes
        The serialized message (`path_cdr`, or rclpy's serializer), or empty.
    """

    frame_id: str
    stamp: object
    xy: np.ndarray
    quat: np.ndarray
    data: bytes = b""

    def msg(self, pool: list[PoseStamped] | None = None) -> Path:
        """The nav_msgs/Path.

        Without `pool` its poses are new messages (`new_poses`). `pool`: PoseStamped
        messages to fill instead (it grows to the longest path), for a caller that sends
        each path before it builds the next; the returned message then shares them, so it
        changes with the next path built from the pool.
        """
        msg = Path()
        msg.header.frame_id = self.frame_id
        msg.header.stamp = self.stamp
        k = len(self.xy)
        if k == 0:
            return msg
        header = msg.header
        if pool is None:
            msg.poses = new_poses(header, self.xy, self.quat)
            return msg
        if len(pool) < k:
            pool.extend(new_poses(header, self.xy[len(pool) : k], self.quat[len(pool) : k]))
        poses = pool[:k]
        # Field by field (no Quaternion or Point per pose): every field is set, so a
        # pooled pose keeps nothing of the path it held before.
        xs, ys = self.xy[:, 0].tolist(), self.xy[:, 1].tolist()
        for ps, x, y, (qx, qy, qz, qw) in zip(poses, xs, ys, self.quat.tolist(), strict=True):
            ps.header = header
            pose = ps.pose
            p, o = pose.position, pose.orientation
            p.x, p.y, p.z = x, y, 0.0
            o.x, o.y, o.z, o.w = qx, qy, qz, qw
        msg.poses = poses
        return msg


def new_poses(header: Header, xy: np.ndarray, quat: np.ndarray) -> list[PoseStamped]:
    """New PoseStamped messages sharing `header`, at `xy` (k, 2) metres, z 0, facing
    `quat` (k, 4) (x, y, z, w).

    The generated constructors take ~13 us a pose (each builds its Header, Pose, Point and
    Quaternion through keyword checks and setters; a large map's path has thousands of
    poses); this writes the fields the constructors write, in their slots, at ~2.5 us.
    `fast_poses` checks once that both give the same messages; where they do not (another
    rosidl), the constructors are used.
    """
    if not fast_poses():
        return constructed_poses(header, xy, quat)
    return _written_poses(header, xy, quat)


def _written_poses(header: Header, xy: np.ndarray, quat: np.ndarray) -> list[PoseStamped]:
    """`new_poses` written into the messages' slots."""
    check = _CHECK_FIELDS
    new_ps, new_pose, new_pt, new_q = (
        PoseStamped.__new__,
        Pose.__new__,
        Point.__new__,
        Quaternion.__new__,
    )
    out = []
    for (x, y), (qx, qy, qz, qw) in zip(xy.tolist(), quat.tolist(), strict=True):
        p = new_pt(Point)
        p._check_fields, p._x, p._y, p._z = check, x, y, 0.0
        o = new_q(Quaternion)
        o._check_fields, o._x, o._y, o._z, o._w = check, qx, qy, qz, qw
        pose = new_pose(Pose)
        pose._check_fields, pose._position, pose._orientation = check, p, o
        ps = new_ps(PoseStamped)
        ps._check_fields, ps._header, ps._pose = check, header, pose
        out.append(ps)
    return out


_CHECK_FIELDS = PoseStamped()._check_fields  # what the constructors set


def constructed_poses(header: Header, xy: np.ndarray, quat: np.ndarray) -> list[PoseStamped]:
    """`new_poses` through the generated constructors (its fallback and its reference)."""
    out = []
    for (x, y), (qx, qy, qz, qw) in zip(xy.tolist(), quat.tolist(), strict=True):
        ps = PoseStamped(header=header)
        ps.pose.position = Point(x=x, y=y, z=0.0)
        ps.pose.orientation = Quaternion(x=qx, y=qy, z=qz, w=qw)
        out.append(ps)
    return out


@functools.cache
def fast_poses() -> bool:
    """Whether `new_poses`' direct writes give what the generated constructors give: the
    messages' slots are the fields' names with a leading underscore (the constructors
    assert as much), and rclpy converts them to the same message."""
    from rclpy.serialization import deserialize_message, serialize_message

    try:
        for cls in (PoseStamped, Pose, Point, Quaternion):
            names = {"_" + f for f in cls.get_fields_and_field_types()}
            if not names <= set(cls.__slots__):
                return False
        header = Header(frame_id="map")
        xy = np.array([[0.5, -1.25], [3.0, 1e-9]])
        quat = np.array([[0.0, 0.0, 0.6, 0.8], [0.1, 0.2, 0.3, 0.9]])
        a, b = Path(header=header), Path(header=header)
        a.poses = _written_poses(header, xy, quat)
        b.poses = constructed_poses(header, xy, quat)
        return a == b and deserialize_message(serialize_message(a), Path) == b
    except (AttributeError, TypeError, AssertionError):
        return False


def path_poses(
    grid: MapGrid,
    points: np.ndarray,
    goal_orientation: Quaternion | None,
    stamp,
    serialized: bool = False,
) -> PathPoses:
    """The Path of cell-coordinate points (k, 2) in the map frame as `PathPoses`.

    Parameters
    ----------
    grid, points, goal_orientation, stamp
        As `path_msg`.
    serialized : bool, optional
        Also serialize it (`path_cdr`) into `data`.

    Returns
    -------
    PathPoses
    """
    xy, quat = path_arrays(grid, points, goal_orientation)
    out = PathPoses(grid.frame_id, stamp, xy, quat)
    return replace(out, data=_cdr(out)) if serialized else out


_CDR_LE = b"\x00\x01\x00\x00"  # the encapsulation of little-endian plain CDR (XCDR1)


def _pad(n: int, align: int) -> int:
    return -n % align


def pose_count(path: Path | PathPoses) -> int:
    """The number of poses of a Path or a PathPoses."""
    return len(path.xy) if isinstance(path, PathPoses) else len(path.poses)


def path_cdr(
    grid: MapGrid, points: np.ndarray, goal_orientation: Quaternion | None, stamp
) -> bytes:
    """The serialized nav_msgs/Path of `path_msg(grid, points, goal_orientation, stamp)`,
    built from arrays: what a publisher sends for it, without a Python object per pose.

    Plain little-endian CDR as ROS 2's middlewares send it: each field aligned to its
    size, counted from after the 4-byte encapsulation header; strings as a uint32
    length with their terminating NUL. Every PoseStamped after the first starts 8-aligned,
    so they share one layout: a (k - 1, record) byte array filled by numpy.
    `path_serializer` checks it against rclpy's own serializer before the node uses it.

    Parameters
    ----------
    grid, points, goal_orientation, stamp
        As `path_msg`.

    Returns
    -------
    bytes
        The message as `rclpy.serialization.serialize_message` writes it (padding
        bytes zero).
    """
    return _cdr(path_poses(grid, points, goal_orientation, stamp))


def _cdr(path: PathPoses) -> bytes:
    """`path_cdr` of a PathPoses."""
    xy, quat, stamp = path.xy, path.quat, path.stamp
    k = len(xy)
    fid = path.frame_id.encode() + b"\x00"
    header = struct.pack("<iII", stamp.sec, stamp.nanosec, len(fid)) + fid  # std_msgs/Header
    head = header + bytes(_pad(len(header), 4)) + struct.pack("<I", k)
    if k == 0:
        return _CDR_LE + head
    doubles = np.zeros((k, 7), dtype="<f8")  # position x, y, z; orientation x, y, z, w
    doubles[:, :2], doubles[:, 3:] = xy, quat
    raw = doubles.view(np.uint8).reshape(k, 56)
    first = header + bytes(_pad(len(head) + len(header), 8))
    rec = len(header) + _pad(len(header), 8) + 56
    rest = np.zeros((k - 1, rec), dtype=np.uint8)
    rest[:, : len(header)] = np.frombuffer(header, dtype=np.uint8)
    rest[:, rec - 56 :] = raw[1:]
    return b"".join((_CDR_LE, head, first, raw[0].tobytes(), rest.tobytes()))


def path_serializer() -> bool:
    """Whether `path_cdr` writes what rclpy's serializer writes for the same Path: as
    many bytes, which rclpy reads back as that Path (a few paths, frame ids of every
    length mod 8; rclpy leaves alignment padding unset, so the bytes themselves may
    differ there). A node that finds it does not serialises its Path messages with
    rclpy instead."""
    from builtin_interfaces.msg import Time
    from rclpy.serialization import deserialize_message, serialize_message

    pts = np.array([[0.0, 0.0], [0.0, 1.0], [1.0, 1.0], [1.0, 1.0], [3.0, 2.5]])
    q = quaternion_from_yaw(0.3)
    for name in ("", "m", "ma", "map", "odom", "world", "base_l", "base_li", "earth_map"):
        g = MapGrid(np.zeros((4, 4), np.int8), 0.05, -1.5, 2.0, 0.2, name)
        for k in (0, 1, 2, 5):
            stamp = Time(sec=-7 + k, nanosec=123456789)
            msg = path_msg(g, pts[:k], q if k % 2 else None, stamp)
            ours = path_cdr(g, pts[:k], q if k % 2 else None, stamp)
            if len(ours) != len(serialize_message(msg)) or deserialize_message(ours, Path) != msg:
                return False
    return True


def empty_path(frame_id: str, stamp) -> Path:
    """A Path with no poses (the answer of a failed make_plan).

    Parameters
    ----------
    frame_id : str
    stamp : builtin_interfaces.msg.Time

    Returns
    -------
    nav_msgs.msg.Path
    """
    msg = Path()
    msg.header.frame_id = frame_id
    msg.header.stamp = stamp
    return msg


def path_length_m(path: Path | PathPoses) -> float:
    """Euclidean length of a Path's poses (x, y only).

    Parameters
    ----------
    path : nav_msgs.msg.Path or PathPoses

    Returns
    -------
    float
        Metres (0 for fewer than two poses).
    """
    if pose_count(path) < 2:
        return 0.0
    if isinstance(path, PathPoses):
        xy = path.xy
    else:
        xy = np.array([(p.pose.position.x, p.pose.position.y) for p in path.poses])
    return float(np.hypot(*np.diff(xy, axis=0).T).sum())
