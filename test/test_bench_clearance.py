"""Exp. 11 (`python -m ehaco_lab clearance`): the quick form writes its rows, meets
the costmap target on the hand-made room, and the clearance metrics give known answers
on hand-made grids."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from ehaco_lab.experiments import EXPERIMENTS, main
from ehaco_lab.experiments.clearance import (
    QUICK_WEIGHTS,
    ObstacleIndex,
    clearance,
    far_pairs,
    free_width,
    obstacle_mask,
    path_clearance,
    path_samples,
    room_grid,
    wide_space,
)

PNG = b"\x89PNG\r\n\x1a\n"
RES = 0.05  # m/cell in the hand-made grids


@pytest.fixture(scope="module")
def quick(tmp_path_factory) -> tuple[Path, dict]:
    out = tmp_path_factory.mktemp("clearance")
    assert main(["clearance", "--quick", "--out", str(out), "--no-progress"]) == 0
    return out, json.loads((out / "results" / "clearance.json").read_text())


def _row(doc: dict, name: str, weight: float) -> dict:
    rows = [r for r in doc["rows"] if r["map"] == name and r["weight"] == weight]
    assert len(rows) == 1, (name, weight)
    return rows[0]


def test_registered():
    assert EXPERIMENTS["clearance"][0] == "clearance:exp_clearance"


def test_quick_rows_for_every_map_and_weight(quick):
    out, doc = quick
    assert doc["experiment"] == "clearance" and doc["quick"] is True
    assert doc["maps"] == ["room", "turtlebot3_world"]
    assert doc["settings"]["weights"] == list(QUICK_WEIGHTS)
    for name in doc["maps"]:
        for w in QUICK_WEIGHTS:
            r = _row(doc, name, w)
            assert r["samples"] > 100
            assert 0.8 < r["length_ratio"] < 2.0
            assert 0.0 < r["min_clearance_m"] <= r["mean_clearance_m"]
            assert 0.0 <= r["share_ge_target"] <= 1.0
            assert r["time_s"] > 0 and r["stop_reason"]
        assert _row(doc, name, 0.0)["time_ratio"] == pytest.approx(1.0)
    agg = {(a["map"], a["weight"]) for a in doc["summary"]}
    assert agg == {(m, w) for m in doc["maps"] for w in QUICK_WEIGHTS}
    lines = (out / "results" / "clearance.csv").read_text().splitlines()
    assert len(lines) == 1 + len(doc["rows"])
    for fig in doc["figures"]:
        data = (out / "figures" / fig).read_bytes()
        assert fig.startswith("clearance") and data[:8] == PNG and len(data) > 5000
    md = (out / "RESULTS.md").read_text()
    assert "## 11. Clearance" in md
    assert "python -m ehaco_lab clearance --quick" in md
    for fig in doc["figures"]:
        assert f"](figures/{fig})" in md


def test_quick_room_meets_the_target_at_the_default_weight(quick):
    _out, doc = quick
    w0, w2 = _row(doc, "room", 0.0), _row(doc, "room", 2.0)
    assert w2["min_clearance_wide_m"] >= 0.30
    assert w2["length_ratio"] <= 1.15
    # the target's motivation: without the cost the path grazes the shelf corner with space to spare
    assert w0["min_clearance_m"] < 0.2 < w2["min_clearance_m"]
    assert w0["min_clearance_m"] < w2["min_clearance_m"]
    # the smoothed (any-angle) path may undercut the 8-connected grid optimum
    assert w0["length_ratio"] < 1.0
    assert w2["share_ge_target"] == pytest.approx(1.0)
    room = [a for a in doc["summary"] if a["map"] == "room" and a["weight"] == 2.0][0]
    assert room["target_met"] is True


# --------------------------------------------------------------------------- metrics


def test_clearance_to_a_wall_square():
    obs = np.zeros((10, 10), dtype=bool)
    obs[0, :] = True
    # 3 cells centre to centre = 2.5 cells to the wall cell's square = 0.125 m
    assert clearance(np.array([[3.0, 5.0]]), obs, RES) == pytest.approx([0.125])
    # off-centre points: distance to the face, not to a centre
    assert clearance(np.array([[0.75, 2.3]]), obs, RES) == pytest.approx([0.0125])
    # inside the obstacle square: 0
    assert clearance(np.array([[0.2, 4.0]]), obs, RES) == pytest.approx([0.0])


def test_clearance_to_a_single_cell_is_to_its_corner():
    obs = np.zeros((9, 9), dtype=bool)
    obs[4, 4] = True
    # (7, 7): 3 cells each way from the centre, 2.5 from the corner (4.5, 4.5)
    d = clearance(np.array([[7.0, 7.0], [4.0, 8.0]]), obs, RES)
    assert d == pytest.approx([2.5 * math.sqrt(2) * RES, 3.5 * RES])
    idx = ObstacleIndex(obs, RES)
    dist, near = idx.nearest(np.array([[7.0, 7.0]]))
    assert dist[0] == pytest.approx(2.5 * math.sqrt(2))
    assert near[0] == pytest.approx([4.5, 4.5])


def test_clearance_matches_brute_force():
    rng = np.random.default_rng(3)
    obs = rng.random((40, 50)) < 0.08
    pts = rng.uniform(-0.5, 49.5, size=(400, 2)) * [40 / 50, 1.0]
    centres = np.argwhere(obs).astype(float)
    o = np.clip(pts[:, None, :], centres - 0.5, centres + 0.5)
    brute = np.hypot(*(pts[:, None, :] - o).transpose(2, 0, 1)).min(axis=1) * RES
    assert clearance(pts, ObstacleIndex(obs, RES)) == pytest.approx(brute, abs=1e-12)


def test_obstacle_mask_counts_occupied_and_unknown():
    values = np.array([[0, 64, 65, 100, -1]])
    assert obstacle_mask(values).tolist() == [[False, False, True, True, True]]


def _corridor(cells: int, length: int = 60) -> np.ndarray:
    """Walls at rows 0 and cells + 1, `cells` free rows between them."""
    obs = np.zeros((cells + 2, length), dtype=bool)
    obs[0, :] = obs[-1, :] = True
    return obs


@pytest.mark.parametrize(
    ("cells", "wide"), [(20, False), (22, False), (23, True), (24, True), (30, True)]
)
def test_wide_space_in_a_corridor(cells, wide):
    # 20 cells = 1.0 m, 22 = 1.1 m, 24 = exactly 1.2 m, 30 = 1.5 m; wherever across it;
    # 23 = 1.15 m counts: within the documented slack of a cell's diagonal
    obs = _corridor(cells)
    pts = np.array([[1.0, 30.0], [cells / 2 + 0.3, 30.0], [float(cells), 12.0]])
    assert wide_space(pts, obs, RES).tolist() == [wide] * 3


def test_wide_space_a_pillar_narrows_the_space_beside_it():
    # a wall at row 0 (face at row 0.5) and a pillar in front of it: (3, 30) lies between
    # them, (3, 50) is beside the pillar, where a 1.2 m disc fits between wall and border
    obs = np.zeros((60, 60), dtype=bool)
    obs[0, :] = True
    obs[26:31, 28:33] = True  # pillar face at row 25.5: 25 cells = 1.25 m from the wall
    pts = np.array([[3.0, 30.0], [3.0, 50.0]])
    assert wide_space(pts, obs, RES).tolist() == [True, True]
    obs[16:31, 28:33] = True  # now from row 15.5: 15 cells = 0.75 m from the wall
    assert wide_space(pts, obs, RES).tolist() == [False, True]


def test_wide_space_no_obstacle_on_obstacle_and_the_map_border():
    assert wide_space(np.array([[20.0, 20.0]]), np.zeros((40, 40), bool), RES).tolist() == [True]
    # a 1.2 m disc does not fit in a 1 m x 1 m map with no obstacle at all
    assert wide_space(np.array([[10.0, 10.0]]), np.zeros((20, 20), bool), RES).tolist() == [False]
    obs = _corridor(30)
    # on the wall face: inside a disc that touches the wall, so wide (and clearance 0)
    assert wide_space(np.array([[0.5, 30.0]]), obs, RES).tolist() == [True]
    # deep inside the wall, more than a disc's reach from any free centre
    thick = np.zeros((60, 60), dtype=bool)
    thick[:20, :] = True
    assert wide_space(np.array([[5.0, 30.0]]), thick, RES).tolist() == [False]


def test_wide_space_sees_a_gap_between_corners():
    # a block below (rows 0..39, cols 0..39) and one above-right (rows 50.., cols 40..):
    # the gap between the lower block's top-right corner and the upper block's
    # bottom-left corner is ~10 cells (0.5 m) on the diagonal, whichever way it is crossed
    obs = np.zeros((100, 100), dtype=bool)
    obs[:40, :40] = True
    obs[50:, 40:] = True
    p = np.array([41.0, 38.0])
    assert free_width(p, obs, RES) == pytest.approx(0.51, abs=0.02)
    assert wide_space(p[None], obs, RES).tolist() == [False]
    # far from the corners, on the lower block's top face, the space above is wide
    assert wide_space(np.array([[41.0, 10.0]]), obs, RES).tolist() == [True]
    # across a 20-cell (1.0 m) corridor, wherever in it
    corridor = np.zeros((80, 80), dtype=bool)
    corridor[:, 49] = corridor[:, 70] = True  # columns 50..69 free
    for col in (51.0, 60.0, 68.5):
        assert free_width(np.array([40.0, col]), corridor, RES) == pytest.approx(1.0, abs=0.01)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_wide_space_matches_a_brute_force_opening(seed):
    # every point inside a free disc of radius 12 cells, found by brute force over a
    # 0.25-cell lattice of centres (finer than wide_space's), is wide; and every wide
    # point is within the stated tolerance of such a disc
    from scipy.spatial import cKDTree

    rng = np.random.default_rng(seed)
    obs = rng.random((80, 80)) < 0.004
    obs[:, 0] = True
    pts = rng.uniform(0, 79, size=(300, 2))
    got = wide_space(pts, obs, RES)
    idx = ObstacleIndex(obs, RES)
    g = np.arange(-0.5, 79.5 + 1e-9, 0.25)
    lat = np.stack(np.meshgrid(g, g, indexing="ij"), axis=-1).reshape(-1, 2)
    edge = np.minimum.reduce([lat[:, 0] + 0.5, 79.5 - lat[:, 0], lat[:, 1] + 0.5, 79.5 - lat[:, 1]])
    clear = np.minimum(idx.nearest(lat)[0], edge)
    exact = cKDTree(lat[clear >= 12.0]).query(pts)[0] <= 12.0
    loose = cKDTree(lat[clear >= 11.29]).query(pts)[0] <= 12.71  # half a diagonal
    assert exact.any() and not exact.all()  # the map has both kinds of point
    assert not (exact & ~got).any()  # a true disc is never missed
    assert not (got & ~loose).any()  # and nothing far from one counts


def test_path_samples_trim_and_spacing():
    line = np.array([[0.0, 0.0], [0.0, 100.0]])  # 100 cells = 5 m at 0.05 m/cell
    s = path_samples(line, RES)
    steps = np.hypot(*np.diff(s, axis=0).T)
    assert steps.max() <= 0.25 + 1e-9
    assert s[0] == pytest.approx([0.0, 10.0]) and s[-1] == pytest.approx([0.0, 90.0])
    assert len(path_samples(np.array([[0.0, 0.0], [0.0, 19.0]]), RES)) == 0  # < 1 m


def test_path_clearance_of_a_straight_path_along_a_wall():
    obs = np.zeros((40, 120), dtype=bool)
    obs[0, :] = True
    path = np.array([[7.0, 10.0], [7.0, 110.0]])  # 6.5 cells = 0.325 m from the wall face
    m = path_clearance(path, obs, RES)
    assert m["min"] == pytest.approx(0.325) and m["mean"] == pytest.approx(0.325)
    assert m["share_ok"] == 1.0 and m["share_wide"] == 1.0
    assert m["min_wide"] == pytest.approx(0.325)


def test_room_and_pairs():
    g = room_grid()
    assert g.shape == (102, 202) and g.resolution == RES
    free = g.values == 0
    # the shelf (x 4..6, y 1.5..2) is occupied at its centre, the room free around it
    assert not free[g.world_to_cell(5.0, 1.75)] and free[g.world_to_cell(5.0, 1.2)]
    pairs = far_pairs(free, 3, seed=1)
    assert len(pairs) == 3
    for s, t in pairs:
        assert free[s] and free[t] and math.dist(s, t) >= 0.4 * 200
    assert pairs == far_pairs(free, 3, seed=1)


def test_the_clearance_sweep_script_reports_each_setting_and_the_references():
    import subprocess
    import sys

    root = Path(__file__).resolve().parents[1]
    r = subprocess.run(
        [
            sys.executable,
            str(root / "benchmarks" / "clearance_sweep.py"),
            "--maps",
            "room",
            "--weights",
            "0",
            "2",
            "--inflation",
            "0.55",
            "--scaling",
            "3",
        ],
        capture_output=True,
        text=True,
        timeout=600,
        cwd=root,
    )
    assert r.returncode == 0, r.stdout + r.stderr
    out = r.stdout
    # cost_weight 0 is the shortest path, which grazes the shelf; the default keeps away
    assert "w 0, inflation 0.55, scaling 3: target met on 0/2" in out
    assert "w 2, inflation 0.55, scaling 3: target met on 2/2" in out
    assert out.count("miss room ") == 2
    assert "centre band: target met on 2/2" in out and "safe band: target met on 2/2" in out
