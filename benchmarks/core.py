#!/usr/bin/env python3
"""Speed benchmark of the planning core (issue 2, "Speed"), rerunnable by anyone.

Run from the repository root with the project's virtualenv:

    .venv/bin/python benchmarks/core.py            # full run, about a minute
    .venv/bin/python benchmarks/core.py --quick    # CI smoke, < 60 s with a warm cache
    .venv/bin/python benchmarks/core.py --json results.json

On the same maps and queries it measures

* the EH-ACO colony (`ehaco_ros.core.plan`, ColonyParams defaults: 10 ants x 50 iterations),
  one plan per seed: wall time, ant-steps per second (the run's `ant_steps` / its wall time,
  one thread), cost / optimum, and where the time goes (numba kernels vs the Python loop);
* the reference shortest-path search `scipy.sparse.csgraph.dijkstra` on the same
  8-connected graph (no corner cutting, costs 1 and sqrt 2): the CSR graph build (numpy)
  and the dijkstra call are timed separately;
* in fresh subprocesses: import + first plan with a warm compile cache, the cold compile
  (NUMBA_CACHE_DIR pointing to an empty directory), and the peak RSS of one plan on a
  4096 x 4096 generated map next to the same process's RSS before planning.

Maps: a 1000 x 1000 generated obstacle map (`generate_obstacle_map`, documented seed,
~25 % blocked, start and goal at opposite corners, connectivity checked with
`core.reachable`) and Moving AI ``street/Paris_0_1024.map`` with the longest rows of its
``.scen`` (their optimal length is the reference cost).

Every target is printed next to its figure with PASS or MISS; nothing is asserted, the
exit status is 0 unless the benchmark itself fails. Timings are medians over repeats
(seeds), with min and max. Other processes on the machine skew them: the load average
and the share of the CPUs other processes used during the run are printed.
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
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from ehaco_ros.bench.common import cpu_model

REPO = Path(__file__).resolve().parent.parent
PARIS_REPO = REPO / "data" / "movingai" / "street" / "Paris_0_1024.map"
PARIS_SHARED = Path("/work/shared/maps/movingai/street/Paris_0_1024.map")

MAP_SEED = 20240602  # seed of the generated obstacle maps (1000^2 and 4096^2)
BLOCKED_FRACTION = 0.25
SQRT2 = math.sqrt(2.0)

# Targets of issue 2 on the 2-core reference machine.
TARGET_STEPS_PER_S = 10e6  # ant-steps per second per core
TARGET_COLONY_S = 1.0  # 10 ants x 50 iterations on a 1024^2 street map, compiled
TARGET_PEAK_BYTES = 2e9  # one plan on a 4096^2 map (SI: 2 GB = 2000 MB)
TARGET_IMPORT_PLAN_S = 3.0  # import ehaco_ros.core + first plan, warm compile cache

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
            capture_output=True, text=True, check=True, timeout=10,
        ).stdout.strip()  # fmt: skip
        dirty = subprocess.run(
            ["git", "--no-optional-locks", "-C", str(REPO), "diff", "--quiet", "HEAD", "--",
             "ehaco_ros/core"],
            capture_output=True, timeout=10,
        ).returncode  # fmt: skip
        return head + ("+dirty(ehaco_ros/core)" if dirty else "")
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def cpu_ticks() -> tuple[float, float] | None:
    """(busy, total) seconds of all CPUs since boot from /proc/stat; None where unavailable."""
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
    """One start/goal pair on a map; `optimum` is the reference cost (scen or dijkstra)."""

    name: str
    start: Cell
    goal: Cell
    optimum: float = math.nan


@dataclass
class BenchMap:
    """A free mask with its queries and where it came from."""

    name: str
    free: np.ndarray = field(repr=False)
    queries: list[Query]
    source: str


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


def _parse_movingai_fallback(path: Path) -> np.ndarray:
    """Minimal Moving AI .map parser ('.', 'G', 'S' free), used only without ehaco_ros.maps."""
    lines = path.read_text().splitlines()
    body = lines[lines.index("map") + 1 :]
    rows = [line for line in body if line.strip()]
    grid = np.array([list(r) for r in rows])
    return np.isin(grid, list(".GS"))


def _parse_scen_fallback(path: Path) -> list[tuple[int, int, int, int, float]]:
    """Minimal .scen parser: (start_x, start_y, goal_x, goal_y, optimal_length) per row."""
    out = []
    for line in path.read_text().splitlines()[1:]:
        f = line.split("\t") if "\t" in line else line.split()
        if len(f) == 9:
            out.append((int(f[4]), int(f[5]), int(f[6]), int(f[7]), float(f[8])))
    return out


def load_paris(path: Path | None, n_rows: int) -> BenchMap:
    """Paris_0_1024 with the `n_rows` scen rows of longest optimal length (ties: file order).

    Prefers the repository copy and reader (`ehaco_ros.maps`); falls back to the shared
    copy and the tiny local parser above, and says so in `source`.
    """
    candidates = [path] if path is not None else [PARIS_REPO, PARIS_SHARED]
    found = next((p for p in candidates if p is not None and p.is_file()), None)
    if found is None:
        raise FileNotFoundError(f"Paris_0_1024.map not found in {', '.join(map(str, candidates))}")
    scen_path = found.with_name(found.name + ".scen")
    try:
        from ehaco_ros.maps import read_movingai_map, read_scen

        free = read_movingai_map(found)
        rows = [(*s.start_xy, *s.goal_xy, s.optimal_length) for s in read_scen(scen_path)]
        reader = "ehaco_ros.maps"
    except ImportError:
        free = _parse_movingai_fallback(found)
        rows = _parse_scen_fallback(scen_path)
        reader = "local fallback parser (ehaco_ros.maps not importable)"
    order = sorted(range(len(rows)), key=lambda i: (-rows[i][4], i))[:n_rows]
    queries = []
    for i in order:
        sx, sy, gx, gy, opt = rows[i]
        queries.append(Query(f"scen row {i + 1}", (sy, sx), (gy, gx), opt))
    return BenchMap("Paris_0_1024", free, queries, f"{found} [{reader}]")


# --------------------------------------------------------------------------- reference


def build_csr(free: np.ndarray, allow_corner_cutting: bool = False):
    """The 8-connected move graph of `free` as a scipy CSR matrix, node = row * W + col.

    Built directly in CSR order with numpy: for each of the 8 moves a bool (H, W) layer of
    legal moves (both cells free; for a diagonal without corner cutting also both side
    cells), stacked to (H, W, 8) so that `nonzero` lists edges sorted by source node.
    Edge weights are 1 (straight) and sqrt 2 (diagonal).
    """
    from scipy.sparse import csr_matrix

    from ehaco_ros.core.grid import MOVES

    h, w = free.shape
    ok = np.zeros((h, w, 8), dtype=bool)
    for k, (dr, dc) in enumerate(MOVES):
        r0, r1 = max(0, -dr), h - max(0, dr)
        c0, c1 = max(0, -dc), w - max(0, dc)
        layer = free[r0:r1, c0:c1] & free[r0 + dr : r1 + dr, c0 + dc : c1 + dc]
        if dr and dc and not allow_corner_cutting:
            layer &= free[r0 + dr : r1 + dr, c0:c1] & free[r0:r1, c0 + dc : c1 + dc]
        ok[r0:r1, c0:c1, k] = layer
    rr, cc, kk = np.nonzero(ok)
    drs = np.array([m[0] for m in MOVES], dtype=np.int64)
    dcs = np.array([m[1] for m in MOVES], dtype=np.int64)
    indices = ((rr + drs[kk]) * w + (cc + dcs[kk])).astype(np.int32)
    data = np.where(kk >= 4, SQRT2, 1.0)
    indptr = np.zeros(h * w + 1, dtype=np.int32)
    np.cumsum(ok.sum(axis=2, dtype=np.int32).ravel(), out=indptr[1:])
    return csr_matrix((data, indices, indptr), shape=(h * w, h * w))


def _stats(values: Sequence[float]) -> dict:
    v = [float(x) for x in values]
    return {"median": statistics.median(v), "min": min(v), "max": max(v), "n": len(v)}


def time_reference(bm: BenchMap, repeats: int) -> dict:
    """Median times of the CSR build and of single-source dijkstra per query.

    `dijkstra(graph, directed=True, indices=start)` computes the full single-source tree
    (scipy has no goal early exit). A query without a scen optimum takes dijkstra's cost.
    """
    from scipy.sparse.csgraph import dijkstra

    w = bm.free.shape[1]
    builds = []
    graph = None
    for _ in range(repeats):
        t = time.perf_counter()
        graph = build_csr(bm.free)
        builds.append(time.perf_counter() - t)
    out = {"build_s": _stats(builds), "edges": int(graph.nnz), "queries": []}
    for q in bm.queries:
        calls = []
        dist = None
        for _ in range(repeats):
            t = time.perf_counter()
            dist = dijkstra(graph, directed=True, indices=q.start[0] * w + q.start[1])
            calls.append(time.perf_counter() - t)
        cost = float(dist[q.goal[0] * w + q.goal[1]])
        if math.isnan(q.optimum):
            q.optimum = cost
        out["queries"].append(
            {"query": q.name, "dijkstra_s": _stats(calls), "cost": cost, "optimum": q.optimum}
        )
    return out


# --------------------------------------------------------------------------- colony


@contextlib.contextmanager
def kernel_timers(module: object | None = None) -> Iterator[dict[str, float]]:
    """Time every kernel the colony loop calls (wrapping the attributes of core.kernels).

    The loop calls `K.<kernel>(...)` through the module, so wrapping the attribute is
    enough; the wrapper costs ~1 us per call (a few hundred calls per plan). Restored on
    exit. Kernels calling kernels (run_ants -> walk_ant) are compiled calls, not seen here.
    `module` replaces core.kernels (for timing experimental kernel modules).
    """
    if module is None:
        from ehaco_ros.core import kernels as module
    K = module

    names = ("run_ants", "merge_paths", "add_path_moves", "shortcut", "diffuse_deposit",
             "cell_path_cost", "apply_pheromone", "bfs_steps", "legal_moves",
             "heuristic_field")  # fmt: skip
    spent: dict[str, float] = dict.fromkeys(names, 0.0)
    originals = {n: getattr(K, n) for n in names if hasattr(K, n)}

    def wrap(name: str, fn: Callable) -> Callable:
        def timed(*args: object) -> object:
            t = time.perf_counter()
            try:
                return fn(*args)
            finally:
                spent[name] += time.perf_counter() - t

        return timed

    for n, fn in originals.items():
        setattr(K, n, wrap(n, fn))
    try:
        yield spent
    finally:
        for n, fn in originals.items():
            setattr(K, n, fn)


def run_colony(bm: BenchMap, seeds: Sequence[int]) -> dict:
    """One default-parameter plan per (query, seed): time, steps/s, cost/optimum, breakdown."""
    from ehaco_ros.core import ColonyParams, plan

    runs = []
    for q in bm.queries:
        for seed in seeds:
            with kernel_timers() as spent:
                c = time.process_time()
                t = time.perf_counter()
                r = plan(bm.free, q.start, q.goal, ColonyParams(seed=seed))
                wall = time.perf_counter() - t
                cpu = time.process_time() - c
            kernels = sum(spent.values())
            runs.append({
                "query": q.name, "seed": seed, "wall_s": wall, "success": r.success,
                "cost": r.cost, "optimum": q.optimum, "cost_ratio": r.cost / q.optimum,
                "iterations": r.iterations, "ant_steps": r.ant_steps,
                "steps_per_s": r.ant_steps / wall, "lost_ants": r.lost_ants, "cpu_s": cpu,
                "steps_per_cpu_s": r.ant_steps / max(cpu, 1e-12),
                "wall_per_cpu": wall / max(cpu, 1e-12),
                "stop_reason": r.stop_reason,
                "run_ants_s": spent["run_ants"], "merge_paths_s": spent["merge_paths"],
                "other_kernels_s": kernels - spent["run_ants"] - spent["merge_paths"],
                "python_s": wall - kernels,
                "run_ants_steps_per_s": r.ant_steps / max(spent["run_ants"], 1e-12),
            })  # fmt: skip
    keys = ("wall_s", "cpu_s", "wall_per_cpu", "steps_per_s", "steps_per_cpu_s", "cost_ratio",
            "ant_steps", "run_ants_s", "merge_paths_s",
            "other_kernels_s", "python_s", "run_ants_steps_per_s")  # fmt: skip
    return {"runs": runs, "summary": {k: _stats([r[k] for r in runs]) for k in keys}}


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

_MEMORY_CHILD = """
import json, sys, time

