"""File command line: ``python -m ehaco_ros plan MAP --start X,Y --goal X,Y [...]``.

Point convention (`--start`, `--goal`, JSON `path`):

* grid files (.map, .txt, .npy): X = column, Y = row, zero-based, (0, 0) the top-left cell
  (the Moving AI convention); JSON `path` is a list of [col, row] cells;
* map_server YAML maps: X, Y are metres in the map frame (x right, y up) and pick the cell that
  contains the point; JSON `path` is [col, row] cells (row 0 = image top) and `path_world` the
  [x, y] metre centres of the same cells.

Exit status: 0 path found, 1 no path, 2 bad input (unreadable map, start/goal off the map or
blocked, bad parameter, malformed X,Y, usage error) with a one-line ``error: ...`` on stderr.
The experiments are not the planner's: ``ehaco bench`` only says so (they are the lab's
``python -m ehaco_lab EXPERIMENT``, from a checkout).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import re
import sys
from collections.abc import Sequence
from typing import NoReturn

import numpy as np

from ehaco_ros.core import ColonyParams, ColonyResult, InputError
from ehaco_ros.core.colony import available_cores
from ehaco_ros.core.params import kind_of, range_text
from ehaco_ros.core.variants import params_for
from ehaco_ros.maps import LoadedMap, load_map
from ehaco_ros.pipeline import (
    GoalOutsideMapBounds,
    MaskOptions,
    NoValidPathCouldBeFound,
    Pipeline,
    PlannerTimedOut,
    Route,
    StartOutsideMapBounds,
    default_memory_budget_mb,
    map_budget_problem,
    max_cells,
)
from ehaco_ros.png import require_matplotlib, write_png
from ehaco_ros.safe_io import clean, short
from ehaco_ros.settings import (
    GEODESIC_PLAN_DEFAULTS,
    NODE_PARAMETERS,
    SPECS,
    Settings,
    default_values,
    read_params_file,
)

EXIT_FOUND, EXIT_NO_PATH, EXIT_INPUT = 0, 1, 2


def _geodesic_options() -> str:
    """GEODESIC_PLAN_DEFAULTS as options: "--epsilon 0.05, --stop-at-optimum, ..."."""
    flags = {k: "--" + k.replace("_", "-") for k in GEODESIC_PLAN_DEFAULTS}
    return ", ".join(
        flags[k] if v is True else f"{flags[k]} {v:g}" for k, v in GEODESIC_PLAN_DEFAULTS.items()
    )


_NEG_POINT = re.compile(r"^-\.?\d")  # a value such as "-2,3" or "-.5,1", not an option name


class _Parser(argparse.ArgumentParser):
    """argparse with the CLI's one-line error format (still exit status 2)."""

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_INPUT, f"error: {message} (see '{self.prog} --help')\n")


def build_parser() -> argparse.ArgumentParser:
    """The CLI's argument parser: the ``plan`` command with its colony, map and robot,
    params-file and output options.

    Returns
    -------
    argparse.ArgumentParser
        Its errors are one line, exit status 2.
    """
    parser = _Parser(
        prog="ehaco",
        description="EH-ACO ant-colony grid path planner (file front end).",
    )
    sub = parser.add_subparsers(dest="command", metavar="{plan}")
    sub.required = True
    p = sub.add_parser(
        "plan",
        help="plan one path on a map file",
        description=(
            "Plan a path on a map file (.map, .txt, .yaml/.yml, .npy). For grid files X is the "
            "column and Y the row, zero-based, (0,0) top-left; for map_server YAML maps X,Y are "
            "metres in the map frame. Exit 0 = path found, 1 = no path, 2 = bad input."
        ),
    )
    p.add_argument("map", metavar="MAP", help="map file: .map, .txt, .yaml/.yml or .npy")
    p.add_argument("--start", required=True, metavar="X,Y", help="start point")
    p.add_argument("--goal", required=True, metavar="X,Y", help="goal point")
    add_colony_options(p)
    masks = p.add_argument_group(
        "map and robot (the node's parameters; distances in metres for YAML maps, cells for "
        "grid files)"
    )
    add_node_options(masks)
    node = p.add_argument_group("the node's path")
    node.add_argument(
        "--params-file",
        metavar="FILE",
        help="a ROS 2 parameters YAML in the node's format (config/planner.yaml): "
        "plan with the node's parameters, its defaults where FILE has none; "
        "options given here override it",
    )
    node.add_argument(
        "--max-memory-mb",
        type=int,
        metavar="MB",
        help="memory budget in MiB: a map whose planning would need more (judged from its "
        "declared size, before it is read) is refused, exit 2 (default: the params file's "
        "max_memory_mb, else 40 %% of the machine's memory)",
    )
    node.add_argument(
        "--smooth",
        action=argparse.BooleanOptionalAction,
        help="report the final path smoothed as the node publishes it (default: "
        "off, or the params file's smoothing)",
    )
    out = p.add_argument_group("output")
    out.add_argument("--json", action="store_true", help="print one JSON object")
    out.add_argument("--png", metavar="FILE", help="draw map, pheromone and path (matplotlib)")
    return parser


