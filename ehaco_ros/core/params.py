"""Colony parameters and results: small frozen dataclasses, validated in one place.

Defaults are the paper's EH-ACO column of Table 4 (alpha=1, beta=1, epsilon=0.5,
10 ants, 50 iterations). The paper gives no rho, Q or tau0; ours are documented
choices (see docs/DESIGN.md, "Where the paper is silent").
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

ALGORITHMS = ("ehaco", "aco", "aco-pdg", "two-stage")
HEURISTICS = ("euclidean", "octile", "geodesic")
# eq (9)'s epsilon with the geodesic d: every move of an optimal path then has
# d(i,j) + d(j,T) - d(i,T) = 0, and a small epsilon makes the ants prefer those moves
# strongly (eta 20 against about 1 for a sideways move). Measured in docs/RESULTS.md.
GEODESIC_EPSILON = 0.05
MAX_THREADS = 256
DIFFUSION_COMBINE = ("sum", "max")


class InputError(ValueError):
    """A documented, user-facing input error; its message is one line naming the problem."""


class ParamError(InputError):
    """An invalid colony parameter."""


@dataclass(frozen=True)
class ColonyParams:
    """Parameters of one colony run.

    Units: cells for distances and step budgets, seconds for `time_budget`.
    Every strategy of the paper has its own switch, so "traditional ACO" is the
    same engine with all four off (see `ColonyParams.traditional`).
    """

    algorithm: str = "ehaco"
    ants: int = 10
    iterations: int = 50
    alpha: float = 1.0  # pheromone exponent, eq (3)
    beta: float = 1.0  # visibility exponent, eq (3)
    rho: float = 0.1  # evaporation rate, eq (4)
    q: float = 1.0  # deposit constant Q, eq (5)/(11)
    tau0: float = 1.0  # initial pheromone on every free cell
    epsilon: float = 0.5  # eq (9) denominator offset
    # Metric of d(., target) in eq (8)/(9): the paper's straight-line "euclidean", "octile",
    # or "geodesic", the exact shortest-path length around obstacles (computed once per
    # map and goal; the node's default).
    heuristic: str = "euclidean"
    enhanced_visibility: bool = True  # eq (9) if True, eq (8) if False
    diffusion: bool = True  # eq (10)/(11) if True, eq (5) if False
    diffusion_combine: str = "sum"  # how overlapping eq (10) kernels of one ant combine
    backtracking: bool = True  # Step 5
    merging: bool = True  # Step 6, eq (12)-(13)
    geometric: bool = True  # Step 6, grid shortcutting
    allow_corner_cutting: bool = False
    max_steps: int = 0  # per ant, forward + backward moves; 0 = auto (2 x free cells)
    step_budget_factor: float = 4.0  # after arrivals, cap walks at this x their mean; 0 = off
    time_budget: float = 0.0  # wall-clock seconds for the colony; 0 = no budget
    stop_at_first_success: bool = False  # end the run as soon as one ant arrives
    seed: int | None = None
    threads: int = 0  # walker threads for the ants of an iteration; 0 = every usable core
    # Baseline-specific knobs (ignored by ehaco), see core/baselines.py.
    pdg_gamma: float = 0.01  # ACO-PDG diffusion coefficient (Liu 2017: 0.01)
    two_stage_reading: str = "A"  # Two-stage ACO: "A" hard 1-minus restriction, "B" scent as eta

    def validate(self) -> ColonyParams:
        """Return self if every field is valid, else raise ParamError naming the field."""

        def bad(name: str, why: str) -> ParamError:
            return ParamError(f"invalid parameter {name}={getattr(self, name)!r}: {why}")

        if self.algorithm not in ALGORITHMS:
            raise bad("algorithm", f"must be one of {', '.join(ALGORITHMS)}")
        for name in ("ants", "iterations"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
                raise bad(name, "must be an integer >= 1")
        if self.ants > 100_000 or self.iterations > 10_000_000:
            raise bad("ants" if self.ants > 100_000 else "iterations", "is unreasonably large")
        numbers = ("alpha", "beta", "q", "tau0", "epsilon", "time_budget", "pdg_gamma", "rho",
                   "step_budget_factor")  # fmt: skip
        for name in numbers:
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float, np.floating, np.integer)):
                raise bad(name, "must be a number")
            if not math.isfinite(v):
                raise bad(name, "must be finite")
        for name in ("alpha", "beta", "time_budget", "pdg_gamma", "step_budget_factor"):
            if getattr(self, name) < 0:
                raise bad(name, "must be >= 0")
        for name in ("q", "tau0", "epsilon"):
            if getattr(self, name) <= 0:
                raise bad(name, "must be > 0")
        if not 0.0 <= self.rho < 1.0:
            raise bad("rho", "must be in [0, 1)")
        if self.alpha > 100 or self.beta > 100:
            raise bad("alpha" if self.alpha > 100 else "beta", "must be <= 100")
        if self.heuristic not in HEURISTICS:
            raise bad("heuristic", f"must be one of {', '.join(HEURISTICS)}")
        if self.diffusion_combine not in DIFFUSION_COMBINE:
            raise bad("diffusion_combine", f"must be one of {', '.join(DIFFUSION_COMBINE)}")
        if self.two_stage_reading not in ("A", "B"):
            raise bad("two_stage_reading", "must be 'A' or 'B'")
        if isinstance(self.max_steps, bool) or not isinstance(self.max_steps, (int, np.integer)):
            raise bad("max_steps", "must be an integer")
        if isinstance(self.threads, bool) or not isinstance(self.threads, (int, np.integer)):
            raise bad("threads", "must be an integer")
        if not 0 <= self.threads <= MAX_THREADS:
            raise bad("threads", f"must be in [0, {MAX_THREADS}] (0 = every usable core)")
        if self.max_steps < 0:
            raise bad("max_steps", "must be >= 0 (0 = automatic)")
        if self.seed is not None and (
            isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer))
        ):
            raise bad("seed", "must be an integer or None")
        return self

    def replace(self, **changes: object) -> ColonyParams:
        """A copy with `changes` applied, validated."""
        return dataclasses.replace(self, **changes).validate()

    @classmethod
    def traditional(cls, **changes: object) -> ColonyParams:
        """The same engine with the paper's four strategies and shortcutting off."""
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
        """EH-ACO with the geodesic d of eq (8)/(9) and its epsilon (the node's defaults)."""
        base: dict[str, object] = dict(heuristic="geodesic", epsilon=GEODESIC_EPSILON)
        base.update(changes)
        return cls(**base).validate()

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


@dataclass(frozen=True)
class PlanResult:
    """What a colony run returns.

    `path` is an (n, 2) int array of (row, col) cells, start first and goal last,
    every step one legal 8-connected move; empty (0, 2) when `success` is False.
    `cost` is the path length in cells (1 per straight, sqrt(2) per diagonal
    move), inf when there is no path. `history[i]` is the best cost after
    iteration i (inf before the first success); `iteration_best[i]` the best cost
    found within iteration i alone (Liu 2017's x2 needs it).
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
    pheromone: np.ndarray = field(repr=False)  # (H, W) float64, 0 on blocked cells
    time_s: float
    stop_reason: str  # completed | first_success | time_budget | cancelled | unreachable
    params: ColonyParams | None = None