def status():
    out = {}
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith(("VmRSS:", "VmHWM:")):
                key, value = line.split(":")
                out[key] = int(value.split()[0]) * 1024
    return out

import numpy as np
import ehaco_ros.core as core
after_import = status()
core.warmup()
after_warmup = status()
free = np.load(sys.argv[1])
after_map = status()
h, w = free.shape
t = time.perf_counter()
r = core.plan(free, (0, 0), (h - 1, w - 1),
              core.ColonyParams(seed=1, iterations=int(sys.argv[2])))
wall = time.perf_counter() - t
after_plan = status()
print(json.dumps({
    "after_import": after_import, "after_warmup": after_warmup, "after_map": after_map,
    "after_plan": after_plan, "plan_s": wall, "success": bool(r.success), "cost": r.cost,
    "ant_steps": r.ant_steps, "iterations": r.iterations,
}))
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
            [sys.executable, "-c", code, *args], stdout=subprocess.PIPE, stderr=err,
            env=env, cwd=tempfile.gettempdir(),
        )  # fmt: skip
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


def measure_memory(size: int, iterations: int) -> dict:
    """Peak RSS of a fresh process planning once on a size^2 generated map (seed MAP_SEED).

    The parent generates the map and saves it as .npy, so the child's peak is imports +
    kernels + the map + the plan, with no generator temporaries.
    """
    free, attempts = generate_obstacle_map(size)
    with tempfile.TemporaryDirectory(prefix="ehaco-bench-") as tmp:
        path = os.path.join(tmp, "map.npy")
        np.save(path, free)
        res = run_child(_MEMORY_CHILD, [path, str(iterations)])
    res.update(size=size, iterations_requested=iterations, digest=map_digest(free),
               attempts=attempts, blocked=float(1 - free.mean()))  # fmt: skip
    res["peak_bytes"] = max(res["after_plan"]["VmHWM"], res["ru_maxrss_bytes"])
    res["plan_own_bytes"] = res["after_plan"]["VmHWM"] - res["after_map"]["VmRSS"]
    return res


