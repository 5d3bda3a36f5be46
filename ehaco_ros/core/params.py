"""Colony parameters and results: small frozen dataclasses, validated in one place.

Defaults are the paper's EH-ACO column of Table 4 (alpha=1, beta=1, epsilon=0.5,
10 ants, 50 iterations). The paper gives no rho, Q or tau0; ours are documented
choices (see docs/DESIGN.md, "Where the paper is silent").
"""

from __future__ import annotations

import dataclasses
import functools
import math
import threading
from collections.abc import Collection
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ehaco_ros.core.registry import VARIANTS

# The registered algorithms (core/registry.py), read at each use: a variant registered
# after this import is a valid `algorithm` too.
ALGORITHMS = VARIANTS
HEURISTICS = ("euclidean", "octile", "geodesic")
# eq (9)'s epsilon with the geodesic d: every move of an optimal path then has
# d(i,j) + d(j,T) - d(i,T) = 0, and a small epsilon makes the ants prefer those moves
# strongly (eta 20 against about 1 for a sideways move). Measured in docs/RESULTS.md.
GEODESIC_EPSILON = 0.05
MAX_THREADS = 256
DIFFUSION_COMBINE = ("sum", "max")


def cost_per_percent(cost_weight: float) -> float:
    """The one scaling of `cost_weight`: the added cost per unit length per percent of a
    cell's traversal cost.

    Every weighted cost of a plan is length x (1 + cost_weight x c), c = p / 100 in
    [0, 1) the traversal cost p in percent (0..99): per unit length inside a cell,
    1 + `cost_per_percent(w)` x p. The smoothing integrates that along a segment
    (core/smoothing.py); a grid move runs half in each of its two cells, so the kernels'
    move cost is STEP x (1 + `cost_per_percent(w)` / 2 x (p_u + p_v)) (`moves.PaddedGrid.hw`,
    set in core/prepared.py): the same model, halved for the mean of two cells.

    Parameters
    ----------
    cost_weight : float
        The move-cost weight w (`ColonyParams.cost_weight`), >= 0.

    Returns
    -------
    float
        w / 100, per percent point (0 = moves cost their length).
    """
    return float(cost_weight) / 100.0


class InputError(ValueError):
    """A documented, user-facing input error; its message is one line naming the problem."""


class ParamError(InputError):
    """An invalid colony parameter."""


@functools.cache  # validate() asks for every field on every plan
def kind_of(f: dataclasses.Field) -> str:
    """'bool', 'int', 'float', 'str' or 'int?' (an int or None) for a ColonyParams field.

    Parameters
    ----------
    f : dataclasses.Field
        A field of ColonyParams.

    Returns
    -------
    str
        The kind, one of the above.
    """
    t = str(f.type).replace(" ", "")
    return {"int|None": "int?", "Optional[int]": "int?"}.get(t, t)


def range_text(m: dict) -> str:
    """A field's range in interval notation, e.g. [0, 1).

    Parameters
    ----------
    m : dict
        The field's metadata (`param`): lo, hi, lo_open, hi_open.

    Returns
    -------
    str
        E.g. "[0, 1)", the bounds in %g notation.
    """
    left = "(" if m["lo_open"] else "["
    right = ")" if m["hi_open"] else "]"
    return f"{left}{m['lo']:g}, {m['hi']:g}{right}"


def type_problem(kind: str, v: object) -> str | None:
    """Why `v` is not of a parameter's type, for ColonyParams' fields and the node's table.

    Parameters
    ----------
    kind : {"bool", "int", "int?", "float", "str"}
        The type (`kind_of`); "int?" is an int or None. An integer is taken for a
        float; a bool is never a number.
    v : object
        The value.

    Returns
    -------
    str or None
        None if `v` is of that type, else the reason, e.g. "must be an integer".
    """
    if kind == "bool":
        return None if isinstance(v, (bool, np.bool_)) else "must be true or false"
    if kind == "str":
        return None if isinstance(v, str) else "must be a string"
    if kind == "int?" and v is None:
        return None
    if isinstance(v, (bool, np.bool_)):
        ok = False
    elif kind in ("int", "int?"):
        ok = isinstance(v, (int, np.integer))
    else:
        ok = isinstance(v, (int, float, np.floating, np.integer))
    if ok:
        return None
    if kind == "float":
        return "must be a number"
    return "must be an integer" + (" or None" if kind == "int?" else "")


