"""The CLI's ``--png``: the map, the pheromone field on free cells and the path, drawn with
matplotlib (an optional extra, imported only here and only when a PNG is asked for).

Cells are (row, col) as in the core; the drawing's axes are cells (X = column right,
Y = row down) for grid files and map-frame metres for unrotated YAML maps.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

from ehaco_ros.core import ColonyResult, InputError
from ehaco_ros.maps import LoadedMap

PNG_NEEDS_MATPLOTLIB = "--png needs matplotlib (pip install matplotlib)"


def require_matplotlib() -> None:
    """Check that matplotlib can be imported, before a plan whose PNG would need it.

    Raises
    ------
    InputError
        When it cannot (`PNG_NEEDS_MATPLOTLIB`).
    """
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        raise InputError(PNG_NEEDS_MATPLOTLIB) from None


def _matplotlib() -> tuple:
    """(pyplot on the headless Agg backend, matplotlib.colors, matplotlib.ticker), or
    InputError when matplotlib is not installed (an optional extra)."""
    try:
        import matplotlib

        matplotlib.use("Agg")  # headless; no display needed
        import matplotlib.pyplot as plt
        from matplotlib import colors, ticker
    except ImportError:
        raise InputError(PNG_NEEDS_MATPLOTLIB) from None
    return plt, colors, ticker


def _png_frame(m: LoadedMap) -> tuple[bool, tuple, Callable[[np.ndarray], tuple]]:
    """(metric, imshow extent, cells (n, 2) (row, col) -> drawn (x, y) arrays).

    Metric maps (rows in OccupancyGrid order, row 0 at the bottom) are drawn in metres
    when unrotated; grid files, and rotated maps, in cells with row 0 at the top.
    """
    h, w = m.shape
    metric = m.is_metric and m.origin[2] == 0.0
    if metric:
        ox, oy, _ = m.origin
        res = m.resolution
        extent = (ox, ox + w * res, oy, oy + h * res)

        def xy(cells: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            pts = m.cells_to_world(cells)
            return pts[:, 0], pts[:, 1]
    else:
        extent = (-0.5, w - 0.5, h - 0.5, -0.5)

        def xy(cells: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            c = np.asarray(cells).reshape(-1, 2)
            return c[:, 1], c[:, 0]

    return metric, extent, xy


def _pheromone_shown(
    m: LoadedMap, result: ColonyResult, colors
) -> tuple[np.ma.MaskedArray, object]:
    """The pheromone on free cells (masked elsewhere) and its colour norm."""
    tau = np.asarray(result.pheromone, dtype=np.float64)
    if tau.shape != m.free.shape:  # (0, 0): the plan stopped before the colony began
        tau = np.zeros(m.free.shape)
    shown = np.ma.masked_where(~m.free | ~np.isfinite(tau) | (tau <= 0), tau)
    lo, hi = (float(shown.min()), float(shown.max())) if shown.count() else (1.0, 1.0)
    # Pheromone spans orders of magnitude after evaporation: log scale keeps trails visible.
    if hi > lo * 10:
        norm = colors.LogNorm(lo, hi)
    else:
        norm = colors.Normalize(lo, max(hi, lo * (1 + 1e-9)))
    return shown, norm


def _png_crop(
    m: LoadedMap, cells: np.ndarray, start: tuple[int, int], goal: tuple[int, int]
) -> tuple[int, int, int, int]:
    """(r0, c0, r1, c1): the free cells, the path and start/goal with a margin
    (map_server maps are often mostly unknown)."""
    h, w = m.shape
    keep = np.argwhere(m.free)
    box = np.concatenate([keep, cells, np.array([start, goal])]) if len(keep) else cells
    r0, c0 = box.min(axis=0)
    r1, c1 = box.max(axis=0)
    pad = max(2, int(0.04 * max(r1 - r0, c1 - c0)))
    r0, c0 = max(0, r0 - pad), max(0, c0 - pad)
    r1, c1 = min(h - 1, r1 + pad), min(w - 1, c1 + pad)
    return r0, c0, r1, c1


def _png_view(
    ax, m: LoadedMap, metric: bool, xy: Callable, crop: tuple[int, int, int, int], ticker
) -> None:
    """The axes' limits (the crop), ticks and labels."""
    r0, c0, r1, c1 = crop
    # the lower-left and upper-right corners of the crop, as drawn
    low, high = ([[r0, c0]], [[r1, c1]]) if metric else ([[r1, c0]], [[r0, c1]])
    (xa, ya), (xb, yb) = ((v[0][0], v[1][0]) for v in (xy(np.array(low)), xy(np.array(high))))
    half = m.resolution / 2 if metric else 0.5
    ax.set_xlim(xa - half, xb + half)
    ax.set_ylim((ya - half, yb + half) if metric else (ya + half, yb - half))
    if not metric:
        ax.xaxis.set_major_locator(ticker.MaxNLocator(integer=True))
        ax.yaxis.set_major_locator(ticker.MaxNLocator(integer=True))
    ax.set_xlabel("x [m]" if metric else "X (column)")
    ax.set_ylabel("y [m]" if metric else "Y (row)")


