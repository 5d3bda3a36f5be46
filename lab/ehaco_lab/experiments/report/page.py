"""The page the sections write into and the formatting they share."""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any

GEODESIC_NOTE = (
    "*EH-ACO (geodesic)* is not the paper's algorithm: EH-ACO with the d(g, target) of eq "
    "(8)/(9) replaced by the exact shortest-path distance around obstacles and epsilon "
    "0.05 (`ColonyParams.geodesic()`, the ROS node's default), same seeds as the other rows; "
    "every row labelled *EH-ACO (paper, Euclidean)* uses the paper's Euclidean d."
)


class Page:
    """The RESULTS.md being written: where it goes (figure and file links are relative to
    it) and the summary lines the sections add, one per claim or figure checked."""

    def __init__(self, out: Path, md: Path) -> None:
        self.out = out
        self.md = md
        self.summary: list[str] = []

    def rel(self, path: Path) -> str:
        """`path` as a link relative to the page."""
        return Path(os.path.relpath(path, self.md.parent)).as_posix()

    def fig(self, name: str) -> str:
        """The image OUT/figures/`name`."""
        rel = os.path.relpath(self.out / "figures" / name, self.md.parent)
        return f"![{name}]({Path(rel).as_posix()})"


def number(x: Any, nd: int = 3, pct: bool = False) -> str:
    """A number with `nd` decimals (ints as they are, `pct` adds " %"); None/inf -> '–'."""
    if x is None:
        return "–"
    if isinstance(x, (int, float)) and not math.isfinite(x):
        return "–"
    if isinstance(x, int) and not isinstance(x, bool):
        return str(x)
    s = f"{x:.{nd}f}"
    return s + (" %" if pct else "")


def lookup(d: dict | None, *keys: str) -> Any:
    """d[k0][k1]...; None as soon as a level is missing."""
    for k in keys:
        if d is None:
            return None
        d = d.get(k)
    return d


def table(header: list[str], rows: list[list[Any]]) -> str:
    """A markdown table."""
    out = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(out)


def reduction(before: float | None, after: float | None) -> float | None:
    """How much `after` is below `before`, in percent of `before` (None if either is)."""
    if before is None or after is None or not before:
        return None
    return 100.0 * (before - after) / before


def verdict(ok: bool | None) -> str:
    """The bold verdict of a stated test: agrees / disagrees (n/a when it cannot be told)."""
    return "n/a" if ok is None else ("**agrees**" if ok else "**disagrees**")
