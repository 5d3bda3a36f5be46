"""`colcon build` of this checkout's package into a temporary workspace: the CI test of
the build (test/ros/test_colcon_build.py) and `benchmarks/cold_start.py --parts build`."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

from ehaco_lab.testing.dds import REPO

# top-level entries of the repository that are not package source
_SKIP_TOP = {".venv", ".git", "build", "install", "log", "out", "results", "data"}
_SKIP_ANY = {"__pycache__", ".pytest_cache", ".ruff_cache", ".hypothesis"}


def _ignore(folder: str, names: list[str]) -> set[str]:
    skip = {n for n in names if n in _SKIP_ANY or n.endswith((".egg-info", ".nbi", ".nbc"))}
    if Path(folder) == REPO:
        skip |= _SKIP_TOP & set(names)
    return skip


def colcon() -> list[str]:
    """The colcon command: the one beside this Python (the project's .venv), else PATH's."""
    exe = Path(sys.executable).parent / "colcon"
    return [str(exe) if exe.exists() else "colcon"]


def build_env(**extra: str) -> dict[str, str]:
    """This environment without NUMBA_CACHE_DIR (so that the install step fills the cache
    beside the installed files), with `extra` set: `build_workspace`'s default."""
    return {**{k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}, **extra}


def build_workspace(ws: Path, env: dict[str, str] | None = None, timeout: float = 900.0):
    """Copy the package's source into `ws`/src/ehaco_ros and run `colcon build
    --merge-install` there, with `env` (default: this environment without
    NUMBA_CACHE_DIR, so the install step fills the cache beside the installed files).
    Returns (the finished process, wall seconds of the build); build.out in `ws` holds
    its output."""
    shutil.copytree(REPO, ws / "src" / "ehaco_ros", ignore=_ignore)
    cmd = [
        *colcon(),
        "--log-base",
        str(ws / "log"),
        "build",
        "--base-paths",
        str(ws / "src"),
        "--build-base",
        str(ws / "build"),
        "--install-base",
        str(ws / "install"),
        "--merge-install",
        "--event-handlers",
        "console_direct-",
    ]
    if env is None:
        env = build_env()
    t = time.monotonic()
    r = subprocess.run(cmd, cwd=ws, env=env, capture_output=True, text=True, timeout=timeout)
    seconds = time.monotonic() - t
    (ws / "build.out").write_text(r.stdout + r.stderr)
    return r, seconds
