#!/usr/bin/env python3
"""Cold start: the node's kernel warm-up with an empty numba cache, against a warm one.

    .venv/bin/python benchmarks/cold_start.py            # 2 cold + 2 warm runs
    .venv/bin/python benchmarks/cold_start.py --repeats 1

A fresh install has no numba cache, so the node's first start compiles every kernel
(`ehaco_ros.core.warmup` and `ehaco_ros.core.smoothing.warmup`, what
`PlannerNode.__init__` runs before its `ready:` line). Each run is a fresh process
with NUMBA_CACHE_DIR set to a new empty directory (cold), or to a directory that one
discarded run filled (warm, the reference). Printed per run: wall and CPU seconds of
the warm-up, and for a cold run the number of specialisations that numba compiled
for the colony kernels (a warm run loads callees inside their callers, uncounted).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

_CHILD = """
import json, time
c0, w0 = time.process_time(), time.perf_counter()
from ehaco_ros.core import kernels, smoothing, warmup
warmup()
smoothing.warmup()
c1, w1 = time.process_time(), time.perf_counter()
sigs = {n: len(f.signatures) for n, f in vars(kernels).items() if hasattr(f, "signatures")}
print(json.dumps({"wall_s": w1 - w0, "cpu_s": c1 - c0, "specialisations": sum(sigs.values()),
                  "walk": sigs["walk"], "run_iterations": sigs["run_iterations"]}))
"""


def run(cache: str) -> dict:
    """One fresh process warming up with NUMBA_CACHE_DIR=cache; its JSON line."""
    root = str(Path(__file__).resolve().parents[1])
    env = {**os.environ, "NUMBA_CACHE_DIR": cache}
    env["PYTHONPATH"] = os.pathsep.join(p for p in (root, env.get("PYTHONPATH")) if p)
    out = subprocess.run([sys.executable, "-c", _CHILD], env=env, capture_output=True,
                         text=True, check=True, cwd=tempfile.gettempdir())  # fmt: skip
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=2)
    args = ap.parse_args(argv)
    rows = []
    warm_dir = tempfile.mkdtemp(prefix="ehaco-numba-warm-")
    try:
        for _ in range(args.repeats):
            cold_dir = tempfile.mkdtemp(prefix="ehaco-numba-cold-")
            try:
                rows.append(("cold", run(cold_dir)))
            finally:
                shutil.rmtree(cold_dir, ignore_errors=True)
        run(warm_dir)  # fills the warm cache; not counted
        rows += [("warm", run(warm_dir)) for _ in range(args.repeats)]
    finally:
        shutil.rmtree(warm_dir, ignore_errors=True)
    print("kernel warm-up of the node, fresh process per run")
    for kind, r in rows:
        counts = (f", {r['specialisations']} specialisations (walk {r['walk']}, "
                  f"run_iterations {r['run_iterations']})" if kind == "cold" else "")  # fmt: skip
        print(f"  {kind}: wall {r['wall_s']:6.2f} s, CPU {r['cpu_s']:6.2f} s{counts}")
    cold = statistics.median(r["wall_s"] for k, r in rows if k == "cold")
    warm = statistics.median(r["wall_s"] for k, r in rows if k == "warm")
    print(f"median: cold {cold:.2f} s, warm (reference) {warm:.2f} s, {cold / warm:.0f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
