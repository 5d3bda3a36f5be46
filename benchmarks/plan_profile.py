#!/usr/bin/env python3
"""Where a node-default plan's time goes, in-process, stage by stage, on obstacles.py's maps.

The code is the lab's `ehaco_lab.benchmarks.plan_profile` (options: `--help`; figures:
benchmarks/README.md). Runs from a checkout, lab installed or not.
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "lab"))
from ehaco_lab.benchmarks.plan_profile import main  # noqa: E402

if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
