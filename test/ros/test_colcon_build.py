"""`colcon build` of the package into a temporary workspace, and the installed executable.

This is what `ros2 run ehaco_ros planner` starts: lib/ehaco_ros/planner under the
install prefix, found through the ament resource index.
"""

from __future__ import annotations

import os
import subprocess
import sys
import sysconfig
import time
from pathlib import Path

import numpy as np
import pytest

from ehaco_lab.testing.colcon import build_workspace, colcon
from ehaco_lab.testing.dds import Probe, map_queries, pose, start_planner
from ehaco_lab.testing.geometry import MsgMap, node_masks, segment_clear


@pytest.fixture(scope="module")
def workspace(tmp_path_factory) -> Path:
    ws = tmp_path_factory.mktemp("colcon_ws")
    r, seconds = build_workspace(ws)
    assert r.returncode == 0, f"colcon build failed:\n{r.stdout}\n{r.stderr}"
    (ws / "build.seconds").write_text(f"{seconds:.1f}\n")
    return ws


def _site_packages(install: Path) -> Path:
    ver = sysconfig.get_python_version()
    return install / "lib" / f"python{ver}" / "site-packages"


def test_colcon_build_installs_the_executable_and_resource_marker(workspace):
    install = workspace / "install"
    exe = install / "lib" / "ehaco_ros" / "planner"
    assert exe.is_file() and os.access(exe, os.X_OK)
    assert "'console_scripts', 'planner'" in exe.read_text()
    (entry_points,) = _site_packages(install).glob("ehaco_ros-*/entry_points.txt")
    assert "planner = ehaco_ros.ros.node:main" in entry_points.read_text()
    index = install / "share" / "ament_index" / "resource_index" / "packages"
    assert (index / "ehaco_ros").is_file()
    assert (install / "share" / "ehaco_ros" / "package.xml").is_file()
    assert (install / "share" / "ehaco_ros" / "config" / "planner.yaml").is_file()
    assert (install / "share" / "ehaco_ros" / "config" / "ehaco.rviz").is_file()
    assert (install / "share" / "ehaco_ros" / "config" / "maps" / "turtlebot3_world.yaml").is_file()
    assert (_site_packages(install) / "ehaco_ros" / "ros" / "node.py").is_file()


def test_colcon_build_fills_numbas_cache_beside_the_installed_files(workspace):
    core = _site_packages(workspace / "install") / "ehaco_ros" / "core"
    # module file names beside their __pycache__: walk.walk_ants-123.py311.nbi -> "walk",
    # field/__pycache__/band.geodesic_band-... -> "field/band"
    index = {
        str(p.parent.parent.relative_to(core) / p.name.split(".")[0]).removeprefix("./")
        for p in core.glob("**/__pycache__/*.nbi")
    }
    assert {"walk", "settle", "field/band", "field/fill", "moves"} <= index, sorted(index)
    logs = "".join(p.read_text() for p in (workspace / "log").rglob("*.log"))
    assert "numba kernels for algorithm ehaco" in logs


def test_colcon_builds_only_the_planner_and_installs_no_lab_code(workspace):
    """lab/ (its own pyproject.toml) is in the source tree beside the package: colcon finds
    only ehaco_ros (lab/COLCON_IGNORE keeps it out of any colcon crawl), and the package
    installs none of the lab's modules."""
    src = workspace / "src"
    assert (src / "ehaco_ros" / "lab" / "pyproject.toml").is_file()  # it was there to find
    assert (src / "ehaco_ros" / "lab" / "COLCON_IGNORE").is_file()
    listed = subprocess.run(
        [*colcon(), "list", "--names-only", "--base-paths", str(src)],
        cwd=workspace,
        capture_output=True,
        text=True,
        check=True,
    ).stdout.split()
    assert listed == ["ehaco_ros"]
    assert "Summary: 1 package finished" in (workspace / "build.out").read_text()
    install = workspace / "install"
    site = _site_packages(install)
    assert sorted(p.name for p in site.iterdir() if p.is_dir() and "egg" not in p.name) == [
        "ehaco_ros"
    ]
    installed = {p.relative_to(site / "ehaco_ros").as_posix() for p in site.rglob("*.py")}
    assert "cli.py" in installed and "ros/node.py" in installed
    assert not {p for p in installed if p.split("/")[0] in ("bench", "testing", "oracle.py")}
    assert not list(install.rglob("ehaco_lab*"))


def test_installed_executable_runs_with_map_yaml_from_the_install(workspace):
    install = workspace / "install"
    env = dict(os.environ)
    # what `source install/setup.bash` adds for this package
    env["PYTHONPATH"] = os.pathsep.join(
        [str(_site_packages(install))] + ([env["PYTHONPATH"]] if env.get("PYTHONPATH") else [])
    )
    env["AMENT_PREFIX_PATH"] = str(install)
    where = subprocess.run(
        [sys.executable, "-c", "import ehaco_ros; print(ehaco_ros.__file__)"],
        env=env,
        cwd=workspace,
        capture_output=True,
        text=True,
        check=True,
    ).stdout.strip()
    assert where.startswith(str(install)), f"ehaco_ros imported from {where}"
    env.pop("NUMBA_CACHE_DIR", None)  # the cache the build filled, beside the installed files
    share = install / "share" / "ehaco_ros"
    t = time.monotonic()
    p = start_planner(
        "--params-file",
        str(share / "config" / "planner.yaml"),
        "-p",
        f"map_yaml:={share / 'config' / 'maps' / 'turtlebot3_world.yaml'}",
        cmd=[str(install / "lib" / "ehaco_ros" / "planner")],
        env=env,
    )
    try:
        probe = Probe()
        try:
            m = probe.wait(lambda: [s.msg for s in probe.maps if s.t >= t], what="the map")[-1]
            assert (m.info.width, m.info.height) == (384, 384)
            assert m.info.resolution == pytest.approx(0.05)
            assert (m.info.origin.position.x, m.info.origin.position.y) == (-10.0, -10.0)
            data = np.array(m.data, dtype=np.int8)
            assert set(np.unique(data)) <= {-1, 0, 100} and (data == 0).any()
            # the build filled numba's cache: the warm-up loaded every kernel
            line = p.wait_line("specialisations compiled", 10)
            assert " 0 specialisations compiled here" in line, line
            # the installed node plans: a make_plan answer on that map, checked with the
            # independent geometry (robot_radius 0.1 m, smoothing: the shipped values)
            yaml_path = share / "config" / "maps" / "turtlebot3_world.yaml"
            _grid, _free, pairs = map_queries(yaml_path, 1, 5, 0.1, 2.0)
            mm = MsgMap.from_msg(m)
            (s_cell, g_cell) = pairs[0]
            path = probe.plan_service(pose(*mm.centre(g_cell)), pose(*mm.centre(s_cell)), 0.0)
            assert len(path.poses) >= 2, "the installed node found no path"
            _raw, free, _src = node_masks(mm.values, mm.resolution, robot_radius=0.1)
            pts = [mm.point(q.pose.position.x, q.pose.position.y) for q in path.poses]
            cells = [mm.cell(q.pose.position.x, q.pose.position.y) for q in path.poses]
            assert cells[0] == tuple(s_cell) and cells[-1] == tuple(g_cell)
            for a, b in zip(pts[:-1], pts[1:], strict=True):
                assert segment_clear(free, a, b), f"a segment {a}->{b} touches a blocked cell"
        finally:
            probe.close()
        assert p.alive()
    finally:
        rc = p.stop()
    assert rc == 0, p.output()
