"""`plan --params-file` reads every key the CLI takes from the file, and options given on
the command line override it.

The files hold values that differ from the node's defaults (and, where a key has one,
from the CLI's own), and the map is built so that each map and robot key changes the
answer: the planned cost is checked against an independent reference of the node's masks
and cost (ehaco_lab.testing.geometry) and scipy's optimum, and the test first shows that
putting any one key back to the CLI's default would change that reference.
"""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
import yaml
from PIL import Image

from ehaco_lab.oracle import optimal_cost
from ehaco_lab.testing.geometry import nav2_cost, node_masks, reachable_from, segment_clear
from ehaco_ros import cli
from ehaco_ros.core import ColonyParams
from ehaco_ros.settings import SPECS
from test.nondefault import NON_DEFAULT

RES = 0.1
START, GOAL = (15, 5), (15, 35)  # (row, col); the goal cell is an obstacle

#: the CLI's defaults of the node's map and robot keys (cli.cli_node_defaults(), written out)
CLI_DEFAULTS = {
    "occupied_threshold": 65,
    "allow_unknown": False,
    "inflate_unknown": False,
    "robot_radius": 0.0,
    "inflation_radius": 0.55,
    "cost_scaling_factor": 3.0,
    "goal_tolerance": 0.0,
}


def occupancy() -> np.ndarray:
    """30 x 40 cells, row 0 the origin row: a wall at column 20 with three gaps, a soft
    one (value 50, blocked from threshold 50 down), an unknown one and an open one, an
    unknown blob beside the open route and the goal cell blocked."""
    v = np.zeros((30, 40), dtype=np.int8)
    v[:, 20] = 100
    v[1:10, 20] = -1  # unknown gap
    v[13:18, 20] = 50  # soft gap
    v[25:30, 20] = 0  # open gap
    v[21:24, 9:12] = -1  # unknown blob near the open route
    v[GOAL] = 100
    return v


def write_map(tmp_path) -> str:
    v = occupancy()
    img = np.where(v < 0, 255, v).astype(np.uint8)[::-1]  # raw mode: the pixel is the value
    Image.fromarray(img, mode="L").save(tmp_path / "m.pgm")
    meta = {
        "image": "m.pgm",
        "mode": "raw",
        "resolution": RES,
        "origin": [0.0, 0.0, 0.0],
        "negate": 0,
        "occupied_thresh": 0.65,
        "free_thresh": 0.25,
    }
    (tmp_path / "m.yaml").write_text(yaml.safe_dump(meta))
    return str(tmp_path / "m.yaml")


def write_params(tmp_path, name: str, values: dict) -> str:
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump({"/**": {"ros__parameters": values}}))
    return str(path)


def world(cell) -> str:
    return f"{(cell[1] + 0.5) * RES},{(cell[0] + 0.5) * RES}"


def reference(s: dict) -> tuple[float, ...]:
    """The optimal costs (cells, sorted) to each cell the goal may be planned to under the
    map and robot keys `s` and its `cost_weight` (the goal cell is blocked: the nearest
    reachable free cells within goal_tolerance), from the independent masks and cost; ()
    without a plan."""
    v = occupancy()
    _raw, free, sources = node_masks(
        v, RES, s["occupied_threshold"], s["allow_unknown"], s["inflate_unknown"], s["robot_radius"]
    )
    assert free[START], "the start is outside the inflation (no start escape here)"
    cost = nav2_cost(
        v,
        sources,
        RES,
        s["occupied_threshold"],
        s["robot_radius"],
        s["inflation_radius"],
        s["cost_scaling_factor"],
    )
    cells = np.argwhere(reachable_from(free, START, False))
    d = np.hypot(*(cells - GOAL).T)
    ok = d <= s["goal_tolerance"] / RES + 1e-9
    if not ok.any():
        return ()
    near = cells[ok & np.isclose(d, d[ok].min())]
    w = s["cost_weight"]
    return tuple(sorted(optimal_cost(free, START, tuple(c), False, cost, w) for c in near))


def differ(a: tuple[float, ...], b: tuple[float, ...]) -> bool:
    return len(a) != len(b) or not np.allclose(a, b, rtol=1e-9)


def plan_json(capsys, *args: str) -> tuple[int, dict]:
    rc = cli.main(["plan", *args, "--json"])
    out = capsys.readouterr().out
    return rc, json.loads(out) if out.strip() else {}


#: every colony key, each value unlike the node's default, and smoothing off
COLONY_FILE = {
    **{f.name: NON_DEFAULT[f.name] for f in dataclasses.fields(ColonyParams)},
    "smoothing": NON_DEFAULT["smoothing"],
}


