"""Moving AI benchmark files: ``.map`` grids (`read_movingai_map`) and ``.scen`` scenarios
(`read_scen`), indexed (row, col) with row 0 the first map row; a point (x, y) is
(column, row).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ehaco_ros.core.params import InputError
from ehaco_ros.mapfiles.limits import check_cells, file_limit, one_line, read_text

MOVINGAI_FREE = b".GS"  # passable from normal ground (hog2 terrain classes)
MOVINGAI_BLOCKED = b"@OTW"  # out of bounds, trees, water (W cannot be entered from ground)


def read_movingai_map(path: str | Path, max_cells: int | None = None) -> np.ndarray:
    """Read a Moving AI ``.map`` file into a bool (H, W) free mask, True = traversable.

    Format: ``type <name>``, ``height H``, ``width W`` (either order), ``map``, then H rows of
    exactly W terrain characters. Row 0 of the result is the first map row (y = 0), column x is
    character x, so scenario point (x, y) is cell (row=y, col=x). '.', 'G' and 'S' are free;
    '@', 'O', 'T' and 'W' are blocked (water cannot be entered from normal ground). LF and CRLF
    line endings are both accepted.

    Parameters
    ----------
    path : str or Path
        The ``.map`` file.
    max_cells : int, optional
        Refuse a header declaring more cells (and a file longer than such a map).

    Returns
    -------
    ndarray of bool, shape (H, W)
        True = traversable, indexed (row, col), row 0 the first map row.

    Raises
    ------
    InputError
        If the file is missing or unreadable, or malformed; one line naming the file and
        the problem.
    """
    path = Path(path)
    lines = read_text(path, "map file", file_limit(max_cells, 2)).splitlines()
    where = f"map file {path}"

    def header_line(i: int) -> list[str]:
        if i >= len(lines):
            raise InputError(f"{where}: truncated header (expected type/height/width/map lines)")
        return lines[i].split()

    first = header_line(0)
    if len(first) != 2 or first[0] != "type":
        raise InputError(f"{where}: line 1 must be 'type <name>', got {one_line(lines[0])}")
    dims: dict[str, int] = {}
    i = 1
    while True:
        words = header_line(i)
        if words == ["map"]:
            break
        if len(words) != 2 or words[0] not in ("height", "width") or words[0] in dims:
            raise InputError(
                f"{where}: line {i + 1}: expected 'height H', 'width W' or 'map', "
                f"got {one_line(lines[i])}"
            )
        try:
            value = int(words[1])
        except ValueError:
            value = 0
        if value < 1:
            raise InputError(f"{where}: line {i + 1}: {words[0]} must be a positive integer")
        dims[words[0]] = value
        i += 1
    for key in ("height", "width"):
        if key not in dims:
            raise InputError(f"{where}: header has no '{key}' line")
    h, w = dims["height"], dims["width"]
    check_cells(where, h, w, max_cells)
    rows = lines[i + 1 : i + 1 + h]
    if len(rows) < h:
        raise InputError(f"{where}: has {len(rows)} map rows, header says height {h}")
    if any(line.strip() for line in lines[i + 1 + h :]):
        raise InputError(f"{where}: has more than the {h} map rows the header states")
    allowed = set((MOVINGAI_FREE + MOVINGAI_BLOCKED).decode())
    for r, row in enumerate(rows):
        if len(row) != w:
            raise InputError(f"{where}: map row {r} has {len(row)} characters, header says {w}")
        if not set(row) <= allowed:
            c = next(k for k, ch in enumerate(row) if ch not in allowed)
            raise InputError(
                f"{where}: unknown terrain character {row[c]!r} at row {r}, col {c} "
                f"(expected one of {''.join(sorted(allowed))})"
            )
    grid = np.frombuffer("".join(rows).encode("ascii"), dtype=np.uint8).reshape(h, w)
    return np.isin(grid, np.frombuffer(MOVINGAI_FREE, dtype=np.uint8))


@dataclass(frozen=True)
class Scenario:
    """One Moving AI scenario row (frozen). Points are (x, y) = (column, row), zero-based.

    Attributes
    ----------
    bucket : int
        The scenario's bucket (difficulty group).
    map_name : str
        The map as written in the file; may be a hog2-relative path, match on
        `map_basename`.
    width, height : int
        The map's size in cells.
    start_xy, goal_xy : tuple of int
        (x, y) = (column, row), zero-based; `start_cell` / `goal_cell` are the core's
        (row, col).
    optimal_length : float
        The 8-connected, no-corner-cutting octile optimum in cells, as printed (2 to 8
        decimals depending on the file).
    """

    bucket: int
    map_name: str  # as written in the file; may be a hog2-relative path, match on the basename
    width: int
    height: int
    start_xy: tuple[int, int]
    goal_xy: tuple[int, int]
    optimal_length: float

    @property
    def start_cell(self) -> tuple[int, int]:
        """The start as a core (row, col) cell."""
        return (self.start_xy[1], self.start_xy[0])

    @property
    def goal_cell(self) -> tuple[int, int]:
        """The goal as a core (row, col) cell."""
        return (self.goal_xy[1], self.goal_xy[0])

    @property
    def map_basename(self) -> str:
        """The map's file name without its folders."""
        return self.map_name.replace("\\", "/").rsplit("/", 1)[-1]


