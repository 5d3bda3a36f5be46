"""The node's parameters as one ROS-free table, the Settings snapshot, the checks and
the reader of ROS 2 parameter files.

The colony's parameters are not declared here: their defaults, ranges, choices and
help come from `ehaco_ros.core.params.ColonyParams`' field declarations, with the
node's own defaults on top (`NODE_COLONY_DEFAULTS`: geodesic d with its companions
`GEODESIC_PLAN_DEFAULTS`, a time budget, a traversal cost). The node's own parameters
(map, robot, publishing) are declared below, the map and robot ones at the pipeline's
defaults (`MaskOptions`) unless the node's differ. From this table come the node's
declarations (`ehaco_ros.ros.parameters`), config/planner.yaml (`planner_yaml`, checked
by a test), docs/NODE.md's table (`parameters_table`), the file CLI's map and robot
options (`Spec.cli`) and its `--params-file` (`read_params_file`), and the Settings
snapshot (`Settings.from_values`).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path

from ehaco_ros.core import ColonyParams, ParamError
from ehaco_ros.core.params import GEODESIC_EPSILON, range_text, type_problem
from ehaco_ros.pipeline import MaskOptions, default_memory_budget_mb
from ehaco_ros.safe_io import short

_INT_MAX = 2**31 - 1


@dataclass(frozen=True)
class Spec:
    """One ROS parameter of the node: default, range or choices, and whether the colony
    uses it (frozen).

    Attributes
    ----------
    name : str
        The parameter's name (also the ColonyParams field for a colony parameter).
    default : bool, int, float or str
        The node's default; its type is the parameter's type (a ROS double for a float).
    description : str
        One line for the descriptor, config/planner.yaml and docs/NODE.md, with units.
    lo, hi : float or None
        The range (closed unless `lo_open` / `hi_open`); None for any value.
    choices : tuple of str
        The allowed strings; empty for a number or free text.
    read_only : bool
        Settable at start-up only.
    colony : bool
        A ColonyParams field (else a node parameter).
    lo_open, hi_open : bool
        The range excludes `lo` / `hi`. ROS ranges are closed, so the node's on-set
        check refuses the open end.
    cli : bool
        The file CLI takes it as an option ``--name`` (`ehaco_ros.cli.add_node_options`),
        with the core's default there (`ehaco_ros.cli.cli_node_defaults`). The colony's
        parameters are the CLI's options from ColonyParams' declarations.
    """

    name: str
    default: bool | int | float | str
    description: str
    lo: float | None = None
    hi: float | None = None
    choices: tuple[str, ...] = ()
    read_only: bool = False
    colony: bool = False
    lo_open: bool = False  # the range excludes lo (ROS ranges are closed: the on-set
    hi_open: bool = False  # check refuses it)
    cli: bool = False

    def range_text(self) -> str:
        """The allowed values as text.

        Returns
        -------
        str
            '[0, 1)' for a range with an open end, '[0 .. 100]' for a closed one,
            'a | b' for choices, or '' for any value.
        """
        if self.choices:
            return " | ".join(self.choices)
        if self.lo is None:
            return ""
        if self.lo_open or self.hi_open:
            return range_text(dataclasses.asdict(self))  # as ColonyParams' help says it
        return f"[{self.lo:g} .. {self.hi:g}]"

    def problem(self, value: object) -> str | None:
        """Why a value is not valid for this parameter.

        Parameters
        ----------
        value : object
            A candidate value, e.g. from a parameters file.

        Returns
        -------
        str or None
            None if the value is valid, else the reason as the end of a sentence, e.g.
            "must be in [0, 1)": the type must be the default's (an integer is taken
            for a double, a bool is never a number), a string must be one of the
            choices, a number must be finite and in the range.
        """
        why = type_problem(type(self.default).__name__, value)
        if why:
            return why
        if self.choices and value not in self.choices:
            return f"must be one of {', '.join(self.choices)}"
        if self.lo is not None:
            v = float(value)
            if (
                not math.isfinite(v)
                or v < self.lo
                or v > self.hi
                or ((self.lo_open and v == self.lo) or (self.hi_open and v == self.hi))
            ):
                return f"must be in {self.range_text()}"
        return None


# What goes with the geodesic d wherever it is chosen (the node's default; the CLI's
# `--heuristic geodesic`, unless an option says otherwise): its epsilon, the certified
# stop (the field at the start is the optimum's cost) and the wider merge, which meets it
# sooner.
GEODESIC_PLAN_DEFAULTS: dict[str, object] = {
    "epsilon": GEODESIC_EPSILON,
    "stop_at_optimum": True,
    "merge_neighbours": True,
}

# The node's one layer of colony defaults over ColonyParams' (the paper's): robots plan
# with the geodesic d, a traversal cost that keeps them off obstacles (Smac's
# cost_travel_multiplier default) and a time budget (Smac2D's max_planning_time default).
NODE_COLONY_DEFAULTS: dict[str, object] = {
    "heuristic": "geodesic",
    **GEODESIC_PLAN_DEFAULTS,
    "cost_weight": 2.0,
    "time_budget": 2.0,
    "seed": -1,
}


def node_colony(**changes: object) -> ColonyParams:
    """The node's default colony parameters, `changes` on top, validated.

    `NODE_COLONY_DEFAULTS` over ColonyParams' own; `seed` None (a new one per plan).

    Parameters
    ----------
    **changes
        ColonyParams fields to set.

    Returns
    -------
    ColonyParams

    Raises
    ------
    ParamError
        For a value outside its range.
    """
    kw = {k: v for k, v in NODE_COLONY_DEFAULTS.items() if k != "seed"}
    return ColonyParams(**{**kw, **changes}).validate()


NODE_PARAMETERS: tuple[Spec, ...] = (
    # node
    Spec(
        "autostart",
        True,
        "configure and activate the lifecycle node at start (false: wait for a lifecycle "
        "manager or `ros2 lifecycle set`)",
        read_only=True,
    ),
    Spec("map_yaml", "", "map_server YAML file the node loads and publishes on `map` ('' = off)"),
    Spec(
        "robot_pose_topic",
        "amcl_pose",
        "PoseWithCovarianceStamped topic with the robot pose ('' = only initialpose)",
        read_only=True,
    ),
    Spec(
        "robot_pose_transient_local",
        True,
        "subscribe robot_pose_topic transient local (as AMCL publishes); false = volatile",
        read_only=True,
    ),
    # The map and robot parameters: the pipeline's defaults (MaskOptions, also the
    # CLI's) unless the node's own differ.
    Spec(
        "occupied_threshold",
        MaskOptions.occupied_threshold,
        "a cell with value >= this (percent) is an obstacle",
        1,
        100,
        cli=True,
    ),
    Spec("allow_unknown", MaskOptions.allow_unknown, "plan through unknown (-1) cells", cli=True),
    Spec(
        "map_is_costmap",
        MaskOptions.costmap,
        "the map is a Nav2 costmap as an OccupancyGrid (0..100, 99 inscribed, 100 lethal, "
        "-1 unknown): plan on its own values, 99 and 100 blocked, 1..98 the traversal cost, "
        "nothing inflated again (occupied_threshold, robot_radius, inflation_radius, "
        "cost_scaling_factor and inflate_unknown are not used)",
    ),
    Spec(
        "inflate_unknown",
        MaskOptions.inflate_unknown,
        "inflate blocked unknown cells by robot_radius and the inflation cost, as lethal "
        "ones (false: Nav2's inflation layer default, only known obstacles are inflated)",
        cli=True,
    ),
    # The node's own: costmap_2d's robot_radius default (the pipeline's is a point robot)
    Spec(
        "robot_radius",
        0.1,
        "robot radius in m: obstacles are inflated by this disc",
        0.0,
        100.0,
        cli=True,
    ),
    Spec(
        "inflation_radius",
        MaskOptions.inflation_radius,
        "m: cells this close to an obstacle carry Nav2's inflation cost (costmap_2d's "
        "inflation_radius; inscribed radius = robot_radius); used when cost_weight > 0",
        0.0,
        100.0,
        cli=True,
    ),
    Spec(
        "cost_scaling_factor",
        MaskOptions.cost_scaling_factor,
        "1/m: inflation cost 252 exp(-factor (d - robot_radius)), as costmap_2d",
        0.0,
        1e6,
        cli=True,
    ),
    # The node's own: NavFn's default (the pipeline's is none)
    Spec(
        "goal_tolerance",
        0.5,
        "m: a goal in an obstacle or unreachable is moved to the nearest reachable free cell "
        "within this distance (topic goals; make_plan uses the request's tolerance)",
        0.0,
        1e6,
        cli=True,
    ),
    Spec(
        "smoothing",
        True,
        "any-angle shortcuts through free cells that never raise the weighted cost, poses "
        "resampled at map resolution (false: the grid path)",
    ),
    Spec(
        "use_final_approach_orientation",
        False,
        "the last pose of a path faces along its last segment (the approach), not the "
        "goal's orientation (Nav2's planners' parameter)",
    ),
    Spec(
        "planner_id",
        "GridBased",
        "the one planner id the Nav2 actions answer to; a goal naming another is "
        "INVALID_PLANNER ('' in a goal means this one)",
    ),
    Spec("publish_intermediate", True, "publish the best path so far as it improves"),
    Spec(
        "intermediate_min_period",
        0.1,
        "s between two intermediate paths (the first and the final are never held back)",
        0.0,
        3600.0,
    ),
    Spec("replan_on_map_update", True, "re-plan the current goal when a new map arrives"),
    Spec(
        "planner_frequency",
        0.0,
        "Hz: re-plan the current goal from the newest start at this rate and publish each "
        "path, until a new goal, the start within goal_tolerance of the goal or an "
        "unreachable goal (0 = plan each goal once; move_base's planner_frequency)",
        0.0,
        100.0,
    ),
    Spec("publish_pheromone", True, "publish the pheromone field on pheromone_map"),
    Spec(
        "pheromone_max_rate",
        1.0,
        "Hz: at most this many pheromone maps a second; a plan's map due sooner is sent "
        "when the period ends, unless a newer plan's replaces it (0 = every plan's at once)",
        0.0,
        100.0,
    ),
    Spec(
        "reuse_pheromone",
        False,
        "warm-start a re-plan on the same map from the previous pheromone field",
    ),
    Spec(
        "pheromone_decay",
        0.5,
        "reuse: initial = (1 - decay) * previous field + decay * tau0 (1 = no reuse)",
        0.0,
        1.0,
    ),
    Spec(
        "max_memory_mb",
        0,
        "memory budget in MiB: a map whose planning would need more is refused as InvalidMap "
        "(0 = 40 % of the machine's memory)",
        0,
        10_000_000,
    ),
)


# What docs/NODE.md's parameter table says beyond each description (`parameters_table`).
DOC_NOTES: dict[str, str] = {
    "map_yaml": "Settable at run time: a change is refused at once unless it names a regular "
    "file of at most 1 MiB; the map worker then reads it (its image checked against "
    "max_memory_mb from its header) and publishes and plans on it, or answers InvalidMap "
    "and keeps the previous map",
    "autostart": "(read-only) Nav2's lifecycle_manager `autostart` for one node",
    "robot_pose_topic": "(read-only)",
    "robot_pose_transient_local": "(read-only)",
    "occupied_threshold": "(map_server's trinary maps hold 0, 100 and -1)",
    "allow_unknown": "Nav2's planners default to true on a costmap; here the OccupancyGrid's "
    "unknown is usually the outside of the building, where ants would wander",
    "inflate_unknown": "With false, unknown space is blocked (`allow_unknown: false`) but a "
    "goal or path may pass next to it",
    "robot_radius": "With `inflate_unknown`, blocked unknown cells are inflated too "
    "(costmap_2d's default 0.1)",
    "cost_scaling_factor": "Translated to percent as a published costmap (the value in Nav2's "
    "shipped params)",
    "goal_tolerance": "NavFn's default",
    "map_is_costmap": "Remap `map` to Nav2's global costmap topic with this on, as the "
    "planner server plans on its global costmap (docs/NODE.md, Nav2)",
    "planner_id": "Nav2's default config names its planner `GridBased`",
    "smoothing": "A shortcut never runs through inscribed or lethal cells nor through a cell "
    "costlier than the costliest of the grid stretch it replaces, so it keeps the grid "
    "path's clearance",
    "max_memory_mb": "(`pipeline.planning_bytes`: bytes per cell x cells, counting both workers, "
    "every walker thread and the inflation's tables), checked from a map's declared size "
    "before it is read; the node keeps its previous map. A change of it, `ants`, `threads`, "
    "`robot_radius` or `inflation_radius` that the current map would not fit is refused",
    "epsilon": "The node's default suits `heuristic` geodesic; set the paper's 0.5 with "
    "`euclidean`",
    "heuristic": "**The node defaults to `geodesic`**: d is the exact shortest-path length "
    "around obstacles under the plan's move rule, computed once per map and goal (a re-plan "
    "from a moving robot to the same goal reuses it) and also used as the reachability "
    "check. `euclidean` is the paper's straight-line d (the core's and the CLI's default)",
    "cost_weight": "Smac's `cost_travel_multiplier`. **The node's default is 2.0**; 0 is the "
    "paper's pure-length planning (the core's and the CLI's default)",
    "time_budget": "Smac2D's `max_planning_time` default; the core's own default is 0",
    "stop_at_optimum": "With `heuristic` geodesic the bound is the field's value at the start, "
    "the optimum's cost under the plan's move model, so a plan ends with its first optimal "
    "path; otherwise it is the octile distance. The core's default is false, so the paper's "
    "experiments run every iteration",
    "merge_neighbours": "Beyond the paper: the merge (Step 6) searches every cell within one "
    "move of the ants' paths, with every legal move between them, so a plan meets its lower "
    "bound in fewer iterations (on a 16 M-cell map, in its first). The core's default is "
    "false (the paper's merge along the ants' moves)",
}


def parameters_table() -> str:
    """docs/NODE.md's parameter table, from the table.

    Returns
    -------
    str
        A Markdown table (Name, Type, Default, Range, Description), one row a
        parameter, ending with a newline.
    """
    rows = ["| Name | Type | Default | Range | Description |", "| --- | --- | --- | --- | --- |"]
    kinds = {bool: "bool", int: "int", float: "double", str: "string"}
    for s in PARAMETERS:
        if s.choices:
            allowed = " \\| ".join(f"`{c}`" for c in s.choices)
        elif s.lo is not None and not (s.lo_open or s.hi_open):
            allowed = f"{s.lo:g} .. {s.hi:g}"
        else:
            allowed = s.range_text()
        note = DOC_NOTES.get(s.name, "")
        text = s.description + ((" " if note.startswith("(") else ". ") + note if note else "")
        rows.append(
            f"| `{s.name}` | {kinds[type(s.default)]} | `{_yaml_value(s.default)}` | "
            f"{allowed} | {text} |"
        )
    return "\n".join(rows) + "\n"


def colony_specs() -> tuple[Spec, ...]:
    """The colony's parameters as Specs, from ColonyParams' field declarations.

    Returns
    -------
    tuple of Spec
        One per ColonyParams field, in field order, with the node's defaults
        (`NODE_COLONY_DEFAULTS`). `seed` is an int here, -1 for a new random seed per
        plan (a ROS parameter cannot be None).
    """
    out = []
    for f in ColonyParams.fields_info():
        m = f.metadata
        default = NODE_COLONY_DEFAULTS.get(f.name, f.default)
        lo, hi, text = m["lo"], m["hi"], m["help"]
        lo_open, hi_open = m["lo_open"], m["hi_open"]
        if f.name == "seed":
            lo, hi, text = -1, _INT_MAX, "random seed (-1 = a new random seed per plan)"
        out.append(
            Spec(
                f.name,
                default,
                text,
                lo,
                hi,
                tuple(m["choices"]),
                colony=True,
                lo_open=lo_open,
                hi_open=hi_open,
            )
        )
    return tuple(out)


def parameters() -> tuple[Spec, ...]:
    """Every parameter of the node: its own (`NODE_PARAMETERS`), then the colony's.

    Returns
    -------
    tuple of Spec
        `NODE_PARAMETERS` + `colony_specs()`; `PARAMETERS` is this at import.
    """
    return NODE_PARAMETERS + colony_specs()


PARAMETERS: tuple[Spec, ...] = parameters()
SPECS = {s.name: s for s in PARAMETERS}


def default_values() -> dict[str, object]:
    """Every parameter at the node's default, by name (the input of `Settings.from_values`
    for the node's defaults, and the base under a parameters file).

    Returns
    -------
    dict
        Name -> default, in `PARAMETERS` order.
    """
    return {s.name: s.default for s in PARAMETERS}


def _yaml_entry(s: Spec) -> str:
    allowed = f" {s.range_text()}" if s.lo is not None else ""
    if s.choices:
        allowed = f" [{s.range_text()}]"
    elif s.lo_open or s.hi_open:
        allowed = f", in {s.range_text()}"
    return f"    # {s.description}{allowed}\n    {s.name}: {_yaml_value(s.default)}\n"


def _yaml_value(v: bool | int | float | str) -> str:
    """A default as a ROS 2 parameters file writes it."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return f'"{v}"'
    return repr(v)  # a double keeps its decimal point, as ROS 2 requires


