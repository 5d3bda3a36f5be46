"""Shared pieces of the experiment harness: configuration, the optimum oracle, timed runs,
statistics, JSON output and the machine description.

Conventions: cells are (row, col) as in the core; costs are path lengths in cells (1 per
straight, sqrt(2) per diagonal move); times are wall-clock seconds measured by the core
(`ColonyResult.time_s`, which includes each algorithm's preprocessing). scipy is imported
lazily, only here, for the Dijkstra oracle.
"""

from __future__ import annotations

import datetime as _dt
import json
import math
import os
import platform
import shlex
import sys
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ehaco_ros.core import ColonyParams, ColonyResult, plan
from ehaco_ros.core.grid import path_problem
from ehaco_ros.core.variants import paper_algorithms

# The paper's four algorithms in its Table 4 column order (core/variants.py).
ALGORITHMS = paper_algorithms()
# EH-ACO with the geodesic d of eq (8)/(9) and epsilon GEODESIC_EPSILON (the node's
# default, `ColonyParams.geodesic`); not the paper's algorithm, shown beside it.
GEODESIC = "ehaco-geodesic"
LABELS = {
    "aco": "Traditional ACO",
    "aco-pdg": "ACO-PDG",
    "two-stage": "Two-stage ACO*",
    "ehaco": "EH-ACO (paper, Euclidean)",
    "ehaco-unbounded": "EH-ACO, unbounded backtracking",
    GEODESIC: "EH-ACO (geodesic)",
}
COLORS = {
    "aco": "tab:gray",
    "aco-pdg": "tab:orange",
    "two-stage": "tab:green",
    "ehaco": "tab:blue",
    "ehaco-unbounded": "tab:purple",
    GEODESIC: "tab:red",
}
RECONSTRUCTION_NOTE = (
    "*Two-stage ACO is our reconstruction from the abstract of Chen et al. 2013 "
    "(reading A: BFS scent from the goal, moves restricted to one step closer); "
    "its numbers are not Chen et al.'s."
)


@dataclass
class BenchConfig:
    """What one `bench` invocation asked for.

    `runs` overrides each experiment's default number of seeded runs; `quick` selects the
    small CI form. Results go to out/results/<experiment>.json, figures to out/figures/.
    """

    out: Path
    quick: bool = False
    runs: int | None = None
    seed: int = 0
    progress: bool = True
    command: str = ""
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def results_dir(self) -> Path:
        return self.out / "results"

    @property
    def figures_dir(self) -> Path:
        return self.out / "figures"

    def n_runs(self, full: int, quick: int) -> int:
        """Number of runs: --runs if given, else the experiment's full or quick default."""
        if self.runs is not None:
            return self.runs
        return quick if self.quick else full


def progress(it: Iterable, cfg: BenchConfig, desc: str, total: int | None = None) -> Iterable:
    """A tqdm progress bar on stderr (no-op when disabled)."""
    if not cfg.progress:
        return it
    from tqdm import tqdm

    return tqdm(it, desc=desc, total=total, leave=False, dynamic_ncols=True, file=sys.stderr)


def algorithm_params(name: str, seed: int | None = None, **changes: Any) -> ColonyParams:
    """Table 4 parameters for an algorithm of ALGORITHMS, or for GEODESIC (EH-ACO with
    heuristic "geodesic" and epsilon GEODESIC_EPSILON). EH-ACO is pinned to the paper's
    Euclidean heuristic."""
    from ehaco_ros.core.baselines import params_for
    from ehaco_ros.core.params import GEODESIC_EPSILON

    if name == GEODESIC:
        return params_for(
            "ehaco", heuristic="geodesic", epsilon=GEODESIC_EPSILON, seed=seed, **changes
        )
    if name == "ehaco":
        return params_for("ehaco", heuristic="euclidean", seed=seed, **changes)
    return params_for(name, seed=seed, **changes)


# --------------------------------------------------------------------------- optimum oracle


