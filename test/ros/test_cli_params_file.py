"""The file CLI with `--params-file` plans the node's path: the same poses as the node's
make_plan at the shipped defaults (config/planner.yaml), and one-line errors for bad
parameter files. One planner process of its own (a second planner on the domain would
take the other's map and service calls)."""

from __future__ import annotations

import json

import golden_node
import numpy as np

from ehaco_lab.testing import dds
from ehaco_ros import cli

SEED = 5


WAREHOUSE = dds.REPO / "config" / "maps" / "warehouse.yaml"
PLANNER_YAML = dds.REPO / "config" / "planner.yaml"
# the warehouse's far query (opposite corners, both ways) and two random pairs 40 m apart


def far_queries() -> list[tuple[float, float, float, float]]:
    grid, _free, pairs = dds.map_queries(WAREHOUSE, 2, 3, 0.1, 40.0)
    out = [(13.685, 24.275, -11.995, -24.085), (-11.995, -24.085, 13.685, 24.275)]
    for s, g in pairs:
        (sx, sy), (gx, gy) = grid.cells_to_world(np.array([s, g], dtype=float))
        out.append((float(sx), float(sy), float(gx), float(gy)))
    return out


def test_the_cli_with_the_params_file_gives_the_nodes_path_pose_for_pose(capsys):
    """`plan MAP --params-file config/planner.yaml` is the node's make_plan at its shipped
    defaults (traversal cost, smoothing, certified stop, goal tolerance 0.5 m), given the
    same seed; both with no time budget, so that a slow moment cannot cut either short."""
    proc = dds.start_planner(
        "--params-file",
        str(PLANNER_YAML),
        "-p",
        f"map_yaml:={WAREHOUSE}",
        "-p",
        f"seed:={SEED}",
        "-p",
        "time_budget:=0.0",
    )
    probe = dds.Probe()
    try:
        probe.wait_matched()
        for sx, sy, gx, gy in far_queries():
            path = probe.plan_service(dds.pose(gx, gy, 0.3), dds.pose(sx, sy), 0.5)
            assert path.poses, "the node found a path"
            rc = cli.main(
                [
                    "plan",
                    str(WAREHOUSE),
                    f"--start={sx},{sy}",
                    f"--goal={gx},{gy}",
                    "--params-file",
                    str(PLANNER_YAML),
                    "--seed",
                    str(SEED),
                    "--time-budget",
                    "0",
                    "--json",
                ]
            )
            doc = json.loads(capsys.readouterr().out)
            assert rc == 0 and doc["smoothed"] and doc["stop_reason"] == "optimal"
            world = doc["final_path_world"]
            assert len(world) == len(path.poses) > 100
            for (x, y), p in zip(world, path.poses, strict=True):
                assert abs(x - p.pose.position.x) < 1e-6 and abs(y - p.pose.position.y) < 1e-6
    finally:
        probe.close()
        proc.stop()


def test_params_file_errors_are_one_line_and_exit_2(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    cases = [
        (
            "/**:\n  ros__parameters:\n    robot_radius: 0.2\n    bogus: 1\n    rho2: 3\n",
            "unknown parameters: bogus, rho2",
        ),
        ("/**:\n  ros__parameters:\n    rho: 1.0\n", "rho=1.0 must be in [0, 1)"),
        ("/**:\n  ros__parameters:\n    smoothing: 3\n", "smoothing=3 must be true or false"),
        ("just text\n", "expected one"),
        ("a: [\n", "invalid YAML"),
    ]
    for text, words in cases:
        bad.write_text(text)
        rc = cli.main(
            [
                "plan",
                str(golden_node.MAP),
                "--start",
                "0,0",
                "--goal",
                "1,1",
                "--params-file",
                str(bad),
            ]
        )
        err = capsys.readouterr().err
        assert rc == 2 and words in err and err.count("\n") == 1, err
    rc = cli.main(
        [
            "plan",
            str(golden_node.MAP),
            "--start",
            "0,0",
            "--goal",
            "1,1",
            "--params-file",
            str(tmp_path / "none.yaml"),
        ]
    )
    err = capsys.readouterr().err
    assert rc == 2 and "none.yaml" in err and err.count("\n") == 1
