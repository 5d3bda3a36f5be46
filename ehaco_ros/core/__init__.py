"""The ROS-free planning core: plain functions over numpy arrays (numpy and numba only).

Cells are (row, col) everywhere in the core; row 0 is the first row of the array.
"""

from ehaco_ros.core.colony import CancelToken, nearest_free, plan, reachable, warm
from ehaco_ros.core.params import ColonyParams, ColonyResult, InputError, ParamError

__all__ = [
    "CancelToken",
    "ColonyParams",
    "InputError",
    "ParamError",
    "ColonyResult",
    "nearest_free",
    "plan",
    "reachable",
    "warm",
]
