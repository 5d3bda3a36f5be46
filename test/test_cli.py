"""The file CLI: exit codes, one-line errors, JSON contents and the [X, Y] = [col, row] rule."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from ehaco_ros import cli
from ehaco_ros.core.grid import cell_path_length, is_legal_move
from ehaco_ros.core.params import GEODESIC_EPSILON
from ehaco_ros.maps import load_map, read_map_server_yaml, read_scen

REPO = Path(__file__).resolve().parents[1]
DATA = REPO / "data"
MAPS = REPO / "config" / "maps"
LIU = DATA / "classic" / "liu2017_fig13.txt"
FAST = ["--iterations", "4", "--ants", "6", "--seed", "1"]

REQUIRED_KEYS = {
    "success",
    "cost",
    "path",
    "iterations",
    "time_s",
    "lost_ants",
    "history",
    "params",
    "first_success_iteration",
    "stop_reason",
    "visited_cells",
}


def run(*args: str | Path) -> subprocess.CompletedProcess:
    """`python -m ehaco_ros ...` in a fresh interpreter."""
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    return subprocess.run(
        [sys.executable, "-m", "ehaco_ros", *map(str, args)],
        capture_output=True,
        text=True,
        cwd=REPO,
        env=env,
        timeout=300,
    )


def strict_json(text: str) -> dict:
    """Parse exactly one JSON object, refusing NaN/Infinity (not JSON)."""

    def no_constants(name: str) -> None:
        raise AssertionError(f"non-JSON constant {name}")

    assert text.count("\n") == 1 and text.endswith("\n")
    return json.loads(text, parse_constant=no_constants)


def main_json(capsys, *args: str | Path) -> tuple[int, dict]:
    rc = cli.main([str(a) for a in args] + ["--json"])
    out, err = capsys.readouterr()
    assert err == ""
    return rc, strict_json(out)


def assert_one_line_error(stderr: str) -> None:
    assert stderr.startswith("error: ")
    assert stderr.count("\n") == 1 and stderr.endswith("\n")
    assert "Traceback" not in stderr


def assert_valid_xy_path(free: np.ndarray, path: list, start_xy, goal_xy, corner_cut=False):
    """Every [X, Y] = [col, row] cell free and every step one legal move."""
    assert path[0] == list(start_xy) and path[-1] == list(goal_xy)
    cells = [(y, x) for x, y in path]
    h, w = free.shape
    for r, c in cells:
        assert 0 <= r < h and 0 <= c < w and free[r, c]
    for a, b in zip(cells, cells[1:], strict=False):
        assert is_legal_move(free, a, b, corner_cut), (a, b)


# --------------------------------------------------------------------------- success, exit 0


def test_subprocess_json_liu2017():
    proc = run("plan", LIU, "--start", "0,0", "--goal", "19,19", *FAST, "--json")
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""
    doc = strict_json(proc.stdout)
    assert REQUIRED_KEYS <= doc.keys()
    assert doc["success"] is True
    free = load_map(LIU).free
    assert_valid_xy_path(free, doc["path"], (0, 0), (19, 19))
    rows_cols = np.array(doc["path"])[:, ::-1]
    assert doc["cost"] == pytest.approx(cell_path_length(rows_cols))
    assert doc["cost"] >= 30.3848 - 1e-4  # the no-corner-cutting optimum of this map
    assert doc["iterations"] == 4 and len(doc["history"]) == 4
    assert doc["history"][-1] == pytest.approx(doc["cost"])
    assert doc["params"]["seed"] == 1 and doc["params"]["ants"] == 6
    assert doc["params"]["iterations"] == 4
    assert doc["stop_reason"] == "completed"
    assert 0 <= doc["first_success_iteration"] < 4
    assert isinstance(doc["lost_ants"], int) and isinstance(doc["visited_cells"], int)
    assert doc["start_cell"] == [0, 0] and doc["goal_cell"] == [19, 19]
    assert "path_world" not in doc


def test_subprocess_human_summary():
    proc = run("plan", LIU, "--start", "0,0", "--goal", "19,19", *FAST)
    assert proc.returncode == 0, proc.stderr
    assert "path found: cost" in proc.stdout and "seed 1" in proc.stdout
    with pytest.raises(json.JSONDecodeError):
        json.loads(proc.stdout)


def test_path_is_x_col_y_row_on_a_non_square_map(capsys):
    # den312d is 65 wide and 81 high: swapping X and Y would leave the map or hit walls.
    path = DATA / "movingai/game/den312d.map"
    free = load_map(path).free
    assert free.shape == (81, 65)
    scen = next(
        s
        for s in read_scen(path.with_suffix(".map.scen"))
        if s.optimal_length > 20 and s.start_xy[1] > 64
    )
    sx, sy = scen.start_xy
    gx, gy = scen.goal_xy
    rc, doc = main_json(
        capsys, "plan", path, "--start", f"{sx},{sy}", "--goal", f"{gx},{gy}", *FAST
    )
    assert rc == 0 and doc["success"]
    assert_valid_xy_path(free, doc["path"], (sx, sy), (gx, gy))
    assert doc["cost"] >= scen.optimal_length - 1e-4
    assert (doc["width"], doc["height"]) == (65, 81)


def test_in_process_32x32_movingai_scenarios(capsys):
    for name in ("maze/maze-32-32-2", "random/random-32-32-10", "room/room-32-32-4"):
        m = DATA / f"movingai/{name}.map"
        s = read_scen(DATA / f"movingai/{name}-random-1.scen")[0]
        rc, doc = main_json(
            capsys,
            "plan",
            m,
            "--start",
            "{},{}".format(*s.start_xy),
            "--goal",
            "{},{}".format(*s.goal_xy),
            *FAST,
        )
        assert rc == 0 and doc["success"], name
        assert_valid_xy_path(load_map(m).free, doc["path"], s.start_xy, s.goal_xy)
        assert doc["cost"] >= s.optimal_length - 1e-6


def test_switches_reach_colony_params(capsys):
    rc, doc = main_json(
        capsys,
        "plan",
        LIU,
        "--start",
        "0,0",
        "--goal",
        "19,19",
        *FAST,
        "--no-visibility",
        "--no-diffusion",
        "--no-backtracking",
        "--no-merging",
        "--no-geometric",
        "--allow-corner-cutting",
        "--alpha",
        "2",
        "--beta",
        "3",
        "--rho",
        "0.3",
        "--epsilon",
        "0.25",
        "--q",
        "2",
        "--tau0",
        "0.5",
        "--heuristic",
        "octile",
        "--max-steps",
        "500",
        "--time-budget",
        "60",
    )
    p = doc["params"]
    assert (p["enhanced_visibility"], p["diffusion"], p["backtracking"]) == (False, False, False)
    assert (p["merging"], p["geometric"], p["allow_corner_cutting"]) == (False, False, True)
    assert (p["alpha"], p["beta"], p["rho"], p["epsilon"]) == (2.0, 3.0, 0.3, 0.25)
    assert (p["q"], p["tau0"], p["heuristic"], p["max_steps"]) == (2.0, 0.5, "octile", 500)
    assert p["time_budget"] == 60.0
    if rc == 0:
        assert_valid_xy_path(load_map(LIU).free, doc["path"], (0, 0), (19, 19), corner_cut=True)
    else:
        assert rc == 1 and not doc["success"]


def test_defaults_are_colony_params_defaults(capsys):
    rc, doc = main_json(capsys, "plan", LIU, "--start", "0,0", "--goal", "19,19", *FAST)
    assert rc == 0
    expected = cli.ColonyParams(ants=6, iterations=4, seed=1).to_dict()
    assert doc["params"] == expected


@pytest.mark.parametrize(
    "algorithm, alpha, beta, backtracking",
    [("aco", 2.1, 12.0, False), ("aco-pdg", 2.1, 12.0, False), ("two-stage", 4.0, 1.5, False)],
)
def test_algorithm_brings_table4_parameters_and_explicit_options_win(
    capsys, algorithm, alpha, beta, backtracking
):
    base = ("plan", LIU, "--start", "0,0", "--goal", "19,19", *FAST, "--algorithm", algorithm)
    rc, doc = main_json(capsys, *base)
    p = doc["params"]
    assert rc in (0, 1) and p["algorithm"] == algorithm
    assert (p["alpha"], p["beta"], p["backtracking"]) == (alpha, beta, backtracking)
    assert not p["merging"] and not p["diffusion"]
    _, doc = main_json(capsys, *base, "--alpha", "3")
    assert doc["params"]["alpha"] == 3.0 and doc["params"]["beta"] == beta


def test_seed_is_reported_and_reproducible(capsys):
    args = ("plan", LIU, "--start", "0,0", "--goal", "19,19", "--iterations", "3")
    _, first = main_json(capsys, *args)
    seed = first["params"]["seed"]
    assert isinstance(seed, int)
    _, again = main_json(capsys, *args, "--seed", str(seed))
    assert again["path"] == first["path"] and again["history"] == first["history"]


# --------------------------------------------------------------------------- no path, exit 1


def test_unreachable_goal_exits_1(tmp_path, capsys):
    p = tmp_path / "wall.txt"
    p.write_text("0 0 1 0\n0 0 1 0\n0 0 1 0\n")
    rc, doc = main_json(capsys, "plan", p, "--start", "0,0", "--goal", "3,2", *FAST)
    assert rc == 1
    assert doc["success"] is False and doc["cost"] is None and doc["path"] == []
    proc = run("plan", p, "--start", "0,0", "--goal", "3,2", *FAST)
    assert proc.returncode == 1 and "no path found" in proc.stdout and proc.stderr == ""


def test_lost_ants_give_null_history_and_exit_1(capsys):
    # One move per ant cannot reach a goal 19 cells away: every ant is lost.
    rc, doc = main_json(
        capsys, "plan", LIU, "--start", "0,0", "--goal", "19,19", *FAST, "--max-steps", "1"
    )
    assert rc == 1 and doc["success"] is False
    assert doc["history"] == [None] * 4
    assert doc["lost_ants"] == 24 and doc["cost"] is None


# --------------------------------------------------------------------------- bad input, exit 2


@pytest.mark.parametrize(
    "args, fragment",
    [
        (["plan", "nope.map", "--start", "0,0", "--goal", "1,1"], "no such file"),
        (["plan", "data/movingai/game/den312d.map.scen", "--start", "0,0", "--goal", "1,1"], "ext"),
        (["plan", LIU, "--start", "0,0", "--goal", "20,19"], "outside the map (20x20 cells"),
        (["plan", LIU, "--start", "-1,0", "--goal", "19,19"], "outside"),
        (["plan", LIU, "--start", "0,0", "--goal", "2,2"], "in an obstacle"),
        (
            ["plan", LIU, "--start", "0,0", "--goal", "19,19", "--robot-radius", "-1"],
            "--robot-radius",
        ),
        (
            ["plan", LIU, "--start", "0,0", "--goal", "19,19", "--goal-tolerance", "nan"],
            "--goal-tolerance",
        ),
        (
            ["plan", LIU, "--start", "0,0", "--goal", "19,19", "--occupied-threshold", "0"],
            "--occupied-threshold",
        ),
        (["plan", LIU, "--start", "0,0", "--goal", "19,19", "--cost-weight", "-1"], "cost_weight"),
        (["plan", LIU, "--start", "0,0", "--goal", "19,19", "--cost-weight", "x"], "--cost-weight"),
        (
            ["plan", LIU, "--start", "0,0", "--goal", "19,19", "--inflation-radius", "-0.5"],
            "--inflation-radius",
        ),
        (
            ["plan", LIU, "--start", "0,0", "--goal", "19,19", "--cost-scaling-factor", "inf"],
            "--cost-scaling-factor",
        ),
        (["plan", LIU, "--start", "0,0", "--goal", "19,19", "--rho", "1.5"], "rho"),
        (["plan", LIU, "--start", "0,0", "--goal", "19,19", "--ants", "0"], "ants"),
        (["plan", LIU, "--start", "0,0", "--goal", "19,19", "--ants", "x"], "--ants"),
        (["plan", LIU, "--start", "0,0", "--goal", "19,19", "--algorithm", "x"], "--algorithm"),
        (["plan", LIU, "--start", "0,0", "--goal", "19,19", "--heuristic", "x"], "--heuristic"),
        (["plan", LIU, "--start", "0,0", "--goal", "19,19", "--threads", "-1"], "threads"),
        (["plan", LIU, "--start", "0,0", "--goal", "19,19", "--threads", "300"], "threads"),
        (["plan", LIU, "--start", "0,0", "--goal", "19,19", "--threads", "two"], "--threads"),
        (["plan", LIU, "--start", "0", "--goal", "19,19"], "--start must be X,Y"),
        (["plan", LIU, "--start", "0,0", "--goal", "a,b"], "--goal must be X,Y"),
        (["plan", LIU, "--start", "0,0,0", "--goal", "19,19"], "--start must be X,Y"),
        (["plan", LIU, "--start", "nan,0", "--goal", "19,19"], "finite"),
        (["plan", LIU, "--start", "0.5,0", "--goal", "19,19"], "whole cell numbers"),
        (["plan", LIU, "--goal", "19,19"], "--start"),
        (["plan", LIU, "--start", "0,0", "--goal", "19,19", "--bogus"], "--bogus"),
        (["plan", MAPS / "tb3_sandbox.yaml", "--start", "50,0", "--goal", "0,0"], "outside"),
        (["plan", MAPS / "tb3_sandbox.yaml", "--start", "8,8", "--goal", "0,0"], "unknown"),
        ([], "required"),
    ],
)
def test_bad_input_exits_2_with_one_line(args, fragment, capsys):
    rc = cli.main([str(a) for a in args])
    out, err = capsys.readouterr()
    assert rc == 2 and out == ""
    assert_one_line_error(err)
    assert fragment in err


def test_bad_input_subprocess_has_no_traceback(tmp_path):
    bad = tmp_path / "bad.map"
    bad.write_text("type octile\nheight 3\nwidth 2\nmap\n..\n")
    for args in (
        ["plan", bad, "--start", "0,0", "--goal", "1,0"],
        ["plan", LIU, "--start", "0;0", "--goal", "19,19"],
        ["plan", LIU, "--start", "0,0", "--goal", "19,19", "--iterations", "-3"],
        ["plan", LIU, "--start", "0,0", "--goal", "19,19", "--ants", "1.5"],
    ):
        proc = run(*args)
        assert proc.returncode == 2, args
        assert proc.stdout == ""
        assert_one_line_error(proc.stderr)
    assert str(bad) in run("plan", bad, "--start", "0,0", "--goal", "1,0").stderr


def test_help_exits_0(capsys):
    assert cli.main(["plan", "--help"]) == 0
    assert "--no-visibility" in capsys.readouterr().out


# --------------------------------------------------------------------------- YAML maps, metres


def test_yaml_map_metres_subprocess():
    yaml_path = MAPS / "tb3_sandbox.yaml"
    # Negative values right after --start must not be taken for options.
    proc = run("plan", yaml_path, "--start", "-2,-0.5", "--goal", "1.8,0.5", *FAST, "--json")
    assert proc.returncode == 0, proc.stderr
    doc = strict_json(proc.stdout)
    m = load_map(yaml_path)
    assert doc["start"] == [-2.0, -0.5] and doc["goal"] == [1.8, 0.5]
    assert len(doc["path_world"]) == len(doc["path"])
    ox, oy, _ = m.origin
    res = m.resolution
    for (col, row), (x, y) in zip(doc["path"], doc["path_world"], strict=True):
        # cells are (col, row) of the OccupancyGrid order: row 0 is the origin row
        assert x == pytest.approx(ox + (col + 0.5) * res)
        assert y == pytest.approx(oy + (row + 0.5) * res)
    start_xy = doc["path"][0]
    assert_valid_xy_path(m.free, doc["path"], start_xy, doc["path"][-1])
    # The start cell is the one containing (-2, -0.5): its centre is within half a cell.
    sx, sy = doc["path_world"][0]
    gx, gy = doc["path_world"][-1]
    half = res / 2 + 1e-9  # -2.0 lies on a cell edge
    assert abs(sx + 2.0) <= half and abs(sy + 0.5) <= half
    assert abs(gx - 1.8) <= half and abs(gy - 0.5) <= half
    assert doc["cost_m"] == pytest.approx(doc["cost"] * res)
    assert doc["cost"] == pytest.approx(doc["length"])  # no traversal cost by default
    assert doc["length_m"] == pytest.approx(doc["length"] * res)
    assert doc["resolution"] == res and doc["origin"] == [-10.0, -10.0, 0.0]


def test_cost_weight_plans_a_dearer_but_clearer_path(capsys):
    """--cost-weight: the weighted cost is reported next to the geometric length, and it is
    at least the length; with the weight, the path stays farther from obstacles."""
    from scipy.ndimage import distance_transform_edt

    m = load_map(MAPS / "turtlebot3_world.yaml")
    args = [
        "plan",
        str(MAPS / "turtlebot3_world.yaml"),
        "--start",
        "-1.9,-0.5",
        "--goal",
        "1.8,0.5",
        "--heuristic",
        "geodesic",
        "--robot-radius",
        "0.1",
        "--seed",
        "3",
        "--json",
    ]
    docs = {}
    for w in ("0", "5"):
        assert cli.main([*args, "--cost-weight", w]) == 0
        docs[w] = json.loads(capsys.readouterr().out)
    assert docs["0"]["cost"] == pytest.approx(docs["0"]["length"])
    assert docs["5"]["cost"] > docs["5"]["length"] >= docs["0"]["length"] - 1e-9
    d = distance_transform_edt(m.grid.free_mask())
    clear = {w: min(d[r, c] for c, r in doc["path"][3:-3]) for w, doc in docs.items()}
    assert clear["5"] > clear["0"]


def test_yaml_allow_unknown(tmp_path, capsys):
    # A 6x6 map: free row at the top, unknown everywhere else (value 205 -> p = .196 > .196).
    from PIL import Image

    px = np.full((6, 6), 205, dtype=np.uint8)
    px[0] = 255
    Image.fromarray(px).save(tmp_path / "u.pgm")
    (tmp_path / "u.yaml").write_text(
        "image: u.pgm\nresolution: 1.0\norigin: [0, 0, 0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.196\n"
    )
    assert (read_map_server_yaml(tmp_path / "u.yaml").occupancy[1:] == -1).all()
    args = ["plan", tmp_path / "u.yaml", "--start", "0.5,5.5", "--goal", "5.5,0.5", *FAST]
    assert cli.main([str(a) for a in args]) == 2  # goal is in the unknown part
    assert "unknown" in capsys.readouterr().err
    rc, doc = main_json(capsys, *args, "--allow-unknown")
    # (col, row) with row 0 the origin (bottom) row: the start (0.5, 5.5) is in the top row
    assert rc == 0 and doc["path"][0] == [0, 5] and doc["path"][-1] == [5, 0]


# --------------------------------------------------------------------------- --png


def test_png_is_written(tmp_path):
    out = tmp_path / "liu.png"
    proc = run("plan", LIU, "--start", "0,0", "--goal", "19,19", *FAST, "--png", out)
    assert proc.returncode == 0, proc.stderr
    data = out.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000
    from PIL import Image

    with Image.open(out) as img:
        assert min(img.size) > 300


def test_png_for_yaml_and_for_no_path(tmp_path, capsys):
    out = tmp_path / "tb3.png"
    rc, _ = main_json(
        capsys,
        "plan",
        MAPS / "tb3_sandbox.yaml",
        "--start",
        "-2,-0.5",
        "--goal",
        "1.8,0.5",
        *FAST,
        "--png",
        out,
    )
    assert rc == 0 and out.stat().st_size > 10_000
    wall = tmp_path / "wall.txt"
    wall.write_text("0 1 0\n0 1 0\n")
    out2 = tmp_path / "none.png"
    assert cli.main(["plan", str(wall), "--start", "0,0", "--goal", "2,1", "--png", str(out2)]) == 1
    assert out2.stat().st_size > 1000


def test_png_unwritable_is_exit_2(tmp_path, capsys):
    target = tmp_path / "no" / "such" / "dir" / "x.png"
    rc = cli.main(
        ["plan", str(LIU), "--start", "0,0", "--goal", "19,19", *FAST, "--png", str(target)]
    )
    assert rc == 2
    assert_one_line_error(capsys.readouterr().err)


def test_png_without_matplotlib_is_exit_2(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "matplotlib", None)  # makes `import matplotlib` fail
    out = tmp_path / "x.png"
    rc = cli.main(["plan", str(LIU), "--start", "0,0", "--goal", "19,19", *FAST, "--png", str(out)])
    _, err = capsys.readouterr()
    assert rc == 2 and "matplotlib" in err and not out.exists()
    assert_one_line_error(err)


# --------------------------------------------------------------------------- bench (moved)


def test_bench_says_the_experiments_are_the_labs(capsys):
    assert cli.main(["bench", "liu", "--quick"]) == 2
    out, err = capsys.readouterr()
    assert out == "" and "python -m ehaco_lab EXPERIMENT" in err
    assert_one_line_error(err)


def test_geodesic_heuristic_and_threads_reach_the_colony(capsys):
    rc, doc = main_json(
        capsys,
        "plan",
        LIU,
        "--start",
        "0,0",
        "--goal",
        "19,19",
        "--seed",
        "3",
        "--heuristic",
        "geodesic",
        "--threads",
        "2",
    )
    assert rc == 0 and doc["success"] is True
    assert doc["params"]["heuristic"] == "geodesic" and doc["params"]["threads"] == 2
    assert doc["params"]["epsilon"] == GEODESIC_EPSILON  # geodesic's own epsilon unless given
    # ... and the certified stop with the wider merge (cli.GEODESIC_PLAN_DEFAULTS)
    assert doc["params"]["stop_at_optimum"] is True and doc["params"]["merge_neighbours"] is True
    rc, doc = main_json(
        capsys,
        "plan",
        LIU,
        "--start",
        "0,0",
        "--goal",
        "19,19",
        "--seed",
        "3",
        "--heuristic",
        "geodesic",
        "--epsilon",
        "0.3",
        "--no-merge-neighbours",
    )
    assert rc == 0 and doc["params"]["epsilon"] == 0.3
    assert doc["params"]["merge_neighbours"] is False and doc["params"]["stop_at_optimum"]


def _valid_non_default(f) -> tuple[list[str], object]:
    """CLI words setting field f to a valid value other than its default, and the value."""
    from ehaco_ros.core.params import kind_of

    m, kind, flag = f.metadata, kind_of(f), cli.colony_flag(f)
    if kind == "bool":
        return [flag], not f.default
    if m["choices"]:
        v = next(c for c in reversed(m["choices"]) if c != f.default)
        return [flag, v], v
    if kind in ("int", "int?"):
        v = 42 if m["lo"] is None else int(m["lo"]) + 2
        return [flag, str(v)], v
    v = 0.3 if m["lo"] is None else m["lo"] + 0.3
    return [flag, repr(v)], v


def test_every_colony_field_has_a_cli_option_from_its_declaration():
    from ehaco_ros.core import ColonyParams

    parser = cli.build_parser()
    for f in ColonyParams.fields_info():
        words, value = _valid_non_default(f)
        args = parser.parse_args(["plan", "m.map", "--start", "0,0", "--goal", "1,1", *words])
        assert getattr(cli._colony_params(args), f.name) == value, f.name


@pytest.mark.parametrize(
    "flag, value",
    [
        ("--rho", "1"),
        ("--q", "0"),
        ("--ants", "100001"),
        ("--time-budget", "4000"),
        ("--pdg-gamma", "-1"),
    ],
)
def test_values_outside_the_declared_range_exit_2(flag, value, capsys):
    rc = cli.main(["plan", str(LIU), "--start", "0,0", "--goal", "19,19", f"{flag}={value}"])
    err = capsys.readouterr().err
    assert rc == 2 and "must be in" in err and flag[2:].replace("-", "_") in err
    assert_one_line_error(err)


def test_geodesic_plans_stop_at_the_proven_optimum_unless_told_not_to(capsys):
    from ehaco_lab.oracle import optimal_cost

    free = load_map(LIU).free
    opt = optimal_cost(free, (0, 0), (19, 19))
    words = ["plan", LIU, "--start", "0,0", "--goal", "19,19", "--seed", "3"]
    rc, doc = main_json(capsys, *words, "--heuristic", "geodesic")
    assert rc == 0 and doc["params"]["stop_at_optimum"] is True
    assert doc["stop_reason"] == "optimal" and doc["iterations"] < 50
    assert doc["cost"] == pytest.approx(opt, rel=1e-9)
    assert doc["lower_bound"] == pytest.approx(opt, rel=1e-6) and 0 <= doc["gap"] < 1e-6
    rc, doc = main_json(capsys, *words, "--heuristic", "geodesic", "--no-stop-at-optimum")
    assert rc == 0 and doc["stop_reason"] == "completed" and doc["iterations"] == 50
    rc, doc = main_json(capsys, *words)  # the paper's Euclidean mode: every iteration
    assert doc["params"]["stop_at_optimum"] is False and doc["iterations"] == 50
    assert doc["lower_bound"] == pytest.approx(19 * 2**0.5) and doc["gap"] > 0


def test_lower_bound_in_metres_for_yaml_maps(capsys):
    words = ["--start=-2,-0.5", "--goal", "1.5,0.5", "--heuristic", "geodesic", "--seed", "1"]
    rc, doc = main_json(capsys, "plan", MAPS / "turtlebot3_world.yaml", *words)
    assert rc == 0 and doc["stop_reason"] == "optimal"
    assert doc["lower_bound_m"] == pytest.approx(doc["lower_bound"] * doc["resolution"])


@pytest.mark.parametrize("words", [["--stop-at-optimum=yes"], ["--no-stop-at-optimum=1"]])
def test_a_value_for_the_stop_switch_exits_2(words, capsys):
    rc = cli.main(["plan", str(LIU), "--start", "0,0", "--goal", "19,19", *words])
    err = capsys.readouterr().err
    assert rc == 2 and "stop-at-optimum" in err
    assert_one_line_error(err)
