"""ros/outputs.py: the log lines that name the kernels compiled on first use, after a
plan and after a map's preparation (the band's and the sweep's kernels of a large map
compile on the map worker, not in the next plan)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from ehaco_ros.mapgrid import MapGrid
from ehaco_ros.ros.outputs import NodeOutputs


class Log:
    """A logger that keeps its info lines."""

    def __init__(self) -> None:
        self.lines: list[str] = []

    def info(self, text: str) -> None:
        self.lines.append(text)


class Compiled:
    """A FirstUse whose checks return `batches` in turn, then nothing."""

    def __init__(self, *batches: dict[str, int]) -> None:
        self.batches = list(batches)

    def check(self) -> dict[str, int]:
        return self.batches.pop(0) if self.batches else {}


def node(first_use) -> SimpleNamespace:
    log = Log()
    return SimpleNamespace(_first_use=first_use, get_logger=lambda: log, log=log)


def grid(height: int, width: int) -> MapGrid:
    return MapGrid(np.zeros((height, width), dtype=np.int8), 0.05, 0.0, 0.0, 0.0, "map")


def test_a_map_whose_preparation_compiled_kernels_says_which() -> None:
    n = node(Compiled({"geodesic_band": 2, "geodesic_sweep": 2}))
    NodeOutputs(n).map_installed(grid(20, 30), "map")
    assert n.log.lines[0].startswith("map from map: 30x20 cells"), n.log.lines
    assert n.log.lines[1] == (
        "map from map: its preparation compiled on first use (not in numba's cache for "
        "this configuration or CPU): geodesic_band (2), geodesic_sweep (2)"
    )
    # the next map compiled nothing: one line
    NodeOutputs(n).map_installed(grid(20, 30), "map")
    assert len(n.log.lines) == 3, n.log.lines


def test_no_first_use_check_before_the_warm_up_ends() -> None:
    n = node(None)
    NodeOutputs(n).map_installed(grid(2, 3), "map")
    assert len(n.log.lines) == 1, n.log.lines
