"""The node's kernel warm-up (ehaco_ros.warmup): what a configuration compiles.

The compile checks run fresh processes with an empty NUMBA_CACHE_DIR (a fresh install),
since this test process may have compiled any kernel already.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

from ehaco_ros.core import ColonyParams
from ehaco_ros.settings import NODE_COLONY_DEFAULTS
from ehaco_ros.warmup import Selection

REPO = Path(__file__).resolve().parents[1]
NODE = {k: v for k, v in NODE_COLONY_DEFAULTS.items() if k != "seed"}
# the node's default path: map (legal moves, traversal cost), goal tolerance, geodesic
# field, both iteration forms, smoothing and the smoothed path's cost
NODE_KERNELS = (
    "legal_moves_into",
    "distance_lookup",
    "bfs_steps",
    "geodesic_fill",
    "run_iterations",
    "walk_ants",
    "settle_iteration",
    "_smooth_indices",
    "_polyline_cost",
)

_CHILD = """
import json, sys
from ehaco_ros.core import ColonyParams
from ehaco_ros.warmup import warm
kw, smooth = json.loads(sys.argv[1]), json.loads(sys.argv[2])
first = warm(ColonyParams(**kw).validate(), smooth)
again = warm(ColonyParams(**kw).validate(), smooth)
print(json.dumps({"compiled": first.compiled, "loaded": first.loaded,
                  "steps": [s for s, _ in first.steps], "again": again.compiled,
                  "summary": first.summary()}))
"""


def warm_in_fresh_process(cache: Path, kw: dict, smooth: bool) -> subprocess.Popen:
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache), "PYTHONPATH": str(REPO)}
    return subprocess.Popen(
        [sys.executable, "-c", _CHILD, json.dumps(kw), json.dumps(smooth)],
        env=env,
        stdout=subprocess.PIPE,
        text=True,
    )


def result(proc: subprocess.Popen) -> dict:
    out, _ = proc.communicate(timeout=600)
    assert proc.returncode == 0
    return json.loads(out.strip().splitlines()[-1])


def test_selection_names_the_configured_path():
    node = Selection.of(ColonyParams(**NODE).validate(), smoothing=True)
    assert (node.algorithm, node.heuristic, node.weighted) == ("ehaco", "geodesic", True)
    assert node.forms == ("chunked", "walker threads")
    assert node.steps() == ("map", "goal tolerance", "plan", "walker threads", "smoothing")
    assert node.describe() == ("algorithm ehaco, heuristic geodesic, a traversal cost, smoothing")
    plain = Selection.of(ColonyParams(algorithm="aco"), smoothing=False)
    assert (plain.algorithm, plain.heuristic, plain.weighted) == ("aco", "euclidean", False)
    assert plain.steps()[-1] == "path cost"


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
    assert node["steps"] == list(Selection.of(ColonyParams(**NODE), True).steps())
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
    assert "0 loaded from numba's cache" in node["summary"]

    plain = got["euclidean"]["compiled"]
    assert plain.get("heuristic_field") == 1 and plain.get("reaches") == 1, plain
    for kernel in ("geodesic_fill", "distance_lookup", "_smooth_indices", "_segment_walk"):
        assert kernel not in plain, (kernel, plain)
    assert got["euclidean"]["steps"][-1] == "path cost"

    # a later start with the cache filled loads the kernels and compiles none
    warm_start = result(warm_in_fresh_process(tmp_path / "node", NODE, True))
    assert warm_start["compiled"] == {}
    assert {"run_iterations", "walk_ants", "settle_iteration"} <= set(warm_start["loaded"])
