"""The lab's band options (ehaco_lab.benchmarks.band_kernels, measured by band_profile):
the variant band search gives `geodesic_band`'s field without landmarks and an exact,
admissible and consistent one with them; the A* replica finds pyastar2d's path cost;
band_profile runs end to end on a small map."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ehaco_lab.benchmarks import band_profile
from ehaco_lab.benchmarks.band_kernels import astar_pops, band_variant
from ehaco_ros.core import field as F
from ehaco_ros.core.field import geodesic_band, geodesic_distances
from ehaco_ros.core.prepared import PreparedGrid
from test.core.test_field import inconsistency


@st.composite
def problems(draw) -> tuple:
    h = draw(st.integers(2, 24))
    w = draw(st.integers(2, 24))
    rng = np.random.default_rng(draw(st.integers(0, 2**31)))
    free = rng.random((h, w)) >= draw(st.floats(0.0, 0.5))
    start = (draw(st.integers(0, h - 1)), draw(st.integers(0, w - 1)))
    goal = (draw(st.integers(0, h - 1)), draw(st.integers(0, w - 1)))
    free[start] = free[goal] = True
    cost = rng.integers(0, 100, (h, w)).astype(np.uint8)
    pg = PreparedGrid(free, draw(st.booleans()), cost)
    weight = draw(st.sampled_from([0.0, 2.0]))
    return pg, weight, pg.index(start), pg.index(goal)


def _exact(g, source: int) -> np.ndarray:
    d, _done, _limit = geodesic_distances(g, source, np.zeros(1, np.uint8), -1, 1.0, 0.0)
    return d


def _landmarks(pg: PreparedGrid, g, k: int, seed: int) -> np.ndarray:
    cells = np.flatnonzero(pg.free_p)
    picks = np.random.default_rng(seed).choice(cells, size=k)
    lm = np.stack([_exact(g, int(c)) for c in picks], axis=1)
    lm[~np.isfinite(lm)] = 0.0
    return lm.astype(np.float32)


@given(problems())
@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
def test_without_landmarks_the_variant_gives_the_bands_field_bit_for_bit(problem):
    pg, weight, s, t = problem
    g = pg.weighted(weight)
    n = pg.cells
    ref, out = np.empty(n, np.float32), np.empty(n, np.float32)
    stop = np.zeros(1, np.uint8)
    done, limit, exhausted, closed = geodesic_band(
        np.full(n, np.inf), ref, g, s, t, stop, 0.0, 4.0, n, True
    )
    assert done
    dist = np.full(n, np.inf)
    lm = np.zeros((n, 0), np.float32)
    r = band_variant(dist, out, g, s, t, 0.0, 4.0, lm, np.zeros(0))
    assert (r[0], r[1], r[2]) == (limit, exhausted, closed)
    assert r[3] >= closed and r[4] >= r[3]  # every pop was pushed; a close is a pop
    np.testing.assert_array_equal(out, ref)
    assert np.isinf(dist).all()  # left clean


@given(problems(), st.integers(1, 3), st.integers(0, 99))
@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
def test_with_landmarks_the_field_is_exact_on_the_band_admissible_and_consistent(problem, k, seed):
    pg, weight, s, t = problem
    g = pg.weighted(weight)
    n = pg.cells
    exact = _exact(g, s)
    lm = _landmarks(pg, g, k, seed)
    out = np.empty(n, np.float32)
    dist = np.full(n, np.inf)
    r = band_variant(dist, out, g, s, t, 0.0, 4.0, lm, lm[t].astype(np.float64))
    assert np.isinf(dist).all()
    if math.isfinite(exact[t]):
        # exact on every cell of a path costing at most the optimum + the margin
        near = exact + _exact(g, t) <= exact[t] + 4.0 - 1e-9
        assert near[t]
        np.testing.assert_array_equal(out[near], exact[near].astype(np.float32))
    reach = np.isfinite(exact)
    assert np.all(out[reach].astype(np.float64) <= exact[reach] * (1 + 1e-6) + 1e-6)
    assert inconsistency(pg, out, weight) <= 1e-3
    assert r[2] <= np.count_nonzero(reach)


def test_the_exact_heuristic_closes_no_more_than_the_octile_one():
    rng = np.random.default_rng(4)
    free = rng.random((60, 60)) >= 0.2
    free[5, 5] = free[54, 50] = True
    pg = PreparedGrid(free, False, rng.integers(0, 100, (60, 60)).astype(np.uint8))
    g = pg.weighted(2.0)
    s, t = pg.index((5, 5)), pg.index((54, 50))
    if not math.isfinite(_exact(g, s)[t]):
        pytest.skip("the draw did not connect the pair")
    n = pg.cells
    out = np.empty(n, np.float32)
    octile = band_variant(
        np.full(n, np.inf), out, g, s, t, 0.0, 4.0, np.zeros((n, 0), np.float32), np.zeros(0)
    )
    lm = _exact(g, t)[:, None]
    lm[~np.isfinite(lm)] = 0.0
    lm = lm.astype(np.float32)
    best = band_variant(np.full(n, np.inf), out, g, s, t, 0.0, 4.0, lm, lm[t].astype(np.float64))
    assert best[2] < octile[2]


def test_the_astar_replica_finds_pyastar2ds_path_cost():
    pyastar2d = pytest.importorskip("pyastar2d")
    rng = np.random.default_rng(2)
    for _ in range(20):
        w = (1.0 + rng.integers(0, 100, (30, 40)) / 50.0).astype(np.float32)
        w[rng.random((30, 40)) < 0.25] = np.inf
        w[0, 0] = w[29, 39] = 1.0
        path = pyastar2d.astar_path(w, (0, 0), (29, 39), allow_diagonal=True)
        pops, distinct, cost = astar_pops(w.ravel(), 30, 40, 0, 29 * 40 + 39)
        if path is None:
            assert cost == math.inf
            continue
        assert cost == pytest.approx(float(w[path[1:, 0], path[1:, 1]].sum()), rel=1e-5)
        assert pops >= distinct >= len(path) - 1


def test_band_profile_runs_on_a_small_map(capsys, monkeypatch):
    pytest.importorskip("pyastar2d")
    monkeypatch.setattr(F, "BOUNDED_FIELD_CELLS", 0)  # its plans take band fields too
    argv = ["--size", "150", "--seeds", "1", "--pairs", "2", "--repeats", "1"]
    argv += ["--landmarks", "1", "--margins", "0", "--plan-options", "band, margin 0", "ALT 1"]
    assert band_profile.main(argv) == 0
    out = capsys.readouterr().out
    for row in ("band ", "band, margin 0", "ALT 1", "exact h", "pyastar2d"):
        assert f"\n{row}" in out
    assert "its path cost = its replica's on 2/2" in out
    assert "whole plans with" in out
