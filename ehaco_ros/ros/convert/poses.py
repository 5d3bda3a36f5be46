"""Quaternions and poses: geometry_msgs/Pose -> `Pose2D` (x, y metres and a yaw in the
header's frame), with the message's validation (one-line `InputError`)."""

from __future__ import annotations

import math

from geometry_msgs.msg import Pose, Quaternion

from ehaco_ros.core.params import InputError
from ehaco_ros.mapgrid import Pose2D
from ehaco_ros.safe_io import frame_id_problem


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
