#!/usr/bin/env python3
"""Re-run the paper's experiments and the optimum benchmark, regenerating docs/RESULTS.md.

    .venv/bin/python benchmarks/experiments.py            # all nine, full size (~15 min)
    .venv/bin/python benchmarks/experiments.py liu movingai
    .venv/bin/python benchmarks/experiments.py --quick    # small forms into out/bench-quick

A thin wrapper over `python -m ehaco_lab EXPERIMENT --out docs`, so every
figure in docs/RESULTS.md comes from a script in this folder.
"""

from __future__ import annotations

import sys
from pathlib import Path

from ehaco_lab.experiments import EXPERIMENTS
from ehaco_lab.experiments import main as bench_main

REPO = Path(__file__).resolve().parents[3]


def main(argv: list[str]) -> int:
    flags = [a for a in argv if a.startswith("-")]
    names = [a for a in argv if not a.startswith("-")] or list(EXPERIMENTS)
    # quick forms never overwrite the published full-run results in docs/
    default = REPO / ("out/bench-quick" if "--quick" in flags else "docs")
    out = [] if any(a.startswith("--out") for a in flags) else ["--out", str(default)]
    for name in names:
        rc = bench_main([name, *out, *flags])
        if rc != 0:
            return rc
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
