#!/usr/bin/env bash
# The whole test suite: lint, format check, unit, property and ROS integration tests.
# Extra arguments go to pytest (e.g. `bash scripts/test.sh -k colony`).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
.venv/bin/ruff check .
.venv/bin/ruff format --check .
exec .venv/bin/python -m pytest "$@"
