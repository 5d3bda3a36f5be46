"""The kernel warm-up of one configuration: compile (or load from numba's on-disk cache)
the kernels that plans with this configuration run, and nothing else.

The node calls `warm` before it is ready (after its subscriptions and its service are
up), so that no plan pays for a compile: a plan's time budget (2 s by default) is far
shorter than a cold compile. The cache is filled ahead when the package is built or set
up (`fill_cache`, the `warmup` executable), so a start after the README's steps loads
everything. Everything another configuration would need (another algorithm or
heuristic, no traversal cost) compiles on first use, as numba does for any kernel.

What one configuration compiles (`Selection`): the map's kernels (legal moves, the
traversal cost when cost_weight > 0), the plan (its d field and its algorithm's rules
and kernels) in both iteration forms, and the smoothing kernels with `smoothing`. (The
goal tolerance needs no kernel of its own: numpy over the tolerance's window, and the
plan's field.) The plan first runs with a plain callable cancel, so that `walk_ants` and
`settle_iteration` are called from Python (the walker threads of large maps call them
with the same argument types); the chunk driver (`settle.run_iterations`, several
iterations per call on small maps, which reads a CancelToken) compiles last. A caller
may defer that last step (`warm(..., defer_chunks=True)`, the node): plans can run
before it, with tokens that ask for no chunks (`CancelToken(chunked=False)`), at the
same result. No module state is changed: warming may run beside a plan.

ROS-free, like `pipeline`; a tiny map stands in for the real one, since numba compiles
for argument types, not sizes.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Collection
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ehaco_ros.core import (
    CancelToken,
    ColonyParams,
    colony,
    jit,
    merge,
    moves,
    rng,
    settle,
    smoothing,
    variants,
    walk,
)
from ehaco_ros.core import field as geodesic
from ehaco_ros.core.field import band, fill, sweep
from ehaco_ros.mapgrid import MapGrid
from ehaco_ros.pipeline import MaskOptions, Pipeline, PlanningError

# The modules whose numba dispatchers `WarmupReport` counts: every module of the core
# that defines kernels (the field's private helpers included).
KERNEL_MODULES = (jit, moves, rng, fill, band, sweep, walk, merge, settle, variants, smoothing)
CHUNK_DRIVER = "chunk driver"  # the last step, which `warm(..., defer_chunks=True)` may defer
# the kernels that step compiles (its callees are the plan step's already)
CHUNK_KERNELS = (settle.run_iterations.__name__,)


@dataclass(frozen=True)
class Selection:
    """What a configuration needs compiled before its first plan."""

    algorithm: str
    heuristic: str
    weighted: bool  # a traversal cost (cost_weight > 0): the cost kernels and weighted moves
    smoothing: bool  # the node's any-angle smoothing of the final path

    @staticmethod
    def of(params: ColonyParams, smoothing: bool = True) -> Selection:
        """The selection of a node with `params` and `smoothing`.

        Parameters
        ----------
        params : ColonyParams
            Its algorithm, heuristic and cost_weight matter.
        smoothing : bool, optional
            Whether the node smooths its final paths.

        Returns
        -------
        Selection
        """
        return Selection(params.algorithm, params.heuristic, params.cost_weight > 0, smoothing)

    def steps(self) -> tuple[str, ...]:
        """The warm-up's steps in order, as `WarmupReport.steps` names them.

        Returns
        -------
        tuple of str
        """
        last = "smoothing" if self.smoothing else "path cost"
        return ("map", "plan", last, CHUNK_DRIVER)

    def describe(self) -> str:
        """The configuration in words, for the log and the readiness status.

        Returns
        -------
        str
        """
        cost = "a traversal cost" if self.weighted else "no traversal cost"
        smooth = "smoothing" if self.smoothing else "no smoothing"
        return f"algorithm {self.algorithm}, heuristic {self.heuristic}, {cost}, {smooth}"


@dataclass
class WarmupReport:
    """What `warm` did: seconds per step, and the kernel specialisations it compiled or
    loaded from numba's cache (per kernel name; a callee compiled inside its caller is
    counted too, one loaded from the cache inside its caller is not)."""

    selection: Selection
    steps: list[tuple[str, float]] = field(default_factory=list)
    compiled: dict[str, int] = field(default_factory=dict)
    loaded: dict[str, int] = field(default_factory=dict)
    # the deferred chunk driver's step (`warm(..., defer_chunks=True)`): run it once
    rest: Callable[[], None] | None = None

    @property
    def seconds(self) -> float:
        """The steps' total, in seconds."""
        return sum(t for _, t in self.steps)

    def summary(self) -> str:
        """One line for the log.

        Returns
        -------
        str
        """
        parts = ", ".join(f"{name} {t:.2f} s" for name, t in self.steps)
        n_c, n_l = sum(self.compiled.values()), sum(self.loaded.values())
        later = (
            f"; the {CHUNK_DRIVER} of small maps comes next (loaded, or compiled in "
            "2-3 s), their iterations run one by one until it is ready"
            if self.rest is not None
            else ""
        )
        return (
            f"numba kernels for {self.selection.describe()} ready in {self.seconds:.2f} s "
            f"({parts}): {n_c} specialisations compiled here, {n_l} loaded from numba's "
            f"cache; other configurations compile on first use{later}"
        )


