#!/usr/bin/env python3
"""The band search at its limit, against pyastar2d's C++ A*, on obstacles.py's maps.

The code is the lab's `ehaco_lab.benchmarks.band_profile` (options: `--help`; figures:
benchmarks/README.md). Runs from a checkout, lab installed or not.
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "lab"))
from ehaco_lab.benchmarks.band_profile import main  # noqa: E402

if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
