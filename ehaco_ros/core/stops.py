"""A plan's stops: the caller's cancel token and the time budget's deadline.

A plan's deadline is computed once, by `budget_deadline` at the call that has none (the
scheduler at a request's arrival, `Pipeline.plan_cells` or `colony.plan` called without
one), and passed down unchanged: nothing below recomputes it.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable

import numpy as np

Callback = Callable[[int, "np.ndarray | None", float], None]  # iteration, best path, cost


def budget_deadline(time_budget: float, t0: float) -> float:
    """The deadline of a time budget that starts at `t0`.

    Parameters
    ----------
    time_budget : float
        Seconds; 0 (or less) is no budget.
    t0 : float
        When the budget starts, a `time.perf_counter()` value (s).

    Returns
    -------
    float
        ``t0 + time_budget`` (perf_counter seconds), or inf without a budget.
    """
    return t0 + time_budget if time_budget > 0 else math.inf


def watched(
    work: Callable[[np.ndarray], object], stop_now: Callable[[], str | None], poll: float
) -> object:
    """`work(stop)` with a stop flag that a watcher thread raises once `stop_now()` says
    stop: a kernel that reads the flag (a large map's geodesic field) ends soon after the
    deadline or a cancel.

    Parameters
    ----------
    work : callable
        ``work(stop)``, `stop` a uint8 array of shape (1,) (non-zero = stop).
    stop_now : callable
        Returns why to stop now (`Clock.stop_now`), or None.
    poll : float
        Seconds between two calls of `stop_now`.

    Returns
    -------
    object
        What `work` returned.
    """
    stop = np.zeros(1, dtype=np.uint8)
    finished = threading.Event()

    def watcher() -> None:
        while not finished.wait(poll):
            if stop_now():
                stop[0] = 1
                return

    threading.Thread(target=watcher, name="ehaco-watch", daemon=True).start()
    try:
        return work(stop)
    finally:
        finished.set()


class CancelToken:
    """A cancel flag that another thread raises; pass it as `plan(..., cancel=token)`.

    Calling it tells whether it was raised, so it is a `cancel` callable too, but unlike
    an arbitrary callable the kernels read its flag directly: a raised token stops a
    walk within 1024 steps and a chunk of iterations before its next iteration.

    Parameters
    ----------
    chunked : bool, optional
        Whether a small map's plan may run several iterations in one kernel call (the
        chunk driver, `settle.run_iterations`). False runs them one by one from Python,
        with the same result: a caller whose chunk driver still compiles (the node just
        after a cache miss) plans meanwhile instead of waiting for that compile.
    """

    def __init__(self, chunked: bool = True) -> None:
        self.flag = np.zeros(1, dtype=np.uint8)
        self.chunked = chunked

    def cancel(self) -> None:
        """Raise the flag: the plan ends with `stop_reason` "cancelled"."""
        self.flag[0] = 1

    def __call__(self) -> bool:
        return bool(self.flag[0])


class Clock:
    """A plan's stops: the caller's `cancel` and the `deadline` (perf_counter seconds),
    which moves to `reserve` seconds before it once a path exists (for the caller's work
    on the final path); `first_path` is the iteration callback that notices the path."""

    def __init__(
        self,
        deadline: float,
        cancel: Callable[[], bool] | None,
        reserve: float,
        callback: Callback | None,
    ) -> None:
        self.deadline, self.cancel, self.reserve, self.callback = (
            deadline,
            cancel,
            reserve,
            callback,
        )
        self.found = math.inf  # the deadline once a path exists

    def stop_now(self) -> str | None:
        """Why the plan stops now ("cancelled", "time_budget"), or None.

        Returns
        -------
        str or None
            "cancelled", "time_budget" or None (go on).
        """
        if self.cancel is not None and self.cancel():
            return "cancelled"
        if time.perf_counter() >= min(self.deadline, self.found):
            return "time_budget"
        return None

    def first_path(self, it: int, path: np.ndarray | None, cost: float) -> None:
        """The caller's callback, after moving the deadline at the first path.

        Parameters
        ----------
        it : int
            The iteration just settled, 0-based.
        path : ndarray of int64, shape (n, 2), or None
            The best path so far as (row, col) cells; None if there is none yet.
        cost : float
            Its cost in cells of length (inf without a path).
        """
        if path is not None and math.isinf(self.found):
            self.found = self.deadline - self.reserve
        if self.callback is not None:
            self.callback(it, path, cost)
