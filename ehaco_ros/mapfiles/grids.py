"""0/1 text grids (`read_text_grid`) and ``.npy`` bool arrays (`read_npy_grid`): free masks
indexed (row, col), row 0 the first line of the file (True = free).
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from ehaco_ros import safe_io
from ehaco_ros.core.params import InputError
from ehaco_ros.mapfiles.limits import (
    MAX_FILE_BYTES,
    TEXT_BYTES_PER_CELL,
    check_cells,
    file_limit,
    one_line,
    read_text,
)

_SEPARATORS = re.compile(r"[\s,;]+")


def read_text_grid(path: str | Path, max_cells: int | None = None) -> np.ndarray:
    """Read a 0/1 text grid into a bool (H, W) free mask (0 = free, 1 = obstacle).

    One grid row per line, line 1 = row 0 = top. Cells may be separated by spaces, tabs, commas
    or semicolons, or written without separators (``0010``). Blank lines and lines starting
    with ``#`` are ignored. Point (X, Y) is cell (row=Y, col=X).

    Parameters
    ----------
    path : str or Path
        The text file.
    max_cells : int, optional
        Refuse a file longer than such a grid could be, or holding more cells.

    Returns
    -------
    ndarray of bool, shape (H, W)
        True = free, indexed (row, col), row 0 the first grid line.

    Raises
    ------
    InputError
        If the file is missing or unreadable, or malformed; one line naming the file and
        the problem.
    """
    path = Path(path)
    where = f"grid file {path}"
    # Each row becomes a bool array at once (1 byte a cell): a list of one-character
    # strings per cell held ~45 bytes a cell (1.2 GB for a 25 MB file).
    rows: list[np.ndarray] = []
    text = read_text(path, "grid file", file_limit(max_cells, TEXT_BYTES_PER_CELL))
    for n, line in enumerate(text.splitlines(), start=1):
        s = line.strip()
        if not s or s.startswith("#"):
            continue
        tokens = [t for t in _SEPARATORS.split(s) if t]
        joined = tokens[0] if len(tokens) == 1 else "".join(tokens)  # "0010": a cell a char
        if len(tokens) > 1 and any(len(t) != 1 for t in tokens):
            bad = next(t for t in tokens if t not in ("0", "1"))
            raise InputError(f"{where}: line {n}: cell {one_line(bad, 20)} is not 0 or 1")
        chars = np.frombuffer(joined.encode("utf-8", "replace"), dtype=np.uint8)
        if len(chars) != len(joined) or not np.isin(chars, (48, 49)).all():  # "0", "1"
            bad = next(c for c in joined if c not in "01")
            raise InputError(f"{where}: line {n}: cell {one_line(bad, 20)} is not 0 or 1")
        if rows and len(chars) != len(rows[0]):
            raise InputError(
                f"{where}: line {n} has {len(chars)} cells, the first row has {len(rows[0])}"
            )
        rows.append(chars == 48)
        if max_cells is not None and len(rows) * len(chars) > max_cells:
            check_cells(where, len(rows), len(chars), max_cells)
    if not rows:
        raise InputError(f"{where}: no grid rows")
    check_cells(where, len(rows), len(rows[0]), max_cells)
    return np.stack(rows)


def read_npy_grid(path: str | Path, max_cells: int | None = None) -> np.ndarray:
    """Read a ``.npy`` 2-D bool array (True = free, indexed (row, col), row 0 = top).

    The header (magic, dtype, shape) is read and checked first; only then the data.

    Parameters
    ----------
    path : str or Path
        The ``.npy`` file (no pickles).
    max_cells : int, optional
        Refuse a header declaring more cells.

    Returns
    -------
    ndarray of bool, shape (H, W)
        C-contiguous.

    Raises
    ------
    InputError
        If the file is missing or unreadable, not a .npy array (e.g. an .npz renamed),
        or does not hold a non-empty 2-D bool array.
    """
    path = Path(path)
    where = f"grid file {safe_io.clean(str(path), 200)}"
    fmt = np.lib.format
    with safe_io.open_regular(path, "grid file", MAX_FILE_BYTES) as f:  # the header decides
        try:
            version = fmt.read_magic(f)
            if version == (1, 0):
                shape, fortran, dtype = fmt.read_array_header_1_0(f)
            elif version == (2, 0):
                shape, fortran, dtype = fmt.read_array_header_2_0(f)
            else:
                raise ValueError(f"unsupported .npy version {version}")
        except Exception as e:  # any parser exception: one line
            raise InputError(f"{where}: not a readable .npy array ({one_line(e, 80)})") from None
        if dtype != np.bool_:
            raise InputError(f"{where}: must hold a bool array (True = free), got {dtype}")
        if len(shape) != 2 or shape[0] < 1 or shape[1] < 1:
            raise InputError(f"{where}: must hold a non-empty 2-D array, got shape {shape}")
        check_cells(where, shape[0], shape[1], max_cells)
        n = shape[0] * shape[1]
        data = f.read(n + 1)
    if len(data) != n:
        raise InputError(f"{where}: holds {len(data)} bytes of data, its header says {n}")
    arr = np.frombuffer(data, dtype=np.bool_).reshape(shape, order="F" if fortran else "C")
    return np.ascontiguousarray(arr)
