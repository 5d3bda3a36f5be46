"""The walk phase of an iteration: the ants of one iteration on the walker slots, in the
calling thread on small maps, else on the shared pool's worker threads, and the per-cell
working arrays a plan's walkers and settle step use (taken from and given back to the
planner's `workspace.Workspace`).

Every ant's random stream depends only on (seed, iteration, ant), and the walkers'
outputs are joined in ant order, so the result is the same for any number of threads.
Cells are padded flat indices here (core/moves.py's layout).
"""

from __future__ import annotations

import os
import threading
import time
from collections.abc import Callable
from concurrent.futures import FIRST_EXCEPTION, ThreadPoolExecutor, wait
from typing import NamedTuple

import numpy as np

from ehaco_ros.core import walk
from ehaco_ros.core.moves import PaddedGrid
from ehaco_ros.core.params import ColonyParams
from ehaco_ros.core.prepared import PreparedGrid
from ehaco_ros.core.rules import (
    REC_LOG_OFF,
    REC_OPT_OFF,
    REC_OUTCOME,
    REC_RAW_OFF,
    WALK_STOPPED,
    Deposit,
    Merging,
    Rules,
    Slot,
    Spread,
)
from ehaco_ros.core.workspace import Workspace

# Maps with fewer padded cells walk in the calling thread (a thread hand-off costs more
# than their walks) until one iteration's walks take longer than INLINE_SECONDS.
INLINE_CELLS = 1 << 18
INLINE_SECONDS = 0.02
POLL_SECONDS = 0.005  # how often the walk phase checks the deadline and cancel()

_pool: ThreadPoolExecutor | None = None
_pool_lock = threading.Lock()


def available_cores() -> int:
    """The cores this process may run on.

    Returns
    -------
    int
        The CPUs in the process's affinity mask (os.cpu_count() where that is not known),
        at least 1.
    """
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


def _walk_pool(threads: int) -> ThreadPoolExecutor:
    """The shared walker pool, with room for two plans at once using `threads` each."""
    global _pool
    with _pool_lock:
        if _pool is None or _pool._max_workers < 2 * threads:
            _pool = ThreadPoolExecutor(max_workers=2 * threads, thread_name_prefix="ehaco-walk")
        return _pool


