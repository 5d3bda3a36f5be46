"""A value unlike the node's default for every parameter of the node: for the tests
that show a parameters file is read (the node's and the CLI's --params-file)."""

from __future__ import annotations

from pathlib import Path

REPO = Path(__file__).resolve().parents[1]

#: every parameter of the node, each unlike its default
NON_DEFAULT: dict[str, object] = {
    "autostart": False,
    "map_yaml": str(REPO / "config" / "maps" / "tb3_sandbox.yaml"),
    "robot_pose_topic": "my_pose",
    "robot_pose_transient_local": False,
    "occupied_threshold": 55,
    "allow_unknown": True,
    "inflate_unknown": True,
    "robot_radius": 0.17,
    "inflation_radius": 0.7,
    "cost_scaling_factor": 2.5,
    "goal_tolerance": 0.3,
    "smoothing": False,
    "publish_intermediate": False,
    "intermediate_min_period": 0.4,
    "replan_on_map_update": False,
    "planner_frequency": 1.5,
    "publish_pheromone": False,
    "pheromone_max_rate": 4.0,
    "reuse_pheromone": True,
    "pheromone_decay": 0.25,
    "max_memory_mb": 900,
    "algorithm": "aco-pdg",
    "ants": 7,
    "iterations": 13,
    "alpha": 1.5,
    "beta": 2.5,
    "rho": 0.2,
    "q": 2.0,
    "tau0": 0.5,
    "epsilon": 0.25,
    "heuristic": "octile",
    "cost_weight": 3.5,
    "enhanced_visibility": False,
    "diffusion": False,
    "diffusion_combine": "max",
    "backtracking": False,
    "merging": False,
    "merge_neighbours": False,
    "geometric": False,
    "allow_corner_cutting": True,
    "max_steps": 5000,
    "step_budget_factor": 6.0,
    "time_budget": 7.5,
    "stop_at_first_success": True,
    "stop_at_optimum": False,
    "seed": 42,
    "threads": 1,
    "pdg_gamma": 0.02,
    "two_stage_reading": "B",
    "planner_id": "EhAco",
    "use_final_approach_orientation": True,
    "map_is_costmap": True,
}
