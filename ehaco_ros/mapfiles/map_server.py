"""ROS map_server maps (YAML + PGM/PNG image), read as nav2's map_server reads them.

`read_map_server_yaml` gives the occupancy in image row order (row 0 = the image's top,
`MapServerMap`); `MapServerMap.grid` and `read_map_yaml` give the package's map model with
the rows flipped once (row 0 = the origin row, as in an OccupancyGrid). The pixel rule is
`occupancy_from_image`'s.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from PIL import Image

from ehaco_ros import safe_io
from ehaco_ros.core.params import InputError
from ehaco_ros.mapfiles.limits import (
    IMAGE_BYTES_PER_CELL,
    check_cells,
    file_limit,
    one_line,
    read_text,
)
from ehaco_ros.mapgrid import MapGrid

MAP_MODES = ("trinary", "scale", "raw")
OCC_FREE, OCC_OCCUPIED, OCC_UNKNOWN = 0, 100, -1


@dataclass(frozen=True)
class MapServerMap:
    """A map_server map as nav2 would publish it, but in image row order (frozen).

    Attributes
    ----------
    yaml_path : Path
        The YAML file.
    image : Path
        The image file, resolved against the YAML's folder.
    occupancy : ndarray of int8, shape (H, W)
        -1 unknown, 0..100 occupancy in percent, row 0 = TOP row of the image (nav2's
        OccupancyGrid.data is the same grid with rows flipped, row 0 at the bottom).
    resolution : float
        Metres per cell, as written in the YAML (not yet rounded to float32).
    origin : tuple of float
        (x, y, yaw) in metres and radians of the lower-left pixel's outer corner in the
        map frame.
    mode : {"trinary", "scale", "raw"}
    negate : bool
    occupied_thresh, free_thresh : float
        The YAML keys of the same names (see `occupancy_from_image`).
    yaml : dict
        The whole YAML document.
    """

    yaml_path: Path
    image: Path
    occupancy: np.ndarray = field(repr=False)
    resolution: float
    origin: tuple[float, float, float]
    mode: str
    negate: bool
    occupied_thresh: float
    free_thresh: float
    yaml: dict = field(repr=False, default_factory=dict)

    @property
    def shape(self) -> tuple[int, int]:
        """(H, W) in cells."""
        return self.occupancy.shape

    def grid(self, frame_id: str = "map") -> MapGrid:
        """The map model of this map as the node sees it: rows flipped once (row 0 = the
        origin row) and the resolution an OccupancyGrid carries (float32: 0.1 arrives as
        0.100000001), so that the file CLI and the node put a world point in the same
        cell. Its `free_mask` is the one free-mask rule.

        Parameters
        ----------
        frame_id : str, optional
            Default "map".

        Returns
        -------
        MapGrid
        """
        res = float(np.float32(self.resolution))
        return MapGrid.from_image(self.occupancy, res, self.origin, frame_id)


def read_map_yaml(path: str | Path, max_cells: int | None = None) -> MapGrid:
    """A map_server map (YAML + image) as the MapGrid that nav2's map_server would publish.

    `read_map_server_yaml` reads the file, `MapServerMap.grid` converts (rows flipped, the
    resolution rounded to float32, frame "map").

    Parameters
    ----------
    path : str or Path
        The YAML file.
    max_cells : int, optional
        See `read_map_server_yaml`.

    Returns
    -------
    MapGrid

    Raises
    ------
    InputError
        If the file is missing or unreadable, or malformed; one line naming the file and
        the problem.
    """
    return read_map_server_yaml(path, max_cells).grid()


def _yaml_number(doc: dict, key: str, where: str) -> float:
    if key not in doc:
        raise InputError(f"{where}: missing key '{key}'")
    v = doc[key]
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise InputError(f"{where}: '{key}' must be a finite number, got {safe_io.short(v, 30)}")
    return float(v)


def _image_channels(img: Image.Image) -> tuple[np.ndarray, np.ndarray | None, int]:
    """(colour channels (k, H, W) float64, alpha (H, W) or None, max value) of an image."""
    mode = img.mode
    if mode in ("I;16", "I;16L", "I;16B", "I"):
        a = np.asarray(img, dtype=np.float64)
        if a.size and (a.min() < 0 or a.max() > 65535):
            raise ValueError(f"unsupported integer image range {a.min():.0f}..{a.max():.0f}")
        return a[None], None, 65535
    if mode == "1":
        img = img.convert("L")
    elif mode not in ("L", "LA", "RGB", "RGBA"):
        has_alpha = "A" in mode or "transparency" in img.info
        img = img.convert("RGBA" if has_alpha else "RGB")
    a = np.asarray(img, dtype=np.float64)
    if img.mode == "L":
        return a[None], None, 255
    a = np.moveaxis(a, -1, 0)
    if img.mode == "LA":
        return a[:1], a[1], 255
    if img.mode == "RGB":
        return a, None, 255
    return a[:3], a[3], 255


def occupancy_from_image(
    img: Image.Image, mode: str, negate: bool, occupied_thresh: float, free_thresh: float
) -> np.ndarray:
    """nav2 map_io's pixel -> occupancy rule, vectorised; int8 (H, W), row 0 = image top.

    Follows nav2_map_server `loadMapFromFile`: shade = mean of the R, G, B channels scaled to
    [0, 1] (grey images have R = G = B), plus the alpha channel (1 = opaque) averaged in for
    trinary images that have one; occ = shade if negate else 1 - shade.

    * trinary: 100 if occupied_thresh < occ, else 0 if occ < free_thresh, else -1;
    * scale: -1 if the pixel is not fully opaque, 100 / 0 as trinary, else
      rint(100 * (occ - free_thresh) / (occupied_thresh - free_thresh)) (half to even);
    * raw: round(255 * shade) (negate and alpha ignored) if it is in 0..100, else -1.

    Parameters
    ----------
    img : PIL.Image.Image
        The map image (grey or colour, with or without alpha, 8 or 16 bit).
    mode : {"trinary", "scale", "raw"}
    negate : bool
    occupied_thresh, free_thresh : float
        Thresholds on occ in [0, 1].

    Returns
    -------
    ndarray of int8, shape (H, W)
        -1 unknown, 0..100 percent, row 0 = the image's top row.

    Raises
    ------
    ValueError
        For a 32-bit integer image with values outside 0..65535 (`read_map_server_yaml`
        reports it as an InputError).
    """
    colour, alpha, vmax = _image_channels(img)
    channels = list(colour)
    if colour.shape[0] == 1:
        channels = channels * 3  # grey -> R = G = B, so the alpha weight matches nav2's 1/4
    if mode == "trinary" and alpha is not None:
        channels.append(alpha)
    shade = np.sum(channels, axis=0) / len(channels) / vmax
    occ = shade if negate else 1.0 - shade
    if mode == "raw":
        v = np.floor(shade * 255.0 + 0.5)  # std::round: half away from zero (v >= 0 here)
        return np.where((v >= 0) & (v <= 100), v, OCC_UNKNOWN).astype(np.int8)
    occupied = occupied_thresh < occ
    free = occ < free_thresh
    if mode == "trinary":
        middle = np.full(occ.shape, OCC_UNKNOWN, dtype=np.float64)
    else:
        middle = np.rint((occ - free_thresh) / (occupied_thresh - free_thresh) * 100.0)
    out = np.select([occupied, free], [OCC_OCCUPIED, OCC_FREE], middle)
    if mode == "scale" and alpha is not None:
        out[alpha != vmax] = OCC_UNKNOWN
    return np.clip(out, -1, 100).astype(np.int8)


def read_map_server_yaml(path: str | Path, max_cells: int | None = None) -> MapServerMap:
    """Read a ROS map_server map (YAML + PGM/PNG image) as nav2 map_server would.

    Required keys, as in nav2: image (absolute or relative to the YAML file), resolution
    (m/cell, > 0), origin [x, y, yaw], negate (0/1 or bool), occupied_thresh, free_thresh;
    optional mode (trinary | scale | raw, default trinary). See `occupancy_from_image` for the
    pixel rule and `MapServerMap` for the row order (row 0 = image top).

    Parameters
    ----------
    path : str or Path
        The YAML file (a regular file of at most `safe_io.YAML_MAX_BYTES`, parsed with
        `safe_io.load_yaml`'s depth and size limits).
    max_cells : int, optional
        Refuse an image whose header declares more pixels, before decoding it.

    Returns
    -------
    MapServerMap

    Raises
    ------
    InputError
        If the file is missing or unreadable, or malformed; one line naming the file and
        the problem.
    """
    path = Path(path)
    where = f"map yaml {safe_io.clean(str(path), 200)}"
    text = read_text(path, "map yaml", safe_io.YAML_MAX_BYTES)
    doc = safe_io.load_yaml(text, where)
    if not isinstance(doc, dict):
        raise InputError(f"{where}: must be a YAML mapping with image, resolution, origin, ...")
    image = doc.get("image")
    if not isinstance(image, str) or not image.strip():
        raise InputError(f"{where}: 'image' must be a non-empty file name")
    resolution = _yaml_number(doc, "resolution", where)
    if resolution <= 0:
        raise InputError(f"{where}: 'resolution' must be > 0, got {resolution}")
    origin = _yaml_origin(doc, where)
    rule = _PixelRule.from_yaml(doc, where)
    image_path = Path(image.strip())
    if not image_path.is_absolute():
        image_path = path.parent / image_path
    occupancy = _read_occupancy(image_path, where, rule, max_cells)
    return MapServerMap(
        yaml_path=path,
        image=image_path,
        occupancy=occupancy,
        resolution=resolution,
        origin=origin,
        mode=rule.mode,
        negate=rule.negate,
        occupied_thresh=rule.occupied_thresh,
        free_thresh=rule.free_thresh,
        yaml=doc,
    )


def _yaml_origin(doc: dict, where: str) -> tuple[float, float, float]:
    """The YAML's ``origin`` [x, y, yaw] (metres, radians), checked finite."""
    origin = doc.get("origin")
    if (
        not isinstance(origin, (list, tuple))
        or len(origin) != 3
        or not all(
            isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
            for v in origin
        )
    ):
        raise InputError(f"{where}: 'origin' must be [x, y, yaw], got {safe_io.short(origin, 40)}")
    return (float(origin[0]), float(origin[1]), float(origin[2]))


@dataclass(frozen=True)
class _PixelRule:
    """The YAML keys of the pixel -> occupancy rule (`occupancy_from_image`)."""

    mode: str
    negate: bool
    occupied_thresh: float
    free_thresh: float

    @classmethod
    def from_yaml(cls, doc: dict, where: str) -> _PixelRule:
        """Read and check occupied_thresh, free_thresh, negate and mode, in that order."""
        occ_t = _yaml_number(doc, "occupied_thresh", where)
        free_t = _yaml_number(doc, "free_thresh", where)
        if "negate" not in doc:
            raise InputError(f"{where}: missing key 'negate'")
        negate = doc["negate"]
        if not isinstance(negate, (bool, int)):
            raise InputError(f"{where}: 'negate' must be 0, 1, true or false")
        mode = doc.get("mode", "trinary")
        if not isinstance(mode, str) or mode not in MAP_MODES:
            raise InputError(
                f"{where}: 'mode' must be one of {', '.join(MAP_MODES)}, "
                f"got {safe_io.short(mode, 40)}"
            )
        if mode == "scale" and not free_t < occ_t:
            raise InputError(f"{where}: scale mode needs free_thresh < occupied_thresh")
        return cls(mode, bool(negate), occ_t, free_t)


def _read_occupancy(
    image_path: Path, where: str, rule: _PixelRule, max_cells: int | None
) -> np.ndarray:
    """Decode the map image into occupancy (int8, row 0 = the image's top), refusing it
    from its header's size beyond `max_cells` before decoding it."""
    shown = safe_io.clean(str(image_path), 200)
    limit = file_limit(max_cells, IMAGE_BYTES_PER_CELL)
    with safe_io.open_regular(image_path, f"{where}: image", limit) as f:
        try:
            with warnings.catch_warnings():
                if max_cells is not None:  # the budget's bound replaces Pillow's warning
                    warnings.simplefilter("ignore", Image.DecompressionBombWarning)
                img = Image.open(f)
            with img:
                w, h = img.size  # from the header: nothing decoded yet
                check_cells(f"{where}: image {shown}", h, w, max_cells)
                img.load()
                occupancy = occupancy_from_image(
                    img, rule.mode, rule.negate, rule.occupied_thresh, rule.free_thresh
                )
        except InputError:
            raise
        except Exception as e:  # any decoder exception (and MemoryError): one line
            raise InputError(f"{where}: cannot read image {shown} ({one_line(e, 80)})") from None
    if occupancy.ndim != 2 or occupancy.size == 0:
        raise InputError(f"{where}: image {image_path} is empty")
    return occupancy
