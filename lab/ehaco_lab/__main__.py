"""`python -m ehaco_lab EXPERIMENT [...]`: the paper's experiments and docs/RESULTS.md."""

import sys

from ehaco_lab.experiments import main

if __name__ == "__main__":
    sys.exit(main())
