"""A new parameter is one line of the table: a ColonyParams field declared with `param`,
or a Spec in `settings.NODE_PARAMETERS`, reaches the node's descriptors, config/
planner.yaml, docs/NODE.md's table, the parameters-file check, the Settings snapshot and
(where its front ends say) the file CLI, with nothing else written. A node parameter read
at run time also needs its typed Settings field; the last test keeps the two in step.
No DDS."""

from __future__ import annotations

import argparse
import dataclasses
from dataclasses import dataclass

import pytest

from ehaco_ros import cli, settings
from ehaco_ros.core import ColonyParams, InputError
from ehaco_ros.core.params import check_value, kind_of, param
from ehaco_ros.pipeline import MaskOptions
from ehaco_ros.ros.parameters import descriptor
from ehaco_ros.settings import Settings, Spec
from test.nondefault import NON_DEFAULT


@dataclass(frozen=True)
class WithKnob(ColonyParams):
    """ColonyParams with one more field: the one line a new colony parameter is."""

    new_knob: float = param(0.25, "a new knob of the colony", lo=0.0, hi=2.0)


def use_table(monkeypatch: pytest.MonkeyPatch, node: tuple[Spec, ...]) -> None:
    """Rebuild the derived tables as the import does, with `node` as the node's own."""
    monkeypatch.setattr(settings, "NODE_PARAMETERS", node)
    monkeypatch.setattr(cli, "NODE_PARAMETERS", node)
    table = settings.parameters()
    specs = {s.name: s for s in table}
    monkeypatch.setattr(settings, "PARAMETERS", table)
    monkeypatch.setattr(settings, "SPECS", specs)
    monkeypatch.setattr(cli, "SPECS", specs)


def plan_help(capsys: pytest.CaptureFixture) -> str:
    with pytest.raises(SystemExit):
        cli.build_parser().parse_args(["plan", "--help"])
    return " ".join(capsys.readouterr().out.split())


def plan_args(*extra: str) -> argparse.Namespace:
    return cli.build_parser().parse_args(
        ["plan", "m.map", "--start", "0,0", "--goal", "1,1", *extra]
    )


def params_file(tmp_path, name: str, value: object) -> str:
    path = tmp_path / "p.yaml"
    path.write_text(f"/**:\n  ros__parameters:\n    {name}: {value}\n")
    return str(path)


def test_a_new_colony_parameter_is_one_field_line(monkeypatch, capsys, tmp_path):
    monkeypatch.setattr(settings, "ColonyParams", WithKnob)
    monkeypatch.setattr(cli, "ColonyParams", WithKnob)
    use_table(monkeypatch, settings.NODE_PARAMETERS)
    spec = settings.SPECS["new_knob"]
    assert spec.colony and spec.default == 0.25 and (spec.lo, spec.hi) == (0.0, 2.0)
    # the node declares descriptor(s) for every s of PARAMETERS
    assert settings.PARAMETERS[-1] is spec
    (r,) = descriptor(spec).floating_point_range
    assert (r.from_value, r.to_value) == (0.0, 2.0)
    assert descriptor(spec).description == "a new knob of the colony"
    assert "    # a new knob of the colony [0 .. 2]\n    new_knob: 0.25\n" in settings.planner_yaml(
        ""
    )
    row = "| `new_knob` | double | `0.25` | 0 .. 2 | a new knob of the colony |"
    assert row in settings.parameters_table()
    assert settings.read_params_file(params_file(tmp_path, "new_knob", 0.5)) == {"new_knob": 0.5}
    with pytest.raises(InputError, match=r"new_knob=3.0 must be in \[0 \.\. 2\]"):
        settings.read_params_file(params_file(tmp_path, "new_knob", 3.0))
    values = {**settings.default_values(), "new_knob": 1.5}
    assert Settings.from_values(values).colony.new_knob == 1.5
    # the CLI's colony options come from the fields
    assert "--new-knob NEW_KNOB a new knob of the colony (default 0.25; [0, 2])" in plan_help(
        capsys
    )
    assert plan_args("--new-knob", "0.5").new_knob == 0.5


def test_a_new_node_parameter_is_one_spec_line(monkeypatch, capsys, tmp_path):
    new = Spec("new_clearance", 0.3, "m: a new start-up knob", 0.0, 5.0, read_only=True, cli=True)
    use_table(monkeypatch, (*settings.NODE_PARAMETERS, new))
    assert settings.SPECS["new_clearance"] is new and not new.colony
    d = descriptor(new)
    assert d.read_only and d.description == "m: a new start-up knob"
    assert (
        "    # m: a new start-up knob [0 .. 5]\n    new_clearance: 0.3\n"
        in settings.planner_yaml("")
    )
    assert "| `new_clearance` | double | `0.3` | 0 .. 5 |" in settings.parameters_table()
    assert settings.read_params_file(params_file(tmp_path, "new_clearance", 1)) == {
        "new_clearance": 1
    }
    with pytest.raises(InputError, match="new_clearance=.* must be a number"):
        settings.read_params_file(params_file(tmp_path, "new_clearance", "wide"))
    # read once at start, so no Settings field: the snapshot builds without one
    Settings.from_values(settings.default_values())
    # cli=True: an option of the CLI, the node's default (the core has none), range-checked
    assert cli.cli_node_defaults()["new_clearance"] == 0.3
    assert "--new-clearance C m: a new start-up knob (default 0.3; [0 .. 5])" in plan_help(capsys)
    assert cli.mask_options(plan_args("--new-clearance", "0.7")) == MaskOptions()
    with pytest.raises(InputError, match=r"--new-clearance 9.0 must be in \[0 \.\. 5\]"):
        cli.mask_options(plan_args("--new-clearance", "9"))


def test_a_run_time_node_parameter_without_a_settings_field_is_refused(monkeypatch):
    new = Spec("new_period", 1.0, "s: a new run-time knob", 0.0, 10.0)
    use_table(monkeypatch, (*settings.NODE_PARAMETERS, new))
    with pytest.raises(TypeError, match="new_period"):
        Settings.from_values(settings.default_values())


def test_settings_fields_are_the_run_time_node_parameters_with_their_types():
    fields = {f.name: f.type for f in dataclasses.fields(Settings) if f.name != "colony"}
    own = [s for s in settings.NODE_PARAMETERS if not s.read_only]
    assert fields == {s.name: type(s.default).__name__ for s in own}


def test_mask_options_take_each_field_from_the_settings_field_of_its_name():
    s = Settings.from_values({**settings.default_values(), **NON_DEFAULT})
    got = dataclasses.asdict(s.mask_options())
    want = {k: NON_DEFAULT[k] for k in got if k != "costmap"}
    assert got == {**want, "costmap": NON_DEFAULT["map_is_costmap"]}
    assert got != dataclasses.asdict(Settings.from_values(settings.default_values()).mask_options())


def test_the_table_and_colony_params_refuse_a_wrong_type_in_the_same_words():
    wrong = {"bool": 1, "int": 0.5, "float": "x"}
    checked = 0
    for f in ColonyParams.fields_info():
        kind = kind_of(f)
        if kind in wrong:
            why = check_value(f, wrong[kind])
            assert why and settings.SPECS[f.name].problem(wrong[kind]) == why, f.name
            checked += 1
    assert checked >= 20
