"""The three comparison algorithms of Gao et al. 2020 Sect. 4.2, as rules over the EH-ACO kernels.

Every algorithm runs the same loop (`colony.plan`) over the same kernels, with the same
move model (8-connected, no corner cutting by default), the same rho, Q, tau0 and
per-ant step budget; they differ only in what `apply_rules` hands to the kernels and in
the strategy switches `params_for` sets. The full list of choices, with the sources and
what each source leaves open, is in docs/BASELINES.md; in short:

* ``aco`` -- traditional ACO as the paper compares it: eq (8) visibility, ants die at a
  dead end (no backtracking), eq (5) deposit on the path cells, no diffusion, merging or
  geometric optimisation. Table 4: alpha 2.1, beta 12.
* ``aco-pdg`` -- Liu et al. 2017 ACO-PDG: eq (8) visibility (Liu never defines eta),
  in-walk pheromone diffusion in the direction of a potential-field force (Liu Sect. 3.2,
  gamma = 0.01, cone weight (r - xi)/r, r = 3 sqrt(2)/2), geometric local optimisation
  (the grid shortcut kernel, Liu Sect. 3.3) and two deposits per ant: Q/L on the raw path
  and Q/L' on the optimised one (Liu Steps 8 and 10; evaporation once per iteration). Ants
  die at dead ends. Table 4: alpha 2.1, beta 12.
* ``two-stage`` -- Chen et al. 2013 Two-stage ACO, a RECONSTRUCTION from the abstract
  only. Stage 1, "scent pervasion": a breadth-first wave from the goal over legal moves,
  one unit less per step. Stage 2, the "1-minus" search. Reading A (default): from cell i
  only neighbours whose scent is one unit stronger (step distance one less) are allowed,
  picked by tau^alpha (1/d(i,j))^beta; no ant can be lost. Reading B
  (``two_stage_reading="B"``): no restriction, the normalised scent is eta. Table 4:
  alpha 4, beta 1.5.

Potential-field constants (Liu gives none): K_a = 1, K_r = 25, rho_o = 4 cells, the values
of the public Python reproduction of Liu et al. 2017 (github.com/Haghrah/ACO---Robot-Path-
Planning, class ``ACO_PDG``). Cells are (row, col); the kernels work on the padded flat
layout described in core/kernels.py.

References
----------
W. Gao, Q. Tang, B. Ye, Y. Yang, J. Yao, "An enhanced heuristic ant colony optimization
for mobile robot path planning", Soft Computing 24 (2020).
J. Liu, J. Yang, H. Liu, X. Tian, M. Gao, "An improved ant colony algorithm for robot path
planning", Soft Computing 21:5829-5839 (2017), DOI 10.1007/s00500-016-2161-7.
X. Chen, Y. Kong, X. Fang, Q. Wu, "A fast two-stage ACO algorithm for robotic path
planning", Neural Computing and Applications 22 (2013) (read from its abstract only).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ehaco_ros.core import kernels as K
from ehaco_ros.core.params import ALGORITHMS, ColonyParams, ParamError

# Potential field of ACO-PDG (Liu 2017 eq (1)-(3)); constants from the Haghrah/ACO---Robot-Path-
# Planning reproduction of Liu 2017 (see the module docstring).
PDG_KA = 1.0  # attraction gain
PDG_KR = 25.0  # repulsion gain
PDG_RHO0 = 4.0  # repulsion radius, cells

# Gao et al. 2020 Table 4, one column per algorithm (epsilon only applies to eq (9)).
TABLE4: dict[str, dict[str, float | int]] = {
    "aco": dict(alpha=2.1, beta=12.0, ants=10, iterations=50),
    "aco-pdg": dict(alpha=2.1, beta=12.0, ants=10, iterations=50),
    "two-stage": dict(alpha=4.0, beta=1.5, ants=10, iterations=50),
    "ehaco": dict(alpha=1.0, beta=1.0, ants=10, iterations=50, epsilon=0.5),
}

_OFF = dict(enhanced_visibility=False, diffusion=False, backtracking=False, merging=False)
# The strategy switches of each algorithm (see docs/BASELINES.md for why).
SWITCHES: dict[str, dict[str, bool]] = {
    "aco": dict(_OFF, geometric=False),
    "aco-pdg": dict(_OFF, geometric=True),
    "two-stage": dict(_OFF, geometric=False),
    "ehaco": dict(
        enhanced_visibility=True, diffusion=True, backtracking=True, merging=True, geometric=True
    ),
}


def params_for(algorithm: str, **overrides: Any) -> ColonyParams:
    """ColonyParams for `algorithm` with Table 4's values and its strategy switches.

    `overrides` are ColonyParams fields applied on top (e.g. seed, ants, iterations);
    overrides whose value is None are ignored, so CLI options left unset keep Table 4's
    value. Raises ParamError for an unknown algorithm or an invalid override.
    """
    if algorithm not in ALGORITHMS:
        raise ParamError(
            f"invalid parameter algorithm={algorithm!r}: must be one of {', '.join(ALGORITHMS)}"
        )
    fields = {f for f in ColonyParams.__dataclass_fields__}
    unknown = sorted(set(overrides) - fields)
    if unknown:
        raise ParamError(f"unknown colony parameter(s): {', '.join(unknown)}")
    values: dict[str, Any] = dict(TABLE4[algorithm])
    values.update(SWITCHES[algorithm])
    values["algorithm"] = algorithm
    values.update({k: v for k, v in overrides.items() if v is not None})
    return ColonyParams(**values).validate()


def scent_field(free_p: np.ndarray, wp: int, goal: int, allow_cut: bool) -> np.ndarray:
    """Two-stage ACO stage 1 ("scent pervasion"): step distance from the goal to every padded
    cell over legal moves (-1 = unreached). The scent is S_max minus this, so "one unit less
    per pervasion step" is the breadth-first wave from the goal."""
    return K.bfs_steps(free_p, wp, goal, allow_cut)