def planner_yaml(header: str) -> str:
    """config/planner.yaml, from the table.

    Parameters
    ----------
    header : str
        Comment lines to start the file with (each ending with a newline).

    Returns
    -------
    str
        A ROS 2 parameters file (`/**:` then `ros__parameters:`) with every parameter at
        its default, its description and range as a comment above it.
    """
    return (
        header
        + "/**:\n  ros__parameters:\n\n    # --- node ---\n"
        + "".join(_yaml_entry(s) for s in NODE_PARAMETERS)
        + "\n    # --- EH-ACO colony (ehaco_ros.core.ColonyParams; the node's defaults) ---\n"
        + "".join(_yaml_entry(s) for s in colony_specs())
    )


@dataclass(frozen=True)
class Settings:
    """A consistent snapshot of every parameter; a plan uses the one current at its start.

    Build it with `from_values`, which validates. One field per parameter of the node that
    is not read-only, of its Spec's type (the read-only ones are read once at start); the
    colony's are in `colony`. Distances are metres (the node plans on metric maps), rates
    in Hz, periods in seconds; see docs/NODE.md for each parameter.

    Attributes
    ----------
    colony : ColonyParams
        The colony's parameters (a negative `seed` becomes None).
    map_yaml : str
        The map_server YAML the node loads ('' = none).
    occupied_threshold : int
        Percent; a cell with value >= this is an obstacle.
    allow_unknown, inflate_unknown : bool
        Plan through unknown cells; inflate blocked unknown cells.
    map_is_costmap : bool
        The map is a Nav2 costmap: plan on its own values (`MaskOptions.costmap`).
    robot_radius, inflation_radius : float
        Metres.
    cost_scaling_factor : float
        1/m.
    goal_tolerance : float
        Metres, for topic goals.
    smoothing, publish_intermediate, replan_on_map_update : bool
    use_final_approach_orientation : bool
        The last pose faces along the last segment instead of the goal's orientation.
    planner_id : str
        The planner id the Nav2 actions answer to.
    intermediate_min_period : float
        Seconds between two intermediate paths.
    planner_frequency : float
        Hz (0 = plan each goal once).
    publish_pheromone, reuse_pheromone : bool
    pheromone_max_rate : float
        Hz (0 = no limit).
    pheromone_decay : float
        In [0, 1].
    max_memory_mb : int
        MiB (0 = the default share of the machine's memory, see `memory_budget_mb`).
    """

    colony: ColonyParams
    map_yaml: str
    occupied_threshold: int
    allow_unknown: bool
    map_is_costmap: bool
    inflate_unknown: bool
    robot_radius: float
    inflation_radius: float
    cost_scaling_factor: float
    goal_tolerance: float
    smoothing: bool
    use_final_approach_orientation: bool
    planner_id: str
    publish_intermediate: bool
    intermediate_min_period: float
    replan_on_map_update: bool
    planner_frequency: float
    publish_pheromone: bool
    pheromone_max_rate: float
    reuse_pheromone: bool
    pheromone_decay: float
    max_memory_mb: int

    def mask_options(self) -> MaskOptions:
        """The pipeline's mask options of these settings.

        Returns
        -------
        MaskOptions
            Each field the Settings field of its name (`costmap` from map_is_costmap):
            occupied_threshold, allow_unknown, robot_radius, inflation_radius,
            cost_scaling_factor, inflate_unknown.
        """
        names = {f.name: f.name for f in dataclasses.fields(MaskOptions)}
        names["costmap"] = "map_is_costmap"
        return MaskOptions(**{k: getattr(self, v) for k, v in names.items()})

    @property
    def memory_budget_mb(self) -> int:
        """The memory budget in MiB: max_memory_mb, or for 0 the default share of the
        machine's memory (`pipeline.default_memory_budget_mb`)."""
        return self.max_memory_mb or default_memory_budget_mb()

    @staticmethod
    def from_values(values: dict[str, object]) -> Settings:
        """Build the snapshot from every parameter's value, and validate it.

        Parameters
        ----------
        values : dict
            Every parameter of `PARAMETERS` by name (the node's current values).

        Returns
        -------
        Settings

        Raises
        ------
        ParamError
            One line naming the bad parameter: a string not among its choices, an
            invalid colony value (`ColonyParams.validate`), or a non-finite double of the
            node (a distance, rate, period or decay).
        KeyError
            If a parameter is missing from `values`.
        TypeError
            If a node parameter that is not read-only has no Settings field (a new
            node parameter of the table needs one; a colony parameter does not).
        """
        for s in PARAMETERS:
            v = values[s.name]
            if s.choices and v not in s.choices:
                raise ParamError(f"{s.name}={short(v)}: must be one of {', '.join(s.choices)}")
        kw = {s.name: values[s.name] for s in PARAMETERS if s.colony}
        kw["seed"] = None if int(kw["seed"]) < 0 else int(kw["seed"])
        colony = ColonyParams(**kw).validate()
        own = [s for s in PARAMETERS if not s.colony]
        for s in own:
            if isinstance(s.default, float) and not math.isfinite(float(values[s.name])):
                raise ParamError(f"{s.name}={short(values[s.name])}: must be finite")
        # the read-only parameters are the node's start-up ones, read once, not a plan's
        node = {s.name: values[s.name] for s in own if not s.read_only}
        return Settings(colony=colony, **node)


