#!/usr/bin/env python3
"""Speed, quality and memory benchmark of the planning core (the large-maps issue).

Run from the repository root with the project's virtualenv:

    .venv/bin/python benchmarks/core.py            # full run, a few minutes
    .venv/bin/python benchmarks/core.py --quick    # CI smoke, < 60 s with a warm cache
    .venv/bin/python benchmarks/core.py --json results.json
    .venv/bin/python benchmarks/core.py --only paris-paper   # one target, ~10 s

Every figure is printed next to a reference measured in the same run, and every target
with PASS or MISS (nothing is asserted; the exit status is 0 unless the benchmark fails):

1. the CLI's geodesic default colony (`ColonyParams.geodesic(seed=s,
   stop_at_optimum=True, merge_neighbours=True)`, threads default) on the warehouse
   map's far queries, the longest Paris_0_1024 scenario rows and generated 1000^2 trap
   maps: every plan's stop is "optimal" at the optimum (1e-6), and each plan's time against scipy's
   `dijkstra` call on the same map and start (<= 0.5x on the warehouse and Paris,
   <= 2x on the trap maps, where a Dijkstra call is only 0.1-0.2 s);
2. paper mode (`ColonyParams(seed=s)`, Euclidean d) on the warehouse far query and on
   Paris: time and cost / optimum (reported);
3. ant-steps/s inside the walk (`walk.walk_ants`, one thread, >= 20 M per core) and
   of the whole colony;
4. thread scaling: the same plans with threads=1 and threads=2 (identical results;
   speed-up of the walk phase, the wall time of `walkers.Walks.run`, >= 1.7x, and of
   the whole plan);
5. in fresh subprocesses: the peak memory (VmHWM) of the CLI planning on a generated
   4096^2 Moving AI map, geodesic (<= 1000 MB) and paper mode; import + first plan
   with a warm cache (<= 3 s) and the cold compile (reported).

`--only paris-paper` measures only the paper-mode target (`TARGET_PARIS_PAPER_S`): the
colony's own `time_s` on the longest Paris row (`--scen-rows`), seeds 1..3 (`--seeds`),
`--rounds` times, each plan right after a dijkstra call from the same start, so that
the plan and its reference see the same load.

Reference: `ehaco_lab.oracle.grid_graph` (8-connected, no corner cutting, costs 1 and
sqrt 2) and `scipy.sparse.csgraph.dijkstra(directed=False, indices=start)`, the full
single-source tree (scipy has no goal early exit); the graph build is timed separately.
Timings are medians with (min..max). Other processes skew them: the load average and
the share of the CPUs other processes used during the run are printed.
"""

from __future__ import annotations

import argparse
import contextlib
import datetime
import hashlib
import json
import math
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ehaco_lab.experiments.common import cpu_model, cpu_ticks, own_cpu_s

REPO = Path(__file__).resolve().parents[3]

WAREHOUSE = REPO / "config" / "maps" / "warehouse.yaml"
PARIS = REPO / "data" / "movingai" / "street" / "Paris_0_1024.map"

MAP_SEED = 20240602  # seed of the generated obstacle maps (generate_obstacle_map)
BLOCKED_FRACTION = 0.25  # generate_obstacle_map's default
MEMORY_BLOCKED = 0.2  # the 4096^2 memory-test map
TRAP_SEEDS = (1, 2, 3)  # ehaco_lab.experiments.mapgen.complex_map(1000, seed)

# Targets of the large-maps issue (2-core reference machine).
TARGET_RATIO_MEDIAN = 1.005  # geodesic colony cost / optimum, median
TARGET_RATIO_MAX = 1.01  # ... and max
# each certified geodesic plan <= this x scipy's dijkstra call on the same map and start
TARGET_TIME_VS_DIJKSTRA = {"warehouse": 0.5, "Paris_0_1024": 0.5, "trap": 2.0}
OPTIMAL_RTOL = 1e-6  # "optimal": cost <= optimum x (1 + this)
TARGET_WALK_STEPS_PER_S = 20e6  # ant-steps/s inside walk_ants, one thread
TARGET_WALK_SPEEDUP = 1.7  # walk phase with 2 threads vs 1
TARGET_PEAK_BYTES = 1e9  # CLI geodesic plan on a 4096^2 map (1 GB = 1000 MB)
TARGET_IMPORT_PLAN_S = 3.0  # import ehaco_ros.core + first plan, warm compile cache
TARGET_PARIS_PAPER_S = 1.0  # the 10 x 50 paper-mode colony on a 1024^2 street map

Cell = tuple[int, int]


# --------------------------------------------------------------------------- machine


def _mem_total_bytes() -> int | None:
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemTotal:"):
                return int(line.split()[1]) * 1024
    except OSError:
        pass
    return None


