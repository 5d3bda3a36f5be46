"""The memory budget: the bytes a map and its plans need (`planning_bytes`), the largest
map a budget allows (`max_cells`), and why a declared map cannot be planned on
(`map_budget_problem`, checked before any array of the map exists)."""

from __future__ import annotations

import math

from ehaco_ros.core.grid import INFLATE_KERNEL_REACH
from ehaco_ros.pipeline.masks import radius_cells

# Bytes per map cell that planning needs, from the arrays the code allocates: per map
# the occupancy (1), the message being converted (1), the raw and inflated masks (2), the
# prepared grid (free mask and legal moves, 2), the traversal cost (1, and 1 padded) and
# its distance transform's scratch (2), FIELD_CACHE_SIZE float32 geodesic fields (8) and
# the float64 scratch of a field computation, kept between them (8); per plan in
# progress (one plan's set kept between plans in the Workspace the pipeline keeps beside
# the prepared grid, the first one's written ahead when the map is prepared) the pheromone
# and the deposits (16), the list of the cells deposited on (4: int32, written only as
# far as the plan's deposits go), the move graph and merge parents (2), the pheromone
# message and its float temporaries (17), and per walker thread an int32 tabu stamp and
# the int32 list of the cells it entered (8 each; the list written only as far as it goes).
# A map image is decoded through float64 channels (`maps.occupancy_from_image`, at most
# ~56 bytes a cell at its peak), less than the 104 + that planning needs, so a map that
# fits the budget can also be decoded.
BYTES_PER_CELL_MAP = 26
BYTES_PER_CELL_PLAN = 39
BYTES_PER_CELL_THREAD = 8
# core.grid.inflate with a reach of 16 cells or more: the distance kernel's int16
# column distances and its output (3) up to INFLATE_KERNEL_REACH, beyond it three
# int32 (int64 on maps of more than 32767 rows + columns) distance arrays (24).
BYTES_PER_CELL_INFLATE_KERNEL = 3
BYTES_PER_CELL_INFLATE = 24
INFLATE_EXACT_REACH = 16.0  # from this reach on, inflate uses the distance arrays
# core.grid.inflation_cost's table: float64 entries for every squared distance within
# the reach, with its temporaries (d2, d, the exponential, the clip, the percent).
BYTES_PER_TABLE_ENTRY = 48
# Per ant of an iteration: its loop-free path (int32) and its logged moves (int64), kept
# until the iteration settles, for a path of up to 4 x (H + W) cells (an estimate: a
# loop-free path rarely winds more on a planning map; the buffers grow as needed).
BYTES_PER_ANT_STEP = 12
ANT_PATH_SPAN = 4  # x (H + W) cells
# The longest reach (robot_radius or inflation_radius / resolution, capped at the map's
# diagonal) a map may need: the inflation's tables grow with its square, inflate's time
# with the reach x the cells. 1000 cells is 50 m at 0.05 m, 1 m at 1 mm.
MAX_REACH_CELLS = 1000


def reach_cells(radius: float, resolution: float, width: int, height: int) -> float:
    """How far a radius reaches on a map, in cells: `radius_cells`, capped at the map's
    diagonal (a longer one reaches no further cell; `core.grid` caps it the same way).

    Parameters
    ----------
    radius : float
        Map units (m).
    resolution : float
        Map units per cell (m/cell), > 0.
    width, height : int
        The map's size in cells.

    Returns
    -------
    float
        Cells.
    """
    return min(radius_cells(radius, resolution), math.hypot(width, height))


def reach_problem(
    width: int, height: int, resolution: float, radii: dict[str, float]
) -> str | None:
    """Why a map's resolution makes a radius reach too far (None: it does not).

    Parameters
    ----------
    width, height : int
        The map's size in cells.
    resolution : float
        m/cell.
    radii : dict of str to float
        Parameter name -> radius in m (e.g. robot_radius, inflation_radius).

    Returns
    -------
    str or None
        A one-line reason naming the parameter, its reach and the limit.
    """
    for name, radius in radii.items():
        if radius <= 0:
            continue
        reach = reach_cells(radius, resolution, width, height)
        if reach > MAX_REACH_CELLS:
            return (
                f"{name} {radius:g} m reaches {reach:.0f} cells at resolution {resolution:g} m "
                f"(at most {MAX_REACH_CELLS}): use a coarser map or a smaller {name}"
            )
    return None


