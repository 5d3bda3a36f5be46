#!/usr/bin/env bash
# The main job on a fresh machine: set up .venv, start the planner node on the
# bundled TurtleBot3 world map (map_yaml), send it a start and a goal over DDS,
# print the plan's summary and save a picture to out/demo.png.
# Extra arguments go to scripts/demo_node.py (see its --help).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
mkdir -p out
exec .venv/bin/python scripts/demo_node.py --out out/demo.png "$@"