class Walks:
    """The walk phase of one iteration over the walker slots (see the module docstring)."""

    def __init__(
        self,
        grid: PreparedGrid,
        kgrid: PaddedGrid,
        rules: Rules,
        hfield: np.ndarray,
        tau: np.ndarray,
        start: int,
        goal: int,
        seed: np.uint64,
        ants: int,
        stamps: list[np.ndarray],
        bases: list[np.ndarray],
        seen: list[np.ndarray],
        stop_now: Callable[[], str | None],
    ) -> None:
        self.grid, self.kgrid, self.rules, self.hfield, self.tau = grid, kgrid, rules, hfield, tau
        self.start, self.goal, self.seed, self.ants = start, goal, seed, ants
        self.span = grid.free_count + 1
        self.stop_now = stop_now
        self.stop = np.zeros(1, dtype=np.uint8)
        self.reason: str | None = None
        self.threads = len(stamps)
        # each slot's base continues from the last plan's (its stamps are not cleared);
        # from here on the plan's ants stamp at least the floor, base[1], and list the
        # cells they bring up to it, base[2] of them
        for b in bases:
            b[1], b[2] = b[0], 0
        self.slots = [Slot(*s) for s in zip(stamps, bases, seen, strict=True)]
        self.inline = grid.cells < INLINE_CELLS

    def _call(self, it: int, a0: int, a1: int, max_steps: int, slot: Slot) -> tuple:
        return walk.walk_ants(
            self.kgrid,
            self.rules,
            self.hfield,
            self.tau,
            self.start,
            self.goal,
            self.seed,
            it,
            a0,
            a1,
            max_steps,
            self.span,
            slot,
            self.stop,
        )

    def run(self, it: int, max_steps: int) -> tuple[tuple, bool]:
        """Walk every ant of iteration `it`; returns (walk_ants output, complete).

        Parameters
        ----------
        it : int
            The iteration's index, 0-based.
        max_steps : int
            Each ant's step budget.

        Returns
        -------
        tuple of (tuple, bool)
            `walk.walk_ants`'s (records, costs, raw_costs, paths, log) for all the ants in
            index order, and whether no walk was stopped.
        """
        if self.inline:
            t = time.perf_counter()
            out = self._call(it, 0, self.ants, max_steps, self.slots[0])
            if time.perf_counter() - t > INLINE_SECONDS:
                self.inline = False
            return out, True
        # One kernel call per walker over a contiguous share of the ants: each call asks
        # for the GIL only when it starts and ends (one call per ant made the walkers
        # queue for it); the shares joined in order are the ants in index order.
        t = len(self.slots)
        bounds = [self.ants * i // t for i in range(t + 1)]
        results: list[tuple | None] = [None] * t

        def worker(i: int) -> None:
            results[i] = self._call(it, bounds[i], bounds[i + 1], max_steps, self.slots[i])

        pool = _walk_pool(self.threads)
        futures = [pool.submit(worker, i) for i in range(t) if bounds[i] < bounds[i + 1]]
        pending = set(futures)
        while pending:
            _done, pending = wait(pending, timeout=POLL_SECONDS, return_when=FIRST_EXCEPTION)
            if pending and self.stop[0] == 0:
                why = self.stop_now()
                if why:
                    self.reason = why
                    self.stop[0] = 1
        for f in futures:
            f.result()
        results = [r for r in results if r is not None]  # a share may be empty
        return _concat(results), all(
            not (r[0][:, REC_OUTCOME] == WALK_STOPPED).any() for r in results
        )

    def visited(self) -> int:
        """Cells entered by any ant of the run: those each slot listed (`Slot.seen`), a
        cell listed by several slots counted at the first; no pass over the map.

        Returns
        -------
        int
            The number of distinct cells entered.
        """
        total = 0
        for i, s in enumerate(self.slots):
            cells = s.seen[: int(s.base[2])]
            for e in self.slots[:i]:  # not already counted by an earlier slot
                cells = cells[e.stamp[cells] < int(e.base[1])]
            total += len(cells)
        return total


def _concat(results: list[tuple]) -> tuple:
    """One walk_ants output from the walkers' outputs for consecutive shares of the ants."""
    recs, costs, raw, paths, logs = [], [], [], [], []
    p_off = 0
    l_off = 0
    for r in results:
        rec = r[0].copy()
        rec[:, REC_RAW_OFF] += p_off
        rec[:, REC_OPT_OFF] += p_off
        rec[:, REC_LOG_OFF] += l_off
        recs.append(rec)
        costs.append(r[1])
        raw.append(r[2])
        paths.append(r[3])
        logs.append(r[4])
        p_off += len(r[3])
        l_off += len(r[4])
    return (
        np.concatenate(recs),
        np.concatenate(costs),
        np.concatenate(raw),
        np.concatenate(paths) if paths else np.empty(0, dtype=np.int32),
        np.concatenate(logs) if logs else np.empty(0, dtype=np.int64),
    )


class Scratch(NamedTuple):
    """A plan's per-cell working arrays (see rules.Colony and rules.Slot), kept in the
    planner's Workspace between plans: on a large map, faulting in these fresh pages took
    a quarter of a re-plan (25 ms of 1.7 M cells' 30 MB); the next plan resets none of
    them over the map (see `take_scratch`)."""

    key: tuple
    delta: np.ndarray
    dstamp: np.ndarray
    moves: np.ndarray
    parent: np.ndarray
    stamps: list[np.ndarray]
    bases: list[np.ndarray]  # per walker, its Slot's base: (next base, the plan's floor, seen)
    seen: list[np.ndarray]  # per walker, its Slot's list of the cells the plan reached
    dirty: np.ndarray  # int32: the cells a plan's deposits reached (rules.Colony.dirty)
    clean: bool = False  # still zero: prepared, no plan has used it yet


def walker_count(params: ColonyParams, spread: int) -> int:
    """Walker threads of a plan. A spread (ACO-PDG) writes pheromone during the walk and
    the next ant sees it, so the ants walk one after another; every other rule only
    reads shared state.

    Parameters
    ----------
    params : ColonyParams
        The plan's parameters (`threads`: 0 = every available core; `ants`).
    spread : int
        The variant's spread rule (rules.Spread).

    Returns
    -------
    int
        1 <= walkers <= max(1, ants).
    """
    threads = params.threads if params.threads > 0 else available_cores()
    return 1 if spread != Spread.NONE else max(1, min(threads, params.ants))


def take_scratch(workspace: Workspace, walkers: int, deposit: int, merging: int) -> Scratch:
    """Zeroed working arrays for a plan with `walkers` and the rule components `deposit`
    and `merging`: the workspace's spare set when it fits, else new ones (np.full, not
    np.zeros: written once here, sequentially, the pages are not faulted in one by one
    where a path first touches them).

    Parameters
    ----------
    workspace : Workspace
        The working arrays of the plans on the plan's grid (its spare set, its cell count).
    walkers : int
        Walker threads, one stamp array each.
    deposit : int
        The variant's deposit rule (rules.Deposit).
    merging : int
        The variant's merging rule (rules.Merging).

    Returns
    -------
    Scratch
        The arrays, one entry per padded cell (empty where the rules need none).
    """
    n = workspace.cells
    combine_max = deposit == Deposit.DIFFUSE_MAX
    merging = merging != Merging.NONE
    key = (walkers, combine_max, merging)
    spare = workspace.take_spare(key)
    if spare is not None:
        # Only what a plan leaves dirty is reset, and none of it cell by cell over the map:
        # a settled iteration leaves `delta` and `moves` zero (settle.apply_pheromone and
        # merge.merge_paths reset the cells they wrote), `parent` is read only where the
        # merge search wrote it, and the stamps stay (the bases go on above them). Only
        # DIFFUSE_MAX's deposit stamps, whose ids repeat from plan to plan, are cleared.
        if not spare.clean:
            spare.dstamp.fill(0)
        return spare._replace(clean=False)
    return Scratch(
        key,
        delta=np.full(n, 0.0, dtype=np.float64),
        dstamp=np.full(n if combine_max else 0, 0, dtype=np.int64),
        moves=np.full(n if merging else 0, 0, dtype=np.uint8),
        parent=np.full(n if merging else 0, 0, dtype=np.uint8),
        stamps=[np.full(n, 0, dtype=np.int32) for _ in range(walkers)],
        bases=[np.ones(3, dtype=np.int64) for _ in range(walkers)],
        # lists filled from their start, never reset: only the pages a plan lists are touched
        seen=[np.empty(n, dtype=np.int32) for _ in range(walkers)],
        # a list filled from its start, never reset: only the pages a plan lists are touched
        dirty=np.empty(n, dtype=np.int32),
    )
