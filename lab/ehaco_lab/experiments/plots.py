"""matplotlib helpers (Agg backend, PNG files). Maps are drawn with row 0 at the top, like the
arrays: x = column, y = row."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

DPI = 110


def new(nrows: int = 1, ncols: int = 1, size: tuple[float, float] = (5.0, 4.5)):
    fig, axes = plt.subplots(
        nrows, ncols, figsize=(size[0] * ncols, size[1] * nrows), squeeze=False
    )
    return fig, axes


def save(fig, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI, bbox_inches="tight")
    plt.close(fig)
    return path


def draw_map(
    ax,
    free: np.ndarray,
    start: tuple[int, int] | None = None,
    goal: tuple[int, int] | None = None,
    field: np.ndarray | None = None,
    cmap: str = "viridis",
    colorbar_label: str | None = None,
) -> None:
    """Obstacles in black on white, or a scalar field (e.g. pheromone) on free cells."""
    h, w = free.shape
    if field is not None:
        f = np.where(free, field, np.nan)
        im = ax.imshow(f, cmap=cmap, interpolation="nearest", origin="upper")
        ax.imshow(
            np.where(free, np.nan, 1.0),
            cmap="gray_r",
            vmin=0,
            vmax=1,
            interpolation="nearest",
            origin="upper",
        )
        cb = ax.figure.colorbar(im, ax=ax, fraction=0.046, pad=0.04)
        if colorbar_label:
            cb.set_label(colorbar_label)
    else:
        ax.imshow(~free, cmap="gray_r", vmin=0, vmax=1, interpolation="nearest", origin="upper")
    if start is not None:
        ax.plot(start[1], start[0], "o", color="red", ms=7, mec="k", zorder=5, label="start")
    if goal is not None:
        ax.plot(goal[1], goal[0], "o", color="lime", ms=7, mec="k", zorder=5, label="goal")
    ax.set_xlim(-0.5, w - 0.5)
    ax.set_ylim(h - 0.5, -0.5)
    ax.set_xticks([])
    ax.set_yticks([])


def logx(ax) -> None:
    """Log x axis with labels on the decades only (minor labels overlap)."""
    from matplotlib.ticker import NullFormatter

    ax.set_xscale("log")
    ax.xaxis.set_minor_formatter(NullFormatter())


def draw_path(ax, path: np.ndarray, **kw) -> None:
    p = np.asarray(path).reshape(-1, 2)
    if len(p):
        ax.plot(p[:, 1], p[:, 0], **kw)
