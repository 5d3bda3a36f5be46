"""The node's kernel warm-up (ehaco_ros.warmup): what a configuration compiles, that a
second start loads it from numba's cache, and the `warmup` executable that fills the
cache ahead.

The compile checks run fresh processes with an empty NUMBA_CACHE_DIR (a fresh install),
since this test process may have compiled any kernel already.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from ehaco_ros.core import ColonyParams
from ehaco_ros.settings import NODE_COLONY_DEFAULTS, node_colony
from ehaco_ros.warmup import Selection

REPO = Path(__file__).resolve().parents[1]
NODE = {k: v for k, v in NODE_COLONY_DEFAULTS.items() if k != "seed"}
# the node's default path: map (legal moves, traversal cost), geodesic field, both
# iteration forms, smoothing and the smoothed path's cost
NODE_KERNELS = (
    "legal_moves_into",
    "distance_lookup",
    "geodesic_fill",
    "run_iterations",
    "walk_ants",
    "settle_iteration",
    "_smooth_indices",
    "_polyline_cost",
)

# argv: the configuration, smoothing. The warm-up as the node runs it (the chunk driver
# deferred after a cache miss), a plan on another map of the same configuration without
# chunks before the deferred part and one with chunks after it, through the pipeline as
# the node plans, then plans to a blocked goal and to a goal in an enclosed pocket, both
# with a goal tolerance: what each compiled.
_CHILD = """
import json, sys
import numpy as np
from ehaco_ros.core import CancelToken, ColonyParams
from ehaco_ros.mapgrid import MapGrid
from ehaco_ros.pipeline import MaskOptions, Pipeline, PlanningError
from ehaco_ros.warmup import KERNEL_MODULES, _stats, warm
kw, smooth = (json.loads(a) for a in sys.argv[1:3])
params = ColonyParams(**kw).validate()
values = np.zeros((40, 30), dtype=np.int8)
values[20, 0:25] = 100
values[30:36, 10:16] = 100
values[32:34, 12:14] = 0  # a pocket no path enters
pipe = Pipeline(MapGrid(values, 0.05, 0.0, 0.0, 0.0, "map"))
opts = MaskOptions(robot_radius=0.1, inflation_radius=0.3)
def plan_compiled(token, goal=(37, 2), tolerance=0.0):
    before = _stats()
    try:
        r = pipe.plan_cells((2, 2), goal, params.replace(seed=3), opts, tolerance,
                            cancel=token, smooth=True)
    except PlanningError as e:  # no path is fine: the kernels ran
        r = e.planned
    after = _stats()
    return r.result.cost, {n: m - before.get(n, (0, 0))[0] for n, (m, _) in after.items()
                           if m > before.get(n, (0, 0))[0]}
first = warm(params, smooth, defer_chunks=True)
deferred = first.rest is not None
before_rest, summary_before_rest = dict(first.compiled), first.summary()
cost_unchunked, unchunked = plan_compiled(CancelToken(chunked=False))
if deferred:
    first.rest()
again = warm(params, smooth)
cost_chunked, chunked = plan_compiled(CancelToken())
tolerance = {str(goal): plan_compiled(CancelToken(), goal, 0.5)[1]
             for goal in ((20, 5), (33, 12))}
sigs = {n: len(f.signatures) for m in KERNEL_MODULES for n, f in vars(m).items()
        if hasattr(f, "signatures") and f.signatures}
print(json.dumps({"compiled": first.compiled, "loaded": first.loaded,
                  "deferred": deferred, "before_rest": before_rest,
                  "steps": [s for s, _ in first.steps], "again": again.compiled,
                  "unchunked_compiled": unchunked, "plan_compiled": chunked,
                  "tolerance_compiled": tolerance,
                  "costs": [cost_unchunked, cost_chunked], "signatures": sigs,
                  "summary": first.summary(), "summary_before_rest": summary_before_rest}))
