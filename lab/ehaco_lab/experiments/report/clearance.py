"""Exp. 11: clearance of the node's path against cost_weight."""

from __future__ import annotations

from typing import Any

from ehaco_lab.experiments.report.page import Page, number, table


def intro(d: dict[str, Any]) -> str:
    """What was run and how every column is measured."""
    st = d["settings"]
    tc = st["target_clearance_m"]
    s = [
        "The ROS node's request without ROS (`lab/ehaco_lab/experiments/clearance.py`): "
        f"`Pipeline.plan_cells` with robot_radius {st['robot_radius_m']:g} m, "
        f"inflation_radius {st['inflation_radius_m']:g} m, cost_scaling_factor "
        f"{st['cost_scaling_factor']:g}, occupied_threshold {st['occupied_threshold']}; "
        "EH-ACO (geodesic) with the node's colony defaults (10 ants, 50 iterations, no "
        f"time budget, seeds {', '.join(str(x) for x in st['seeds'])}); the node's final "
        "path `resample(smooth_path(free, path, cost, cost_weight), 1.0)`. Maps: *room* "
        "(hand-made 10 m x 5 m room, a shelf and three pillars, two fixed diagonal "
        "crossings), *rooms* / *offices* (seeded `mapgen.room_map` layouts at 0.05 m/cell), "
        f"and the ROS maps of `config/maps` with {st['pairs_per_map']} seeded start/goal "
        f"pair(s) each (seed {st['pair_seed']} + map index, largest region of the inflated "
        f"mask, >= {st['pair_separation']:g} x its larger side apart). *Clearance*: "
        "distance from the path to the nearest obstacle cell's square (occupied or "
        f"unknown), sampled every {st['sample_step_cells']:g} cell, the first and last "
        f"{st['trim_m']:g} m left out. *Where wide*: samples that some free disc of "
        f"diameter {st['wide_m']:g} m inside the map contains (the free space's opening "
        "by that disc: in a corridor at least that wide, wherever across it). "
        "*length/shortest*: the final path's length over the 8-connected grid optimum "
        "on the inflated mask (any-angle smoothing can go below 1). *time/w0*: plan time "
        "over the weight-0 plan's time on the same pair and seed. Per map and weight: "
        "medians (length, time) and maxima of length over pairs, minima of clearances, "
        "means of mean clearance and of the share >= "
        f"{tc:g} m. *optimum*: the same metrics for the weighted optimum (Dijkstra on the "
        "planner's own weighted move cost, smoothed the same way)."
    ]
    return s[0]


def summary_table(d: dict[str, Any]) -> str:
    """Per map and cost_weight: length, clearances, time, and the weighted optimum's."""
    tc = d["settings"]["target_clearance_m"]
    rows = []
    for a in d["summary"]:
        rows.append(
            [
                a["map"],
                f"{a['weight']:g}",
                a["runs"],
                number(a["length_ratio"]["median"]),
                number(a["length_ratio"]["max"]),
                number(a["min_clearance_m"]),
                number(a["min_clearance_wide_m"]),
                number(a["mean_clearance_m"]),
                number(None if a["share_ge_target"] is None else 100 * a["share_ge_target"], 1)
                + " %",
                number(a["time_s"]["median"], 3),
                number(a["time_ratio"]["median"], 2),
                number(a["optimum_min_clearance_wide_m"]),
                number(a["optimum_length_ratio"]["max"]),
            ]
        )
    return table(
        [
            "map",
            "cost_weight",
            "runs",
            "length/shortest median",
            "max",
            "min clearance [m]",
            "min clearance where wide [m]",
            "mean clearance [m]",
            f"share >= {tc:g} m",
            "plan time median [s]",
            "time/w0 median",
            "optimum: min where wide [m]",
            "optimum: length/shortest max",
        ],
        rows,
    )


def target_line(d: dict[str, Any], page: Page) -> str:
    """Where the target is met at the node's default cost_weight (a summary line too)."""
    st = d["settings"]
    tw, tc, tl = st["default_weight"], st["target_clearance_m"], st["target_length_ratio"]
    target = [a for a in d["summary"] if a["weight"] == tw]
    met = [a["map"] for a in target if a["target_met"]]
    missed = [a["map"] for a in target if not a["target_met"]]
    line = (
        f"Target at cost_weight {tw:g} (the node's default; min clearance where wide >= "
        f"{tc:g} m and length <= {tl:g} x shortest on every pair): met on "
        f"{', '.join(met) or 'none'}; missed on {', '.join(missed) or 'none'}"
    )
    page.summary.append(f"Exp. 11 (no paper claim): {line}")
    return line + "."


def runs_table(d: dict[str, Any]) -> str:
    """Every run at the default cost_weight, with what explains a miss."""
    st = d["settings"]
    tw, tc, tl = st["default_weight"], st["target_clearance_m"], st["target_length_ratio"]
    rows = []
    for r in d["rows"]:
        if r["weight"] != tw:
            continue
        ok = (
            r["min_clearance_wide_m"] is not None
            and r["min_clearance_wide_m"] >= tc - 1e-9
            and r["length_ratio"] <= tl + 1e-9
        )
        rows.append(
            [
                r["map"],
                r["pair"],
                r["seed"],
                "yes" if ok else "**no**",
                number(r["length_ratio"]),
                number(r["min_clearance_wide_m"]),
                number(r["optimum_length_ratio"]),
                number(r["optimum_min_clearance_wide_m"]),
                number(r["worst_free_width_m"], 2),
                number(r["worst_from_start_m"], 2),
                number(r["worst_from_goal_m"], 2),
                number(r["start_clearance_m"], 2),
                number(r["goal_clearance_m"], 2),
            ]
        )
    return (
        f"Every run at cost_weight {tw:g}, with what explains a miss: the weighted "
        "optimum's numbers (if it misses too, the cost model and not the colony sets the "
        "path), the narrowest free chord through the sample that sets the min clearance "
        "where wide, that sample's distance to the start and goal, and their own "
        "clearance.\n\n"
        + table(
            [
                "map",
                "pair",
                "seed",
                "target met",
                "length/shortest",
                "min where wide [m]",
                "optimum length/shortest",
                "optimum min where wide [m]",
                "free chord at worst [m]",
                "worst to start [m]",
                "worst to goal [m]",
                "start clearance [m]",
                "goal clearance [m]",
            ],
            rows,
        )
    )


def section(d: dict[str, Any], page: Page) -> str:
    s = [intro(d), summary_table(d), target_line(d, page), runs_table(d)]
    s.append(
        "Figures: the map (black occupied, dark grey unknown, light grey the robot_radius "
        "inflation, row 0 at the bottom as in RViz), the final path for each cost_weight, "
        "start red, goal green."
    )
    s += [page.fig(x) for x in d["figures"]]
    return "\n\n".join(s)