def dijkstra_field(
    free: np.ndarray, source: tuple[int, int], allow_cut: bool = False
) -> np.ndarray:
    """(H, W) shortest path lengths from `source` (inf = unreachable): the optimum oracle
    (`ehaco_lab.oracle`, scipy Dijkstra on the core's move model)."""
    from ehaco_lab.oracle import distances_from

    return distances_from(free, source, allow_cut)


def optimal_cost(
    free: np.ndarray, start: tuple[int, int], goal: tuple[int, int], allow_cut: bool = False
) -> float:
    """The true optimum start -> goal (cells), inf if there is no path."""
    from ehaco_lab.oracle import optimal_cost as oracle_cost

    return oracle_cost(free, start, goal, allow_cut)


def largest_component(free: np.ndarray) -> np.ndarray:
    """Bool mask of the largest 8-connected (no corner cutting) component of `free`."""
    from scipy.sparse.csgraph import connected_components

    from ehaco_lab.oracle import grid_graph

    n, labels = connected_components(grid_graph(free), directed=False)
    labels = labels.reshape(free.shape)
    counts = np.bincount(labels[free], minlength=n)
    return free & (labels == int(np.argmax(counts)))


def corner_cells(free: np.ndarray) -> tuple[tuple[int, int], tuple[int, int]]:
    """Start and goal at opposite corners: the free cells of the largest component nearest
    (Euclidean) to the top-left and to the bottom-right corner."""
    comp = largest_component(free)
    rows, cols = np.nonzero(comp)
    h, w = free.shape
    i = int(np.argmin(rows**2 + cols**2))
    j = int(np.argmin((h - 1 - rows) ** 2 + (w - 1 - cols) ** 2))
    return (int(rows[i]), int(cols[i])), (int(rows[j]), int(cols[j]))


# --------------------------------------------------------------------------- runs


@dataclass
class Run:
    """One timed colony run. `iter_times[i]` is the wall time (s) from the call to the end of
    iteration i; `history[i]` the best cost after iteration i."""

    result: ColonyResult
    iter_times: np.ndarray
    wall_s: float

    def time_to_cost(self, target: float, tol: float = 1e-9) -> tuple[int | None, float | None]:
        """(1-based iteration, seconds) at which the best cost first reached <= target."""
        h = self.result.history
        hit = np.flatnonzero(h <= target + tol)
        if len(hit) == 0:
            return None, None
        i = int(hit[0])
        return i + 1, float(self.iter_times[i])


def run_plan(
    free: np.ndarray,
    start: tuple[int, int],
    goal: tuple[int, int],
    params: ColonyParams,
    initial_pheromone: np.ndarray | None = None,
    check: bool = True,
) -> Run:
    """Run the colony once, recording per-iteration times; validate the returned path."""
    times: list[float] = []
    t0 = time.perf_counter()

    def cb(_it: int, _path: object, _cost: float) -> None:
        times.append(time.perf_counter() - t0)

    res = plan(free, start, goal, params, callback=cb, initial_pheromone=initial_pheromone)
    wall = time.perf_counter() - t0
    if check and res.success:
        why = path_problem(free, res.path, start, goal, params.allow_corner_cutting)
        if why is not None:
            raise AssertionError(f"{params.algorithm} returned an invalid path: {why}")
    # an iteration ended by stop_at_first_success still calls back; pad for safety
    while len(times) < len(res.history):
        times.append(wall)
    return Run(res, np.asarray(times, dtype=np.float64), wall)


# --------------------------------------------------------------------------- statistics


def finite(values: Iterable[float]) -> np.ndarray:
    a = np.asarray(list(values), dtype=np.float64)
    return a[np.isfinite(a)]


def summary(values: Iterable[float]) -> dict[str, float | int | None]:
    """n, mean, sd, median, p95, min, max of the finite values (None when there are none)."""
    a = finite(values)
    if len(a) == 0:
        return dict(n=0, mean=None, sd=None, median=None, p95=None, min=None, max=None)
    return dict(
        n=int(len(a)),
        mean=float(a.mean()),
        sd=float(a.std(ddof=1)) if len(a) > 1 else 0.0,
        median=float(np.median(a)),
        p95=float(np.percentile(a, 95)),
        min=float(a.min()),
        max=float(a.max()),
    )


