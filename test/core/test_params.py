import math

import pytest

from ehaco_ros.core import ColonyParams, ParamError


def test_defaults_are_the_papers_ehaco_column():
    p = ColonyParams()
    assert (p.alpha, p.beta, p.epsilon, p.ants, p.iterations) == (1.0, 1.0, 0.5, 10, 50)
    assert p.enhanced_visibility and p.diffusion and p.backtracking and p.merging
    assert p.validate() is p


def test_traditional_turns_every_strategy_off():
    p = ColonyParams.traditional()
    assert not (p.enhanced_visibility or p.diffusion or p.backtracking or p.merging)
    assert not p.geometric


@pytest.mark.parametrize(
    "change, name",
    [
        ({"ants": 0}, "ants"),
        ({"ants": 2.5}, "ants"),
        ({"iterations": -1}, "iterations"),
        ({"alpha": -1.0}, "alpha"),
        ({"beta": math.nan}, "beta"),
        ({"rho": 1.0}, "rho"),
        ({"rho": -0.1}, "rho"),
        ({"epsilon": 0.0}, "epsilon"),
        ({"q": 0}, "q"),
        ({"tau0": math.inf}, "tau0"),
        ({"heuristic": "manhattan"}, "heuristic"),
        ({"algorithm": "dijkstra"}, "algorithm"),
        ({"max_steps": -5}, "max_steps"),
        ({"seed": "x"}, "seed"),
        ({"diffusion_combine": "mean"}, "diffusion_combine"),
        ({"time_budget": -1.0}, "time_budget"),
    ],
)
def test_invalid_values_are_refused_with_a_one_line_reason(change, name):
    with pytest.raises(ParamError) as e:
        ColonyParams().replace(**change)
    msg = str(e.value)
    assert name in msg and "\n" not in msg


def test_replace_returns_a_validated_copy():
    p = ColonyParams().replace(ants=3, seed=4)
    assert p.ants == 3 and p.seed == 4 and ColonyParams().ants == 10
    assert p.to_dict()["ants"] == 3
