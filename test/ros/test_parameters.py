"""ehaco_ros.ros.parameters: the node's ROS parameter descriptors come from the one
parameter table (ehaco_ros.settings), with its descriptions, ranges and choices, and the
table's checks refuse what the descriptors' closed ranges let through. No DDS."""

from __future__ import annotations

import dataclasses

import pytest
from rcl_interfaces.msg import ParameterDescriptor

from ehaco_ros.core import ColonyParams, ParamError
from ehaco_ros.ros import parameters
from ehaco_ros.ros.parameters import PARAMETERS, SPECS, Settings, descriptor
from ehaco_ros.settings import NODE_PARAMETERS, default_values


def test_the_module_exports_the_settings_table():
    from ehaco_ros import settings

    assert parameters.PARAMETERS is settings.PARAMETERS
    assert parameters.SPECS is settings.SPECS
    assert parameters.Settings is settings.Settings
    assert set(parameters.__all__) <= set(dir(parameters))


def test_every_parameter_has_one_spec_and_a_descriptor_of_its_name():
    names = [s.name for s in PARAMETERS]
    assert len(names) == len(set(names)) == len(SPECS)
    assert {f.name for f in dataclasses.fields(ColonyParams)} <= set(names)
    for s in PARAMETERS:
        d = descriptor(s)
        assert isinstance(d, ParameterDescriptor)
        assert d.name == s.name
        assert d.read_only == s.read_only
        assert d.description.startswith(s.description)


def test_read_only_parameters_are_those_read_once_at_start():
    read_only = {s.name for s in PARAMETERS if descriptor(s).read_only}
    assert read_only == {"autostart", "robot_pose_topic", "robot_pose_transient_local"}


@pytest.mark.parametrize("spec", PARAMETERS, ids=lambda s: s.name)
def test_descriptor_carries_the_range_or_choices(spec):
    d = descriptor(spec)
    is_int = isinstance(spec.default, int) and not isinstance(spec.default, bool)
    if spec.choices:
        assert d.additional_constraints == "one of: " + ", ".join(spec.choices)
        assert not d.floating_point_range and not d.integer_range
    elif spec.lo is not None and isinstance(spec.default, float):
        (r,) = d.floating_point_range
        assert (r.from_value, r.to_value, r.step) == (spec.lo, spec.hi, 0.0)
        assert not d.integer_range
    elif spec.lo is not None and is_int:
        (r,) = d.integer_range
        assert (r.from_value, r.to_value, r.step) == (int(spec.lo), int(spec.hi), 1)
        assert not d.floating_point_range
    else:
        assert not d.floating_point_range and not d.integer_range
        assert d.additional_constraints == ""


def test_an_open_range_end_is_named_in_the_description():
    for name, text in [("rho", "[0, 1)"), ("q", "(0, 1e+09]"), ("epsilon", "(0, 1e+09]")]:
        spec = SPECS[name]
        assert spec.lo_open or spec.hi_open
        assert descriptor(spec).description == f"{spec.description}, {text}"
    # a closed range is in the ROS range only, not repeated in the text
    assert descriptor(SPECS["ants"]).description == SPECS["ants"].description


def test_node_parameter_descriptions_are_the_tables():
    assert descriptor(SPECS["robot_radius"]).description == SPECS["robot_radius"].description
    assert "robot radius in m" in SPECS["robot_radius"].description
    for s in NODE_PARAMETERS:
        assert descriptor(s).description


@pytest.mark.parametrize(
    "name, value, words",
    [
        ("rho", 1.0, "must be in [0, 1)"),  # inside the ROS range [0, 1]: the open end
        ("q", 0.0, "must be in (0, 1e+09]"),
        ("ants", 0, "must be in [1 .. 100000]"),
        ("ants", 100_001, "must be in [1 .. 100000]"),
        ("robot_radius", -0.1, "must be in [0 .. 100]"),
        ("occupied_threshold", 101, "must be in [1 .. 100]"),
        ("time_budget", float("nan"), "must be in [0 .. 3600]"),
        ("seed", -2, "must be in [-1 .. 2.14748e+09]"),
        ("ants", 2.5, "must be an integer"),
        ("smoothing", 1, "must be true or false"),
        ("algorithm", "dijkstra", "must be one of ehaco, aco, aco-pdg, two-stage"),
        ("map_yaml", 3, "must be a string"),
    ],
)
def test_a_value_outside_the_table_is_refused(name, value, words):
    assert SPECS[name].problem(value) == words


def test_values_at_the_closed_ends_pass():
    for s in PARAMETERS:
        if s.lo is None:
            continue
        is_int = isinstance(s.default, int) and not isinstance(s.default, bool)
        lo, hi = (int(s.lo), int(s.hi)) if is_int else (s.lo, s.hi)
        if not s.lo_open:
            assert s.problem(lo) is None, s.name
        if not s.hi_open:
            assert s.problem(hi) is None, s.name
    assert SPECS["rho"].problem(0.99) is None
    assert SPECS["robot_radius"].problem(1) is None  # an integer is taken for a double


@pytest.mark.parametrize(
    "name, value", [("ants", 0), ("rho", 1.0), ("threads", 257), ("heuristic", "manhattan")]
)
def test_settings_refuse_a_colony_value_out_of_range(name, value):
    values = default_values()
    values[name] = value
    with pytest.raises(ParamError, match=name):
        Settings.from_values(values)


@pytest.mark.parametrize("name", ["robot_radius", "goal_tolerance", "planner_frequency"])
def test_settings_refuse_a_non_finite_node_value(name):
    values = default_values()
    values[name] = float("inf")
    with pytest.raises(ParamError, match=f"{name}=inf: must be finite"):
        Settings.from_values(values)


def test_settings_of_the_default_values():
    s = Settings.from_values(default_values())
    assert s.colony.seed is None  # -1: a new seed per plan
    assert s.mask_options().robot_radius == SPECS["robot_radius"].default
    assert s.memory_budget_mb > 0  # 0 = the default share of the machine's memory
    values = default_values()
    values["seed"] = 7
    values["max_memory_mb"] = 123
    s = Settings.from_values(values)
    assert s.colony.seed == 7 and s.memory_budget_mb == 123
