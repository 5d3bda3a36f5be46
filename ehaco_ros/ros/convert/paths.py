"""Paths: cell-coordinate points (row, col) -> the poses of a nav_msgs/Path in the map
frame, as arrays (`PathPoses`), as messages, or serialized (CDR) without a Python object
per pose."""

from __future__ import annotations

import functools
import struct
from dataclasses import dataclass, replace

import numpy as np
from geometry_msgs.msg import Point, Pose, PoseStamped, Quaternion
from nav_msgs.msg import Path
from std_msgs.msg import Header

from ehaco_ros.mapgrid import MapGrid
from ehaco_ros.ros.convert.poses import quaternion_from_yaw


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

        Parameters
        ----------
        pool : list of PoseStamped, optional
            Messages to fill instead of new ones (`new_poses`); it grows to the longest
            path. For a caller that sends each path before it builds the next: the
            message returned shares them, so it changes with the next path built from it.

        Returns
        -------
        nav_msgs.msg.Path
            The header, and k poses at (x, y) metres in the map frame, z 0.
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
    """New PoseStamped messages sharing `header`, one per row of `xy` and `quat`.

    The generated constructors take ~13 us a pose (each builds its Header, Pose, Point and
    Quaternion through keyword checks and setters; a large map's path has thousands of
    poses); this writes the fields the constructors write, in their slots, at ~2.5 us.
    `fast_poses` checks once that both give the same messages; where they do not (another
    rosidl), the constructors are used.

    Parameters
    ----------
    header : std_msgs.msg.Header
        Shared by every pose.
    xy : ndarray of float64, shape (k, 2)
        (x, y) metres in the header's frame; z is 0.
    quat : ndarray of float64, shape (k, 4)
        Orientations (x, y, z, w).

    Returns
    -------
    list of PoseStamped
        k messages.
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
    """`new_poses` through the generated constructors (its fallback and its reference).

    Parameters
    ----------
    header, xy, quat
        As `new_poses`.

    Returns
    -------
    list of PoseStamped
    """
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
    assert as much), and rclpy converts them to the same message.

    Returns
    -------
    bool
        Checked on the first call, then cached.
    """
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
    """The number of poses of a Path or a PathPoses.

    Parameters
    ----------
    path : nav_msgs.msg.Path or PathPoses

    Returns
    -------
    int
    """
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
    rclpy instead.

    Returns
    -------
    bool
    """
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
