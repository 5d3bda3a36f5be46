"""Shared test helpers: repo paths and small map builders."""

from __future__ import annotations

import importlib
import pkgutil
from pathlib import Path

import numpy as np
import pytest

import ehaco_lab
import ehaco_ros
from ehaco_ros.warmup import drop_stale_cache

REPO = Path(__file__).resolve().parents[1]
DATA = REPO / "data"

# numba's cache of a kernel does not see edits of the kernels it calls in other files
drop_stale_cache(callers=(Path(ehaco_lab.__file__).parent,))


def _import_first_party() -> None:
    """Import every module of ehaco_ros and ehaco_lab (but their __main__).

    Hypothesis draws some values from the constants of the first-party modules loaded
    in the process, so the examples of a derandomized property test, and the counts the
    counted tests require of them, would depend on which modules the tests collected so
    far imported: one file alone and the whole suite drew different maps. With every
    module loaded first, every run draws the same examples."""
    for package in (ehaco_ros, ehaco_lab):
        for info in pkgutil.walk_packages(package.__path__, package.__name__ + "."):
            if not info.name.endswith(".__main__"):
                importlib.import_module(info.name)


_import_first_party()


def text_grid(text: str) -> np.ndarray:
    """'.'/'#' picture -> bool free mask (row 0 = first line)."""
    rows = [line.strip() for line in text.strip().splitlines()]
    return np.array([[ch == "." for ch in row] for row in rows], dtype=bool)


def classic(name: str) -> np.ndarray:
    """A bundled 0/1 classic grid (0 = free) without depending on the map readers."""
    path = DATA / "classic" / f"{name}.txt"
    if not path.exists():
        pytest.skip(f"{path} not bundled yet")
    lines = [ln.split() for ln in path.read_text().splitlines() if ln.strip()]
    return np.array([[int(v) for v in ln] for ln in lines]) == 0
