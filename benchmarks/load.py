#!/usr/bin/env python3
"""Load (long form): goals at 50 Hz for 20 s while the map changes at 2 Hz.

The code is the lab's `ehaco_lab.benchmarks.load` (options: `--help`; figures and
targets: benchmarks/README.md). Runs from a checkout, lab installed or not.
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "lab"))
from ehaco_lab.benchmarks.load import main  # noqa: E402

if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