def _git_commit() -> str:
    """The checked-out commit (read-only git calls), '+dirty' if the core has local changes."""
    try:
        head = subprocess.run(
            ["git", "-C", str(REPO), "rev-parse", "--short", "HEAD"],
            capture_output=True,
            text=True,
            check=True,
            timeout=10,
        ).stdout.strip()
        dirty = subprocess.run(
            [
                "git",
                "--no-optional-locks",
                "-C",
                str(REPO),
                "diff",
                "--quiet",
                "HEAD",
                "--",
                "ehaco_ros/core",
            ],
            capture_output=True,
            timeout=10,
        ).returncode
        return head + ("+dirty(ehaco_ros/core)" if dirty else "")
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def machine_info() -> dict:
    """CPU model, core counts, memory, library versions and the numba cache in use."""
    import numba
    import scipy

    try:
        usable = len(os.sched_getaffinity(0))
    except AttributeError:
        usable = os.cpu_count() or 1
    return {
        "date": datetime.datetime.now().astimezone().isoformat(timespec="seconds"),
        "cpu": cpu_model(),
        "cpus": os.cpu_count(),
        "cpus_usable": usable,
        "mem_total_bytes": _mem_total_bytes(),
        "platform": platform.platform(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "numba": numba.__version__,
        "scipy": scipy.__version__,
        "numba_cache_dir": os.environ.get("NUMBA_CACHE_DIR", "(default: __pycache__)"),
        "commit": _git_commit(),
        "package": package_root(),
        "loadavg_start": list(os.getloadavg()),
    }


# --------------------------------------------------------------------------- maps


@dataclass
class Query:
    """One start/goal pair; `optimum` is the reference cost (scen row or dijkstra)."""

    name: str
    start: Cell
    goal: Cell
    optimum: float = math.nan
    dijkstra_s: dict = field(default_factory=dict)  # _stats of the dijkstra call from start
    dijkstra_cost: float = math.nan


@dataclass
class BenchMap:
    """A free mask with its queries and where it came from."""

    name: str
    free: np.ndarray = field(repr=False)
    queries: list[Query]
    source: str
    build_s: dict = field(default_factory=dict)


def map_digest(free: np.ndarray) -> str:
    """Short sha1 of the packed mask, so reruns can check they planned on the same map."""
    return hashlib.sha1(np.packbits(free).tobytes() + str(free.shape).encode()).hexdigest()[:12]


def generate_obstacle_map(
    size: int, seed: int = MAP_SEED, blocked_fraction: float = BLOCKED_FRACTION
) -> tuple[np.ndarray, int]:
    """A size x size free mask of random rectangles and discs ("blobs"), start/goal connected.

    Attempt k draws from ``numpy.random.default_rng([seed, k])``: with probability 1/2 an
    axis-aligned rectangle with sides uniform in [4, 60 s + 4], else a disc of radius
    uniform in [3, 25 s], where s = size / 1000, at a uniform position (clipped at the
    border), until at least `blocked_fraction` of the cells are blocked. A square of side
    max(2, 10 s) is then cleared at the start corner (0, 0) and at the goal corner
    (size-1, size-1). If the goal is not reachable from the start (`core.reachable`, no
    corner cutting), attempt k + 1 follows. Returns (free, attempts used).
    """
    from ehaco_ros.core import reachable

    s = size / 1000.0
    clear = max(2, int(10 * s))
    yy, xx = np.ogrid[:size, :size]
    for attempt in range(100):
        rng = np.random.default_rng([seed, attempt])
        blocked = np.zeros((size, size), dtype=bool)
        target = blocked_fraction * size * size
        n_blocked = 0
        while n_blocked < target:
            r0, c0 = (int(v) for v in rng.integers(0, size, 2))
            if rng.random() < 0.5:
                rh, rw = (int(v) for v in rng.integers(4, int(60 * s) + 5, 2))
                window = blocked[r0 : r0 + rh, c0 : c0 + rw]
                n_blocked += window.size - np.count_nonzero(window)
                window[...] = True
            else:
                rad = rng.uniform(3.0, 25.0 * s)
                a, b = max(0, int(r0 - rad)), min(size, int(r0 + rad) + 1)
                c, d = max(0, int(c0 - rad)), min(size, int(c0 + rad) + 1)
                disc = (yy[a:b] - r0) ** 2 + (xx[:, c:d] - c0) ** 2 <= rad * rad
                window = blocked[a:b, c:d]
                n_blocked += np.count_nonzero(disc & ~window)
                window |= disc
        blocked[:clear, :clear] = False
        blocked[-clear:, -clear:] = False
        free = ~blocked
        if reachable(free, (0, 0))[size - 1, size - 1]:
            return free, attempt + 1
    raise RuntimeError(f"no connected {size}^2 map in 100 attempts (seed {seed})")


def _farthest(free: np.ndarray, graph, cell: Cell) -> tuple[Cell, float]:
    """The reachable cell farthest from `cell` by shortest-path length (first in row-major
    order on ties) and that length."""
    from scipy.sparse.csgraph import dijkstra

    w = free.shape[1]
    d = dijkstra(graph, directed=False, indices=cell[0] * w + cell[1])
    d = np.where(np.isfinite(d), d, -1.0)
    i = int(np.argmax(d))
    return (i // w, i % w), float(d[i])


def load_warehouse(n_queries: int) -> BenchMap:
    """The Nav2 warehouse map and up to 3 far queries in its largest component.

    a, b = `corner_cells(free)` (the component's cells nearest the top-left and the
    bottom-right corner); queries: a -> far(a), b -> far(b), far(a) -> far(far(a)), where
    far(x) is the cell farthest from x by shortest-path length (ties: row-major order).
    """
    from ehaco_lab.experiments.common import corner_cells
    from ehaco_lab.oracle import grid_graph
    from ehaco_ros.maps import load_map

    free = load_map(WAREHOUSE).free
    graph = grid_graph(free)
    a, b = corner_cells(free)
    fa, _ = _farthest(free, graph, a)
    queries = [Query("corner a -> farthest", a, fa)]
    if n_queries >= 2:
        queries.append(Query("corner b -> farthest", b, _farthest(free, graph, b)[0]))
    if n_queries >= 3:
        queries.append(Query("double sweep", fa, _farthest(free, graph, fa)[0]))
    return BenchMap("warehouse", free, queries[:n_queries], f"{WAREHOUSE.relative_to(REPO)}")


def load_paris(path: Path, n_rows: int) -> BenchMap:
    """Paris_0_1024 with the `n_rows` scen rows of longest optimal length (ties: file order)."""
    from ehaco_ros.maps import read_movingai_map, read_scen

    free = read_movingai_map(path)
    rows = read_scen(path.with_name(path.name + ".scen"))
    order = sorted(range(len(rows)), key=lambda i: (-rows[i].optimal_length, i))[:n_rows]
    queries = [
        Query(f"scen row {i + 1}", rows[i].start_cell, rows[i].goal_cell, rows[i].optimal_length)
        for i in order
    ]
    try:
        src = str(path.relative_to(REPO))
    except ValueError:
        src = str(path)
    return BenchMap("Paris_0_1024", free, queries, f"{src} (+ .scen, ehaco_ros.maps)")


def load_trap(seed: int) -> BenchMap:
    """`complex_map(1000, seed)` (concave traps), start/goal = `corner_cells`."""
    from ehaco_lab.experiments.common import corner_cells
    from ehaco_lab.experiments.mapgen import complex_map

    free = complex_map(1000, seed)
    s, g = corner_cells(free)
    return BenchMap(
        f"trap 1000x1000 seed {seed}",
        free,
        [Query("corner to corner", s, g)],
        f"ehaco_lab.experiments.mapgen.complex_map(1000, {seed})",
    )


def write_movingai(free: np.ndarray, path: Path) -> None:
    """`free` as a Moving AI .map file ('.' free, '@' blocked)."""
    h, w = free.shape
    body = np.full((h, w + 1), ord("\n"), dtype=np.uint8)
    body[:, :w] = np.where(free, ord("."), ord("@"))
    with open(path, "wb") as f:
        f.write(f"type octile\nheight {h}\nwidth {w}\nmap\n".encode())
        f.write(body.tobytes())


# --------------------------------------------------------------------------- reference


def _stats(values: Sequence[float]) -> dict:
    v = [float(x) for x in values]
    return {"median": statistics.median(v), "min": min(v), "max": max(v), "n": len(v)}


def time_reference(bm: BenchMap, repeats: int) -> None:
    """Graph build and single-source dijkstra from each query's start, `repeats` times.

    Fills bm.build_s and each query's dijkstra_s / dijkstra_cost; a query without a
    scen optimum takes dijkstra's cost as its optimum.
    """
    from scipy.sparse.csgraph import dijkstra

    from ehaco_lab.oracle import grid_graph

    w = bm.free.shape[1]
    builds = []
    graph = None
    for _ in range(repeats):
        t = time.perf_counter()
        graph = grid_graph(bm.free)
        builds.append(time.perf_counter() - t)
    bm.build_s = _stats(builds)
    for q in bm.queries:
        calls = []
        dist = None
        for _ in range(repeats):
            t = time.perf_counter()
            dist = dijkstra(graph, directed=False, indices=q.start[0] * w + q.start[1])
            calls.append(time.perf_counter() - t)
        q.dijkstra_s = _stats(calls)
        q.dijkstra_cost = float(dist[q.goal[0] * w + q.goal[1]])
        if math.isnan(q.optimum):
            q.optimum = q.dijkstra_cost
    del graph


# --------------------------------------------------------------------------- colony


@contextlib.contextmanager
def phase_timers() -> Iterator[dict]:
    """Time the walk phase while a plan runs, by wrapping what the colony loop calls.

    * `walk.walk_ants` (called as `K.walk_ants` through the module, so wrapping the
      attribute is enough): summed call time, calls, and the steps the walks returned
      (column REC_STEPS of their records). With several threads the calls overlap, so
      this sum is CPU-like time, not wall time.
    * `walkers.Walks.run` (one call per iteration, all its ants on the worker threads):
      summed wall time of the walk phase.
    The wrappers cost ~1 us per call. Restored on exit.
    """
    from ehaco_ros.core import walk, walkers
    from ehaco_ros.core.rules import REC_STEPS

    acc = {
        "walk_ants_s": 0.0,
        "walk_ants_calls": 0,
        "walk_steps": 0,
        "walks_run_s": 0.0,
        "walks_run_calls": 0,
    }
    lock = threading.Lock()
    walk_ants, run = walk.walk_ants, walkers.Walks.run

    def timed_walk_ants(*args: object) -> tuple:
        t = time.perf_counter()
        out = walk_ants(*args)
        dt = time.perf_counter() - t
        steps = int(out[0][:, REC_STEPS].sum())
        with lock:
            acc["walk_ants_s"] += dt
            acc["walk_ants_calls"] += 1
            acc["walk_steps"] += steps
        return out

    def timed_run(self: object, *args: object) -> tuple:
        t = time.perf_counter()
        try:
            return run(self, *args)
        finally:
            acc["walks_run_s"] += time.perf_counter() - t
            acc["walks_run_calls"] += 1

    walk.walk_ants, walkers.Walks.run = timed_walk_ants, timed_run
    try:
        yield acc
    finally:
        walk.walk_ants, walkers.Walks.run = walk_ants, run


def one_plan(free: np.ndarray, q: Query, params: object) -> tuple[dict, object]:
    """One plan on the bool mask (so its time includes preparing the grid and, geodesic,
    the field), with the phase timers; returns (figures, ColonyResult)."""
    from ehaco_ros.core import plan

    with phase_timers() as acc:
        c = time.process_time()
        t = time.perf_counter()
        r = plan(free, q.start, q.goal, params)
        wall = time.perf_counter() - t
        cpu = time.process_time() - c
    dj = q.dijkstra_s.get("median", math.nan)
    return {
        "query": q.name,
        "seed": params.seed,
        "threads": params.threads,
        "heuristic": params.heuristic,
        "success": bool(r.success),
        "wall_s": wall,
        "cpu_s": cpu,
        "cost": r.cost,
        "optimum": q.optimum,
        "cost_ratio": r.cost / q.optimum,
        "dijkstra_s": dj,
        "time_vs_dijkstra": wall / dj,
        "iterations": r.iterations,
        "ant_steps": r.ant_steps,
        "lost_ants": r.lost_ants,
        "stop_reason": r.stop_reason,
        "steps_per_s": r.ant_steps / wall,
        **acc,
        "walk_steps_per_s": acc["walk_steps"] / max(acc["walk_ants_s"], 1e-12),
    }, r


def run_colonies(
    bm: BenchMap,
    make: Callable[[int], object],
    seeds: Sequence[int],
    queries: Sequence[Query] | None = None,
) -> list[dict]:
    """One plan per (query, seed) with params `make(seed)`; prints a line per plan."""
    runs = []
    for q in queries if queries is not None else bm.queries:
        for seed in seeds:
            run, _ = one_plan(bm.free, q, make(seed))
            run["map"] = bm.name
            runs.append(run)
            print(
                f"     {q.name} seed {seed}: {run['wall_s']:.3f} s = "
                f"{run['time_vs_dijkstra']:.2f} x dijkstra ({run['dijkstra_s']:.3f} s), "
                f"cost/optimum {run['cost_ratio']:.5f}, {run['ant_steps'] / 1e6:.2f} M steps, "
                f"{run['lost_ants']} lost, {run['stop_reason']}"
            )
    return runs


def _result_digest(r: object) -> str:
    h = hashlib.sha1(np.ascontiguousarray(r.path).tobytes())
    h.update(np.ascontiguousarray(r.pheromone).tobytes())
    return h.hexdigest()[:12]


def machine_scaling(n: int = 200_000_000) -> float:
    """How much faster two threads run a pure-compute nogil numba loop than one: the most
    any parallel code can gain on this machine at this moment (vCPUs may share a core)."""
    import threading

    import numba as nb

    @nb.njit(nogil=True)
    def spin(k: int) -> float:
        x = 0.0
        for i in range(k):
            x += (i % 7) * 1e-9
        return x

    spin(10)
    t = time.perf_counter()
    spin(n)
    one = time.perf_counter() - t
    workers = [threading.Thread(target=spin, args=(n,)) for _ in range(2)]
    t = time.perf_counter()
    for w in workers:
        w.start()
    for w in workers:
        w.join()
    two = time.perf_counter() - t
    return 2 * one / two


def thread_case(name: str, free: np.ndarray, q: Query, params: object) -> dict:
    """The same plan with threads=1 and threads=2: identical results, walk/plan speed-up."""
    runs = {}
    results = {}
    for th in (1, 2):
        run, r = one_plan(free, q, params.replace(threads=th))
        run["digest"] = _result_digest(r)
        runs[th], results[th] = run, r
        del r
    a, b = results[1], results[2]
    identical = bool(
        np.array_equal(a.path, b.path)
        and a.cost == b.cost
        and a.ant_steps == b.ant_steps
        and runs[1]["digest"] == runs[2]["digest"]
    )
    del results, a, b
    one, two = runs[1], runs[2]
    return {
        "case": name,
        "query": q.name,
        "heuristic": params.heuristic,
        "runs": [one, two],
        "identical": identical,
        "walk_share_1": one["walks_run_s"] / one["wall_s"],
        "walk_speedup": one["walks_run_s"] / max(two["walks_run_s"], 1e-12),
        "plan_speedup": one["wall_s"] / two["wall_s"],
    }


# --------------------------------------------------------------------------- subprocesses


_FIRST_PLAN_CHILD = """
import time
t0 = time.perf_counter()
import ehaco_ros.core as core
t1 = time.perf_counter()
import json
import numpy as np
free = np.ones((64, 64), dtype=bool)
free[0:48, 21] = False
free[16:64, 42] = False
r = core.plan(free, (0, 0), (63, 63), core.ColonyParams(seed=1))
t2 = time.perf_counter()
print(json.dumps({"import_s": t1 - t0, "plan_s": t2 - t1, "success": bool(r.success)}))
"""

_CLI_CHILD = """
import contextlib, io, json, sys, time

def status():
    out = {}
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith(("VmRSS:", "VmHWM:")):
                key, value = line.split(":")
                out[key] = int(value.split()[0]) * 1024
    return out

t = time.perf_counter()
from ehaco_ros.cli import main
after_import = status()
buf = io.StringIO()
with contextlib.redirect_stdout(buf):
    rc = main(sys.argv[1:])
wall = time.perf_counter() - t
peak = status()
res = json.loads(buf.getvalue())
keep = ("success", "cost", "time_s", "iterations", "ant_steps", "lost_ants", "stop_reason")
print(json.dumps({"rc": rc, "cli_wall_s": wall, "after_import": after_import, "end": peak,
                  **{k: res.get(k) for k in keep}}))
"""


def package_root() -> str:
    """The directory holding the `ehaco_ros` package this process imports."""
    import ehaco_ros

    return str(Path(ehaco_ros.__file__).resolve().parent.parent)


def run_child(code: str, args: Sequence[str] = (), env: dict | None = None) -> dict:
    """Run `python -c code args` in a fresh process; its JSON line plus wall time and maxrss.

    The child runs in a neutral directory with the parent's package root first on
    PYTHONPATH, so it imports the same `ehaco_ros` as the parent. It is reaped with
    os.wait4, so `ru_maxrss` is that child's own peak RSS.
    """
    env = dict(os.environ if env is None else env)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (package_root(), env.get("PYTHONPATH")) if p)
    with tempfile.TemporaryFile() as err:
        t = time.perf_counter()
        p = subprocess.Popen(
            [sys.executable, "-c", code, *args],
            stdout=subprocess.PIPE,
            stderr=err,
            env=env,
            cwd=tempfile.gettempdir(),
        )
        out = p.stdout.read() if p.stdout else b""
        _, status, usage = os.wait4(p.pid, 0)
        wall = time.perf_counter() - t
        p.returncode = os.waitstatus_to_exitcode(status)
        if p.stdout:
            p.stdout.close()
        if p.returncode != 0:
            err.seek(0)
            tail = err.read().decode(errors="replace").strip().splitlines()[-5:]
            raise RuntimeError(f"child failed ({p.returncode}): " + " | ".join(tail))
    result = json.loads(out.decode().strip().splitlines()[-1])
    result["process_wall_s"] = wall
    result["ru_maxrss_bytes"] = usage.ru_maxrss * 1024  # Linux: KiB
    return result


def measure_first_plan(repeats: int) -> dict:
    """import ehaco_ros.core + first plan on a 64x64 map, warm cache (one discarded run first)."""
    run_child(_FIRST_PLAN_CHILD)  # makes sure the cache is filled for this interpreter
    runs = [run_child(_FIRST_PLAN_CHILD) for _ in range(repeats)]
    total = [r["import_s"] + r["plan_s"] for r in runs]
    return {
        "runs": runs,
        "import_plus_plan_s": _stats(total),
        "import_s": _stats([r["import_s"] for r in runs]),
        "plan_s": _stats([r["plan_s"] for r in runs]),
        "process_wall_s": _stats([r["process_wall_s"] for r in runs]),
    }


def measure_cold_compile(repeats: int) -> dict:
    """The same child with NUMBA_CACHE_DIR set to a new empty directory each time."""
    runs = []
    for _ in range(repeats):
        cache = tempfile.mkdtemp(prefix="ehaco-numba-cold-")
        try:
            runs.append(run_child(_FIRST_PLAN_CHILD, env={**os.environ, "NUMBA_CACHE_DIR": cache}))
        finally:
            shutil.rmtree(cache, ignore_errors=True)
    return {
        "runs": runs,
        "import_plus_plan_s": _stats([r["import_s"] + r["plan_s"] for r in runs]),
        "plan_s": _stats([r["plan_s"] for r in runs]),
        "process_wall_s": _stats([r["process_wall_s"] for r in runs]),
    }


def measure_memory(size: int, heuristics: Sequence[str]) -> dict:
    """Peak memory (VmHWM) of a fresh process running the CLI on a size^2 generated map.

    The parent generates `generate_obstacle_map(size, blocked_fraction=MEMORY_BLOCKED)`
    and writes it as a Moving AI .map file in a temp directory; the child runs
    `ehaco_ros.cli.main(["plan", MAP, "--start", "0,0", "--goal", "N-1,N-1",
    "--heuristic", H, "--seed", "1", "--json"])` in-process and then reads its own
    /proc/self/status (VmHWM = peak RSS of the process, imports and map reading included).
    """
    free, attempts = generate_obstacle_map(size, blocked_fraction=MEMORY_BLOCKED)
    out = {
        "size": size,
        "digest": map_digest(free),
        "attempts": attempts,
        "blocked": float(1 - free.mean()),
        "runs": {},
    }
    with tempfile.TemporaryDirectory(prefix="ehaco-bench-") as tmp:
        path = Path(tmp) / f"generated_{size}.map"
        write_movingai(free, path)
        del free
        out["file_bytes"] = path.stat().st_size
        for h in heuristics:
            g = f"{size - 1},{size - 1}"
            res = run_child(
                _CLI_CHILD,
                [
                    "plan",
                    str(path),
                    "--start",
                    "0,0",
                    "--goal",
                    g,
                    "--heuristic",
                    h,
                    "--seed",
                    "1",
                    "--json",
                ],
            )
            res["peak_bytes"] = res["end"]["VmHWM"]
            out["runs"][h] = res
    return out


# --------------------------------------------------------------------------- report


def _verdict(ok: bool) -> str:
    return "PASS" if ok else "MISS"


def _mmm(s: dict, scale: float = 1.0, fmt: str = "{:.3f}") -> str:
    """'median (min..max)' of a _stats dict."""
    m, lo, hi = (fmt.format(s[k] * scale) for k in ("median", "min", "max"))
    return f"{m} ({lo}..{hi})"


def _mb(b: float) -> str:
    return f"{b / 1e6:,.0f} MB"


def _print_map(bm: BenchMap) -> None:
    h, w = bm.free.shape
    print(
        f"\n   {bm.name}: {h}x{w}, {1 - bm.free.mean():.1%} blocked, digest "
        f"{map_digest(bm.free)}, {bm.source}; graph build {_mmm(bm.build_s)} s"
    )
    for q in bm.queries:
        agree = (
            ""
            if q.optimum == q.dijkstra_cost
            else (f", dijkstra cost/optimum {q.dijkstra_cost / q.optimum:.6f}")
        )
        print(
            f"     {q.name}: {q.start} -> {q.goal}, optimum {q.optimum:.3f}, dijkstra call "
            f"{_mmm(q.dijkstra_s)} s{agree}"
        )


def run_paris_paper(paris: BenchMap, seeds: Sequence[int], rounds: int) -> dict:
    """`--only paris-paper`: the paper-mode colony (`ColonyParams(seed=s)`, the core's
    defaults) on the Paris queries, `rounds` times over (query, seed). Each plan follows
    a dijkstra call from its start on the same graph, so that drifting load on a shared
    machine moves both. The figure is the plan's own `result.time_s`."""
    from scipy.sparse.csgraph import dijkstra

    from ehaco_lab.oracle import grid_graph
    from ehaco_ros.core import ColonyParams, plan

    w = paris.free.shape[1]
    graph = grid_graph(paris.free)
    runs = []
    for rnd in range(rounds):
        for q in paris.queries:
            for seed in seeds:
                t = time.perf_counter()
                dijkstra(graph, directed=False, indices=q.start[0] * w + q.start[1])
                dj = time.perf_counter() - t
                r = plan(paris.free, q.start, q.goal, ColonyParams(seed=seed))
                run = {
                    "round": rnd,
                    "query": q.name,
                    "seed": seed,
                    "time_s": r.time_s,
                    "dijkstra_s": dj,
                    "time_vs_dijkstra": r.time_s / dj,
                    "cost": r.cost,
                    "cost_ratio": r.cost / q.optimum,
                    "ant_steps": r.ant_steps,
                }
                runs.append(run)
                print(
                    f"     round {rnd + 1}, {q.name} seed {seed}: plan {r.time_s:.3f} s, "
                    f"dijkstra call {dj:.3f} s (x {r.time_s / dj:.2f}), cost/optimum "
                    f"{run['cost_ratio']:.5f}, {r.ant_steps / 1e6:.2f} M steps"
                )
    del graph
    return {
        "runs": runs,
        "time_s": _stats([r["time_s"] for r in runs]),
        "dijkstra_s": _stats([r["dijkstra_s"] for r in runs]),
        "time_vs_dijkstra": _stats([r["time_vs_dijkstra"] for r in runs]),
    }


def _ratio_summary(runs: Sequence[dict]) -> tuple[dict, dict]:
    return _stats([r["cost_ratio"] for r in runs]), _stats([r["time_vs_dijkstra"] for r in runs])


def _finish(
    out: dict,
    targets: list,
    t_start: float,
    ticks0: tuple | None,
    own0: float,
    json_path: str | None,
) -> int:
    """Print the targets and the machine's load during the run; write the JSON file."""
    print("\n== targets")
    for name, value, target, ok in targets:
        verdict = "" if ok is None else _verdict(ok)
        print(f"   {name:<46} {value:>10.3f}   {target:<14} {verdict}")
    out["targets"] = [{"name": n, "value": v, "target": t, "pass": ok} for n, v, t, ok in targets]
    out["machine"]["loadavg_end"] = list(os.getloadavg())
    out["total_s"] = time.perf_counter() - t_start
    ticks1, own1 = cpu_ticks(), own_cpu_s()
    other = None
    if ticks0 and ticks1 and ticks1[1] > ticks0[1]:
        # share of all CPUs' time that other processes kept busy while this ran
        busy = ticks1[0] - ticks0[0] - (own1 - own0)
        other = max(0.0, busy / (ticks1[1] - ticks0[1]))
    out["machine"]["other_processes_cpu_share"] = other
    load_end = " ".join(f"{x:.2f}" for x in out["machine"]["loadavg_end"])
    busy_txt = "n/a" if other is None else f"{other:.0%}"
    print(
        f"\n   total {out['total_s']:.0f} s; load average at end {load_end}; other processes kept "
        f"{busy_txt} of the {out['machine']['cpus']} CPUs busy during the run (0% = quiet machine)"
    )
    if json_path:
        Path(json_path).write_text(json.dumps(out, indent=2, default=float) + "\n")
        print(f"   figures written to {json_path}")
    return 0


def parse_args(argv: Sequence[str] | None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument(
        "--quick",
        action="store_true",
        help="1 seed, 1 query per map, small thread cases: < 60 s, warm cache",
    )
    ap.add_argument("--json", metavar="FILE", help="also write every figure to FILE")
    ap.add_argument("--seeds", type=int, help="colony seeds per query (default 3, quick 1)")
    ap.add_argument("--scen-rows", type=int, help="Paris scen rows (default 3, quick 1)")
    ap.add_argument("--paris", type=Path, default=PARIS, help="Paris_0_1024.map (+ .scen)")
    ap.add_argument("--memory-size", type=int, default=4096, help="side of the memory-test map")
    ap.add_argument(
        "--only",
        choices=["paris-paper"],
        help="measure one target only: paris-paper = the paper-mode Paris colony",
    )
    ap.add_argument(
        "--rounds",
        type=int,
        default=3,
        help="with --only paris-paper: plans per (query, seed) (default 3)",
    )
    ap.add_argument(
        "--skip-subprocess",
        action="store_true",
        help="skip the fresh-process measurements (first plan, cold, memory)",
    )
    return ap.parse_args(argv)


def print_header(out: dict) -> None:
    """Section 0: the machine, versions, commit, numba cache and load; then the in-process
    warm-up (compile or cache load) of the core's kernels."""
    info = machine_info()
    out["machine"] = info
    print("EH-ACO core benchmark (benchmarks/core.py)")
    print(f"  date      {info['date']}   command: {out['command']}")
    print(
        f"  machine   {info['cpu']}, {info['cpus']} CPUs ({info['cpus_usable']} usable), "
        f"{(info['mem_total_bytes'] or 0) / 2**30:.1f} GiB RAM, {info['platform']}"
    )
    print(
        f"  versions  python {info['python']}, numpy {info['numpy']}, numba {info['numba']}, "
        f"scipy {info['scipy']}; commit {info['commit']}"
    )
    load = " ".join(f"{x:.2f}" for x in info["loadavg_start"])
    print(f"  numba cache {info['numba_cache_dir']}")
    print(f"  load average at start {load} (other processes skew the timings)")

    import ehaco_ros.core as core
    from ehaco_ros.core.colony import available_cores

    warm = core.warm()
    out["warmup_s"] = warm
    print(
        f"  in-process core.warm() (compile or cache load): {warm:.2f} s; "
        f"threads default = {available_cores()} usable cores"
    )


def paris_paper_only(args: argparse.Namespace, seeds: list[int], out: dict) -> list:
    """`--only paris-paper`: the paper-mode Paris colony against dijkstra; its targets."""
    paris = load_paris(args.paris, args.scen_rows or 1)
    h, w = paris.free.shape
    print(
        f"\n== paper mode on {paris.name} ({h}x{w}, digest {map_digest(paris.free)}): "
        f"ColonyParams(seed=s), seeds {seeds}, {args.rounds} rounds; reference: scipy "
        f"dijkstra from the same start just before each plan"
    )
    for q in paris.queries:
        print(f"   {q.name}: {q.start} -> {q.goal}, optimum {q.optimum:.3f}")
    pp = run_paris_paper(paris, seeds, args.rounds)
    out["paris_paper"] = pp
    t_med = pp["time_s"]["median"]
    ratio = _mmm(pp["time_vs_dijkstra"], fmt="{:.2f}")
    print(
        f"   plan time (result.time_s) {_mmm(pp['time_s'])} s, dijkstra call "
        f"{_mmm(pp['dijkstra_s'])} s, plan / dijkstra {ratio}"
    )
    return [
        (
            "paper 10x50 colony on Paris (s, median)",
            t_med,
            f"<= {TARGET_PARIS_PAPER_S:g}",
            t_med <= TARGET_PARIS_PAPER_S,
        ),
        ("  scipy dijkstra call, same runs (s)", pp["dijkstra_s"]["median"], "(reference)", None),
        ("  plan time / dijkstra call", pp["time_vs_dijkstra"]["median"], "(report only)", None),
    ]


def map_json(bm: BenchMap) -> dict:
    """A map, its queries and their references as written to the JSON file."""
    return {
        "name": bm.name,
        "shape": list(bm.free.shape),
        "blocked": float(1 - bm.free.mean()),
        "digest": map_digest(bm.free),
        "source": bm.source,
        "build_s": bm.build_s,
        "queries": [
            {
                "name": q.name,
                "start": q.start,
                "goal": q.goal,
                "optimum": q.optimum,
                "dijkstra_s": q.dijkstra_s,
                "dijkstra_cost": q.dijkstra_cost,
            }
            for q in bm.queries
        ],
    }


def maps_and_references(args: argparse.Namespace, out: dict) -> list[BenchMap]:
    """The maps and their queries, each with scipy's dijkstra call timed as the reference."""
    quick = args.quick
    n_rows = args.scen_rows or (1 if quick else 3)
    repeats = 1 if quick else 3
    print(f"\n== maps and reference (scipy dijkstra, full single-source tree, median of {repeats})")
    t = time.perf_counter()
    maps = [load_warehouse(1 if quick else 3), load_paris(args.paris, n_rows)]
    maps += [load_trap(s) for s in (TRAP_SEEDS[:1] if quick else TRAP_SEEDS)]
    for bm in maps:
        time_reference(bm, repeats)
        _print_map(bm)
    print(f"   (maps, queries and references: {time.perf_counter() - t:.1f} s)")
    out["maps"] = [map_json(bm) for bm in maps]
    return maps


def cli_geodesic(seed: int) -> object:
    """The colony of the CLI's `--heuristic geodesic` plans with `seed`."""
    from ehaco_ros.cli import GEODESIC_PLAN_DEFAULTS
    from ehaco_ros.core.variants import params_for

    return params_for("ehaco", heuristic="geodesic", seed=seed, **GEODESIC_PLAN_DEFAULTS)


def geodesic_section(maps: list[BenchMap], seeds: list[int], out: dict) -> dict:
    """Section 1: the CLI's certified geodesic colony on every query, against the optimum
    and the dijkstra call; returns out["geodesic"] plus `time_ok` (every time target met)."""
    from ehaco_ros.core import ColonyParams

    print(
        f"\n== 1. the CLI's geodesic default colony: ColonyParams.geodesic(seed=s, "
        f"stop_at_optimum=True, merge_neighbours=True) "
        f"(epsilon {ColonyParams.geodesic().epsilon:g}, threads default), seeds {seeds}; "
        f"plan time includes preparing the grid and the geodesic field"
    )
    geo: list[dict] = []
    for bm in maps:
        print(f"   {bm.name}")
        geo += run_colonies(bm, cli_geodesic, seeds)
    cr, tr = _ratio_summary(geo)
    geo_ok = cr["median"] <= TARGET_RATIO_MEDIAN and cr["max"] <= TARGET_RATIO_MAX
    certified = all(
        r["stop_reason"] == "optimal" and r["cost_ratio"] <= 1 + OPTIMAL_RTOL for r in geo
    )
    print(
        f"   all {cr['n']} plans: cost/optimum {_mmm(cr, fmt='{:.7f}')} [target median <= "
        f"{TARGET_RATIO_MEDIAN}, max <= {TARGET_RATIO_MAX}: {_verdict(geo_ok)}]"
    )
    print(
        f"   stop 'optimal' at the optimum (1e-6): "
        f"{sum(r['stop_reason'] == 'optimal' for r in geo)}/{len(geo)} "
        f"[{_verdict(certified)}]; iterations {sorted({r['iterations'] for r in geo})}"
    )
    time_ok = True
    for kind, limit in TARGET_TIME_VS_DIJKSTRA.items():
        rs = [r["time_vs_dijkstra"] for r in geo if r["map"].startswith(kind)]
        ok = max(rs) <= limit
        time_ok &= ok
        print(
            f"   {kind}: plan time / dijkstra call median {statistics.median(rs):.2f}, max "
            f"{max(rs):.2f} [target every plan <= {limit:g}x: {_verdict(ok)}]"
        )
    out["geodesic"] = {
        "runs": geo,
        "cost_ratio": cr,
        "time_vs_dijkstra": tr,
        "certified": certified,
    }
    return {**out["geodesic"], "time_ok": time_ok}


def paper_section(
    wh: BenchMap, paris: BenchMap, seeds: list[int], quick: bool, out: dict
) -> dict[str, list[dict]]:
    """Section 2: paper mode (Euclidean d) on Paris, and on the warehouse far query unless
    quick (reported only)."""
    from ehaco_ros.core import ColonyParams

    print(
        f"\n== 2. paper mode: ColonyParams(seed=s) (Euclidean d, epsilon "
        f"{ColonyParams().epsilon:g}, threads default), seeds {seeds}"
    )
    paper: dict[str, list[dict]] = {}
    if not quick:  # 1.5 to 2 minutes a plan: one seed
        print(f"   {wh.name} (far query only, seed {seeds[0]})")
        paper["warehouse"] = run_colonies(
            wh, lambda s: ColonyParams(seed=s), seeds[:1], wh.queries[:1]
        )
    print(f"   {paris.name}")
    paper["paris"] = run_colonies(paris, lambda s: ColonyParams(seed=s), seeds)
    for key, runs in paper.items():
        c, tt = _ratio_summary(runs)
        w_ = _stats([r["wall_s"] for r in runs])
        print(
            f"   {key}: time {_mmm(w_)} s = {_mmm(tt, fmt='{:.1f}')} x dijkstra, "
            f"cost/optimum {_mmm(c, fmt='{:.4f}')} (report only)"
        )
    out["paper"] = paper
    return paper


def _print_thread_case(name: str, c: dict) -> None:
    one, two = c["runs"]
    print(
        f"   {name}: cost/optimum {one['cost_ratio']:.4f}, {one['ant_steps'] / 1e6:.1f} M "
        f"steps, dijkstra call {one['dijkstra_s']:.3f} s"
    )
    for r in (one, two):
        print(
            f"     threads={r['threads']}: plan {r['wall_s']:.3f} s "
            f"({r['steps_per_s'] / 1e6:.2f} M steps/s whole colony), walk phase "
            f"{r['walks_run_s']:.3f} s ({r['walks_run_s'] / r['wall_s']:.0%} of the plan), "
            f"walk_ants {r['walk_ants_s']:.3f} s summed over {r['walk_ants_calls']} calls "
            f"= {r['walk_steps_per_s'] / 1e6:.2f} M steps/s"
        )
    print(
        f"     identical results (path, cost, ant_steps, pheromone): "
        f"{'yes' if c['identical'] else 'NO'}; speed-up walk "
        f"{c['walk_speedup']:.2f}x [target >= {TARGET_WALK_SPEEDUP}: "
        f"{_verdict(c['walk_speedup'] >= TARGET_WALK_SPEEDUP)}], whole plan "
        f"{c['plan_speedup']:.2f}x"
    )


def threads_section(paris: BenchMap, quick: bool, out: dict) -> dict:
    """Sections 3 and 4: ant-steps/s and the speed-up of 2 threads over 1, with the
    machine's own ceiling; returns the figures the targets need."""
    from ehaco_ros.core import ColonyParams

    print(
        "\n== 3./4. walk speed and thread scaling: each plan with threads=1 and threads=2 "
        "(walk = wall time of walkers.Walks.run calls; steps/s in walk_ants at threads=1)"
    )
    ceiling = machine_scaling()
    print(
        f"   machine ceiling, same run: a pure-compute numba loop (no memory traffic) runs "
        f"{ceiling:.2f}x as fast on 2 threads as on 1 (2.00 = two full cores)"
    )
    cases = [("paper, Paris longest row", paris.free, paris.queries[0], ColonyParams(seed=1))]
    big = 1024 if quick else 4096
    free_big, _ = generate_obstacle_map(big, blocked_fraction=MEMORY_BLOCKED)
    q_big = Query("corner to corner", (0, 0), (big - 1, big - 1))
    time_reference(BenchMap(f"generated {big}", free_big, [q_big], ""), 1)
    cases.append(
        (
            f"geodesic, generated {big}^2 (blocked {MEMORY_BLOCKED:.0%}, seed {MAP_SEED})",
            free_big,
            q_big,
            ColonyParams.geodesic(seed=1),
        )
    )
    scaling = []
    for name, free, q, params in cases:
        c = thread_case(name, free, q, params)
        scaling.append(c)
        _print_thread_case(name, c)
    del free_big, cases
    out["scaling"] = scaling
    out["machine_ceiling_2_threads"] = ceiling
    walk1 = [c["runs"][0] for c in scaling]
    walk_sps = statistics.median(r["walk_steps_per_s"] for r in walk1)
    colony_sps = statistics.median(r["steps_per_s"] for r in walk1)
    dominated = [c for c in scaling if c["walk_share_1"] >= 0.5]
    speedups = [c["walk_speedup"] for c in (dominated or scaling)]
    print(
        f"   inside walk_ants, threads=1, median over the cases: {walk_sps / 1e6:.2f} M "
        f"steps/s [target >= {TARGET_WALK_STEPS_PER_S / 1e6:.0f} M: "
        f"{_verdict(walk_sps >= TARGET_WALK_STEPS_PER_S)}]; whole colony "
        f"{colony_sps / 1e6:.2f} M steps/s"
    )
    return {
        "ceiling": ceiling,
        "walk_sps": walk_sps,
        "colony_sps": colony_sps,
        "speedups": speedups,
        "identical": all(c["identical"] for c in scaling),
    }


def subprocess_section(args: argparse.Namespace, out: dict) -> dict:
    """Sections 5 and 6 (unless --skip-subprocess): fresh processes for the CLI's peak
    memory, the first plan with a warm cache and with a cold one."""
    sub: dict = {}
    if not args.skip_subprocess:
        quick = args.quick
        print("\n== 5./6. fresh subprocesses")
        hs = ("geodesic",) if quick else ("geodesic", "euclidean")
        mem = measure_memory(args.memory_size, hs)
        sub["memory"] = mem
        n = mem["size"]
        print(
            f"   CLI plan on generated {n}^2 (seed {MAP_SEED}, {mem['blocked']:.1%} blocked, "
            f"digest {mem['digest']}, .map file {_mb(mem['file_bytes'])}), (0,0) -> "
            f"({n - 1},{n - 1}), --seed 1:"
        )
        for h, r in mem["runs"].items():
            print(
                f"     --heuristic {h}: plan {r['time_s']:.2f} s (CLI {r['cli_wall_s']:.2f} s), "
                f"cost {r['cost']:.1f}, {r['ant_steps'] / 1e6:.1f} M steps; RSS after "
                f"import {_mb(r['after_import']['VmRSS'])}, peak VmHWM "
                f"{_mb(r['peak_bytes'])}"
            )
        fp = measure_first_plan(2 if quick else 5)
        sub["first_plan_warm"] = fp
        print(
            f"   warm cache: import ehaco_ros.core {_mmm(fp['import_s'])} s + first plan "
            f"(64x64) {_mmm(fp['plan_s'])} s = {_mmm(fp['import_plus_plan_s'])} s; "
            f"whole process {_mmm(fp['process_wall_s'])} s"
        )
        cold = measure_cold_compile(1 if quick else 2)
        sub["cold_compile"] = cold
        print(
            f"   cold cache (empty NUMBA_CACHE_DIR): import + first plan "
            f"{_mmm(cold['import_plus_plan_s'])} s, whole process "
            f"{_mmm(cold['process_wall_s'])} s"
        )
    out["subprocess"] = sub
    return sub


def colony_targets(geo: dict, threads: dict, paper: dict[str, list[dict]]) -> list:
    """The in-process targets: (name, value, target text, met or None for report only)."""
    cr, tr = geo["cost_ratio"], geo["time_vs_dijkstra"]
    walk_sps, speedups = threads["walk_sps"], threads["speedups"]
    paris_paper = statistics.median(r["wall_s"] for r in paper["paris"])
    return [
        (
            "geodesic cost/optimum, median",
            cr["median"],
            f"<= {TARGET_RATIO_MEDIAN}",
            cr["median"] <= TARGET_RATIO_MEDIAN,
        ),
        (
            "geodesic cost/optimum, max",
            cr["max"],
            f"<= {TARGET_RATIO_MAX}",
            cr["max"] <= TARGET_RATIO_MAX,
        ),
        (
            "geodesic stop 'optimal' at the optimum, every plan",
            float(geo["certified"]),
            "= 1",
            geo["certified"],
        ),
        (
            "geodesic plan time / dijkstra call, max",
            tr["max"],
            "<= 0.5 (warehouse, Paris), 2 (trap)",
            geo["time_ok"],
        ),
        (
            "M ant-steps/s inside walk_ants, 1 thread",
            walk_sps / 1e6,
            f">= {TARGET_WALK_STEPS_PER_S / 1e6:.0f}",
            walk_sps >= TARGET_WALK_STEPS_PER_S,
        ),
        ("  whole colony, 1 thread (M/s)", threads["colony_sps"] / 1e6, "(report only)", None),
        (
            "walk speed-up, 2 threads (min, walk-bound)",
            min(speedups),
            f">= {TARGET_WALK_SPEEDUP}",
            min(speedups) >= TARGET_WALK_SPEEDUP,
        ),
        ("  machine ceiling, pure compute, 2 threads", threads["ceiling"], "(reference)", None),
        (
            "threads=1 and 2 give identical results",
            float(threads["identical"]),
            "= 1",
            threads["identical"],
        ),
        (
            "paper 10x50 colony on Paris (s, median)",
            paris_paper,
            f"<= {TARGET_PARIS_PAPER_S:g}",
            paris_paper <= TARGET_PARIS_PAPER_S,
        ),
    ]


def subprocess_targets(sub: dict) -> list:
    """The fresh-process targets (none when they were skipped)."""
    if not sub:
        return []
    mem = sub["memory"]
    peak = mem["runs"]["geodesic"]["peak_bytes"]
    fp = sub["first_plan_warm"]["import_plus_plan_s"]["median"]
    targets = [
        (
            f"CLI {mem['size']}^2 geodesic peak VmHWM (MB)",
            peak / 1e6,
            f"<= {TARGET_PEAK_BYTES / 1e6:.0f}",
            peak <= TARGET_PEAK_BYTES,
        )
    ]
    if "euclidean" in mem["runs"]:
        peak_paper = mem["runs"]["euclidean"]["peak_bytes"] / 1e6
        targets.append(("  same, paper mode (MB)", peak_paper, "(report only)", None))
    cold = sub["cold_compile"]["import_plus_plan_s"]["median"]
    return targets + [
        (
            "import + first plan, warm cache (s)",
            fp,
            f"<= {TARGET_IMPORT_PLAN_S:g}",
            fp <= TARGET_IMPORT_PLAN_S,
        ),
        ("cold compile: import + first plan (s)", cold, "(report only)", None),
    ]


def main(argv: Sequence[str] | None = None) -> int:
    args = parse_args(argv)
    seeds = list(range(1, (args.seeds or (1 if args.quick else 3)) + 1))
    t_start = time.perf_counter()
    ticks0, own0 = cpu_ticks(), own_cpu_s()
    out: dict = {"command": " ".join([Path(sys.executable).name, *sys.argv]), "quick": args.quick}
    print_header(out)
    if args.only == "paris-paper":
        targets = paris_paper_only(args, seeds, out)
        return _finish(out, targets, t_start, ticks0, own0, args.json)

    maps = maps_and_references(args, out)
    by_name = {bm.name: bm for bm in maps}
    wh, paris = by_name["warehouse"], by_name["Paris_0_1024"]
    geo = geodesic_section(maps, seeds, out)
    paper = paper_section(wh, paris, seeds, args.quick, out)
    threads = threads_section(paris, args.quick, out)
    sub = subprocess_section(args, out)
    targets = colony_targets(geo, threads, paper) + subprocess_targets(sub)
    return _finish(out, targets, t_start, ticks0, own0, args.json)


if __name__ == "__main__":
    sys.exit(main())