CORE_GOAL_TOLERANCE = 0.0  # Pipeline.plan_cells' goal_tolerance default: none


def cli_node_defaults() -> dict[str, object]:
    """The node's map and robot parameters that the CLI takes (`Spec.cli` in the table),
    with the CLI's defaults where no --params-file gives them.

    The CLI plans with the core's defaults where the core has one, not the node's: the
    pipeline's `MaskOptions` (a point robot: grid files are in cells) and no goal
    tolerance (a blocked goal is an error, `Pipeline.plan_cells`' default); else the
    node's (the table's).

    Returns
    -------
    dict
        Parameter name -> the CLI's default, in the table's order.
    """
    core = {**dataclasses.asdict(MaskOptions()), "goal_tolerance": CORE_GOAL_TOLERANCE}
    return {s.name: core.get(s.name, s.default) for s in NODE_PARAMETERS if s.cli}


def add_node_options(group: argparse._ArgumentGroup) -> None:
    """Add one option per parameter of `cli_node_defaults`, from its declaration in the
    parameter table (`ehaco_ros.settings`).

    A bool is a switch; any other is a value with default None, so that a value given
    overrides the --params-file's.

    Parameters
    ----------
    group : argparse._ArgumentGroup
        Where the options go.
    """
    for name, default in cli_node_defaults().items():
        spec, flag = SPECS[name], "--" + name.replace("_", "-")
        if isinstance(default, bool):
            group.add_argument(flag, action="store_true", help=spec.description)
            continue
        allowed = f"; {spec.range_text()}" if spec.range_text() else ""
        group.add_argument(
            flag,
            type=type(default),
            metavar=name.split("_")[-1][0].upper(),
            help=f"{spec.description} (default {default}{allowed})",
        )


def colony_flag(f: dataclasses.Field) -> str:
    """The CLI flag of a ColonyParams field.

    Parameters
    ----------
    f : dataclasses.Field
        A field of `ColonyParams` (its metadata from the parameter declaration).

    Returns
    -------
    str
        Its declared `cli` name, else --name for values, --no-name for switches that default
        on and --name for those that default off.
    """
    if f.metadata["cli"]:
        return f.metadata["cli"]
    name = f.name.replace("_", "-")
    return f"--no-{name}" if kind_of(f) == "bool" and f.default else f"--{name}"