def test_every_colony_key_comes_from_the_file(tmp_path, capsys):
    for k, v in COLONY_FILE.items():
        # with a file the CLI starts from the node's defaults: each value differs from them
        assert SPECS[k].default != v, f"{k}: the file's value is the node's default"
    m = write_map(tmp_path)
    f = write_params(tmp_path, "colony", COLONY_FILE)
    rc, doc = plan_json(
        capsys, m, "--start", world(START), "--goal", world((15, 30)), "--params-file", f
    )
    assert rc in (0, 1), doc
    got = doc["params"]
    for k, v in COLONY_FILE.items():
        if k != "smoothing":
            assert got[k] == v, f"{k}: {got[k]!r}, the file says {v!r}"
    assert doc["smoothed"] is False  # the node's default is true


def geometry_file(**over) -> dict:
    """Map and robot keys unlike the CLI's defaults, and a certified colony (its cost is
    then the optimum)."""
    values = {
        "occupied_threshold": 45,
        "allow_unknown": False,
        "inflate_unknown": True,
        "robot_radius": 0.25,
        "inflation_radius": 0.8,
        "cost_scaling_factor": 1.5,
        "goal_tolerance": 0.4,
        "heuristic": "geodesic",
        "stop_at_optimum": True,
        "cost_weight": 3.0,
        "time_budget": 0.0,
        "seed": 3,
        "smoothing": True,
    }
    values.update(over)
    return values


@pytest.mark.parametrize("unknown", ["inflated", "free"])
def test_the_map_and_robot_keys_come_from_the_file(tmp_path, capsys, unknown):
    over = {"allow_unknown": True, "inflate_unknown": False} if unknown == "free" else {}
    s = geometry_file(**over)
    want = reference(s)
    assert want
    # each key the file sets changes the reference when put back to the CLI's default
    for k, default in CLI_DEFAULTS.items():
        if s[k] != default:
            assert differ(reference({**s, k: default}), want), f"{k} changes nothing"
    m = write_map(tmp_path)
    f = write_params(tmp_path, "geometry", s)
    rc, doc = plan_json(
        capsys, m, "--start", world(START), "--goal", world(GOAL), "--params-file", f
    )
    assert rc == 0 and doc["stop_reason"] == "optimal", doc.get("stop_reason")
    check_plan(doc, s)
    assert doc["smoothed"] is True and doc["final_cost"] <= doc["cost"] * (1 + 1e-9)


def check_plan(doc: dict, s: dict) -> None:
    """The CLI's answer is the reference optimum to a nearest reachable free cell."""
    v = occupancy()
    _raw, free, sources = node_masks(
        v, RES, s["occupied_threshold"], s["allow_unknown"], s["inflate_unknown"], s["robot_radius"]
    )
    col, row = doc["planned_goal_cell"]
    target = (row, col)
    reach = reachable_from(free, START, False)
    cells = np.argwhere(reach)
    nearest = np.hypot(*(cells - GOAL).T).min()
    assert reach[target] and math.isclose(math.dist(target, GOAL), nearest)
    assert math.dist(target, GOAL) <= s["goal_tolerance"] / RES + 1e-9
    cost = nav2_cost(
        v,
        sources,
        RES,
        s["occupied_threshold"],
        s["robot_radius"],
        s["inflation_radius"],
        s["cost_scaling_factor"],
    )
    want = optimal_cost(free, START, target, False, cost, s["cost_weight"])
    assert doc["cost"] == pytest.approx(want, rel=1e-6)
    if doc.get("final_path"):
        pts = np.array(doc["final_path"], dtype=float)[:, ::-1]
        for a, b in zip(pts[:-1], pts[1:], strict=True):
            assert segment_clear(free, a, b)


def test_options_override_the_file(tmp_path, capsys):
    s = geometry_file()
    m = write_map(tmp_path)
    f = write_params(tmp_path, "geometry", s)
    given = {
        "occupied_threshold": 60,
        "allow_unknown": True,
        "robot_radius": 0.15,
        "inflation_radius": 0.4,
        "cost_scaling_factor": 4.0,
        "goal_tolerance": 0.6,
        "cost_weight": 1.0,
    }
    args = [m, "--start", world(START), "--goal", world(GOAL), "--params-file", f]
    for k, v in given.items():
        flag = "--" + k.replace("_", "-")
        args += [flag] if v is True else [flag, str(v)]
    args += ["--ants", "4", "--no-smooth"]
    both = {**s, **given}
    assert differ(reference(both), reference(s))
    rc, doc = plan_json(capsys, *args)
    assert rc == 0 and doc["stop_reason"] == "optimal"
    assert doc["params"]["ants"] == 4 and doc["params"]["cost_weight"] == 1.0
    assert doc["params"]["seed"] == 3 and doc["params"]["heuristic"] == "geodesic"  # the file's
    assert doc["smoothed"] is False
    check_plan(doc, both)
