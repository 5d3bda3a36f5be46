"""Every message <-> grid conversion of the node, plus message validation.

The map model and its conventions (row 0 = the origin row, cell centres, the one
pair of cell <-> world transforms) are `ehaco_ros.mapgrid.MapGrid`'s; messages are
converted to and from it here, with no flip between a message and the core.

Float points (r, c) in *cell coordinates* are cell centres at integer values,
as in ehaco_ros.core.smoothing. Every validator returns or raises one-line reasons
(`InputError`).

Its parts: `poses` (quaternions, Pose -> `Pose2D`), `grids` (OccupancyGrid <->
`MapGrid`, the pheromone map) and `paths` (points -> Path poses, messages and their
serialized form). Every public name is importable from here.
"""

from ehaco_ros.mapgrid import Pose2D, frame_problem, same_frame
from ehaco_ros.ros.convert.grids import (
    check_map_size,
    grid_from_image,
    grid_from_msg,
    grid_to_msg,
    pheromone_msg,
    pheromone_values,
)
from ehaco_ros.ros.convert.paths import (
    PathPoses,
    constructed_poses,
    empty_path,
    fast_poses,
    new_poses,
    path_arrays,
    path_cdr,
    path_length_m,
    path_msg,
    path_poses,
    path_serializer,
    pose_count,
)
from ehaco_ros.ros.convert.poses import normalized, pose2d, quaternion_from_yaw, yaw_from_quaternion

__all__ = [
    "PathPoses",
    "Pose2D",
    "check_map_size",
    "constructed_poses",
    "empty_path",
    "fast_poses",
    "frame_problem",
    "grid_from_image",
    "grid_from_msg",
    "grid_to_msg",
    "new_poses",
    "normalized",
    "path_arrays",
    "path_cdr",
    "path_length_m",
    "path_msg",
    "path_poses",
    "path_serializer",
    "pheromone_msg",
    "pheromone_values",
    "pose2d",
    "pose_count",
    "quaternion_from_yaw",
    "same_frame",
    "yaw_from_quaternion",
]