def cpu_model() -> str:
    """The CPU model name from /proc/cpuinfo, else what `platform` knows."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine() or "unknown"


def machine_info() -> dict[str, Any]:
    """CPU model and core count (/proc/cpuinfo), OS, Python and library versions."""
    import numba

    info = dict(
        cpu=cpu_model(),
        cores=os.cpu_count(),
        os=f"{platform.system()} {platform.release()}",
        python=platform.python_version(),
        numpy=np.__version__,
        numba=numba.__version__,
    )
    try:
        import scipy

        info["scipy"] = scipy.__version__
    except ImportError:  # pragma: no cover
        pass
    try:
        mem = Path("/proc/meminfo").read_text().split("\n", 1)[0].split()
        info["memory_gb"] = round(int(mem[1]) / 1024 / 1024, 1)
    except (OSError, IndexError, ValueError):
        pass
    return info


def to_jsonable(x: Any) -> Any:
    """numpy scalars/arrays -> Python; inf/nan -> None (JSON has neither)."""
    if isinstance(x, dict):
        return {str(k): to_jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [to_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return to_jsonable(x.tolist())
    if isinstance(x, (np.floating, float)):
        v = float(x)
        return v if math.isfinite(v) else None
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, np.bool_):
        return bool(x)
    return x


def write_result(cfg: BenchConfig, name: str, data: dict[str, Any], started: float) -> Path:
    """Write out/results/<name>.json with the data plus provenance (command, machine, date)."""
    cfg.results_dir.mkdir(parents=True, exist_ok=True)
    doc = dict(
        experiment=name,
        command=cfg.command,
        quick=cfg.quick,
        runs_override=cfg.runs,
        seed=cfg.seed,
        date=_dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
        wall_s=round(time.perf_counter() - started, 1),
        machine=machine_info(),
        **data,
    )
    p = cfg.results_dir / f"{name}.json"
    p.write_text(json.dumps(to_jsonable(doc), indent=1) + "\n")
    return p


def write_csv(cfg: BenchConfig, name: str, header: Sequence[str], rows: Iterable[Sequence]) -> Path:
    """Write out/results/<name>.csv (one row per run, for re-analysis)."""
    import csv

    cfg.results_dir.mkdir(parents=True, exist_ok=True)
    p = cfg.results_dir / f"{name}.csv"
    with p.open("w", newline="") as fh:
        wr = csv.writer(fh)
        wr.writerow(header)
        for r in rows:
            wr.writerow(["" if (isinstance(v, float) and not math.isfinite(v)) else v for v in r])
    return p


def command_line(argv: Sequence[str]) -> str:
    return "python -m ehaco_lab " + " ".join(shlex.quote(a) for a in argv)


def params_dict(p: ColonyParams) -> dict[str, Any]:
    """The parameters worth printing (seed omitted: it varies per run)."""
    d = p.to_dict()
    d.pop("seed", None)
    return d


def cpu_ticks() -> tuple[float, float] | None:
    """(busy, total) seconds of all CPUs since boot from /proc/stat; None where unavailable."""
    from pathlib import Path

    try:
        fields = [int(v) for v in Path("/proc/stat").read_text().split("\n", 1)[0].split()[1:]]
    except (OSError, ValueError):
        return None
    hz = os.sysconf("SC_CLK_TCK")
    idle = fields[3] + (fields[4] if len(fields) > 4 else 0)  # idle + iowait
    total = sum(fields[:8])  # user nice system idle iowait irq softirq steal
    return (total - idle) / hz, total / hz


def own_cpu_s() -> float:
    """CPU seconds of this process and of its reaped children."""
    import resource

    me = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime + kids.ru_utime + kids.ru_stime