def read_scen(path: str | Path) -> list[Scenario]:
    """Read a Moving AI ``.scen`` file.

    Handles the current layout (header ``version 1``, tab-separated columns) and the old one
    (``version 1.0``, space-separated, e.g. bg512 ``AR0011SR.map.scen``). Columns:
    bucket, map, width, height, start_x, start_y, goal_x, goal_y, optimal_length.

    Parameters
    ----------
    path : str or Path
        The ``.scen`` file.

    Returns
    -------
    list of Scenario
        In file order.

    Raises
    ------
    InputError
        If the file is missing or unreadable, or malformed; one line naming the file and
        the problem.
    """
    path = Path(path)
    where = f"scenario file {path}"
    lines = read_text(path, "scenario file").splitlines()
    if not lines or lines[0].split()[:1] != ["version"] or len(lines[0].split()) != 2:
        head = lines[0] if lines else ""
        raise InputError(
            f"{where}: line 1 must be 'version 1' or 'version 1.0', got {one_line(head)}"
        )
    version = lines[0].split()[1]
    if version not in ("1", "1.0"):
        raise InputError(f"{where}: unsupported scenario version {version!r}")
    out: list[Scenario] = []
    for n, line in enumerate(lines[1:], start=2):
        if not line.strip():
            continue
        # Version 1 is tab-separated (map names could hold spaces); 1.0 uses runs of spaces.
        fields = line.split("\t") if version == "1" and "\t" in line else line.split()
        fields = [f.strip() for f in fields]
        if len(fields) != 9:
            raise InputError(f"{where}: line {n} has {len(fields)} columns, expected 9")
        try:
            bucket, width, height, sx, sy, gx, gy = (int(fields[k]) for k in (0, 2, 3, 4, 5, 6, 7))
            length = float(fields[8])
        except ValueError:
            raise InputError(f"{where}: line {n}: bad number in {one_line(line)}") from None
        if width < 1 or height < 1:
            raise InputError(f"{where}: line {n}: width and height must be positive")
        for name, x, y in (("start", sx, sy), ("goal", gx, gy)):
            if not (0 <= x < width and 0 <= y < height):
                raise InputError(
                    f"{where}: line {n}: {name} ({x}, {y}) is outside {width}x{height}"
                )
        if not math.isfinite(length) or length < 0:
            raise InputError(f"{where}: line {n}: optimal length must be a finite number >= 0")
        out.append(Scenario(bucket, fields[1], width, height, (sx, sy), (gx, gy), length))
    return out
