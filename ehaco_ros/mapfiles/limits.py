"""What the map-file readers share: the size limits, the size checks, the short error text.

Every reader refuses a file beyond a size limit (`file_limit`) and a map beyond the memory
budget's cell count (`check_cells`) from its declared size, before its cells are read.
"""

from __future__ import annotations

from pathlib import Path

from ehaco_ros import safe_io
from ehaco_ros.core.params import InputError

MAX_FILE_BYTES = 1 << 30  # any map file, without a memory budget
TEXT_BYTES_PER_CELL = 4  # a text grid's "0, " and line ends
IMAGE_BYTES_PER_CELL = 8  # an image file (16-bit RGBA, uncompressed, is 8)


def one_line(text: object, limit: int = 60) -> str:
    """A short single-line rendering of file content for an error message.

    Parameters
    ----------
    text : object
        File content or an exception; truncated before it is formatted (`safe_io.short`).
    limit : int, optional
        The most characters shown.

    Returns
    -------
    str
    """
    return safe_io.short(text if isinstance(text, str) else str(text)[:limit], limit)


def file_limit(max_cells: int | None, per_cell: int) -> int:
    """The most bytes read of a map file holding at most `max_cells` cells.

    Parameters
    ----------
    max_cells : int or None
        The memory budget's cell count (None: no budget, `MAX_FILE_BYTES`).
    per_cell : int
        The file's bytes a cell at most (e.g. `TEXT_BYTES_PER_CELL`).

    Returns
    -------
    int
        Bytes: `max_cells` * `per_cell` + 64 KiB of header, at most `MAX_FILE_BYTES`.
    """
    if max_cells is None:
        return MAX_FILE_BYTES
    return min(MAX_FILE_BYTES, max_cells * per_cell + (1 << 16))


def check_cells(where: str, h: int, w: int, max_cells: int | None) -> None:
    """Refuse a declared size beyond `max_cells`, before anything of that size exists.

    Parameters
    ----------
    where : str
        The file, as the error message names it.
    h, w : int
        The declared rows and columns.
    max_cells : int or None
        The memory budget's cell count (None: no limit).

    Raises
    ------
    InputError
        When h * w > `max_cells`.
    """
    if max_cells is not None and h * w > max_cells:
        raise InputError(
            f"{where}: {w}x{h} cells, more than the {max_cells} that max_memory_mb allows"
        )


def read_text(path: Path, what: str, max_bytes: int = MAX_FILE_BYTES) -> str:
    """A regular file's text, at most `max_bytes` long (`safe_io.read_text`).

    Parameters
    ----------
    path : Path
    what : str
        What the file is, for the error message ("map file", "grid file").
    max_bytes : int, optional
        The size limit.

    Returns
    -------
    str

    Raises
    ------
    InputError
        If the file is missing, not a regular file, too long or not text.
    """
    return safe_io.read_text(path, what, max_bytes)