def _stats() -> dict[str, tuple[int, int]]:
    """(cache misses, cache hits) per kernel of KERNEL_MODULES."""
    out = {}
    for mod in KERNEL_MODULES:
        for name, f in vars(mod).items():
            stats = getattr(f, "stats", None) if hasattr(f, "signatures") else None
            if stats is not None:
                out[name] = (sum(stats.cache_misses.values()), sum(stats.cache_hits.values()))
    return out


# Core modules whose kernels (or frozen constants) other modules' kernels use: numba keys
# a kernel's cache by its own file only, so a change in one of these leaves the cached
# code of their callers stale (numba's documented limitation).
# the core modules (under core/) whose kernels or constants other modules' kernels use
SHARED_KERNEL_MODULES = ("jit", "moves", "rng", "rules", "walk", "merge", "field/fill")


def drop_stale_cache(folder: Path | None = None, callers: tuple[Path, ...] = ()) -> int:
    """Delete the numba cache files beside the core's sources (core/ and its stage
    packages), and beside `callers`' sources, that are older than the newest of
    SHARED_KERNEL_MODULES.

    An install never changes after its warm-up, so nothing goes; in a checkout an edit
    or a `git checkout` of such a module makes its callers' entries stale, and they
    compile again (an entry naming a type the edit renamed would not even load). A cache
    under NUMBA_CACHE_DIR is not touched.

    Parameters
    ----------
    folder : Path, optional
        The core's source folder (default: the imported ehaco_ros/core).
    callers : tuple of Path, optional
        Other source folders whose kernels call the core's (e.g. the lab's), searched
        as `folder` is.

    Returns
    -------
    int
        Cache files deleted.
    """
    folder = folder or Path(colony.__file__).parent
    sources = [folder / f"{m}.py" for m in SHARED_KERNEL_MODULES]
    newest = max(f.stat().st_mtime for f in sources if f.exists())
    dropped = 0
    for root in (folder, *callers):
        for f in root.glob("**/__pycache__/*.nb[ic]"):
            try:
                if f.stat().st_mtime < newest:
                    f.unlink()
                    dropped += 1
            except FileNotFoundError:  # another process dropped it first
                pass
    return dropped