def planning_bytes(
    cells: int,
    threads: int,
    plans: int = 2,
    robot_reach: float = 0.0,
    cost_reach: float = 0.0,
    ants: int = 0,
    span: int = 0,
) -> int:
    """Estimated peak memory that planning on a map adds to the process.

    Parameters
    ----------
    cells : int
        Cells of the map (width x height).
    threads : int
        Walker threads per plan (at least 1 is counted).
    plans : int, optional
        Plans at once; default 2 (the node's goal and make_plan workers).
    robot_reach : float, optional
        robot_radius in cells (`reach_cells`): from `INFLATE_EXACT_REACH` on, the
        inflation's distance arrays and table are counted.
    cost_reach : float, optional
        inflation_radius in cells when the traversal cost is used (cost_weight > 0): its
        lookup table, one entry per squared distance within reach.
    ants : int, optional
        Ants per iteration, each with its path and move log (`BYTES_PER_ANT_STEP`).
    span : int, optional
        H + W of the map, for the ants' paths (`ANT_PATH_SPAN`).

    Returns
    -------
    int
        Bytes; the interpreter, numba and DDS come on top.
    """
    per_plan = BYTES_PER_CELL_PLAN + BYTES_PER_CELL_THREAD * max(1, threads)
    need = cells * (BYTES_PER_CELL_MAP + plans * per_plan)
    if robot_reach > INFLATE_KERNEL_REACH:
        need += cells * BYTES_PER_CELL_INFLATE
    elif robot_reach >= INFLATE_EXACT_REACH:
        need += cells * BYTES_PER_CELL_INFLATE_KERNEL
        need += int(robot_reach * robot_reach) + 2  # its uint8 table
    if cost_reach >= 1.0:
        need += (int(cost_reach * cost_reach) + 2) * BYTES_PER_TABLE_ENTRY
    need += plans * ants * ANT_PATH_SPAN * span * BYTES_PER_ANT_STEP
    return need


def default_memory_budget_mb() -> int:
    """The default memory budget: 40 % of the machine's memory.

    Returns
    -------
    int
        MiB, from /proc/meminfo's MemTotal (4096 where it cannot be read), leaving the
        rest to the robot's other processes.
    """
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemTotal:"):
                    return int(int(line.split()[1]) / 1024 * 0.4)
    except OSError:
        pass
    return 4096


def max_cells(threads: int, budget_mb: int) -> int:
    """The most cells a map may have under a memory budget (before any reach term):
    what a file reader may allocate, checked from a header before reading pixels.

    Parameters
    ----------
    threads : int
        Walker threads per plan.
    budget_mb : int
        MiB.

    Returns
    -------
    int
        Cells.
    """
    return budget_mb * 2**20 // planning_bytes(1, threads)


def memory_problem(
    width: int,
    height: int,
    threads: int,
    budget_mb: int,
    robot_reach: float = 0.0,
    cost_reach: float = 0.0,
    ants: int = 0,
) -> str | None:
    """Why a map does not fit a memory budget.

    Parameters
    ----------
    width, height : int
        The map's size in cells.
    threads : int
        Walker threads per plan.
    budget_mb : int
        The budget in MiB (`max_memory_mb`).
    robot_reach, cost_reach : float, optional
        See `planning_bytes`.
    ants : int, optional
        Ants per iteration (see `planning_bytes`).

    Returns
    -------
    str or None
        A one-line reason naming the need and the budget, or None if `planning_bytes`
        fits the budget.
    """
    need = planning_bytes(width * height, threads, 2, robot_reach, cost_reach, ants, width + height)
    if need <= budget_mb * 2**20:
        return None
    size = f"{need / 2**30:.1f} GB" if need >= 2**30 else f"{need / 2**20:.0f} MB"
    return f"map {width}x{height} needs ~{size} to plan, max_memory_mb is {budget_mb}"


def map_budget_problem(
    width: int,
    height: int,
    resolution: float,
    threads: int,
    budget_mb: int,
    robot_radius: float,
    inflation_radius: float | None,
    ants: int,
) -> str | None:
    """Why a map of this declared size cannot be planned on (None: it can): a radius
    reaching too far (`reach_problem`), else a need beyond the budget (`memory_problem`).

    Parameters
    ----------
    width, height : int
        Cells.
    resolution : float
        Map units per cell (m/cell; 1 for a grid file).
    threads : int
        Walker threads per plan.
    budget_mb : int
        MiB.
    robot_radius : float
        Map units.
    inflation_radius : float or None
        Map units; None when no traversal cost is computed (cost_weight 0).
    ants : int
        Ants per iteration.

    Returns
    -------
    str or None
        One line.
    """
    if not (math.isfinite(resolution) and resolution > 0):
        return f"resolution must be a finite number > 0, got {resolution}"
    radii = {"robot_radius": robot_radius}
    if inflation_radius is not None:
        radii["inflation_radius"] = inflation_radius
    problem = reach_problem(width, height, resolution, radii)
    if problem:
        return problem
    cost_reach = 0.0
    if inflation_radius is not None:
        cost_reach = reach_cells(inflation_radius, resolution, width, height)
    return memory_problem(
        width,
        height,
        threads,
        budget_mb,
        reach_cells(robot_radius, resolution, width, height),
        cost_reach,
        ants,
    )