def add_colony_options(p: argparse.ArgumentParser) -> None:
    """Add one option per ColonyParams field, from its declaration (help, range, choices).

    Parameters
    ----------
    p : argparse.ArgumentParser
        The ``plan`` command's parser; the options go into two groups (values, switches).
    """
    values = p.add_argument_group("colony parameters (ehaco_ros.core.ColonyParams)")
    switches = p.add_argument_group("strategy switches")
    types = {"int": int, "int?": int, "float": float}
    for f in ColonyParams.fields_info():
        m, kind, flag = f.metadata, kind_of(f), colony_flag(f)
        if kind == "bool" and m["negatable"]:
            both = argparse.BooleanOptionalAction  # --name and --no-name, default None
            switches.add_argument(
                f"--{f.name.replace('_', '-')}", dest=f.name, action=both, help=m["help"]
            )
            continue
        if kind == "bool":
            text = f"switch off: {m['help']}" if f.default else m["help"]
            switches.add_argument(flag, dest=f.name, action="store_true", help=text)
            continue
        default = "random, reported in the output" if f.name == "seed" else f.default
        text = f"{m['help']} (default {default}"
        if m["lo"] is not None:
            text += f"; {range_text(m)}"
        if f.name == "heuristic":
            text += f"; geodesic sets {_geodesic_options()} unless given"
        if m["choices"]:
            values.add_argument(flag, dest=f.name, choices=m["choices"], help=text + ")")
        else:
            values.add_argument(
                flag, dest=f.name, type=types[kind], metavar=f.name.upper(), help=text + ")"
            )


def node_settings(args: argparse.Namespace) -> Settings | None:
    """The node's settings from ``--params-file``.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options.

    Returns
    -------
    Settings or None
        The file's values over the node's defaults; None without ``--params-file``.

    Raises
    ------
    InputError
        For a file that cannot be read or holds a bad value (one line).
    """
    if args.params_file is None:
        return None
    values = default_values()
    try:
        values.update(read_params_file(args.params_file))
    except InputError:
        raise
    except Exception as e:  # any parser exception: one line
        where = f"params file {clean(args.params_file, 200)}"
        raise InputError(f"{where}: cannot read ({type(e).__name__}: {short(e)})") from None
    return Settings.from_values(values)


def _colony_params(args: argparse.Namespace, settings: Settings | None = None) -> ColonyParams:
    """ColonyParams from the options given.

    `--algorithm` picks Table 4's parameters and the algorithm's strategy switches
    (core.variants.params_for); options given explicitly override them, and a switch
    given flips its field's default. With the node's `settings` (--params-file), the
    options given override its colony parameters instead.
    """
    kw: dict[str, object] = {}
    for f in ColonyParams.fields_info():
        v = getattr(args, f.name)
        if kind_of(f) == "bool" and f.metadata["negatable"]:
            if v is not None:
                kw[f.name] = v
        elif kind_of(f) == "bool":
            if v:
                kw[f.name] = not f.default
        elif v is not None:
            kw[f.name] = v
    if settings is not None:
        return settings.colony.replace(**kw)
    if kw.get("heuristic") == "geodesic":
        kw = {**GEODESIC_PLAN_DEFAULTS, **kw}
    return params_for(str(kw.pop("algorithm", "ehaco")), **kw)


def parse_point(text: str, name: str) -> tuple[float, float]:
    """Parse a point given as 'X,Y'.

    Parameters
    ----------
    text : str
        Two numbers separated by a comma (spaces ignored): cells (X = column, Y = row) for
        grid files, metres in the map frame for YAML maps.
    name : str
        The option, for the error message ("start", "goal").

    Returns
    -------
    tuple of float
        (X, Y).

    Raises
    ------
    InputError
        If malformed or not finite (one line).
    """
    parts = text.replace(" ", "").split(",")
    try:
        if len(parts) != 2:
            raise ValueError
        x, y = float(parts[0]), float(parts[1])
    except ValueError:
        raise InputError(f"--{name} must be X,Y (two numbers), got {text!r}") from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise InputError(f"--{name} must be finite numbers, got {text!r}")
    return x, y


def _fmt_point(m: LoadedMap, xy: tuple[float, float]) -> str:
    return f"({xy[0]:g}, {xy[1]:g}) m" if m.is_metric else f"({xy[0]:g},{xy[1]:g})"


def _bounds(m: LoadedMap) -> str:
    """The map's extent in user terms, for an 'outside the map' error."""
    h, w = m.shape
    if m.is_metric:
        corners = m.cells_to_world(np.array([[0, 0], [0, w - 1], [h - 1, 0], [h - 1, w - 1]]))
        (x0, y0), (x1, y1) = corners.min(axis=0), corners.max(axis=0)
        half = m.resolution / 2
        return f"x {x0 - half:g}..{x1 + half:g}, y {y0 - half:g}..{y1 + half:g} m"
    return f"{w}x{h} cells, X 0..{w - 1}, Y 0..{h - 1}"


