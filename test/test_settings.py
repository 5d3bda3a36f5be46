"""The parameter table (ehaco_ros.settings): the files derived from it do not drift, and
its checks and the parameters-file reader refuse what the node refuses."""

from __future__ import annotations

import pytest

from ehaco_ros.core import InputError
from ehaco_ros.settings import PARAMETERS, SPECS, read_params_file
from scripts import write_parameters


def test_planner_yaml_and_the_node_md_table_are_the_tables():
    for path, text in write_parameters.expected().items():
        assert path.read_text() == text, f"{path.name}: run scripts/write_parameters.py"


def test_the_shipped_params_file_reads_back_as_the_defaults():
    values = read_params_file(write_parameters.YAML)
    assert values == {s.name: s.default for s in PARAMETERS}


@pytest.mark.parametrize(
    "name, value, words",
    [
        ("rho", 1.0, "[0, 1)"),
        ("q", 0.0, "(0, 1e+09]"),
        ("ants", 0, "[1 .. 100000]"),
        ("ants", 2.5, "must be an integer"),
        ("smoothing", 1, "must be true or false"),
        ("heuristic", "manhattan", "one of"),
        ("robot_radius", float("nan"), "must be in"),
        ("planner_frequency", -1.0, "[0 .. 100]"),
    ],
)
def test_a_value_outside_its_declaration_is_refused(name, value, words):
    assert words in SPECS[name].problem(value)


def test_integers_are_taken_for_doubles_and_valid_values_pass():
    assert SPECS["robot_radius"].problem(1) is None
    assert SPECS["rho"].problem(0.0) is None and SPECS["algorithm"].problem("aco") is None


def test_a_params_file_names_each_unknown_key(tmp_path):
    f = tmp_path / "p.yaml"
    f.write_text("ehaco_planner:\n  ros__parameters:\n    zeta: 1\n    alpha: 2.0\n    eta: 0\n")
    with pytest.raises(InputError, match="unknown parameters: eta, zeta"):
        read_params_file(f)