class FirstUse:
    """The kernel specialisations compiled since the last `check`: after the warm-up,
    a cache miss (another configuration, another CPU) compiles on first use, in a plan;
    the node logs what `check` finds after each plan. Thread-safe.

    `pending` names kernels that a deferred warm-up step (`WarmupReport.rest`) is still
    compiling or loading: their compiles are the warm-up's, not a plan's, and `check`
    leaves them out until `release`."""

    def __init__(self, pending: Collection[str] = ()) -> None:
        self._lock = threading.Lock()
        self._seen = _stats()
        self._pending = frozenset(pending)

    def check(self) -> dict[str, int]:
        """Specialisations compiled per kernel name since the last call (or creation),
        the pending kernels' left out.

        Returns
        -------
        dict of str to int
            Empty when nothing compiled.
        """
        with self._lock:
            now = _stats()
            new = {
                name: miss - self._seen.get(name, (0, 0))[0]
                for name, (miss, _) in now.items()
                if miss > self._seen.get(name, (0, 0))[0] and name not in self._pending
            }
            self._seen = now
        return new

    def release(self) -> None:
        """End the pending kernels' wait (the deferred step ended): what they compiled
        until now was the warm-up's; from now on their compiles are first uses too."""
        with self._lock:
            now = _stats()
            for name in self._pending:
                if name in now:
                    self._seen[name] = now[name]
            self._pending = frozenset()


# The warm-up's map: 10 x 10 cells of 0.1 m with a wall, and mask options under which its
# start and goal stay free and its wall carries a traversal cost. The node's own mask
# options change no kernel's argument types (inflation and thresholds are numpy).
_WALL = (5, slice(1, 8))
_START, _GOAL = (1, 1), (8, 2)
_OPTIONS = MaskOptions(robot_radius=0.0, inflation_radius=0.25)


def _steps(params: ColonyParams, smoothing_on: bool) -> list[tuple[str, Callable[[], None]]]:
    """The warm-up's steps on a new tiny map, as `warm` runs them, in order."""
    sel = Selection.of(params, smoothing_on)
    p = params.replace(ants=2, iterations=2, seed=1, time_budget=0.0, threads=1)
    values = np.zeros((10, 10), dtype=np.int8)
    values[_WALL] = 100
    pipeline = Pipeline(MapGrid(values, 0.1, 0.0, 0.0, 0.0, "map"))
    allow_cut = p.allow_corner_cutting
    planned = None

    def plan(cancel: Callable[[], bool]) -> None:
        nonlocal planned
        try:
            planned = pipeline.plan_cells(_START, _GOAL, p, _OPTIONS, cancel=cancel)
        except PlanningError as e:  # no ant arrived: every kernel was compiled all the same
            planned = e.planned

    def smooth() -> None:
        path = np.array([_START, (2, 2), (3, 3), (4, 3)], dtype=np.int64)
        points = smoothing.smooth_path(planned.free, path, planned.cost, p.cost_weight)
        smoothing.polyline_cost(smoothing.resample(points, 1.0), planned.cost, p.cost_weight)

    def path_cost() -> None:
        points = np.array([_START, _GOAL], dtype=np.float64)
        smoothing.polyline_cost(points, planned.cost, p.cost_weight)

    return [
        ("map", lambda: pipeline.prepare(_OPTIONS, allow_cut, sel.weighted)),
        ("plan", lambda: plan(lambda: False)),  # walk and settle called from Python
        ("smoothing", smooth) if sel.smoothing else ("path cost", path_cost),
        (CHUNK_DRIVER, lambda: plan(CancelToken())),  # the kernels read the token
    ]