def read_params_file(path: str | Path) -> dict[str, object]:
    """Read the parameters of a ROS 2 parameters file in the node's format.

    Parameters
    ----------
    path : str or Path
        A YAML file with one `/**:` or node-name mapping holding `ros__parameters:`
        (e.g. config/planner.yaml).

    Returns
    -------
    dict
        The parameters the file sets, by name, each checked against the table
        (`Spec.problem`); the ones it does not set are absent.

    Raises
    ------
    InputError
        One line: an unreadable file or invalid YAML, another layout, keys not in the
        table (naming every such key) or a value of the wrong type or range.
    """
    from ehaco_ros import safe_io
    from ehaco_ros.core import InputError

    path = Path(path)
    where = f"params file {safe_io.clean(str(path), 200)}"
    text = safe_io.read_text(path, "params file", safe_io.YAML_MAX_BYTES)
    doc = safe_io.load_yaml(text, where)
    tables = [v for v in doc.values() if isinstance(v, dict)] if isinstance(doc, dict) else []
    values = [t["ros__parameters"] for t in tables if isinstance(t.get("ros__parameters"), dict)]
    if len(values) != 1:
        raise InputError(f"{where}: expected one `<node or /**>: ros__parameters:` mapping")
    out = dict(values[0])
    unknown = sorted(safe_io.clean(str(k), 40) for k in out if k not in SPECS)
    if unknown:
        raise InputError(f"{where}: unknown parameters: {', '.join(unknown[:10])}")
    for k, v in out.items():
        why = SPECS[k].problem(v)
        if why:
            raise InputError(f"{where}: {k}={safe_io.short(v, 60)} {why}")
    return out
