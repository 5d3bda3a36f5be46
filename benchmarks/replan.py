#!/usr/bin/env python3
"""Re-plans in the ROS 2 node: one far goal, then the same goal from starts along its path.

The code is the lab's `ehaco_lab.benchmarks.replan` (options: `--help`; figures and
targets: benchmarks/README.md). Runs from a checkout, lab installed or not.
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "lab"))
from ehaco_lab.benchmarks.replan import main  # noqa: E402

if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
