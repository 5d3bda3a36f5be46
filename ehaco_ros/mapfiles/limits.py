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
    """A short single-line rendering of file content for error messages, truncated
    before it is formatted (`safe_io.short`)."""
    return safe_io.short(text if isinstance(text, str) else str(text)[:limit], limit)


def file_limit(max_cells: int | None, per_cell: int) -> int:
    """The most bytes read of a map file holding at most `max_cells` cells."""
    if max_cells is None:
        return MAX_FILE_BYTES
    return min(MAX_FILE_BYTES, max_cells * per_cell + (1 << 16))


def check_cells(where: str, h: int, w: int, max_cells: int | None) -> None:
    """Refuse a declared size beyond `max_cells` (before anything of that size exists)."""
    if max_cells is not None and h * w > max_cells:
        raise InputError(
            f"{where}: {w}x{h} cells, more than the {max_cells} that max_memory_mb allows"
        )


def read_text(path: Path, what: str, max_bytes: int = MAX_FILE_BYTES) -> str:
    return safe_io.read_text(path, what, max_bytes)
