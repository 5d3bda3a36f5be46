# Default ROS parameters of the ehaco_ros planner node (node name: ehaco_planner).
#   ros2 run ehaco_ros planner --ros-args --params-file <this file>
# Every value equals the node's built-in default (test/ros/test_convert.py checks it);
# ranges are enforced by the parameter descriptors, see docs/NODE.md. Write doubles with a
# decimal point (1.0, not 1): ROS 2 refuses an integer for a double parameter.
/**:
  ros__parameters:

    # --- node ---
    # configure and activate the lifecycle node at start (false: wait for a lifecycle manager or `ros2 lifecycle set`)
    autostart: true
    # map_server YAML file the node loads and publishes on `map` ('' = off)
    map_yaml: ""
    # PoseWithCovarianceStamped topic with the robot pose ('' = only initialpose)
    robot_pose_topic: "amcl_pose"
    # subscribe robot_pose_topic transient local (as AMCL publishes); false = volatile
    robot_pose_transient_local: true
    # a cell with value >= this (percent) is an obstacle [1 .. 100]
    occupied_threshold: 65
    # plan through unknown (-1) cells
    allow_unknown: false
    # the map is a Nav2 costmap as an OccupancyGrid (0..100, 99 inscribed, 100 lethal, -1 unknown): plan on its own values, 99 and 100 blocked, 1..98 the traversal cost, nothing inflated again (occupied_threshold, robot_radius, inflation_radius, cost_scaling_factor and inflate_unknown are not used)
    map_is_costmap: false
    # inflate blocked unknown cells by robot_radius and the inflation cost, as lethal ones (false: Nav2's inflation layer default, only known obstacles are inflated)
    inflate_unknown: false
    # robot radius in m: obstacles are inflated by this disc [0 .. 100]
    robot_radius: 0.1
    # m: cells this close to an obstacle carry Nav2's inflation cost (costmap_2d's inflation_radius; inscribed radius = robot_radius); used when cost_weight > 0 [0 .. 100]
    inflation_radius: 0.55
    # 1/m: inflation cost 252 exp(-factor (d - robot_radius)), as costmap_2d [0 .. 1e+06]
    cost_scaling_factor: 3.0
    # m: a goal in an obstacle or unreachable is moved to the nearest reachable free cell within this distance (topic goals; make_plan uses the request's tolerance) [0 .. 1e+06]
    goal_tolerance: 0.5
    # any-angle shortcuts through free cells that never raise the weighted cost, poses resampled at map resolution (false: the grid path)
    smoothing: true
    # the last pose of a path faces along its last segment (the approach), not the goal's orientation (Nav2's planners' parameter)
    use_final_approach_orientation: false
    # the one planner id the Nav2 actions answer to; a goal naming another is INVALID_PLANNER ('' in a goal means this one)
    planner_id: "GridBased"
    # publish the best path so far as it improves
    publish_intermediate: true
    # s between two intermediate paths (the first and the final are never held back) [0 .. 3600]
    intermediate_min_period: 0.1
    # re-plan the current goal when a new map arrives
    replan_on_map_update: true
    # Hz: re-plan the current goal from the newest start at this rate and publish each path, until a new goal, the start within goal_tolerance of the goal or an unreachable goal (0 = plan each goal once; move_base's planner_frequency) [0 .. 100]
    planner_frequency: 0.0
    # publish the pheromone field on pheromone_map
    publish_pheromone: true
    # Hz: at most this many pheromone maps a second; a plan's map due sooner is sent when the period ends, unless a newer plan's replaces it (0 = every plan's at once) [0 .. 100]
    pheromone_max_rate: 1.0
    # warm-start a re-plan on the same map from the previous pheromone field
    reuse_pheromone: false
    # reuse: initial = (1 - decay) * previous field + decay * tau0 (1 = no reuse) [0 .. 1]
    pheromone_decay: 0.5
    # memory budget in MiB: a map whose planning would need more is refused as InvalidMap (0 = 40 % of the machine's memory) [0 .. 1e+07]
    max_memory_mb: 0

    # --- EH-ACO colony (ehaco_ros.core.ColonyParams; the node's defaults) ---
    # colony algorithm [ehaco | aco | aco-pdg | two-stage]
    algorithm: "ehaco"
    # ants per iteration [1 .. 100000]
    ants: 10
    # colony iterations [1 .. 1e+07]
    iterations: 50
    # pheromone exponent, eq (3) [0 .. 100]
    alpha: 1.0
    # visibility exponent, eq (3) [0 .. 100]
    beta: 1.0
    # evaporation rate, eq (4), in [0, 1)
    rho: 0.1
    # deposit constant Q, eq (5)/(11), in (0, 1e+09]
    q: 1.0
    # initial pheromone on every free cell, in (0, 1e+09]
    tau0: 1.0
    # eq (9) denominator offset, in (0, 1e+09]
    epsilon: 0.05
    # metric of d(., target) in eq (8)/(9) [euclidean | octile | geodesic]
    heuristic: "geodesic"
    # a move costs length x (1 + cost_weight x c), c in [0, 1) the mean traversal cost of its two cells (0 = length only, the paper) [0 .. 100]
    cost_weight: 2.0
    # eq (9) visibility (false: eq (8))
    enhanced_visibility: true
    # pheromone diffusion, eq (10)/(11) (false: eq (5))
    diffusion: true
    # how overlapping diffusion kernels of one ant combine [sum | max]
    diffusion_combine: "sum"
    # backtracking strategy (Step 5)
    backtracking: true
    # path merging strategy (Step 6, eq (12)-(13))
    merging: true
    # merge over every cell within one move of the ants' paths too (on in the node and for geodesic CLI plans)
    merge_neighbours: true
    # geometric shortcutting of ant paths (Step 6)
    geometric: true
    # diagonal moves past a blocked side cell
    allow_corner_cutting: false
    # per-ant step budget, forward + backward moves (0 = 2 x free cells) [0 .. 2.14748e+09]
    max_steps: 0
    # after the first arrivals, cap ant walks at this x their mean; with the geodesic heuristic from the first iteration, at this x the optimum's cost in cells (0 = off) [0 .. 1e+06]
    step_budget_factor: 4.0
    # wall-clock seconds per plan; the best path so far is final when it ends (0 = none) [0 .. 3600]
    time_budget: 2.0
    # end the run as soon as one ant arrives
    stop_at_first_success: false
    # end the run once the best cost meets the plan's lower bound (stop_reason optimal; on in the node and for geodesic CLI plans)
    stop_at_optimum: true
    # random seed (-1 = a new random seed per plan) [-1 .. 2.14748e+09]
    seed: -1
    # walker threads per plan (0 = every usable core); results do not depend on it [0 .. 256]
    threads: 0
    # ACO-PDG diffusion coefficient (algorithm aco-pdg) [0 .. 1e+09]
    pdg_gamma: 0.01
    # Two-stage ACO reading (algorithm two-stage): A hard 1-minus restriction, B scent as eta [A | B]
    two_stage_reading: "A"
