"""The pheromone maps of topic plans, sent at most at a rate (`pheromone_max_rate`)."""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable


class PheromonePacer:
    """Sends (`send(report, gen)`: build and publish) the pheromone map of each plan
    offered, at most one per `1 / rate` seconds counted from the end of the last send:
    on a 16 M-cell map building one takes about a second, which a goal at
    `planner_frequency` would otherwise pay on every re-plan. A plan offered sooner waits
    (on a timer thread) until the period ends, and a newer plan's map replaces it
    meanwhile, so the last map sent is the newest plan's. Thread-safe.

    Parameters
    ----------
    send : callable (report, gen) -> None
        Builds and publishes one plan's map (the scheduler checks that `gen` is still
        current before publishing).
    log : callable (level, message) -> None
        Where an exception of a deferred send goes.
    """

    def __init__(
        self, send: Callable[[object, int], None], log: Callable[[str, str], None]
    ) -> None:
        self._send, self._log = send, log
        self._lock = threading.Lock()
        self._sent_at = -math.inf  # time.monotonic() when the last send ended
        self._period = 0.0
        self._pending: tuple[object, int] | None = None
        self._timer: threading.Timer | None = None
        self._busy = False
        self._closed = False

    def offer(self, report: object, gen: int, rate: float) -> None:
        """Send `report`'s map now (on the caller's thread) if the period since the last
        send has ended and none is in progress, else once it ends.

        Parameters
        ----------
        report : RequestReport
            A plan's report, with its pheromone field.
        gen : int
            The goal generation it belongs to.
        rate : float
            Maps a second at most (0 = no limit).
        """
        with self._lock:
            if self._closed:
                return
            self._period = 1.0 / rate if rate > 0 else 0.0
            self._pending = (report, gen)
            if self._busy or self._timer is not None:
                return  # sent when the send in progress or the period ends
            wait = self._sent_at + self._period - time.monotonic()
            if wait > 0:
                self._start_timer(wait)
                return
            job = self._take()
        self._run(job)

    def close(self) -> None:
        """Send nothing more; a waiting map is dropped."""
        with self._lock:
            self._closed, self._pending = True, None
            timer, self._timer = self._timer, None
        if timer is not None:
            timer.cancel()

    def _take(self) -> tuple[object, int]:
        """The waiting map, now being sent (caller holds the lock)."""
        job, self._pending, self._busy = self._pending, None, True
        return job

    def _start_timer(self, wait: float) -> None:
        self._timer = threading.Timer(wait, self._flush)
        self._timer.daemon = True
        self._timer.start()

    def _flush(self) -> None:
        with self._lock:
            self._timer = None
            if self._closed or self._pending is None or self._busy:
                return
            job = self._take()
        try:
            self._run(job)
        except Exception as e:  # a deferred send has no caller to raise to
            self._log("error", f"pheromone map not sent: {type(e).__name__}: {e}")

    def _run(self, job: tuple[object, int]) -> None:
        try:
            self._send(*job)
        finally:
            with self._lock:
                self._busy = False
                self._sent_at = time.monotonic()
                if self._pending is not None and not self._closed and self._timer is None:
                    self._start_timer(self._period)