def mask_options(args: argparse.Namespace, settings: Settings | None = None) -> MaskOptions:
    """The pipeline's mask options from the CLI's map and robot options.

    Each option given is checked against its declaration; those not given come from the
    node's `settings` (--params-file), else `cli_node_defaults()`.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options (radii in metres for YAML maps, cells for grid files).
    settings : Settings, optional
        The node's settings of ``--params-file``.

    Returns
    -------
    MaskOptions

    Raises
    ------
    InputError
        For a value outside its range (one line naming the option).
    """
    defaults = cli_node_defaults()
    given = {}
    for name in defaults:
        v = getattr(args, name)
        if v is None or v is False:  # not given (a switch can only switch on)
            continue
        why = SPECS[name].problem(v)
        if why:
            raise InputError(f"--{name.replace('_', '-')} {v!r} {why}")
        given[name] = v
    masks = {f.name for f in dataclasses.fields(MaskOptions)}  # goal_tolerance is not one
    base = (
        settings.mask_options()
        if settings is not None
        else MaskOptions(**{k: v for k, v in defaults.items() if k in masks})
    )
    return dataclasses.replace(base, **{k: v for k, v in given.items() if k in masks})


def _user_point(m: LoadedMap, xy: tuple[float, float]) -> list:
    """The point as given: metres for YAML maps, whole cell numbers for grids."""
    return [float(xy[0]), float(xy[1])] if m.is_metric else [int(xy[0]), int(xy[1])]


def _finite_or_none(v: float) -> float | None:
    return float(v) if math.isfinite(v) else None


def result_json(
    m: LoadedMap,
    result: ColonyResult,
    start: tuple[int, int],
    goal: tuple[int, int],
    start_xy: tuple[float, float],
    goal_xy: tuple[float, float],
    target: tuple[int, int] | None = None,
) -> dict:
    """The JSON object printed by ``plan --json`` (strict JSON: inf and nan become null).

    Cells are [X, Y] = [col, row] of the planned grid: for grid files row 0 is the first
    line, for YAML maps the origin row (the OccupancyGrid order). Costs and lengths are in
    cells; YAML maps add them in metres and the path in world metres.

    Parameters
    ----------
    m : LoadedMap
        The map planned on.
    result : ColonyResult
        The colony's result.
    start, goal : tuple of int
        (row, col) cells.
    start_xy, goal_xy : tuple of float
        The points as given (cells or metres).
    target : tuple of int, optional
        The (row, col) cell planned to when it differs from `goal` (goal tolerance).

    Returns
    -------
    dict
    """
    path = np.asarray(result.path, dtype=np.int64).reshape(-1, 2)
    d: dict[str, object] = {
        "success": bool(result.success),
        "cost": _finite_or_none(result.cost),
        "length": _finite_or_none(result.length),
        "path": path[:, ::-1].tolist(),  # (row, col) -> [col, row] = [X, Y]
        "n_path_cells": len(path),
        "iterations": int(result.iterations),
        "time_s": float(result.time_s),
        "lost_ants": int(result.lost_ants),
        "successful_ants": int(result.successful_ants),
        "first_success_iteration": int(result.first_success_iteration),
        "stop_reason": result.stop_reason,
        "lower_bound": _finite_or_none(result.lower_bound),
        "gap": _finite_or_none(result.gap),
        "visited_cells": int(result.visited_cells),
        "ant_steps": int(result.ant_steps),
        "history": [_finite_or_none(v) for v in np.asarray(result.history, dtype=float)],
        "params": (result.params or ColonyParams()).to_dict(),
        "map": str(m.path),
        "map_kind": m.kind,
        "width": int(m.shape[1]),
        "height": int(m.shape[0]),
        "start": _user_point(m, start_xy),
        "goal": _user_point(m, goal_xy),
        "start_cell": [start[1], start[0]],
        "goal_cell": [goal[1], goal[0]],
    }
    if target is not None and tuple(target) != tuple(goal):
        d["planned_goal_cell"] = [target[1], target[0]]
    if m.is_metric:
        d["cost_m"] = _finite_or_none(result.cost * m.resolution)
        d["length_m"] = _finite_or_none(result.length * m.resolution)
        d["lower_bound_m"] = _finite_or_none(result.lower_bound * m.resolution)
        d["path_world"] = m.cells_to_world(path).tolist() if len(path) else []
        d["resolution"] = m.resolution
        d["origin"] = list(m.origin)
    return d