# --------------------------------------------------------------------------- report


def _verdict(ok: bool) -> str:
    return "PASS" if ok else "MISS"


def _mmm(s: dict, scale: float = 1.0, fmt: str = "{:.3f}") -> str:
    """'median (min..max)' of a _stats dict."""
    m, lo, hi = (fmt.format(s[k] * scale) for k in ("median", "min", "max"))
    return f"{m} ({lo}..{hi})"


def _mb(b: float) -> str:
    return f"{b / 1e6:,.0f} MB"


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument(
        "--quick",
        action="store_true",
        help="few seeds/rows, 1-iteration memory plan: < 60 s with a warm cache",
    )
    ap.add_argument("--json", metavar="FILE", help="also write every figure to FILE")
    ap.add_argument("--seeds", type=int, help="colony seeds per query (default 5, quick 2)")
    ap.add_argument("--scen-rows", type=int, help="Paris scen rows (default 3, quick 1)")
    ap.add_argument("--paris", type=Path, help="path of Paris_0_1024.map (default: repo copy)")
    ap.add_argument("--memory-size", type=int, default=4096, help="side of the memory-test map")
    ap.add_argument(
        "--memory-iterations",
        type=int,
        help="iterations of the memory-test plan (default 50, quick 1)",
    )
    ap.add_argument(
        "--skip-subprocess",
        action="store_true",
        help="skip the fresh-process measurements (first plan, cold, memory)",
    )
    args = ap.parse_args(argv)  # fmt: skip

    try:
        import ehaco_ros  # noqa: F401
    except ImportError:  # not installed: use the checkout this script lives in
        sys.path.insert(0, str(REPO))
    quick = args.quick
    n_seeds = args.seeds or (2 if quick else 5)
    n_rows = args.scen_rows or (1 if quick else 3)
    repeats = 2 if quick else 5
    mem_iters = args.memory_iterations or (1 if quick else 50)
    seeds = list(range(1, n_seeds + 1))
    t_start = time.perf_counter()
    ticks0, own0 = cpu_ticks(), own_cpu_s()
    out: dict = {"command": " ".join([Path(sys.executable).name, *sys.argv]), "quick": quick}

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
    print(f"  ehaco_ros from {info['package']}; numba cache {info['numba_cache_dir']}")
    print(f"  load average at start {load} (other processes skew the timings)")

    import ehaco_ros.core as core

    warm = core.warmup()
    out["warmup_s"] = warm
    print(f"  in-process core.warmup() (compile or cache load): {warm:.2f} s")
    print(f"  colony: ColonyParams() defaults (EH-ACO, 10 ants x 50 iterations), seeds {seeds}, "
          f"one thread; timings are median (min..max)")  # fmt: skip

    maps = []
    t = time.perf_counter()
    free, attempts = generate_obstacle_map(1000)
    gen_s = time.perf_counter() - t
    maps.append(BenchMap(
        "generated 1000x1000", free, [Query("corner to corner", (0, 0), (999, 999))],
        f"generate_obstacle_map(1000, seed={MAP_SEED}, blocked_fraction={BLOCKED_FRACTION}), "
        f"attempt {attempts}, {gen_s:.2f} s",
    ))  # fmt: skip
    maps.append(load_paris(args.paris, n_rows))

    out["maps"] = []
    for bm in maps:
        h, w = bm.free.shape
        blocked = 1.0 - float(bm.free.mean())
        print(f"\n== {bm.name}: {h}x{w}, {blocked:.1%} blocked, digest {map_digest(bm.free)}")
        print(f"   source: {bm.source}")
        ref = time_reference(bm, repeats)
        print(f"   reference scipy dijkstra, {ref['edges']:,} directed edges; graph build "
              f"(numpy -> CSR) {_mmm(ref['build_s'])} s")  # fmt: skip
        for q, rq in zip(bm.queries, ref["queries"], strict=True):
            print(f"   {q.name}: start {q.start} goal {q.goal}  optimum {q.optimum:.3f}  "
                  f"dijkstra call {_mmm(rq['dijkstra_s'])} s, cost/optimum "
                  f"{rq['cost'] / q.optimum:.6f}")  # fmt: skip
        col = run_colony(bm, seeds)
        for r in col["runs"]:
            print(f"   colony {r['query']} seed {r['seed']}: {r['wall_s']:.3f} s "
                  f"(CPU {r['cpu_s']:.3f} s), "
                  f"{r['ant_steps'] / 1e6:.1f} M steps, {r['steps_per_s'] / 1e6:.2f} M steps/s, "
                  f"cost/optimum {r['cost_ratio']:.4f}, {r['stop_reason']}")  # fmt: skip
        s = col["summary"]
        dj = statistics.median(rq["dijkstra_s"]["median"] for rq in ref["queries"])
        print(
            f"   colony wall        {_mmm(s['wall_s'])} s  "
            f"(= {s['wall_s']['median'] / dj:.0f}x the dijkstra call, "
            f"{s['wall_s']['median'] / (dj + ref['build_s']['median']):.1f}x build + call)"
        )
        print(
            f"   colony CPU time    {_mmm(s['cpu_s'])} s  (wall / CPU "
            f"{_mmm(s['wall_per_cpu'], fmt='{:.2f}')}; > 1 = the process waited for a core)"
        )
        print(
            f"   ant-steps/s        {_mmm(s['steps_per_s'], 1e-6, '{:.2f}')} M "
            f"[target >= {TARGET_STEPS_PER_S / 1e6:.0f} M per core: "
            f"{_verdict(s['steps_per_s']['median'] >= TARGET_STEPS_PER_S)}]"
        )
        print(
            f"   per CPU-second     {_mmm(s['steps_per_cpu_s'], 1e-6, '{:.2f}')} M "
            f"[{_verdict(s['steps_per_cpu_s']['median'] >= TARGET_STEPS_PER_S)} on CPU time]"
        )
        print(f"   cost / optimum     {_mmm(s['cost_ratio'], fmt='{:.4f}')}")
        print(
            f"   time split (median s): run_ants {s['run_ants_s']['median']:.3f}, merge_paths "
            f"{s['merge_paths_s']['median']:.3f}, other kernels "
            f"{s['other_kernels_s']['median']:.3f}, Python loop {s['python_s']['median']:.3f}; "
            f"inside run_ants {s['run_ants_steps_per_s']['median'] / 1e6:.2f} M steps/s"
        )
        out["maps"].append({
            "name": bm.name, "shape": [h, w], "blocked": blocked, "digest": map_digest(bm.free),
            "source": bm.source, "queries": [asdict(q) for q in bm.queries],
            "reference": ref, "colony": col,
        })  # fmt: skip

    sub: dict = {}
    if not args.skip_subprocess:
        print("\n== fresh subprocesses")
        fp = measure_first_plan(repeats)
        sub["first_plan_warm"] = fp
        print(f"   warm cache: import ehaco_ros.core {_mmm(fp['import_s'])} s + first plan "
              f"(64x64) {_mmm(fp['plan_s'])} s = {_mmm(fp['import_plus_plan_s'])} s; "
              f"whole process {_mmm(fp['process_wall_s'])} s")  # fmt: skip
        cold = measure_cold_compile(1 if quick else 2)
        sub["cold_compile"] = cold
        print(f"   cold cache (empty NUMBA_CACHE_DIR): import + first plan "
              f"{_mmm(cold['import_plus_plan_s'])} s, whole process "
              f"{_mmm(cold['process_wall_s'])} s")  # fmt: skip
        mem = measure_memory(args.memory_size, mem_iters)
        sub["memory"] = mem
        print(f"   {mem['size']}^2 generated map (seed {MAP_SEED}, {mem['blocked']:.1%} blocked, "
              f"digest {mem['digest']}), ColonyParams(seed=1, iterations={mem_iters}): "
              f"{mem['plan_s']:.1f} s, {mem['ant_steps'] / 1e6:.0f} M steps, cost "
              f"{mem['cost']:.1f}")  # fmt: skip
        print(
            f"   RSS after imports {_mb(mem['after_import']['VmRSS'])}, after warmup "
            f"{_mb(mem['after_warmup']['VmRSS'])}, with map {_mb(mem['after_map']['VmRSS'])}; "
            f"peak {_mb(mem['peak_bytes'])} (plan's own {_mb(mem['plan_own_bytes'])})"
        )
    out["subprocess"] = sub

    paris = next(m for m in out["maps"] if m["name"] == "Paris_0_1024")["colony"]["summary"]
    runs = [r for m in out["maps"] for r in m["colony"]["runs"]]
    sps = statistics.median(r["steps_per_s"] for r in runs)
    sps_cpu = statistics.median(r["steps_per_cpu_s"] for r in runs)
    targets = [
        ("ant-steps/s per core, all colony runs (M)", sps / 1e6,
         f">= {TARGET_STEPS_PER_S / 1e6:.0f}", sps >= TARGET_STEPS_PER_S),
        ("  same, per CPU-second (M)", sps_cpu / 1e6, f">= {TARGET_STEPS_PER_S / 1e6:.0f}",
         sps_cpu >= TARGET_STEPS_PER_S),
        ("10x50 colony on Paris_0_1024 (s, median)", paris["wall_s"]["median"],
         f"<= {TARGET_COLONY_S:.0f}", paris["wall_s"]["median"] <= TARGET_COLONY_S),
        ("  same, CPU time (s)", paris["cpu_s"]["median"], f"<= {TARGET_COLONY_S:.0f}",
         paris["cpu_s"]["median"] <= TARGET_COLONY_S),
    ]  # fmt: skip
    if sub:
        mem = sub["memory"]
        fp = sub["first_plan_warm"]["import_plus_plan_s"]["median"]
        targets += [
            (f"{mem['size']}^2 plan peak RSS (MB, {mem_iters} it.)", mem["peak_bytes"] / 1e6,
             f"<= {TARGET_PEAK_BYTES / 1e6:.0f}", mem["peak_bytes"] <= TARGET_PEAK_BYTES),
            ("import + first plan, warm cache (s)", fp, f"<= {TARGET_IMPORT_PLAN_S:.0f}",
             fp <= TARGET_IMPORT_PLAN_S),
            ("cold compile: import + first plan (s)",
             sub["cold_compile"]["import_plus_plan_s"]["median"], "(report only)", None),
        ]  # fmt: skip
    print("\n== targets")
    for name, value, target, ok in targets:
        verdict = "" if ok is None else _verdict(ok)
        print(f"   {name:<44} {value:>10.2f}   {target:<14} {verdict}")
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
        f"{busy_txt} of the {info['cpus']} CPUs busy during the run (0% = quiet machine)"
    )
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=2, default=float) + "\n")
        print(f"   figures written to {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
