"""Smoke runs of the node demo and the latency benchmark (they must keep working; no timing)."""

from __future__ import annotations

import os
import subprocess
import sys

from ehaco_lab.testing.dds import REPO


def _env() -> dict[str, str]:
    return dict(os.environ)  # this session's ROS_DOMAIN_ID; no planner of ours runs meanwhile


def test_demo_node_script_writes_a_picture(tmp_path):
    out = tmp_path / "demo.png"
    r = subprocess.run(
        [sys.executable, str(REPO / "scripts" / "demo_node.py"), "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=300,
        env=_env(),
        cwd=REPO,
    )
    assert r.returncode == 0, r.stdout + r.stderr
    assert "outcome   Success" in r.stdout and "cost " in r.stdout and "poses " in r.stdout
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_demo_node_script_fails_on_an_unreachable_goal(tmp_path):
    r = subprocess.run(
        [
            sys.executable,
            str(REPO / "scripts" / "demo_node.py"),
            "--out",
            str(tmp_path / "x.png"),
            "--goal",
            "0.0",
            "0.0",
            "0.0",
            "-p",
            "goal_tolerance:=0.0",
        ],
        capture_output=True,
        text=True,
        timeout=300,
        env=_env(),
        cwd=REPO,
    )
    assert r.returncode == 1, r.stdout + r.stderr
    assert "GoalOccupied" in r.stdout
    assert not (tmp_path / "x.png").exists()


def test_node_latency_benchmark_runs(tmp_path):
    r = subprocess.run(
        [
            sys.executable,
            str(REPO / "benchmarks" / "node_latency.py"),
            "--pairs",
            "2",
            "--maps",
            "turtlebot3_world",
        ],
        capture_output=True,
        text=True,
        timeout=300,
        env=_env(),
        cwd=REPO,
    )
    assert r.returncode == 0, r.stdout + r.stderr
    assert "outcomes: 2/2 Success" in r.stdout
    assert "goal -> first path received" in r.stdout and "target final path" in r.stdout