def final_path_json(m: LoadedMap, path: Route | None, smooth: bool) -> dict:
    """The final path as the node publishes it (`pipeline.route`).

    Parameters
    ----------
    m : LoadedMap
        The map planned on.
    path : Route or None
        The final path (None: no path).
    smooth : bool
        Whether it was smoothed.

    Returns
    -------
    dict
        `smoothed`; with a path also `final_path` [X, Y] cell coordinates (cell centres at
        whole numbers), its `final_length` and weighted `final_cost` in cells, and for YAML
        maps `final_path_world` (the node's poses, metres) and the lengths in metres.
    """
    d: dict[str, object] = {"smoothed": bool(smooth)}
    if path is None:
        return d
    d["final_path"] = path.points[:, ::-1].tolist()
    d["final_length"], d["final_cost"] = path.length, path.cost
    if m.is_metric:
        d["final_path_world"] = m.grid.cells_to_world(path.points).tolist()
        d["final_length_m"] = path.length * m.resolution
        d["final_cost_m"] = path.cost * m.resolution
    return d


def _summary(m: LoadedMap, result: ColonyResult, start_xy, goal_xy) -> str:
    h, w = m.shape
    if m.is_metric:
        kind = f"map_server map, {m.resolution:g} m/cell"
    else:
        kind = {"movingai": "Moving AI grid", "text": "text grid"}.get(m.kind, f"{m.kind} grid")
    lines = [
        f"map {m.path}: {kind}, {w}x{h} cells, {int(np.count_nonzero(m.free))} free",
        f"start {_fmt_point(m, start_xy)} -> goal {_fmt_point(m, goal_xy)}",
    ]
    p = result.params
    if result.success:
        cost = f"cost {result.cost:.4f} cells"
        if m.is_metric:
            cost += f" ({result.cost * m.resolution:.3f} m)"
        if p is not None and p.cost_weight > 0:
            cost += f", length {result.length:.4f} cells"
        lines.append(
            f"path found: {cost}, {len(result.path)} cells, "
            f"first arrival in iteration {result.first_success_iteration}"
        )
        if math.isfinite(result.gap):
            lines.append(f"lower bound {result.lower_bound:.4f} cells, gap {result.gap:.2e}")
    else:
        lines.append("no path found")
    lines.append(
        f"{result.iterations} iterations x {p.ants if p else '?'} ants in {result.time_s:.3f} s, "
        f"{result.lost_ants} lost ants, {result.visited_cells} cells visited, "
        f"stop: {result.stop_reason}, seed {p.seed if p else '?'}"
    )
    return "\n".join(lines)


BENCH_MOVED = (
    "error: the experiments are not part of the installed planner: they are the lab's "
    "(lab/ in the source repository); from a checkout run `bash scripts/setup.sh`, then "
    "`.venv/bin/python -m ehaco_lab EXPERIMENT`"
)


