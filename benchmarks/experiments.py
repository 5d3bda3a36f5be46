#!/usr/bin/env python3
"""Re-run the paper's experiments and the optimum benchmark, regenerating docs/RESULTS.md.

The code is the lab's `ehaco_lab.benchmarks.experiments` (options: `--help`; figures and
targets: benchmarks/README.md). Runs from a checkout, lab installed or not.
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "lab"))
from ehaco_lab.benchmarks.experiments import main  # noqa: E402

if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