"""


def warm_in_fresh_process(cache: Path, kw: dict, smooth: bool) -> subprocess.Popen:
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache), "PYTHONPATH": str(REPO)}
    args = (json.dumps(a) for a in (kw, smooth))
    return subprocess.Popen(
        [sys.executable, "-c", _CHILD, *args],
        env=env,
        stdout=subprocess.PIPE,
        text=True,
    )


def result(proc: subprocess.Popen) -> dict:
    out, _ = proc.communicate(timeout=600)
    assert proc.returncode == 0
    return json.loads(out.strip().splitlines()[-1])


def test_selection_names_the_configured_path():
    node = Selection.of(node_colony(), smoothing=True)
    assert (node.algorithm, node.heuristic, node.weighted) == ("ehaco", "geodesic", True)
    assert node.steps() == ("map", "plan", "smoothing", "chunk driver")
    assert node.describe() == ("algorithm ehaco, heuristic geodesic, a traversal cost, smoothing")
    plain = Selection.of(ColonyParams(algorithm="aco"), smoothing=False)
    assert (plain.algorithm, plain.heuristic, plain.weighted) == ("aco", "euclidean", False)
    assert plain.steps()[-2:] == ("path cost", "chunk driver")


def test_a_cold_warm_up_compiles_the_configured_path_once_and_nothing_else(tmp_path):
    configs = {
        "node": (NODE, True),
        "euclidean": (dict(NODE, heuristic="euclidean", cost_weight=0.0), False),
    }
    procs = {}
    for name, (kw, smooth) in configs.items():
        (tmp_path / name).mkdir()
        procs[name] = warm_in_fresh_process(tmp_path / name, kw, smooth)
    got = {name: result(p) for name, p in procs.items()}

    node = got["node"]
    assert node["steps"] == list(Selection.of(node_colony(), True).steps())
    compiled = node["compiled"]
    for kernel in NODE_KERNELS:
        assert compiled.get(kernel) == 1, (kernel, compiled)
    # other heuristics' and algorithms' kernels compile on first use
    for kernel in ("heuristic_field", "reaches", "potential_force_dir"):
        assert kernel not in compiled, (kernel, compiled)
    # one specialisation per kernel (grow: one per element type), no Literal duplicates
    assert {k: n for k, n in compiled.items() if n != 1} == {"grow": 3}, compiled
    assert node["loaded"] == {}
    assert node["again"] == {}  # a second warm-up compiles nothing
    # a plan of the warmed configuration on another map compiles nothing either
    assert node["plan_compiled"] == {}, node["plan_compiled"]
    # and no goal tolerance does, into an obstacle or into an unreachable pocket
    assert node["tolerance_compiled"] == {"(20, 5)": {}, "(33, 12)": {}}, node
    assert "0 loaded from numba's cache" in node["summary"]
    # the cache miss deferred the chunk driver: the plan before it ran without chunks,
    # compiled nothing and found what the chunked plan after it found
    assert node["deferred"] and "comes next" in node["summary_before_rest"]
    assert "comes next" not in node["summary"]
    assert "run_iterations" not in node["before_rest"], node["before_rest"]
    assert node["unchunked_compiled"] == {}, node["unchunked_compiled"]
    assert node["costs"][0] == node["costs"][1]

    plain = got["euclidean"]["compiled"]
    assert plain.get("heuristic_field") == 1 and plain.get("reaches") == 1, plain
    for kernel in ("geodesic_fill", "distance_lookup", "_smooth_indices", "_segment_walk"):
        assert kernel not in plain, (kernel, plain)
    assert got["euclidean"]["steps"][-2:] == ["path cost", "chunk driver"]
    assert got["euclidean"]["plan_compiled"] == {}, got["euclidean"]["plan_compiled"]

    # a later start with the cache filled loads the kernels and compiles none
    warm_start = result(warm_in_fresh_process(tmp_path / "node", NODE, True))
    assert warm_start["compiled"] == {}
    # its deferred chunk driver loads too (the first start's deferred step cached it)
    assert warm_start["deferred"] and "run_iterations" in warm_start["loaded"]
    assert {"run_iterations", "walk_ants", "settle_iteration"} <= set(warm_start["loaded"])


def test_the_warmup_executable_fills_the_cache_for_a_params_file(tmp_path):
    params = tmp_path / "params.yaml"
    params.write_text("/**:\n  ros__parameters:\n    heuristic: octile\n    smoothing: false\n")
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache"), "PYTHONPATH": str(REPO)}
    cmd = [sys.executable, "-m", "ehaco_ros.warmup", "--params-file", str(params)]
    out = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    first, band = out.stdout.splitlines()
    assert "heuristic octile, a traversal cost, no smoothing" in first, first
    assert "band and sweep fields ready" in band
    assert list((tmp_path / "cache").rglob("*.nbi")), "nothing written to numba's cache"
    again = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=600)
    assert " 0 specialisations compiled here" in again.stdout, again.stdout

    params.write_text("/**:\n  ros__parameters:\n    ants: -3\n")
    bad = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and bad.stdout == ""
    assert bad.stderr.startswith("warmup: ") and len(bad.stderr.splitlines()) == 1, bad.stderr


def test_an_interrupted_warmup_says_so_in_one_line_and_keeps_what_it_cached(tmp_path):
    cache = tmp_path / "cache"
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache), "PYTHONPATH": str(REPO)}
    cmd = [sys.executable, "-m", "ehaco_ros.warmup"]
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        # interrupted once it has cached a kernel, within its first part's compiles
        deadline = time.monotonic() + 300
        while not list(cache.rglob("*.nbi")) and time.monotonic() < deadline:
            assert proc.poll() is None, proc.communicate()
            time.sleep(0.05)
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=120)
    finally:
        proc.kill()
    assert proc.returncode == 130, err
    assert err == "warmup: interrupted; the kernels compiled until now stay cached\n", err
    assert out == ""  # the first part did not end
    assert list(cache.rglob("*.nbi"))


def _checks_of(child: str, cache: Path) -> list[dict]:
    """Run `child` (which prints one JSON `FirstUse.check()` per line) in a fresh process
    with an empty numba cache; its lines, parsed."""
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache), "PYTHONPATH": str(REPO)}
    out = subprocess.run(
        [sys.executable, "-c", child], env=env, capture_output=True, text=True, timeout=300
    )
    assert out.returncode == 0, out.stderr
    return [json.loads(line) for line in out.stdout.splitlines()]


def test_first_use_reports_what_compiled_since_its_last_check(tmp_path):
    child = (
        "import json, numpy as np\n"
        "from ehaco_ros.warmup import FirstUse\n"
        "from ehaco_ros.core.jit import grow\n"
        "fu = FirstUse()\n"
        "print(json.dumps(fu.check()))\n"
        "grow(np.empty(2, dtype=np.int16), 5)\n"
        "print(json.dumps(fu.check()))\n"
        "grow(np.empty(2, dtype=np.int16), 9)\n"
        "print(json.dumps(fu.check()))\n"
    )
    assert _checks_of(child, tmp_path) == [{}, {"grow": 1}, {}]


def test_first_use_leaves_the_deferred_steps_kernels_out_until_released(tmp_path):
    """While the deferred step runs, its kernel's compile is the warm-up's and is not
    reported; another kernel's compile in that window is a plan's first use and is;
    after `release` a new specialisation of the deferred kernel is a first use too."""
    child = (
        "import json, numpy as np\n"
        "from ehaco_ros.warmup import FirstUse\n"
        "from ehaco_ros.core.jit import fill_inf, grow\n"
        "fu = FirstUse(pending=('grow',))\n"
        "grow(np.empty(2, dtype=np.int16), 5)\n"  # the deferred step's compile
        "fill_inf(np.empty(2, dtype=np.float32), np.zeros(2, dtype=np.uint8))\n"  # a plan's
        "print(json.dumps(fu.check()))\n"
        "fu.release()\n"
        "print(json.dumps(fu.check()))\n"
        "grow(np.empty(2, dtype=np.int8), 5)\n"
        "print(json.dumps(fu.check()))\n"
    )
    assert _checks_of(child, tmp_path) == [{"fill_inf": 1}, {}, {"grow": 1}]


def test_cache_entries_older_than_a_shared_kernel_module_are_dropped(tmp_path):
    import time as clock

    from ehaco_ros.warmup import SHARED_KERNEL_MODULES, drop_stale_cache

    cache = tmp_path / "__pycache__"
    cache.mkdir()
    lab = tmp_path.parent / f"{tmp_path.name}-lab"  # a caller's folder outside the core
    (lab / "benchmarks" / "__pycache__").mkdir(parents=True)
    for m in (*SHARED_KERNEL_MODULES, "colony"):
        (tmp_path / f"{m}.py").parent.mkdir(exist_ok=True)
        (tmp_path / f"{m}.py").write_text("")
    (tmp_path / "field" / "__pycache__").mkdir()
    old = [
        cache / "settle.settle_iteration-10.py311.nbi",
        cache / "settle.x-10.py311.1.nbc",
        tmp_path / "field" / "__pycache__" / "band.geodesic_band-20.py311.nbi",  # a stage package
        lab / "benchmarks" / "__pycache__" / "band_kernels.band_variant-30.py311.nbi",
    ]
    for f in old:
        f.write_text("")
    then = clock.time() - 100
    for f in old:
        os.utime(f, (then, then))
    fresh = cache / "walk.walk-20.py311.nbi"
    fresh.write_text("")
    assert drop_stale_cache(tmp_path, callers=(lab,)) == 4  # older than merge.py & co.
    assert not any(f.exists() for f in old) and fresh.exists()
    # a newer colony.py (no kernel another module calls) drops nothing
    (tmp_path / "colony.py").write_text("# edited")
    os.utime(tmp_path / "colony.py", (clock.time() + 100, clock.time() + 100))
    assert drop_stale_cache(tmp_path, callers=(lab,)) == 0 and fresh.exists()


def test_the_report_counts_the_kernels_of_every_core_module():
    import importlib
    import pkgutil

    import ehaco_ros.core
    from ehaco_ros.warmup import KERNEL_MODULES

    def defines_kernels(mod) -> bool:
        return any(
            getattr(getattr(f, "py_func", None), "__module__", None) == mod.__name__
            for f in vars(mod).values()
            if hasattr(f, "signatures")
        )

    found = {
        info.name
        for info in pkgutil.walk_packages(ehaco_ros.core.__path__, "ehaco_ros.core.")
        if defines_kernels(importlib.import_module(info.name))
    }
    assert {"ehaco_ros.core.walk", "ehaco_ros.core.field.fill"} <= found
    assert found <= {m.__name__ for m in KERNEL_MODULES}, found
