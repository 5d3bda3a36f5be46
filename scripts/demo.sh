#!/usr/bin/env bash
# The main job on a fresh machine: set up .venv, then plan across the bundled
# TurtleBot3 world map with the file CLI and save a picture to out/demo.png.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
mkdir -p out
.venv/bin/python -m ehaco_ros plan config/maps/turtlebot3_world.yaml \
    --start -2,-0.5 --goal 1.8,0.5 --seed 1 --png out/demo.png "$@"
