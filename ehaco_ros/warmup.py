"""The kernel warm-up of one configuration: compile (or load from numba's on-disk cache)
the kernels that plans with this configuration run, and nothing else.

The node calls `warm` before it is ready (after its subscriptions and its service are
up), so that no plan pays for a compile: a plan's time budget (2 s by default) is far
shorter than a cold compile. Everything another configuration would need (another
algorithm or heuristic, no traversal cost, the full set that `core.warmup` compiles)
compiles on first use, as numba does for any kernel.

What one configuration compiles (`Selection`): the map's kernels (legal moves, the
traversal cost when cost_weight > 0), reachability (a blocked goal moves within the
goal tolerance), the plan (its d field and its algorithm's rules and kernels) in both
iteration forms, and the smoothing kernels with `smoothing`. The two forms share their
kernels: the chunked form (`kernels.run_iterations`, maps below
`colony._INLINE_CELLS` cells) calls `walk_ants` and `settle_iteration` with exactly
the argument types that the walker-thread form (larger maps) calls them with from
Python, so compiling the chunked form compiles the walker-thread form too; running it
as well costs milliseconds and makes sure a large map's first plan compiles nothing.

ROS-free, like `pipeline`; a tiny map stands in for the real one, since numba compiles
for argument types, not sizes.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ehaco_ros.core import CancelToken, ColonyParams, colony, kernels, reachable, smoothing
from ehaco_ros.mapgrid import MapGrid
from ehaco_ros.pipeline import MaskOptions, Pipeline, PlanningError

# The modules whose numba dispatchers `Report` counts.
KERNEL_MODULES = (kernels, smoothing)
FORMS = ("chunked", "walker threads")


@dataclass(frozen=True)
class Selection:
    """What a configuration needs compiled before its first plan."""

    algorithm: str
    heuristic: str
    weighted: bool  # a traversal cost (cost_weight > 0): the cost kernels and weighted moves
    smoothing: bool  # the node's any-angle smoothing of the final path
    forms: tuple[str, ...] = FORMS

    @staticmethod
    def of(params: ColonyParams, smoothing: bool = True) -> Selection:
        return Selection(params.algorithm, params.heuristic, params.cost_weight > 0, smoothing)

    def steps(self) -> tuple[str, ...]:
        """The warm-up's steps in order, as `Report.steps` names them."""
        last = "smoothing" if self.smoothing else "path cost"
        return ("map", "goal tolerance", "plan", *self.forms[1:], last)

    def describe(self) -> str:
        cost = "a traversal cost" if self.weighted else "no traversal cost"
        smooth = "smoothing" if self.smoothing else "no smoothing"
        return f"algorithm {self.algorithm}, heuristic {self.heuristic}, {cost}, {smooth}"


@dataclass
class Report:
    """What `warm` did: seconds per step, and the kernel specialisations it compiled or
    loaded from numba's cache (per kernel name; a callee compiled inside its caller is
    counted too, one loaded from the cache inside its caller is not)."""

    selection: Selection
    steps: list[tuple[str, float]] = field(default_factory=list)
    compiled: dict[str, int] = field(default_factory=dict)
    loaded: dict[str, int] = field(default_factory=dict)

    @property
    def seconds(self) -> float:
        return sum(t for _, t in self.steps)

    def summary(self) -> str:
        """One line for the log."""
        parts = ", ".join(f"{name} {t:.2f} s" for name, t in self.steps)
        n_c, n_l = sum(self.compiled.values()), sum(self.loaded.values())
        return (
            f"numba kernels for {self.selection.describe()} ready in {self.seconds:.2f} s "
            f"({parts}): {n_c} specialisations compiled, {n_l} loaded from numba's cache; "
            "other configurations compile on first use"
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


# The warm-up's map: 10 x 10 cells of 0.1 m with a wall, and mask options under which its
# start and goal stay free and its wall carries a traversal cost. The node's own mask
# options change no kernel's argument types (inflation and thresholds are numpy).
_WALL = (5, slice(1, 8))
_START, _GOAL = (1, 1), (8, 2)
_OPTIONS = MaskOptions(robot_radius=0.0, inflation_radius=0.25)


def warm(params: ColonyParams, smoothing_on: bool = True) -> Report:
    """Compile the kernels of plans with `params` and `smoothing_on` (the node's settings)
    on a tiny map, as the node runs them (`Pipeline.plan_cells` with a CancelToken, then
    the final path's smoothing and cost); returns what it did.

    Runs the walker-thread form by lowering `colony._INLINE_CELLS` for one plan: call it
    while no other plan runs (the node calls it before it is ready)."""
    sel = Selection.of(params, smoothing_on)
    report = Report(sel)
    before = _stats()
    p = params.replace(ants=2, iterations=2, seed=1, time_budget=0.0, threads=1)
    values = np.zeros((10, 10), dtype=np.int8)
    values[_WALL] = 100
    pipeline = Pipeline(MapGrid(values, 0.1, 0.0, 0.0, 0.0, "map"))
    allow_cut = p.allow_corner_cutting
    planned = None

    def step(name: str, work: Callable[[], object]) -> None:
        t = time.perf_counter()
        work()
        report.steps.append((name, time.perf_counter() - t))

    def plan() -> None:
        nonlocal planned
        try:
            planned = pipeline.plan_cells(_START, _GOAL, p, _OPTIONS, cancel=CancelToken())
        except PlanningError as e:  # no ant arrived: every kernel was compiled all the same
            planned = e.planned

    def walkers() -> None:
        inline = colony._INLINE_CELLS
        colony._INLINE_CELLS = 0  # every map walks on the walker threads
        try:
            plan()
        finally:
            colony._INLINE_CELLS = inline

    def smooth() -> None:
        path = np.array([_START, (2, 2), (3, 3), (4, 3)], dtype=np.int64)
        points = smoothing.smooth_path(planned.free, path, planned.cost, p.cost_weight)
        smoothing.polyline_cost(smoothing.resample(points, 1.0), planned.cost, p.cost_weight)

    def path_cost() -> None:
        points = np.array([_START, _GOAL], dtype=np.float64)
        smoothing.polyline_cost(points, planned.cost, p.cost_weight)

    step("map", lambda: pipeline.prepare(_OPTIONS, allow_cut, sel.weighted))
    free = pipeline.masks(_OPTIONS)[2]
    step("goal tolerance", lambda: reachable(free, _START, allow_cut))
    step("plan", plan)
    if "walker threads" in sel.forms:
        step("walker threads", walkers)
    step(*(("smoothing", smooth) if sel.smoothing else ("path cost", path_cost)))
    for name, (miss, hit) in _stats().items():
        m0, h0 = before.get(name, (0, 0))
        if miss > m0:
            report.compiled[name] = miss - m0
        if hit > h0:
            report.loaded[name] = hit - h0
    return report