def check_value(f: dataclasses.Field, v: object) -> str | None:
    """Why `v` is not a valid value of field `f` (None if it is), from its declaration.

    Parameters
    ----------
    f : dataclasses.Field
        A field of ColonyParams, declared with `param`.
    v : object
        The value.

    Returns
    -------
    str or None
        None if valid, else the reason, e.g. "must be in [0, 1)".
    """
    m, kind = f.metadata, kind_of(f)
    if kind == "str":
        return None if v in m["choices"] else f"must be one of {', '.join(m['choices'])}"
    why = type_problem(kind, v)
    if why or kind == "bool" or v is None:
        return why
    if kind == "float" and not math.isfinite(v):
        return "must be finite"
    lo, hi = m["lo"], m["hi"]
    if lo is not None and (v < lo or (m["lo_open"] and v == lo)):
        return f"must be in {range_text(m)}"
    if hi is not None and (v > hi or (m["hi_open"] and v == hi)):
        return f"must be in {range_text(m)}"
    return None


def param(
    default: object,
    help: str,
    *,
    lo: float | None = None,
    hi: float | None = None,
    lo_open: bool = False,
    hi_open: bool = False,
    choices: Collection[str] = (),
    cli: str | None = None,
    negatable: bool = False,
) -> Any:
    """A ColonyParams field with its declaration: default, range (closed unless `lo_open`
    / `hi_open`) or choices, and help text (with the paper's equation where one applies).
    `validate()`, the node's parameter descriptors, the CLI options and the check of
    config/planner.yaml all derive from it. `cli` overrides the CLI flag ('' = none);
    a `negatable` switch gets both --name and --no-name (its CLI default may depend on
    other options).

    Parameters
    ----------
    default : object
        The field's default.
    help : str
        One line of help text.
    lo, hi : float or None, optional
        The range's bounds (None = unbounded), in the field's own unit.
    lo_open, hi_open : bool, optional
        Exclude the bound (default False: closed).
    choices : collection of str, optional
        The allowed values of a str field.
    cli : str or None, optional
        The CLI flag instead of the one derived from the name ('' = none).
    negatable : bool, optional
        A switch with both --name and --no-name (default False).

    Returns
    -------
    dataclasses.Field
        The field, its declaration in `metadata`.
    """
    meta = dict(
        help=help,
        lo=lo,
        hi=hi,
        lo_open=lo_open,
        hi_open=hi_open,
        choices=choices,
        cli=cli,
        negatable=negatable,
    )
    return field(default=default, metadata=meta)


