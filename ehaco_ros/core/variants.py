"""The colony algorithms' rules: a registry entry and a plan's ColonyParams -> `rules.Rules`.

The entries themselves (each algorithm's Table 4 column, strategy switches and fixed
rule components) are data in core/registry.py, re-exported here. A component that an
entry's composition leaves as None follows its `ColonyParams` switch
(`switch_composition`); one it fixes ignores the switch (traditional ACO keeps eq (8)
with `enhanced_visibility` on). Components that read a per-plan field get it from
`rules_for`: the Two-stage scent wave (`Candidates.DESCENT`, `Visibility.FIELD`) and
ACO-PDG's potential field (`Spread.FORCE`), computed once per plan inside its timing,
as the paper's Sect. 4.2 discussion requires.

Everything that lists the algorithms reads `names()` (the `algorithm` choices of
ColonyParams, hence the CLI, the node's parameter and the settings table read
`registry.VARIANTS` itself) or `paper_algorithms()` (the benchmarks); see
core/baselines.py and docs/BASELINES.md for the three baselines' sources.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numba as nb
import numpy as np

from ehaco_ros.core.jit import JIT
from ehaco_ros.core.moves import DC, DR, STEP, bfs_steps
from ehaco_ros.core.params import ColonyParams, ParamError
from ehaco_ros.core.registry import (
    ACO,
    ACO_PDG,
    EHACO,
    TWO_STAGE,
    TWO_STAGE_A,
    TWO_STAGE_B,
    VARIANTS,
    Composition,
    Variant,
    register,
)
from ehaco_ros.core.rules import (
    Candidates,
    DeadEnd,
    Deposit,
    DepositPaths,
    Merging,
    Optimise,
    Rules,
    Spread,
    Visibility,
)

# The registry's names are importable from here too (they lived here before).
__all__ = [
    "ACO",
    "ACO_PDG",
    "EHACO",
    "TWO_STAGE",
    "TWO_STAGE_A",
    "TWO_STAGE_B",
    "VARIANTS",
    "Composition",
    "Variant",
    "register",
    "composition",
    "get",
    "names",
    "paper_algorithms",
    "params_for",
    "pdg_force_dir",
    "rules_for",
    "scent_eta",
    "scent_field",
    "switch_composition",
]

# Potential field of ACO-PDG (Liu 2017 eq (1)-(3)); Liu gives no constants, these are
# those of the public Python reproduction of Liu 2017 (Haghrah/ACO---Robot-Path-Planning,
# class ACO_PDG; see core/baselines.py).
PDG_KA = 1.0  # attraction gain
PDG_KR = 25.0  # repulsion gain
PDG_RHO0 = 4.0  # repulsion radius, cells


def switch_composition(params: ColonyParams) -> Composition:
    """Every rule component from `params`' strategy switches (EH-ACO's rules).

    Parameters
    ----------
    params : ColonyParams
        The plan's parameters; only the strategy switches are read.

    Returns
    -------
    Composition
        A value for every component.
    """
    if not params.diffusion:
        deposit = Deposit.PATH
    elif params.diffusion_combine == "max":
        deposit = Deposit.DIFFUSE_MAX
    else:
        deposit = Deposit.DIFFUSE_SUM
    merging = Merging.NONE
    if params.merging:
        merging = Merging.NEIGHBOURHOOD if params.merge_neighbours else Merging.MOVE_UNION
    return Composition(
        visibility=Visibility.EQ9 if params.enhanced_visibility else Visibility.EQ8,
        candidates=Candidates.TABU,
        dead_end=DeadEnd.BACKTRACK if params.backtracking else DeadEnd.DIE,
        spread=Spread.NONE,
        optimise=Optimise.SHORTCUT if params.geometric else Optimise.NONE,
        deposit=deposit,
        deposit_paths=DepositPaths.OPTIMISED,
        merging=merging,
    )


def composition(params: ColonyParams) -> Composition:
    """The full composition of a plan with `params`: its algorithm's fixed components,
    the rest from the switches (`switch_composition`). A spread with a zero coefficient
    (`pdg_gamma` = 0) spreads nothing, so it is off, and the ants may walk in parallel
    again.

    Parameters
    ----------
    params : ColonyParams
        The plan's parameters; `params.algorithm` names the registry entry.

    Returns
    -------
    Composition
        A value for every component.

    Raises
    ------
    ParamError
        If no entry has that name.
    """
    rules = get(params.algorithm).rules
    fixed = rules(params) if callable(rules) else rules
    comp = fixed.over(switch_composition(params))
    if comp.spread != Spread.NONE and not params.pdg_gamma > 0.0:
        comp = dataclasses.replace(comp, spread=Spread.NONE)
    return comp


def names() -> tuple[str, ...]:
    """Every registered algorithm, in registry order (the built-ins: ehaco first).

    Returns
    -------
    tuple of str
        The algorithm names.
    """
    return tuple(VARIANTS)


def paper_algorithms() -> tuple[str, ...]:
    """The algorithms of Gao et al. 2020 Table 4, in its column order.

    Returns
    -------
    tuple of str
        The algorithm names.
    """
    cols = [(v.table4_column, v.name) for v in VARIANTS.values() if v.table4_column]
    return tuple(n for _, n in sorted(cols))


def get(name: str) -> Variant:
    """The variant `name`; ParamError naming the registered ones if there is none.

    Parameters
    ----------
    name : str
        The algorithm's name.

    Returns
    -------
    Variant
        The registry entry.

    Raises
    ------
    ParamError
        If no variant of that name is registered.
    """
    try:
        return VARIANTS[name]
    except KeyError:
        raise ParamError(
            f"invalid parameter algorithm={name!r}: must be one of {', '.join(VARIANTS)}"
        ) from None


def params_for(algorithm: str, **overrides: Any) -> ColonyParams:
    """ColonyParams for `algorithm` with Table 4's values and its strategy switches.

    Parameters
    ----------
    algorithm : str
        A registry entry's name.
    **overrides
        ColonyParams fields applied on top (e.g. seed, ants, iterations); those whose
        value is None are ignored, so CLI options left unset keep Table 4's value.

    Returns
    -------
    ColonyParams
        Validated.

    Raises
    ------
    ParamError
        For an unknown algorithm, an unknown field or an invalid value.
    """
    variant = get(algorithm)
    fields = {f.name for f in ColonyParams.fields_info()}
    unknown = sorted(set(overrides) - fields)
    if unknown:
        raise ParamError(f"unknown colony parameter(s): {', '.join(unknown)}")
    values: dict[str, Any] = dict(variant.table4)
    values.update(variant.switches)
    values["algorithm"] = variant.name
    values.update({k: v for k, v in overrides.items() if v is not None})
    return ColonyParams(**values).validate()


def scent_field(free_p: np.ndarray, wp: int, goal: int, allow_cut: bool) -> np.ndarray:
    """Two-stage ACO stage 1 ("scent pervasion"): step distance from the goal to every padded
    cell over legal moves (-1 = unreached). The scent is S_max minus this, so "one unit less
    per pervasion step" is the breadth-first wave from the goal.

    Parameters
    ----------
    free_p : ndarray of uint8, shape (n,)
        Padded flat free mask (1 = traversable).
    wp : int
        Padded width W + 2, in cells.
    goal : int
        Padded flat index of the goal.
    allow_cut : bool
        Allow a diagonal move past a blocked side cell.

    Returns
    -------
    ndarray of int64, shape (n,)
        Moves from the goal per padded cell, -1 where unreached.
    """
    return bfs_steps(free_p, wp, goal, allow_cut)


def scent_eta(steps: np.ndarray) -> np.ndarray:
    """Two-stage reading B's eta per cell: the normalised scent S(j) = (S_max - steps_j) /
    S_max, S_max = max steps + 1 so every reached cell has eta in (0, 1]; unreached 0.

    Parameters
    ----------
    steps : ndarray of int64, shape (n,)
        `scent_field`'s move counts per padded cell (-1 = unreached).

    Returns
    -------
    ndarray of float64, shape (n,)
        eta per padded cell, in (0, 1] where reached, 0 elsewhere.
    """
    s_max = float(steps.max()) + 1.0
    return np.where(steps >= 0, (s_max - steps) / s_max, 0.0).astype(np.float64)


# The baselines' potential field (ACO-PDG), computed once per plan.
@nb.njit(**JIT)
def potential_force_dir(
    free: np.ndarray, wp: int, goal: int, ka: float, kr: float, rho0: float
) -> np.ndarray:
    """ACO-PDG's potential field (Liu et al. 2017, Sect. 3.2): per padded cell, the move
    index 0..7 closest in angle to the resultant force f = -grad(U_att + U_rep), -1 on
    blocked cells or where f = 0.

    U_att = 0.5 ka |p - goal|^2 gives f_att = ka (goal - p). Every blocked cell o within
    rho0 of p (the padding border counts: the map edge repels) adds Khatib's repulsion
    f_rep = kr (1/d - 1/rho0) / d^2 * (p - o)/d, d = |p - o|, "one attraction and m
    repulsions". Picking the move that maximises f . u_k (u_k the unit move vector) is
    Liu's eq (5) sector rule: sector k spans +-pi/8 around move k. Units: cells.

    Parameters
    ----------
    free : ndarray of uint8, shape (n,)
        Padded flat free mask (1 = traversable).
    wp : int
        Padded width W + 2, in cells.
    goal : int
        Padded flat index of the goal.
    ka : float
        Attraction gain.
    kr : float
        Repulsion gain.
    rho0 : float
        Repulsion range, in cells.

    Returns
    -------
    ndarray of int64, shape (n,)
        Move index 0..7 (grid.MOVES order) per padded cell, -1 = none.
    """
    n = free.shape[0]
    hp = n // wp
    out = np.full(n, -1, dtype=np.int64)
    gr = goal // wp
    gc = goal % wp
    rad = int(math.floor(rho0))
    for idx in range(n):
        if free[idx] == 0:
            continue
        r = idx // wp
        c = idx % wp
        fr = ka * float(gr - r)
        fc = ka * float(gc - c)
        for dr in range(-rad, rad + 1):
            rr = r + dr
            if rr < 0 or rr >= hp:
                continue
            for dc in range(-rad, rad + 1):
                cc = c + dc
                if cc < 0 or cc >= wp or (dr == 0 and dc == 0):
                    continue
                if free[rr * wp + cc] != 0:
                    continue
                d = math.sqrt(float(dr * dr + dc * dc))
                if d > rho0:
                    continue
                mag = kr * (1.0 / d - 1.0 / rho0) / (d * d)
                # the obstacle sits at p + (dr, dc); the repulsion points from it to p
                fr -= mag * dr / d
                fc -= mag * dc / d
        if fr == 0.0 and fc == 0.0:
            continue
        best = -1
        bestv = -np.inf
        for k in range(8):
            v = (fr * DR[k] + fc * DC[k]) / STEP[k]
            if v > bestv:
                bestv = v
                best = k
        out[idx] = best
    return out


def pdg_force_dir(free_p: np.ndarray, wp: int, goal: int) -> np.ndarray:
    """ACO-PDG's force direction per padded cell (move index 0..7, -1 = none).

    Parameters
    ----------
    free_p : ndarray of uint8, shape (n,)
        Padded flat free mask (1 = traversable).
    wp : int
        Padded width W + 2, in cells.
    goal : int
        Padded flat index of the goal.

    Returns
    -------
    ndarray of int64, shape (n,)
        Move index 0..7 per padded cell, -1 = none (`potential_force_dir` with Liu's
        PDG_KA, PDG_KR, PDG_RHO0).
    """
    return potential_force_dir(free_p, wp, goal, PDG_KA, PDG_KR, PDG_RHO0)


def rules_for(params: ColonyParams, free_p: np.ndarray, wp: int, goal: int) -> Rules:
    """The kernels' rules of a plan with `params`: its algorithm's composition, the
    constants of eq (3)-(11), and the per-plan fields that its components read.

    `free_p` is the padded flat uint8 free mask, `wp` its width and `goal` the goal's
    padded flat index. Called once per plan, inside its timing.

    Parameters
    ----------
    params : ColonyParams
        The plan's validated parameters.
    free_p : ndarray of uint8, shape (n,)
        Padded flat free mask (1 = traversable).
    wp : int
        Padded width W + 2, in cells.
    goal : int
        Padded flat index of the goal.

    Returns
    -------
    Rules
        The kernels' rules (restrict, eta_field and force_dir arrays per padded cell, empty
        where the composition reads none).
    """
    comp = composition(params)
    empty_i = np.empty(0, dtype=np.int64)
    restrict, eta, force = empty_i, np.empty(0, dtype=np.float64), empty_i
    if comp.candidates == Candidates.DESCENT or comp.visibility == Visibility.FIELD:
        steps = scent_field(free_p, wp, goal, params.allow_corner_cutting)
        if comp.candidates == Candidates.DESCENT:
            restrict = steps  # "1-minus": only moves one pervasion step closer
        if comp.visibility == Visibility.FIELD:
            eta = scent_eta(steps)
    if comp.spread == Spread.FORCE:
        force = pdg_force_dir(free_p, wp, goal)
    return Rules(
        visibility=int(comp.visibility),
        candidates=int(comp.candidates),
        dead_end=int(comp.dead_end),
        spread=int(comp.spread),
        optimise=int(comp.optimise),
        deposit=int(comp.deposit),
        deposit_paths=int(comp.deposit_paths),
        merging=int(comp.merging),
        alpha=float(params.alpha),
        beta=float(params.beta),
        eps=float(params.epsilon),
        q=float(params.q),
        spread_gamma=float(params.pdg_gamma) if comp.spread != Spread.NONE else 0.0,
        restrict=restrict,
        eta_field=eta,
        force_dir=force,
        merge_h=np.empty(0, dtype=np.float32),
    )
