"""The working arrays that plans on one map hand on to the next (`Workspace`): one
plan's walker scratch (`take_spare`/`keep_spare`) and per-cell arrays kept by name
(the pheromone, the field's scratch and values: `take_array`/`keep_array`), some written
ahead where the map is prepared (`prepare_arrays`, `prepare_filled`).

A workspace belongs to whoever plans, not to the map: the pipeline keeps one beside each
`PreparedGrid` it keeps and passes it down to `colony.plan`, which hands it to the field
and the walkers; a caller that plans once passes none and `plan` makes one for the call.

Arrays have one entry per padded cell (core/moves.py's layout). Reusing them is what
keeps a plan's cost to the cells it touches: the first write of fresh memory is what
costs on a large map (numpy backs large arrays with huge pages, and on a 16 M-cell map
faulting in a first plan's field and pheromone took 0.2-0.5 s).
"""

from __future__ import annotations

import threading

import numpy as np


class Workspace:
    """The working arrays of the plans on one prepared grid, taken and given back.

    Thread-safe: a plan takes an array once; a second plan at the same time finds none
    and makes its own (pipeline.budget.planning_bytes counts both).

    Parameters
    ----------
    free_p : ndarray of bool, shape (cells,)
        The padded free mask of the grid it serves (`PreparedGrid.free_p`, the same
        object: `serves`): the arrays' length, and the cells `prepare_filled` fills.
    """

    def __init__(self, free_p: np.ndarray) -> None:
        self.free_p = free_p
        self.cells = int(free_p.shape[0])
        self._spare: tuple[tuple, object] | None = None  # one plan's working arrays
        # Per-cell arrays written ahead of the plans that take them (`keep_array`), with
        # the value each holds on the free cells (None: unknown)
        self._arrays: dict[str, tuple[np.ndarray, float | None]] = {}
        self._lock = threading.Lock()

    def serves(self, free_p: np.ndarray) -> bool:
        """Whether this workspace was made for the grid whose padded free mask is `free_p`
        (the arrays it keeps hold values on that grid's free cells).

        Parameters
        ----------
        free_p : ndarray of bool, shape (cells,)
            A grid's padded free mask (`PreparedGrid.free_p`).

        Returns
        -------
        bool
            True if it is the mask this workspace was made with.
        """
        return free_p is self.free_p

    def take_spare(self, key: tuple) -> object | None:
        """The working arrays a finished plan left with `keep_spare(key, ...)`, once (None
        if there are none for this key, or another plan has them).

        Parameters
        ----------
        key : tuple
            What the arrays were kept for (walkers.Scratch.key: walkers and rule components).

        Returns
        -------
        object or None
            The kept arrays, or None.
        """
        with self._lock:
            if self._spare is None or self._spare[0] != key:
                return None
            spare, self._spare = self._spare[1], None
            return spare

    def keep_spare(self, key: tuple, arrays: object) -> None:
        """Keep one plan's working arrays for the next plan on this grid (one set: a
        second plan at the same time makes its own; pipeline.budget.planning_bytes counts
        both).

        Parameters
        ----------
        key : tuple
            What the arrays are for (`take_spare` matches it).
        arrays : object
            The plan's working arrays.
        """
        with self._lock:
            self._spare = (key, arrays)

    def keep_array(
        self, name: str, array: np.ndarray, replace: bool = True, holds: float | None = None
    ) -> None:
        """Keep one per-cell array under `name` for the next `take_array(name, ...)`
        (with `replace` False only if none is kept there). `holds`: the value it holds
        on every free cell, 0 on every blocked one, if it does (`take_filled`).

        Parameters
        ----------
        name : str
            The array's name (e.g. PHEROMONE, field.FIELD_SCRATCH).
        array : ndarray, shape (cells,)
            One entry per padded cell.
        replace : bool, optional
            Replace an array kept under `name` (default True).
        holds : float or None, optional
            The value it holds on every free cell, None (default) if not known.
        """
        with self._lock:
            if replace or name not in self._arrays:
                self._arrays[name] = (array, holds)

    def take_array(self, name: str, dtype: type) -> np.ndarray:
        """The array kept under `name`, once; a new one (`cells` of `dtype`, contents
        undefined) if there is none or another plan took it.

        The arrays that `prepare_arrays` writes ahead are worth it because the first
        write of fresh memory is what costs: numpy backs large arrays with huge pages,
        and on a 16 M-cell map faulting in the 320 MB of a first plan's field and
        pheromone took 0.2-0.5 s of that plan.

        Parameters
        ----------
        name : str
            The array's name.
        dtype : type
            Its dtype, for a new array.

        Returns
        -------
        ndarray, shape (cells,)
            One entry per padded cell.
        """
        return self.take_filled(name, dtype)[0]

    def take_filled(self, name: str, dtype: type) -> tuple[np.ndarray, float | None]:
        """`take_array`, and the value the array holds on every free cell (0 on every
        blocked one), None if not known (a new array, or one kept without `holds`).

        Parameters
        ----------
        name : str
            The array's name.
        dtype : type
            Its dtype, for a new array.

        Returns
        -------
        tuple of (ndarray, float or None)
            The array (one entry per padded cell) and the value it holds on every free cell.
        """
        with self._lock:
            kept = self._arrays.pop(name, None)
        if kept is not None:
            return kept
        # a numpy allocation, not a numba one: numpy backs large arrays with huge pages
        return np.empty(self.cells, dtype=dtype), None

    def prepare_arrays(self, names: dict[str, type]) -> None:
        """Allocate and write now one array per name (name -> dtype), each for the next
        `take_array` of that name. Called where a map is prepared (the node's map
        worker).

        Parameters
        ----------
        names : dict of str to type
            Array name -> dtype; each array is zero-filled.
        """
        for name, dtype in names.items():
            a = np.empty(self.cells, dtype=dtype)
            a.fill(0)
            self.keep_array(name, a, holds=0.0)

    def prepare_filled(self, name: str, value: float) -> None:
        """Allocate now a float64 array holding `value` on every free cell and 0 on every
        blocked one, for the next `take_filled(name, ...)` (the pheromone's Step 1).

        Parameters
        ----------
        name : str
            The array's name (PHEROMONE).
        value : float
            The value on every free cell (the pheromone's tau0).
        """
        self.keep_array(name, np.multiply(self.free_p, float(value), dtype=np.float64), holds=value)