@dataclass(frozen=True)
class ColonyParams:
    """Parameters of one colony run (frozen; `validate` checks every field).

    Units: cells for distances and step budgets, seconds for `time_budget`.
    Every strategy of the paper has its own switch, so "traditional ACO" is the
    same engine with all four off (see `ColonyParams.traditional`). Each field's
    declaration (`param`) gives its range and help; `fields_info()` lists them.
    The defaults are the paper's EH-ACO column of Table 4; the node's defaults
    differ (`geodesic`, `cost_weight` 2, `stop_at_optimum`; see docs/NODE.md).

    Attributes
    ----------
    algorithm : {"ehaco", "aco", "aco-pdg", "two-stage"} or a registered variant
        The colony algorithm, an entry of the variant registry (core/registry.py): a
        composition of rule components over the same kernels. Default "ehaco".
    ants : int
        Ants per iteration, in [1, 100000]. Default 10.
    iterations : int
        Colony iterations K, in [1, 1e7]. Default 50.
    alpha : float
        Pheromone exponent of eq (3), in [0, 100]. Default 1.
    beta : float
        Visibility exponent of eq (3), in [0, 100]. Default 1.
    rho : float
        Evaporation rate of eq (4), in [0, 1). Default 0.1 (the paper gives none).
    q : float
        Deposit constant Q of eq (5)/(11), in (0, 1e9]. Default 1.
    tau0 : float
        Initial pheromone on every free cell, in (0, 1e9]. Default 1.
    epsilon : float
        Denominator offset of eq (9), in cells, in (0, 1e9]. Default 0.5 (the paper);
        0.05 (`GEODESIC_EPSILON`) suits the geodesic heuristic.
    heuristic : {"euclidean", "octile", "geodesic"}
        Metric of d(., target) in eq (8)/(9): the paper's straight line, the octile
        distance, or the exact shortest-path cost around obstacles under the plan's
        move rule (computed once per map and goal). Default "euclidean".
    cost_weight : float
        Traversal-cost weight w in [0, 100]: a move costs length x (1 + w x c), c in
        [0, 1) the mean traversal cost of its two cells, in every cost of the run (L of
        eq (2)/(7), the deposits Q/L, the geodesic d, merging and shortcutting).
        0 (the default) is the paper's pure length.
    enhanced_visibility : bool
        Eq (9) visibility (False: the original eq (8)). Default True.
    diffusion : bool
        Pheromone diffusion, eq (10)/(11) (False: eq (5)). Default True.
    diffusion_combine : {"sum", "max"}
        How overlapping diffusion kernels of one ant combine. Default "sum".
    backtracking : bool
        The backtracking strategy (Step 5). Default True.
    merging : bool
        The path merging strategy (Step 6, eq (12)-(13)). Default True.
    merge_neighbours : bool
        Merge over every cell within one move of the ants' paths too, with every legal
        move between them (not in the paper): a local search that repairs a path
        running one cell beside the optimum, so a plan meets its lower bound in fewer
        iterations. Default False (the paper's merging); on in the node and in the
        CLI's geodesic plans.
    geometric : bool
        Geometric shortcutting of ant paths (Step 6). Default True.
    allow_corner_cutting : bool
        Allow a diagonal move past a blocked side cell (False: the Moving AI rule).
        Default False.
    max_steps : int
        Per-ant step budget, forward + backward moves; 0 (the default) = 2 x the
        free cells.
    step_budget_factor : float
        After the first arrivals, cap ant walks at this many times the mean walk of
        the arrived ants; with the geodesic heuristic's certified optimum, from the
        first iteration at this many times the optimum's cost in cells, until an
        iteration ends with no ant arrived. In [0, 1e6]; 0 = off. Default 4.
    time_budget : float
        Wall-clock seconds per plan, in [0, 3600]; the best path so far is final when
        it ends. 0 (the default) = no budget.
    stop_at_first_success : bool
        End the run as soon as one ant arrives. Default False.
    stop_at_optimum : bool
        End the run once the best cost meets the plan's lower bound (`stop_reason`
        "optimal"). Default False, so that the paper's experiments run every
        iteration; on in the node and in the CLI's geodesic plans.
    seed : int or None
        Random seed; None (the default) draws a new one per plan, reported in
        `ColonyResult.params`. The result depends only on the seed, not on `threads`.
    threads : int
        Walker threads per plan, in [0, 256]; 0 (the default) = every usable core.
    pdg_gamma : float
        ACO-PDG's diffusion coefficient (algorithm "aco-pdg" only). Default 0.01.
    two_stage_reading : {"A", "B"}
        Two-stage ACO's reading (algorithm "two-stage" only): "A" the hard 1-minus
        restriction, "B" the scent as eta. Default "A".
    """

    algorithm: str = param("ehaco", "colony algorithm", choices=ALGORITHMS)
    ants: int = param(10, "ants per iteration", lo=1, hi=100_000)
    iterations: int = param(50, "colony iterations", lo=1, hi=10_000_000)
    alpha: float = param(1.0, "pheromone exponent, eq (3)", lo=0.0, hi=100.0)
    beta: float = param(1.0, "visibility exponent, eq (3)", lo=0.0, hi=100.0)
    rho: float = param(0.1, "evaporation rate, eq (4)", lo=0.0, hi=1.0, hi_open=True)
    q: float = param(1.0, "deposit constant Q, eq (5)/(11)", lo=0.0, hi=1e9, lo_open=True)
    tau0: float = param(1.0, "initial pheromone on every free cell", lo=0.0, hi=1e9, lo_open=True)
    epsilon: float = param(0.5, "eq (9) denominator offset", lo=0.0, hi=1e9, lo_open=True)
    # The paper's straight-line "euclidean", "octile", or "geodesic": the exact shortest-path
    # length around obstacles (computed once per map and goal; the node's default).
    heuristic: str = param("euclidean", "metric of d(., target) in eq (8)/(9)", choices=HEURISTICS)
    # Traversal cost (Smac's cost_travel_multiplier): a move costs its length x
    # (1 + cost_weight x c), c in [0, 1) the mean cost of its two cells, in L of eq (2)/(7),
    # the deposits Q/L, the geodesic d, merging and shortcutting alike. 0 = the paper.
    cost_weight: float = param(
        0.0,
        "a move costs length x (1 + cost_weight x c), c in [0, 1) "
        "the mean traversal cost of its two cells (0 = length only, "
        "the paper)",
        lo=0.0,
        hi=100.0,
    )
    enhanced_visibility: bool = param(
        True, "eq (9) visibility (false: eq (8))", cli="--no-visibility"
    )
    diffusion: bool = param(True, "pheromone diffusion, eq (10)/(11) (false: eq (5))")
    diffusion_combine: str = param(
        "sum", "how overlapping diffusion kernels of one ant combine", choices=DIFFUSION_COMBINE
    )
    backtracking: bool = param(True, "backtracking strategy (Step 5)")
    merging: bool = param(True, "path merging strategy (Step 6, eq (12)-(13))")
    # Beyond the paper: the merge graph grown by one cell around the ants' paths. In open
    # space ants keep running a cell beside the optimum for a stretch, which the paper's
    # merge (along their moves) cannot repair; this one does, in the same iteration.
    merge_neighbours: bool = param(
        False,
        "merge over every cell within one move of the ants' paths too (on in the node "
        "and for geodesic CLI plans)",
        negatable=True,
    )
    geometric: bool = param(True, "geometric shortcutting of ant paths (Step 6)")
    allow_corner_cutting: bool = param(False, "diagonal moves past a blocked side cell")
    max_steps: int = param(
        0, "per-ant step budget, forward + backward moves (0 = 2 x free cells)", lo=0, hi=2**31 - 1
    )
    step_budget_factor: float = param(
        4.0,
        "after the first arrivals, cap ant walks at this x their mean; with the geodesic "
        "heuristic from the first iteration, at this x the optimum's cost in cells (0 = off)",
        lo=0.0,
        hi=1e6,
    )
    time_budget: float = param(
        0.0,
        "wall-clock seconds per plan; the best path so far is final when it ends (0 = none)",
        lo=0.0,
        hi=3600.0,
    )
    stop_at_first_success: bool = param(False, "end the run as soon as one ant arrives")
    # The certified stop: the plan's lower bound (the exact geodesic field at the start,
    # else the octile distance) is the optimum's cost once a path meets it, so the
    # iterations after that prove nothing new. Off here so that the paper's experiments
    # run their K iterations; on in the node and the CLI's geodesic plans.
    stop_at_optimum: bool = param(
        False,
        "end the run once the best cost meets the plan's "
        "lower bound (stop_reason optimal; on in the node and "
        "for geodesic CLI plans)",
        negatable=True,
    )
    seed: int | None = param(None, "random seed (None = a new random seed per plan)")
    threads: int = param(
        0,
        "walker threads per plan (0 = every usable core); results do not depend on it",
        lo=0,
        hi=MAX_THREADS,
    )
    # Knobs of the baselines' rule components (ignored by ehaco), see core/variants.py.
    pdg_gamma: float = param(
        0.01, "ACO-PDG diffusion coefficient (algorithm aco-pdg)", lo=0.0, hi=1e9
    )
    two_stage_reading: str = param(
        "A",
        "Two-stage ACO reading (algorithm two-stage): A hard 1-minus restriction, B scent as eta",
        choices=("A", "B"),
    )

    @classmethod
    def fields_info(cls) -> tuple[dataclasses.Field, ...]:
        """Every field with its declaration.

        Returns
        -------
        tuple of dataclasses.Field
            In declaration order; `field.metadata` holds help, lo, hi, lo_open, hi_open,
            choices, cli and negatable. The node's parameters, its YAML and docs table
            and the CLI's colony options derive from them, so a new field declared with
            `param` is one line.
        """
        return dataclasses.fields(cls)

    def validate(self) -> ColonyParams:
        """Check every field against its declaration.

        Returns
        -------
        ColonyParams
            `self`, unchanged.

        Raises
        ------
        ParamError
            For the first invalid field, in one line naming the field, its value and
            the rule (e.g. ``invalid parameter rho=1.0: must be in [0, 1)``).
        """
        for f in dataclasses.fields(self):
            why = check_value(f, getattr(self, f.name))
            if why:
                raise ParamError(f"invalid parameter {f.name}={getattr(self, f.name)!r}: {why}")
        return self

    def replace(self, **changes: object) -> ColonyParams:
        """A copy with `changes` applied, validated.

        Parameters
        ----------
        **changes
            Field names and their new values.

        Returns
        -------
        ColonyParams
            The new, validated parameters.

        Raises
        ------
        ParamError
            If a new value is invalid.
        TypeError
            If a name is not a field.
        """
        return dataclasses.replace(self, **changes).validate()

    @classmethod
    def traditional(cls, **changes: object) -> ColonyParams:
        """The same engine with the paper's four strategies and shortcutting off.

        Parameters
        ----------
        **changes
            Other fields to set (they override the switches too).

        Returns
        -------
        ColonyParams
            Validated.

        Raises
        ------
        ParamError
            If a value is invalid.
        """
        base = dict(
            enhanced_visibility=False,
            diffusion=False,
            backtracking=False,
            merging=False,
            geometric=False,
        )
        base.update(changes)
        return cls(**base).validate()

    @classmethod
    def geodesic(cls, **changes: object) -> ColonyParams:
        """EH-ACO with the geodesic d of eq (8)/(9) and its epsilon (the node's defaults).

        Parameters
        ----------
        **changes
            Other fields to set (they may override heuristic and epsilon).

        Returns
        -------
        ColonyParams
            Validated, `heuristic` "geodesic" and `epsilon` `GEODESIC_EPSILON` (0.05).

        Raises
        ------
        ParamError
            If a value is invalid.
        """
        base: dict[str, object] = dict(heuristic="geodesic", epsilon=GEODESIC_EPSILON)
        base.update(changes)
        return cls(**base).validate()

    def to_dict(self) -> dict:
        """Every field by name (`dataclasses.asdict`), e.g. for the CLI's JSON.

        Returns
        -------
        dict
            Field name -> value.
        """
        return dataclasses.asdict(self)


