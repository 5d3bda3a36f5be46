"""The node's parameter declarations: ROS descriptors from the one parameter table
(`ehaco_ros.settings`), which also holds the Settings snapshot and the checks."""

from __future__ import annotations

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor

from ehaco_ros.settings import PARAMETERS, SPECS, Settings, Spec, planner_yaml

__all__ = ["PARAMETERS", "SPECS", "Settings", "Spec", "descriptor", "planner_yaml"]


def descriptor(s: Spec) -> ParameterDescriptor:
    """The ROS descriptor of a parameter: its description with the allowed values, and
    its range (closed: an open end is refused by the node's on-set check) or choices.

    Parameters
    ----------
    s : Spec
        A row of the parameter table.

    Returns
    -------
    rcl_interfaces.msg.ParameterDescriptor
    """
    allowed = s.range_text()
    text = f"{s.description}, {allowed}" if allowed and (s.lo_open or s.hi_open) else s.description
    d = ParameterDescriptor(name=s.name, description=text, read_only=s.read_only)
    if s.choices:
        d.additional_constraints = "one of: " + ", ".join(s.choices)
    elif s.lo is not None and isinstance(s.default, float):
        d.floating_point_range = [FloatingPointRange(from_value=s.lo, to_value=s.hi, step=0.0)]
    elif s.lo is not None and isinstance(s.default, int) and not isinstance(s.default, bool):
        d.integer_range = [IntegerRange(from_value=int(s.lo), to_value=int(s.hi), step=1)]
    return d
