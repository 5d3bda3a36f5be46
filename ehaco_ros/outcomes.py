"""Planning outcome codes, named and numbered as Nav2's ComputePathToPose error codes.

Nav2 (Jazzy) numbers: NONE 0, UNKNOWN 200, INVALID_PLANNER 201, TF_ERROR 202,
START_OUTSIDE_MAP 203, GOAL_OUTSIDE_MAP 204, START_OCCUPIED 205,
GOAL_OCCUPIED 206, TIMEOUT 207, NO_VALID_PATH 208. The names are Nav2's
exception names. Codes Nav2 does not have are ours, numbered from 250 so they
stay clear of Nav2's 200-209 range.
"""

from __future__ import annotations

import enum


class Outcome(enum.IntEnum):
    """Outcome of one planning request; `.label` is the name published on /diagnostics."""

    NONE = 0  # success
    UNKNOWN = 200
    START_OUTSIDE_MAP = 203
    GOAL_OUTSIDE_MAP = 204
    START_OCCUPIED = 205
    GOAL_OCCUPIED = 206
    TIMEOUT = 207
    NO_VALID_PATH = 208
    # ours
    CANCELLED = 250  # preempted by a newer goal or map, or the node is shutting down
    NO_MAP = 251  # no valid map received yet
    NO_START = 252  # no start pose received yet
    INVALID_GOAL = 253  # malformed goal: non-finite, bad quaternion, wrong frame, bad tolerance
    INVALID_START = 254  # malformed start: non-finite, bad quaternion, wrong frame
    INVALID_MAP = 255  # malformed OccupancyGrid or map_yaml file
    INVALID_PARAMETERS = 256  # the colony refused the parameter set
    INACTIVE = 257  # the lifecycle node is not active: it plans nothing
    BUSY = 258  # the queue of service requests is full: answered at once, not planned

    @property
    def label(self) -> str:
        """The name published on /diagnostics, Nav2's exception name where Nav2 has one."""
        return _LABELS[self]


_LABELS = {
    Outcome.NONE: "Success",
    Outcome.UNKNOWN: "Unknown",
    Outcome.START_OUTSIDE_MAP: "StartOutsideMapBounds",
    Outcome.GOAL_OUTSIDE_MAP: "GoalOutsideMapBounds",
    Outcome.START_OCCUPIED: "StartOccupied",
    Outcome.GOAL_OCCUPIED: "GoalOccupied",
    Outcome.TIMEOUT: "PlannerTimedOut",
    Outcome.NO_VALID_PATH: "NoValidPathCouldBeFound",
    Outcome.CANCELLED: "PlannerCancelled",
    Outcome.NO_MAP: "NoMap",
    Outcome.NO_START: "NoStart",
    Outcome.INVALID_GOAL: "InvalidGoal",
    Outcome.INVALID_START: "InvalidStart",
    Outcome.INVALID_MAP: "InvalidMap",
    Outcome.INVALID_PARAMETERS: "InvalidParameters",
    Outcome.INACTIVE: "PlannerInactive",
    Outcome.BUSY: "PlannerBusy",
}


def from_label(label: str) -> Outcome:
    """The Outcome whose label is `label` (KeyError if none).

    Parameters
    ----------
    label : str
        A label, e.g. "PlannerTimedOut".

    Returns
    -------
    Outcome
        The outcome.

    Raises
    ------
    KeyError
        If no outcome has that label.
    """
    for o, name in _LABELS.items():
        if name == label:
            return o
    raise KeyError(label)
