"""Map files, ROS-free (numpy, Pillow and PyYAML only): `load_map` and every reader.

The readers live by format in `ehaco_ros.mapfiles` and are all importable from here.
Supported files (`load_map` dispatches on the extension):

* ``.map``  Moving AI grid (`read_movingai_map`), ``.scen`` its scenarios (`read_scen`);
* ``.txt``  0/1 text grid, 0 = free (`read_text_grid`);
* ``.yaml``/``.yml``  ROS map_server YAML + PGM/PNG image (`read_map_server_yaml`);
* ``.npy``  a 2-D bool numpy array, True = free.

Conventions
-----------
The readers return arrays indexed (row, col) with row 0 the first line of a text file or the
TOP row of an image. `load_map` turns every file into the package's one map model,
`ehaco_ros.mapgrid.MapGrid`, on which the CLI and the node plan alike:

* Grid files (.map, .txt, .npy): a non-metric MapGrid with rows in file order; a point
  (X, Y) is (column, row), zero-based, (0, 0) the upper-left cell -- the Moving AI
  convention, also used by the CLI.
* map_server YAML maps: the image flipped once (`MapGrid.from_image`), so row 0 is the
  origin row as in an OccupancyGrid; a point (x, y) is in metres in the map frame, `origin`
  (ox, oy, yaw) the pose of the lower-left corner of the lower-left pixel, and
  `MapGrid.world_to_cell` / `cells_to_world` are the transforms.

`MapServerMap.occupancy` keeps image row order (row 0 = top).

Every unreadable or malformed file raises `InputError` with a one-line message naming the file
and the problem. Only regular files are read (a FIFO or a device is refused without
reading, `ehaco_ros.safe_io`), each up to a size limit; given `max_cells` (the most
cells the memory budget allows, `pipeline.max_cells`), a map is refused from its
declared size -- a .map header, a .npy header, an image's header -- before its
cells are read or decoded.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ehaco_ros import safe_io
from ehaco_ros.core.params import InputError
from ehaco_ros.mapfiles.grids import read_npy_grid, read_text_grid
from ehaco_ros.mapfiles.map_server import (
    MapServerMap,
    occupancy_from_image,
    read_map_server_yaml,
    read_map_yaml,
)
from ehaco_ros.mapfiles.movingai import Scenario, read_movingai_map, read_scen
from ehaco_ros.mapgrid import MapGrid

__all__ = [
    "LoadedMap",
    "MapServerMap",
    "Scenario",
    "load_map",
    "occupancy_from_image",
    "read_map_server_yaml",
    "read_map_yaml",
    "read_movingai_map",
    "read_npy_grid",
    "read_scen",
    "read_text_grid",
]

MAP_KINDS = ("movingai", "text", "yaml", "npy")


@dataclass(frozen=True)
class LoadedMap:
    """A map ready for the planner: the file's `MapGrid` and its free mask (frozen).

    Attributes
    ----------
    path : Path
        The map file.
    kind : {"movingai", "text", "yaml", "npy"}
        The reader used (`MAP_KINDS`).
    grid : MapGrid
        The map model; non-metric for grid files.
    free : ndarray of bool, shape (H, W)
        True = traversable (no inflation), indexed (row, col) as `grid.values`: for YAML
        maps row 0 is the origin row (the OccupancyGrid order, the image flipped once),
        for grid files row 0 is the first line of the file.
    map_server : MapServerMap or None
        For YAML maps the full reading, else None.
    """

    path: Path
    kind: str  # one of MAP_KINDS
    grid: MapGrid = field(repr=False)
    free: np.ndarray = field(repr=False)
    map_server: MapServerMap | None = field(default=None, repr=False)

    @property
    def shape(self) -> tuple[int, int]:
        """(H, W) in cells."""
        return self.free.shape

    @property
    def is_metric(self) -> bool:
        """True for YAML maps, whose points are metres in the map frame."""
        return self.grid.metric

    @property
    def resolution(self) -> float | None:
        """Metres per cell (float32-rounded, as an OccupancyGrid carries it), None for grid
        files."""
        return self.grid.resolution if self.is_metric else None

    @property
    def origin(self) -> tuple[float, float, float] | None:
        """(x, y, yaw) of the corner of cell (0, 0), metres and radians; None for grid
        files."""
        g = self.grid
        return (g.origin_x, g.origin_y, g.origin_yaw) if self.is_metric else None

    def in_map(self, cell: tuple[int, int]) -> bool:
        """Whether a cell lies on the map.

        Parameters
        ----------
        cell : tuple of int
            (row, col).

        Returns
        -------
        bool
        """
        return self.grid.contains(cell)

    def point_to_cell(self, x: float, y: float) -> tuple[int, int]:
        """(row, col) of a user point: metres in the map frame for YAML maps, else (X=col, Y=row).

        Parameters
        ----------
        x, y : float
            Metres in the map frame for YAML maps; column and row (whole numbers) for grid
            files.

        Returns
        -------
        tuple of int
            (row, col); it may be outside the map (check with `in_map`).

        Raises
        ------
        InputError
            If a grid file's coordinates are not whole numbers.
        """
        if self.is_metric:
            return self.grid.world_to_cell(x, y)
        if not (float(x).is_integer() and float(y).is_integer()):
            raise InputError(f"grid coordinates must be whole cell numbers, got {x:g},{y:g}")
        return int(y), int(x)

    def cell_to_point(self, cell: tuple[int, int]) -> tuple[float, float]:
        """Inverse of `point_to_cell`: the user point of a cell.

        Parameters
        ----------
        cell : tuple of int
            (row, col).

        Returns
        -------
        tuple of float
            The cell centre (x, y) in metres in the map frame for YAML maps, or
            (column, row) for grid files.
        """
        if self.is_metric:
            x, y = self.grid.cells_to_world(np.array([cell]))[0]
            return float(x), float(y)
        return float(cell[1]), float(cell[0])

    def cells_to_world(self, cells: np.ndarray) -> np.ndarray:
        """World points of cell centres (YAML maps only).

        Parameters
        ----------
        cells : array_like of int, shape (n, 2)
            (row, col) cells.

        Returns
        -------
        ndarray of float64, shape (n, 2)
            (x, y) metres in the map frame.

        Raises
        ------
        InputError
            For a grid file, which has no metric frame.
        """
        if not self.is_metric:
            raise InputError(f"{self.path} is a grid map without a metric frame")
        return self.grid.cells_to_world(np.asarray(cells, dtype=np.int64).reshape(-1, 2))


def load_map(
    path: str | Path,
    allow_unknown: bool = False,
    occupied_threshold: int = 65,
    max_cells: int | None = None,
) -> LoadedMap:
    """Load any supported map file by extension (.map, .txt, .yaml/.yml, .npy).

    Parameters
    ----------
    path : str or Path
        A Moving AI ``.map``, a 0/1 text grid ``.txt``, a map_server ``.yaml``/``.yml`` or
        a 2-D bool ``.npy`` (True = free).
    allow_unknown : bool, optional
        YAML maps: unknown (-1) cells are free. Default False.
    occupied_threshold : int, optional
        YAML maps: a cell is free when 0 <= occupancy < this (percent). Default 65.
        Neither option applies to grid files.
    max_cells : int, optional
        Refuse a map declaring more cells (`pipeline.max_cells` of the memory budget),
        before its cells are read.

    Returns
    -------
    LoadedMap
        The MapGrid (YAML: row 0 the origin row, world points (x, y) in metres; grid
        files: rows in file order, points (column, row)) and its free mask.

    Raises
    ------
    InputError
        For an unsupported extension or an unreadable or malformed file.
    """
    path = Path(path)
    ext = path.suffix.lower()
    readers = {
        ".map": ("movingai", read_movingai_map),
        ".txt": ("text", read_text_grid),
        ".npy": ("npy", read_npy_grid),
    }
    if ext in readers:
        kind, read = readers[ext]
        free = read(path, max_cells)
        return LoadedMap(path, kind, MapGrid.from_free(free), free)
    if ext in (".yaml", ".yml"):
        m = read_map_server_yaml(path, max_cells)
        grid = m.grid()
        return LoadedMap(
            path, "yaml", grid, grid.free_mask(occupied_threshold, allow_unknown), map_server=m
        )
    raise InputError(
        f"map file {safe_io.clean(str(path), 200)}: unsupported extension "
        f"{safe_io.short(ext or '(none)', 20)} "
        "(expected .map, .txt, .yaml, .yml or .npy)"
    )
