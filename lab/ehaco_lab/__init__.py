"""The lab of ehaco_ros: everything that measures or checks the planner, none of it installed
with the planner.

* `experiments`: the paper's experiments, the baselines against the optimum, the Moving AI
  runner and the docs/RESULTS.md writer (`python -m ehaco_lab EXPERIMENT`);
* `benchmarks`: the speed, latency and reliability benchmarks behind benchmarks/*.py;
* `testing`: the DDS test harness (planner process, probe node, invariants, load and soak);
* `oracle`: scipy reference shortest paths on the core's move model.

It runs from a checkout of the repository (maps, data and docs are read from there).
"""