def _plan(args: argparse.Namespace) -> int:
    settings = node_settings(args)
    params = _colony_params(args, settings)
    start_xy = parse_point(args.start, "start")
    goal_xy = parse_point(args.goal, "goal")
    options = mask_options(args, settings)
    tolerance = args.goal_tolerance
    if tolerance is None:
        tolerance = settings.goal_tolerance if settings is not None else CORE_GOAL_TOLERANCE
    smooth = args.smooth
    if smooth is None:
        smooth = settings.smoothing if settings is not None else False
    if args.png:
        require_matplotlib()
    budget = args.max_memory_mb
    if budget is None:
        budget = settings.memory_budget_mb if settings is not None else default_memory_budget_mb()
    if budget < 0:
        raise InputError(f"--max-memory-mb must be >= 0, got {budget}")
    budget = budget or default_memory_budget_mb()
    threads = params.threads or available_cores()
    m = _load(args.map, options, max_cells(threads, budget))
    g = m.grid
    problem = map_budget_problem(
        g.width,
        g.height,
        g.resolution,
        threads,
        budget,
        options.robot_radius,
        options.inflation_radius if params.cost_weight > 0 else None,
        params.ants,
    )
    if problem:
        raise InputError(f"map file {m.path}: {problem}")
    pipeline = Pipeline(m.grid)
    try:
        if m.is_metric:
            planned = pipeline.plan_world(
                start_xy, goal_xy, params, options, tolerance, smooth=smooth
            )
        else:
            planned = pipeline.plan_cells(
                m.point_to_cell(*start_xy),
                m.point_to_cell(*goal_xy),
                params,
                options,
                tolerance,
                start_label=_fmt_point(m, start_xy),
                goal_label=_fmt_point(m, goal_xy),
                smooth=smooth,
            )
    except (StartOutsideMapBounds, GoalOutsideMapBounds) as e:
        raise InputError(f"{e} ({_bounds(m)})") from None
    except (PlannerTimedOut, NoValidPathCouldBeFound) as e:
        planned = e.planned  # a run without a path: reported, exit 1
    result = planned.result
    start, goal = planned.start_cell, planned.goal_cell
    if args.png:
        try:
            write_png(args.png, m, result, start, goal)
        except OSError as e:
            raise InputError(f"cannot write {args.png}: {e.strerror or e}") from None
    if args.json:
        doc = result_json(m, result, start, goal, start_xy, goal_xy, planned.target_cell)
        doc.update(final_path_json(m, planned.route, smooth))
        print(json.dumps(doc, allow_nan=False))
    else:
        print(_summary(m, result, start_xy, goal_xy))
        if args.png:
            print(f"wrote {args.png}")
    return EXIT_FOUND if result.success else EXIT_NO_PATH


def _load(path: str, options: MaskOptions, cells: int) -> LoadedMap:
    """`load_map` with any exception of a reader as one InputError line: a bad file is
    a bad input, whatever the parser raised."""
    try:
        return load_map(path, options.allow_unknown, options.occupied_threshold, cells)
    except InputError:
        raise
    except Exception as e:
        why = "out of memory" if isinstance(e, MemoryError) else type(e).__name__
        raise InputError(f"map file {clean(path, 200)}: cannot read ({why}: {short(e)})") from None


def _join_negative_points(argv: list[str]) -> list[str]:
    """``--start -2,-0.5`` -> ``--start=-2,-0.5``: argparse would take the value for an option."""
    out: list[str] = []
    i = 0
    while i < len(argv):
        if argv[i] in ("--start", "--goal") and i + 1 < len(argv) and _NEG_POINT.match(argv[i + 1]):
            out.append(f"{argv[i]}={argv[i + 1]}")
            i += 2
        else:
            out.append(argv[i])
            i += 1
    return out


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI.

    Parameters
    ----------
    argv : sequence of str, optional
        The arguments without the program name (None: ``sys.argv[1:]``).

    Returns
    -------
    int
        The exit status: 0 path found, 1 no path, 2 bad input, 130 interrupted.
    """
    argv = _join_negative_points(list(sys.argv[1:] if argv is None else argv))
    if argv and argv[0] == "bench":
        print(BENCH_MOVED, file=sys.stderr)
        return EXIT_INPUT
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as e:  # argparse: --help (0) or a usage error (2)
        return int(e.code or 0)
    try:
        return _plan(args)
    except InputError as e:
        msg = " ".join(str(e).split())  # guarantee one line
        print(f"error: {clean(msg)}", file=sys.stderr)
        return EXIT_INPUT
    except MemoryError:
        print(
            "error: out of memory: lower the map's size or --max-memory-mb to refuse it early",
            file=sys.stderr,
        )
        return EXIT_INPUT
    except KeyboardInterrupt:
        print("error: interrupted", file=sys.stderr)
        return 130