def _png_layers(fig, ax, m: LoadedMap, metric: bool, extent: tuple, shown, norm) -> None:
    """The map (free white, unknown mid grey, blocked dark grey) and the pheromone over
    it, with its colour bar."""
    image_origin = "lower" if metric else "upper"
    background = np.where(m.free, 1.0, 0.2)
    if m.is_metric:
        background[(m.grid.values < 0) & ~m.free] = 0.55  # map_server's unknown (-1)
    ax.imshow(
        background,
        cmap="gray",
        vmin=0.0,
        vmax=1.0,
        extent=extent,
        origin=image_origin,
        interpolation="nearest",
    )
    im = ax.imshow(
        shown,
        cmap="viridis",
        norm=norm,
        extent=extent,
        origin=image_origin,
        interpolation="nearest",
    )
    fig.colorbar(im, ax=ax, shrink=0.7, label="pheromone (free cells)")


def write_png(
    path: str | Path,
    m: LoadedMap,
    result: ColonyResult,
    start: tuple[int, int],
    goal: tuple[int, int],
) -> None:
    """Draw the map (blocked dark), the pheromone field on free cells and the path.

    Axes are cells (X = column right, Y = row down) for grid files and map-frame metres for
    YAML maps with zero yaw.

    Parameters
    ----------
    path : str or Path
        The PNG file to write.
    m : LoadedMap
        The map planned on.
    result : ColonyResult
        The plan: its path (row, col) cells, pheromone, cost (cells) and stop reason.
    start, goal : tuple of int
        (row, col) cells.

    Raises
    ------
    InputError
        When matplotlib is not installed.
    """
    plt, colors, ticker = _matplotlib()
    metric, extent, xy = _png_frame(m)
    shown, norm = _pheromone_shown(m, result, colors)
    cells = np.asarray(result.path).reshape(-1, 2)
    crop = _png_crop(m, cells, start, goal)
    aspect = (crop[2] - crop[0] + 1) / (crop[3] - crop[1] + 1)

    fig_w = 7.0
    fig, ax = plt.subplots(
        figsize=(fig_w, min(max(fig_w * aspect * 0.9 + 1.2, 3.5), 12.0)),
        dpi=120,
        layout="constrained",
    )
    _png_layers(fig, ax, m, metric, extent, shown, norm)
    if len(cells):
        px, py = xy(cells)
        ax.plot(px, py, color="#ff3030", lw=2.0, label=f"path, cost {result.cost:.2f} cells")
    for cell, colour, label in ((start, "#00e0ff", "start"), (goal, "#ff00d0", "goal")):
        cx, cy = xy(np.array([cell]))
        ax.plot(cx, cy, "o", ms=8, mec="black", mfc=colour, label=label)
    _png_view(ax, m, metric, xy, crop, ticker)
    status = f"cost {result.cost:.3f} cells" if result.success else "no path"
    ax.set_title(
        f"{m.path.name}: {status}, {result.iterations} iterations, {result.stop_reason}",
        fontsize=10,
    )
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=3, fontsize=8)
    try:
        fig.savefig(Path(path))
    finally:
        plt.close(fig)