class PheromoneField:
    """A plan's final pheromone field, built as an (H, W) float64 array when first asked
    for (`array`): a plan writes pheromone only where its ants deposited, so it keeps
    those cells' values and the one value every other free cell holds, and a caller
    that never looks at the field (the node without a pheromone_map subscriber) never
    pays a pass over the map. Thread-safe; the array, once built, is kept and shared.

    Parameters
    ----------
    shape : tuple of int
        (H, W); (0, 0) for a plan that stopped before its colony began.
    dense : ndarray of float64, shape (H, W), optional
        The field itself (then nothing else is read).
    free : ndarray of bool, shape (H, W), optional
        The cells that hold `base` (the others 0) unless listed in `cells`.
    base : float, optional
        The pheromone of every free cell no deposit reached.
    cells : ndarray of int64, shape (k,), optional
        Flat indices of the padded (H + 2) x (W + 2) layout (core/moves.py) of the cells
        whose pheromone is `values`.
    values : ndarray of float64, shape (k,), optional
    """

    def __init__(
        self,
        shape: tuple[int, int],
        dense: np.ndarray | None = None,
        free: np.ndarray | None = None,
        base: float = 0.0,
        cells: np.ndarray | None = None,
        values: np.ndarray | None = None,
    ) -> None:
        self.shape = (int(shape[0]), int(shape[1]))
        self._dense = dense
        self._free, self._base, self._cells, self._values = free, float(base), cells, values
        self._lock = threading.Lock()  # one build, whichever thread asks first

    @property
    def size(self) -> int:
        """Cells of the field (0 for a plan that stopped before its colony began)."""
        return self.shape[0] * self.shape[1]

    def array(self) -> np.ndarray:
        """The (H, W) float64 field, 0 on blocked cells (built on the first call).

        Returns
        -------
        ndarray of float64, shape (H, W)
            Pheromone per (row, col) cell (shared: do not write to it).
        """
        with self._lock:
            return self._build()

    def _build(self) -> np.ndarray:
        if self._dense is None:
            h, w = self.shape
            if self._free is None:
                out = np.zeros((h, w), dtype=np.float64)
            else:
                out = np.multiply(self._free, self._base, dtype=np.float64)
            if self._cells is not None and len(self._cells):
                wp = w + 2
                out[self._cells // wp - 1, self._cells % wp - 1] = self._values
            self._dense = out
        return self._dense


@dataclass(frozen=True)
class ColonyResult:
    """What a colony run returns (frozen). Cells are (row, col); costs are in cells.

    Attributes
    ----------
    success : bool
        Whether a path was found.
    path : ndarray of int64, shape (n, 2)
        (row, col) cells, start first and goal last, every step one legal
        8-connected move; empty (0, 2) when `success` is False.
    cost : float
        The path's cost in cells: its length (1 per straight, sqrt(2) per diagonal
        move) when `params.cost_weight` is 0, else the sum of the weighted move costs
        (see moves.PaddedGrid); inf when there is no path.
    iterations : int
        Iterations run.
    history : ndarray of float64, shape (iterations,)
        `history[i]` is the best cost after iteration i (inf before the first success).
    iteration_best : ndarray of float64, shape (iterations,)
        The best cost found within iteration i alone (inf if no ant arrived; Liu
        2017's x2 needs it).
    first_success_iteration : int
        0-based iteration of the first arrival, -1 if none.
    lost_ants : int
        Ants that ended without reaching the goal (a dead end or the step budget),
        over the run; walks that the time budget or a cancel stopped do not count.
    successful_ants : int
        Ants that reached the goal, over the run.
    visited_cells : int
        Distinct cells entered by any ant, over the run.
    ant_steps : int
        Forward + backward moves of all ants, over the run.
    pheromone : ndarray of float64, shape (H, W)
        The final pheromone field, 0 on blocked cells; (0, 0) if the plan stopped
        before its colony began. A property: built from `pheromone_field` when first
        read (a pass over the map).
    pheromone_field : PheromoneField
        The final pheromone as the plan left it (its shape without building it).
    time_s : float
        Seconds from the call to the return, preprocessing included.
    stop_reason : str
        Why the run ended: "completed" (every iteration ran), "optimal" (the best cost
        met the lower bound), "first_success", "time_budget", "cancelled" or
        "unreachable" (no path exists).
    params : ColonyParams or None
        The parameters the run used, with the seed it drew.
    length : float
        The path's geometric length in cells (inf when there is no path).
    lower_bound : float
        A lower bound on every path's cost, in cells under the cost's model: the
        geodesic field at the start (the optimum's cost when the field is exact
        there), else the octile distance; nan if the plan stopped before it was known.
    gap : float
        cost / lower_bound - 1 (0 = proven optimal); inf without a path, nan without
        a bound.
    """

    success: bool
    path: np.ndarray
    cost: float
    iterations: int
    history: np.ndarray
    iteration_best: np.ndarray  # best cost found within iteration i (inf if none arrived)
    first_success_iteration: int  # 0-based iteration of the first arrival, -1 if none
    lost_ants: int
    successful_ants: int
    visited_cells: int  # distinct cells entered by any ant, over the run
    ant_steps: int  # forward + backward moves of all ants, over the run
    # the final pheromone (`pheromone` builds it); shape (0, 0) if the colony never began
    pheromone_field: PheromoneField = field(repr=False)
    time_s: float
    # completed | optimal | first_success | time_budget | cancelled | unreachable
    stop_reason: str
    params: ColonyParams | None = None
    length: float = math.inf  # geometric length in cells (inf when there is no path)
    # A lower bound on every path's cost (cells, the cost's model): the geodesic field at
    # the start (the optimum's cost when the field is exact there), else the octile
    # distance; nan if the plan stopped before it was known.
    lower_bound: float = math.nan
    # cost / lower_bound - 1 (0 = proven optimal; inf without a path, nan without a bound)
    gap: float = math.nan

    @property
    def pheromone(self) -> np.ndarray:
        """The final (H, W) pheromone field (`PheromoneField.array`)."""
        return self.pheromone_field.array()