def warm(
    params: ColonyParams,
    smoothing_on: bool = True,
    progress: Callable[[str], None] | None = None,
    defer_chunks: bool = False,
) -> WarmupReport:
    """Compile (or load from numba's cache) the kernels of plans with `params` and
    `smoothing_on` on a tiny map, as the node runs them (`Pipeline.plan_cells`, then the
    final path's smoothing and cost). Changes no module state.

    With `defer_chunks` the chunk driver's step, the last, is left to
    `WarmupReport.rest`: after a cache miss it compiles there (2-3 s) while plans run
    without chunks; with the cache filled it loads there in milliseconds. (A process
    that stops before its deferred step ends leaves the chunk driver out of the cache;
    the next start compiles it again, deferred too.)

    Parameters
    ----------
    params : ColonyParams
        The node's colony parameters (algorithm, heuristic, cost_weight matter).
    smoothing_on : bool
        Whether the node smooths its final paths.
    progress : callable, optional
        Called with each step's name (`Selection.steps`) before the step runs.
    defer_chunks : bool, optional
        Leave the chunk driver's step to `WarmupReport.rest`.

    Returns
    -------
    WarmupReport
        Seconds per step, and the specialisations compiled and loaded per kernel.
    """
    report = WarmupReport(Selection.of(params, smoothing_on))
    drop_stale_cache()
    steps = _steps(params, smoothing_on)
    _run_steps(report, steps[:-1], progress)
    if defer_chunks:

        def rest() -> None:
            report.rest = None
            _run_steps(report, steps[-1:], None)

        report.rest = rest
    else:
        _run_steps(report, steps[-1:], progress)
    return report


def _run_steps(
    report: WarmupReport,
    steps: list[tuple[str, Callable[[], None]]],
    progress: Callable[[str], None] | None,
) -> None:
    """Run `steps` in order, adding their seconds and the specialisations they compiled
    and loaded to `report`."""
    before = _stats()
    for name, work in steps:
        if progress is not None:
            progress(name)
        t = time.perf_counter()
        work()
        report.steps.append((name, time.perf_counter() - t))
    for name, (miss, hit) in _stats().items():
        m0, h0 = before.get(name, (0, 0))
        if miss > m0:
            report.compiled[name] = report.compiled.get(name, 0) + miss - m0
        if hit > h0:
            report.loaded[name] = report.loaded.get(name, 0) + hit - h0


def fill_cache(params: ColonyParams, smoothing_on: bool = True) -> list[str]:
    """Fill numba's on-disk cache for a node with `params` and `smoothing_on`: its
    configuration (`warm`), and the field's band and sweep, which maps of more than
    `field.BOUNDED_FIELD_CELLS` cells run (`field.warm`).

    Numba keys its cache by each kernel's source file and that file's modification
    time, so this must run against the files the node will import: after an install,
    with the installed package first on the path (setup.py's install step does).

    Parameters
    ----------
    params : ColonyParams
        The node's colony parameters.
    smoothing_on : bool
        Whether the node smooths its final paths.

    Returns
    -------
    list of str
        One log line per part.
    """
    lines = [warm(params, smoothing_on).summary()]
    lines.append(f"numba kernels of the band and sweep fields ready in {geodesic.warm():.2f} s")
    return lines


def main(argv: list[str] | None = None) -> int:
    """The `warmup` executable: fill numba's cache for the node's configuration (its
    defaults, or a parameters file's), so that the node's next start loads its kernels
    instead of compiling them. Exit status 0, 2 with one line for a bad file, or 130
    with one line when interrupted (SIGINT).

    Parameters
    ----------
    argv : list of str, optional
        The arguments (default: sys.argv[1:]).

    Returns
    -------
    int
        The exit status.
    """
    import argparse
    import sys

    from ehaco_ros.core import InputError, ParamError
    from ehaco_ros.settings import PARAMETERS, Settings, read_params_file

    ap = argparse.ArgumentParser(prog="warmup", description=main.__doc__.splitlines()[0])
    ap.add_argument("--params-file", help="the node's parameters file (default: its defaults)")
    args = ap.parse_args(argv)
    values = {s.name: s.default for s in PARAMETERS}
    try:
        if args.params_file:
            values.update(read_params_file(args.params_file))
        settings = Settings.from_values(values)
    except (InputError, ParamError) as e:
        print(f"warmup: {e}", file=sys.stderr)
        return 2
    try:
        for line in fill_cache(settings.colony, settings.smoothing):
            print(line, flush=True)
    except KeyboardInterrupt:  # Ctrl-C: each kernel compiled so far is cached already
        print("warmup: interrupted; the kernels compiled until now stay cached", file=sys.stderr)
        return 130
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