def pdg_force_dir(free_p: np.ndarray, wp: int, goal: int) -> np.ndarray:
    """ACO-PDG's force direction per padded cell (move index 0..7, -1 = none)."""
    return K.potential_force_dir(free_p, wp, goal, PDG_KA, PDG_KR, PDG_RHO0)


def rules_for(
    base: K.Rules, params: ColonyParams, free_p: np.ndarray, wp: int, goal: int
) -> K.Rules:
    """The kernels' rules of a baseline algorithm (`params.algorithm` != "ehaco"): `base`
    (EH-ACO's rules for `params`' switches) with the baseline's visibility rule, move
    restriction and fields.

    `free_p` is the padded flat uint8 free mask and `goal` the goal's padded flat index.
    Called once per plan, inside its timing, so preprocessing (scent wave, potential
    field) counts in the reported time as the paper's Sect. 4.2 discussion requires.
    """
    alg = params.algorithm
    if alg == "aco":
        return base._replace(vis_mode=K.VIS_EQ8)
    if alg == "aco-pdg":
        return base._replace(
            vis_mode=K.VIS_EQ8,
            force_dir=pdg_force_dir(free_p, wp, goal),
            pdg_gamma=float(params.pdg_gamma),
            deposit_raw=True,
        )
    if alg == "two-stage":
        steps = scent_field(free_p, wp, goal, params.allow_corner_cutting)
        if params.two_stage_reading == "A":
            # "1-minus": only moves one pervasion step closer to the goal are allowed.
            return base._replace(vis_mode=K.VIS_STEP, restrict=steps)
        # Reading B: normalised scent S(j) = (S_max - steps_j) / S_max as eta, S_max =
        # max steps + 1 so every reached cell has eta in (0, 1]; unreached cells 0.
        s_max = float(steps.max()) + 1.0
        eta = np.where(steps >= 0, (s_max - steps) / s_max, 0.0)
        return base._replace(vis_mode=K.VIS_FIELD, eta_field=eta.astype(np.float64))
    raise ParamError(f"rules_for: no baseline rules for algorithm {alg!r}")
