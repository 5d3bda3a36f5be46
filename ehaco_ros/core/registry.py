"""The variant registry's data: every colony algorithm as one entry of `VARIANTS`.

An algorithm is a `Variant`: its column of Gao et al. 2020 Table 4 (alpha, beta, ants,
iterations, and epsilon where eq (9) applies), the strategy switches of `ColonyParams`
that it sets, and its rules, a `Composition` with one value per rule component of the
kernels (`rules.Visibility`, `Candidates`, `DeadEnd`, `Spread`, `Optimise`, `Deposit`,
`DepositPaths`, `Merging`). The kernels dispatch on those values only, never on an
algorithm's name, so a new variant that composes existing components is one entry
(docs/DESIGN.md, "Adding a variant").

This module holds data only and imports the rule components alone: core/params.py
reads `VARIANTS` for the `algorithm` choices and core/variants.py turns an entry and a
plan's ColonyParams into the kernels' rules, so neither imports the other back. The
switches and rules of the baselines are argued in docs/BASELINES.md.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from ehaco_ros.core.rules import (
    Candidates,
    DeadEnd,
    Deposit,
    DepositPaths,
    Merging,
    Optimise,
    Spread,
    Visibility,
)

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
]


@dataclass(frozen=True)
class Composition:
    """One value per rule component (the kernels' IntEnums); None = the component follows
    its ColonyParams switch (`variants.switch_composition`; a component without a switch
    is then its first value: TABU, NONE, OPTIMISED)."""

    visibility: Visibility | None = None  # switch enhanced_visibility: EQ9 / EQ8
    candidates: Candidates | None = None
    dead_end: DeadEnd | None = None  # switch backtracking: BACKTRACK / DIE
    spread: Spread | None = None
    optimise: Optimise | None = None  # switch geometric: SHORTCUT / NONE
    deposit: Deposit | None = None  # switches diffusion, diffusion_combine
    deposit_paths: DepositPaths | None = None
    # switches merging, merge_neighbours: NEIGHBOURHOOD / MOVE_UNION / NONE
    merging: Merging | None = None

    def over(self, base: Composition) -> Composition:
        """`base` with every component that this composition fixes replaced.

        Parameters
        ----------
        base : Composition
            The composition to start from.

        Returns
        -------
        Composition
            A new composition (frozen dataclasses.replace).
        """
        fixed = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        return dataclasses.replace(base, **{k: v for k, v in fixed.items() if v is not None})


# A Composition, or a function of the plan's ColonyParams returning one.
RuleSource = Composition | Callable[[Any], Composition]


@dataclass(frozen=True)
class Variant:
    """One colony algorithm: its Table 4 column, its strategy switches and its rules.

    Attributes
    ----------
    name : str
        The `algorithm` value that selects it.
    table4 : mapping of str to number
        Its column of Gao et al. 2020 Table 4 (ColonyParams fields), which its
        parameters start from.
    switches : mapping of str to bool
        The ColonyParams strategy switches it sets.
    rules : Composition or callable
        Its fixed rule components, or a function of the plan's ColonyParams returning
        them when a parameter picks between compositions (Two-stage ACO's
        `two_stage_reading`).
    table4_column : int or None
        Its column in Table 4 (1-based); None for a variant that the paper does not
        compare.
    """

    name: str
    table4: Mapping[str, float | int]
    switches: Mapping[str, bool]
    rules: RuleSource = field(default_factory=Composition)
    table4_column: int | None = None


# --------------------------------------------------------------------------- built-ins
# Gao et al. 2020 Table 4 (epsilon only applies to eq (9)).

_OFF = dict(enhanced_visibility=False, diffusion=False, backtracking=False, merging=False)

# EH-ACO (Sect. 3): every component from its switch, all strategies on.
EHACO = Variant(
    name="ehaco",
    table4=dict(alpha=1.0, beta=1.0, ants=10, iterations=50, epsilon=0.5),
    switches=dict(
        enhanced_visibility=True, diffusion=True, backtracking=True, merging=True, geometric=True
    ),
    table4_column=4,
)

# Traditional ACO as the paper compares it: eq (8) visibility whatever the switch, ants
# die at a dead end, eq (5) deposit, no merging or geometric optimisation.
ACO = Variant(
    name="aco",
    table4=dict(alpha=2.1, beta=12.0, ants=10, iterations=50),
    switches=dict(_OFF, geometric=False),
    rules=Composition(visibility=Visibility.EQ8),
    table4_column=1,
)

# Liu et al. 2017 ACO-PDG: eq (8) visibility, in-walk diffusion along the potential
# field's force (gamma = pdg_gamma), geometric optimisation, and two deposits per ant.
ACO_PDG = Variant(
    name="aco-pdg",
    table4=dict(alpha=2.1, beta=12.0, ants=10, iterations=50),
    switches=dict(_OFF, geometric=True),
    rules=Composition(
        visibility=Visibility.EQ8,
        spread=Spread.FORCE,
        deposit_paths=DepositPaths.RAW_AND_OPTIMISED,
    ),
    table4_column=2,
)

# Chen et al. 2013 Two-stage ACO, reconstructed from the abstract. Reading A: the
# "1-minus" restriction with eta = 1/d(i,j); reading B: no restriction, scent as eta.
TWO_STAGE_A = Composition(visibility=Visibility.STEP, candidates=Candidates.DESCENT)
TWO_STAGE_B = Composition(visibility=Visibility.FIELD)


def _two_stage(params: Any) -> Composition:
    """Two-stage ACO's composition for the plan's ColonyParams `params`."""
    return TWO_STAGE_A if params.two_stage_reading == "A" else TWO_STAGE_B


TWO_STAGE = Variant(
    name="two-stage",
    table4=dict(alpha=4.0, beta=1.5, ants=10, iterations=50),
    switches=dict(_OFF, geometric=False),
    rules=_two_stage,
    table4_column=3,
)

# The registry: name -> Variant, in the order every list of the algorithms shows them
# (ehaco first). Read at each use, so an entry added later is a valid `algorithm` too.
VARIANTS: dict[str, Variant] = {v.name: v for v in (EHACO, ACO, ACO_PDG, TWO_STAGE)}


def register(variant: Variant) -> Variant:
    """Add `variant` to `VARIANTS` and return it; ValueError if its name is taken.

    The built-ins are the entries above. A test adds an example variant with this and
    removes it with ``del VARIANTS[name]``; a variant meant for the node is an entry
    above, since the node reads its parameter table at import.

    Parameters
    ----------
    variant : Variant
        The variant to add, under `variant.name`.

    Returns
    -------
    Variant
        `variant` itself.

    Raises
    ------
    ValueError
        If a variant of that name is registered already.
    """
    if variant.name in VARIANTS:
        raise ValueError(f"variant {variant.name!r} is already registered")
    VARIANTS[variant.name] = variant
    return variant
