#!/usr/bin/env python3
"""Concurrent make_plan clients: N client processes call the node's service at once.

The code is the lab's `ehaco_lab.benchmarks.clients` (options: `--help`; figures:
docs/RELIABILITY.md). Runs from a checkout, lab installed or not.
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "lab"))
from ehaco_lab.benchmarks.clients import main  # noqa: E402

if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
