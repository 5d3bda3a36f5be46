"""The file CLI and the node run one pipeline: the same map_server map, query, robot
radius, seed and parameters give the same path from `plan --json` (`path_world`) and
from the node's make_plan (smoothing off, no time budget)."""

from __future__ import annotations

import json

import golden_node
import pytest

from ehaco_lab.testing import dds
from ehaco_ros import cli

MAP = golden_node.MAP
SEED = 5


@pytest.fixture(scope="module")
def node():
    proc = dds.start_planner(
        "-p",
        f"map_yaml:={MAP}",
        "-p",
        f"seed:={SEED}",
        "-p",
        "time_budget:=0.0",
        "-p",
        "smoothing:=false",
    )
    probe = dds.Probe()
    try:
        probe.wait_matched()
        yield probe
    finally:
        probe.close()
        proc.stop()


@pytest.mark.parametrize(
    "node_params, cli_args",
    [
        # merge_neighbours as the CLI has it: on in its geodesic plans, off (the paper's
        # merge) in its Euclidean ones, where the node's default is still on
        (
            {
                "heuristic": "geodesic",
                "epsilon": 0.05,
                "robot_radius": 0.1,
                "cost_weight": 0.0,
                "merge_neighbours": True,
            },
            ["--heuristic", "geodesic", "--robot-radius", "0.1"],
        ),
        (
            {
                "heuristic": "euclidean",
                "epsilon": 0.5,
                "robot_radius": 0.1,
                "cost_weight": 0.0,
                "merge_neighbours": False,
            },
            ["--heuristic", "euclidean", "--epsilon", "0.5", "--robot-radius", "0.1"],
        ),
        (
            {
                "heuristic": "euclidean",
                "epsilon": 0.5,
                "robot_radius": 0.0,
                "diffusion": False,
                "cost_weight": 0.0,
                "merge_neighbours": False,
            },
            ["--robot-radius", "0", "--no-diffusion"],
        ),
        # the node's shipped traversal cost (its inflation defaults are the CLI's too)
        (
            {
                "heuristic": "geodesic",
                "epsilon": 0.05,
                "robot_radius": 0.1,
                "cost_weight": 2.0,
                "merge_neighbours": True,
            },
            ["--heuristic", "geodesic", "--robot-radius", "0.1", "--cost-weight", "2"],
        ),
        (
            {
                "heuristic": "geodesic",
                "epsilon": 0.05,
                "robot_radius": 0.1,
                "cost_weight": 5.0,
                "merge_neighbours": True,
                "inflation_radius": 0.3,
                "cost_scaling_factor": 10.0,
            },
            [
                "--heuristic",
                "geodesic",
                "--robot-radius",
                "0.1",
                "--cost-weight",
                "5",
                "--inflation-radius",
                "0.3",
                "--cost-scaling-factor",
                "10",
            ],
        ),
    ],
)
def test_cli_and_make_plan_give_the_same_path(node, capsys, node_params, cli_args):
    node.set_ok(**node_params)
    for sx, sy, gx, gy in golden_node._queries(3, SEED, False):
        poses = golden_node.answer(node, [sx, sy, gx, gy], 0.0)
        assert poses, "the node found a path"
        rc = cli.main(
            [
                "plan",
                str(MAP),
                "--start",
                f"{sx},{sy}",
                "--goal",
                f"{gx},{gy}",
                "--seed",
                str(SEED),
                "--json",
                *cli_args,
            ]
        )
        doc = json.loads(capsys.readouterr().out)
        assert rc == 0 and doc["success"]
        world = doc["path_world"]
        assert len(world) == len(poses)
        # the node's last pose is the goal itself; every other pose is a cell centre
        for (x, y), (px, py, _yaw) in zip(world[:-1], poses[:-1], strict=True):
            assert abs(x - px) < 1e-5 and abs(y - py) < 1e-5
