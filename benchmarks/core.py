#!/usr/bin/env python3
"""Speed, quality and memory benchmark of the planning core (the large-maps issue).

The code is the lab's `ehaco_lab.benchmarks.core` (options: `--help`; figures and
targets: benchmarks/README.md). Runs from a checkout, lab installed or not.
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "lab"))
from ehaco_lab.benchmarks.core import main  # noqa: E402

if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
