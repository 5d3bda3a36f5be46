"""The EH-ACO loop: known optima, each strategy's switch, determinism, budgets."""

import math
import time

import numpy as np
import pytest

from ehaco_lab.oracle import optimal_cost
from ehaco_ros.core import ColonyParams, InputError, nearest_free, plan, reachable
from ehaco_ros.core.grid import cell_path_length, inflate, path_problem
from test.conftest import classic, text_grid

LIU_OPT = 12 + 13 * math.sqrt(2)  # 30.3848, Liu 2017's stated optimum (no corner cutting)
G20_OPT = 28 + 7 * math.sqrt(2)  # 37.8995
G20_OPT_CUT = 16 + 13 * math.sqrt(2)  # 34.3848

TRAP = text_grid(
    """
    ..........
    ..........
    ..#######.
    ..#.....#.
    ..#.###.#.
    ..#.#...#.
    ..#.#####.
    ..#.......
    ..#######.
    ..........
    """
)


def test_liu2017_optimum_in_nearly_every_seed():
    free = classic("liu2017_fig13")
    costs = [plan(free, (0, 0), (19, 19), ColonyParams(seed=s)).cost for s in range(20)]
    assert optimal_cost(free, (0, 0), (19, 19)) == pytest.approx(LIU_OPT)
    hits = sum(abs(c - LIU_OPT) < 1e-6 for c in costs)
    assert hits >= 18, costs


@pytest.mark.parametrize("cut, opt", [(False, G20_OPT), (True, G20_OPT_CUT)])
def test_classic_g20_optimum_with_and_without_corner_cutting(cut, opt):
    free = classic("aco_G20_classic")
    assert optimal_cost(free, (0, 0), (19, 19), cut) == pytest.approx(opt)
    results = [
        plan(free, (0, 0), (19, 19), ColonyParams(seed=s, allow_corner_cutting=cut))
        for s in range(20)
    ]
    for r in results:
        assert path_problem(free, r.path, (0, 0), (19, 19), cut) is None
    hits = sum(abs(r.cost - opt) < 1e-6 for r in results)
    assert hits >= 18, [r.cost for r in results]


def test_result_fields_are_consistent():
    free = classic("liu2017_fig13")
    r = plan(free, (0, 0), (19, 19), ColonyParams(seed=3))
    assert r.success and r.stop_reason == "completed" and r.iterations == 50
    assert len(r.history) == 50 and np.all(np.diff(r.history) <= 1e-12)
    assert r.history[-1] == pytest.approx(r.cost)
    assert r.first_success_iteration == 0
    assert r.successful_ants + r.lost_ants == 10 * 50
    assert r.pheromone.shape == free.shape and np.all(r.pheromone[~free] == 0)
    assert r.visited_cells <= free.sum() and r.ant_steps > 0
    assert r.params.seed == 3


def test_same_seed_same_run_and_seed_none_is_recorded():
    free = classic("aco_G20_classic")
    a = plan(free, (0, 0), (19, 19), ColonyParams(seed=11, iterations=10))
    b = plan(free, (0, 0), (19, 19), ColonyParams(seed=11, iterations=10))
    assert np.array_equal(a.path, b.path) and np.array_equal(a.history, b.history)
    assert np.array_equal(a.pheromone, b.pheromone) and a.ant_steps == b.ant_steps
    c = plan(free, (0, 0), (19, 19), ColonyParams(seed=None, iterations=2))
    again = plan(free, (0, 0), (19, 19), c.params)
    assert c.params.seed is not None and again.ant_steps == c.ant_steps


def test_different_seeds_explore_differently():
    free = classic("aco_G20_classic")
    steps = {
        plan(free, (0, 0), (19, 19), ColonyParams(seed=s, iterations=3)).ant_steps for s in range(5)
    }
    assert len(steps) > 1


def _first_iteration(free, start, goal, seeds, **kw):
    return [plan(free, start, goal, ColonyParams(seed=s, iterations=1, **kw)) for s in seeds]


@pytest.mark.parametrize("switch", ["merging", "geometric"])
def test_merging_and_geometric_never_hurt_and_sometimes_help(switch):
    # Iteration 0 walks are identical with the switch on or off (same seed, same
    # pheromone), so the comparison is exact, ant for ant.
    free = classic("aco_G20_classic")
    off_kw = {"merging": False, "geometric": False}
    on = _first_iteration(free, (0, 0), (19, 19), range(12), **{**off_kw, switch: True})
    off = _first_iteration(free, (0, 0), (19, 19), range(12), **off_kw)
    assert [r.ant_steps for r in on] == [r.ant_steps for r in off]
    assert all(a.cost <= b.cost + 1e-9 for a, b in zip(on, off, strict=True))
    assert any(a.cost < b.cost - 1e-9 for a, b in zip(on, off, strict=True))


@pytest.mark.parametrize("heuristic", ["euclidean", "geodesic"])
def test_the_neighbourhood_merge_never_hurts_and_meets_the_optimum_sooner(heuristic):
    # the same iteration-0 walks, merged along their moves or within one cell of them
    rng = np.random.default_rng(2)
    free = rng.random((150, 150)) > 0.02  # open space: ants run beside the optimum
    free[0, 0] = free[149, 149] = True
    kw = dict(heuristic=heuristic, epsilon=0.05 if heuristic == "geodesic" else 0.5)
    wide = _first_iteration(free, (0, 0), (149, 149), range(8), merge_neighbours=True, **kw)
    plain = _first_iteration(free, (0, 0), (149, 149), range(8), **kw)
    assert [r.ant_steps for r in wide] == [r.ant_steps for r in plain]
    assert all(a.cost <= b.cost + 1e-9 for a, b in zip(wide, plain, strict=True))
    opt = optimal_cost(free, (0, 0), (149, 149))
    hits = [sum(abs(r.cost - opt) < 1e-6 for r in rs) for rs in (wide, plain)]
    assert hits[0] > hits[1], hits


def test_prepared_working_arrays_serve_the_first_plan():
    from ehaco_ros.core.colony import prepare_working_arrays
    from ehaco_ros.core.prepared import PreparedGrid
    from ehaco_ros.core.workspace import Workspace

    grid = PreparedGrid(np.ones((30, 30), dtype=bool))
    ws = Workspace(grid.free_p)
    params = ColonyParams(seed=1, iterations=2, threads=2)
    prepare_working_arrays(ws, params)
    spare = ws._spare
    assert spare is not None and spare[0] == (2, False, True) and spare[1].clean
    r = plan(grid, (0, 0), (29, 29), params, workspace=ws)
    kept = ws._spare[1]
    assert r.success and kept.delta is spare[1].delta, "the plan took the prepared set, kept it"
    assert not kept.clean and kept.stamps[0].any(), "used: its stamps stay, the bases go on"
    again = plan(grid, (0, 0), (29, 29), params, workspace=ws)
    assert (again.path == r.path).all() and again.cost == r.cost
    assert ws._spare[1].delta is spare[1].delta, "the same set again"


def test_a_plan_without_a_workspace_leaves_none_behind_and_a_wrong_one_is_refused():
    """The working arrays belong to whoever plans: a plan given no workspace uses new
    arrays for the call and keeps nothing on the grid; a workspace made for another grid
    (or given with a bool mask) is a one-line InputError before any work."""
    from ehaco_ros.core.colony import prepare_working_arrays
    from ehaco_ros.core.prepared import PreparedGrid
    from ehaco_ros.core.workspace import Workspace

    free = np.ones((30, 30), dtype=bool)
    grid, other = PreparedGrid(free), PreparedGrid(free)
    params = ColonyParams.geodesic(seed=1, iterations=2)
    r = plan(grid, (0, 0), (29, 29), params)
    assert r.success and not hasattr(grid, "workspace")
    ws = Workspace(other.free_p)
    prepare_working_arrays(ws, params)
    for mask in (grid, free):
        with pytest.raises(InputError, match="workspace") as e:
            plan(mask, (0, 0), (29, 29), params, workspace=ws)
        assert "\n" not in str(e.value)
    with pytest.raises(InputError, match="another grid"):
        grid.field(grid.index((29, 29)), workspace=ws)
    assert ws._spare is not None and ws._spare[1].clean, "the refused plans took nothing"
    # a grid prepared again for another move rule plans in new arrays, not the given ones
    cut = plan(other, (0, 0), (29, 29), params.replace(allow_corner_cutting=True), workspace=ws)
    assert cut.success and ws._spare[1].clean


def test_backtracking_saves_the_lost_ants():
    start, goal = (5, 5), (9, 9)
    on = plan(TRAP, start, goal, ColonyParams(seed=1, iterations=5, ants=20))
    off = plan(TRAP, start, goal, ColonyParams(seed=1, iterations=5, ants=20, backtracking=False))
    assert on.lost_ants == 0 and on.successful_ants == 100
    assert off.lost_ants > 0


@pytest.mark.parametrize("heuristic", ["geodesic", "euclidean"])
def test_with_the_geodesic_field_the_step_budget_holds_from_the_first_iteration(heuristic):
    # A 99-move optimum; a factor so small that the first budget is its floor, 64 steps.
    free = np.ones((10, 100), dtype=bool)
    params = ColonyParams(
        seed=3,
        ants=5,
        iterations=4,
        heuristic=heuristic,
        stop_at_optimum=True,
        step_budget_factor=1e-6,
    )
    r = plan(free, (0, 0), (0, 99), params)
    assert r.success
    if heuristic == "geodesic":
        # every first walk ends at 64 steps; no ant arrived, so the next walks get the
        # hard limit (2 x free cells) and arrive
        assert r.first_success_iteration == 1, r
        assert r.lost_ants >= params.ants
    else:  # no certified optimum to scale a first budget: the hard limit from the start
        assert r.first_success_iteration == 0, r


def test_enhanced_visibility_visits_fewer_cells():
    rng = np.random.default_rng(0)
    free = rng.random((50, 50)) > 0.2
    free[0, 0] = free[49, 49] = True
    kw = dict(ants=1, stop_at_first_success=True, merging=False, geometric=False)
    visited = {}
    for enhanced in (False, True):
        runs = [
            plan(free, (49, 0), (0, 49), ColonyParams(seed=s, enhanced_visibility=enhanced, **kw))
            for s in range(30)
        ]
        assert all(r.stop_reason == "first_success" and r.iterations == 1 for r in runs)
        visited[enhanced] = np.mean([r.visited_cells for r in runs])
    assert visited[True] < 0.8 * visited[False], visited


def _one_ant_field(combine: str, diffusion: bool) -> tuple:
    free = np.ones((7, 7), dtype=bool)
    p = ColonyParams(
        seed=2,
        ants=1,
        iterations=1,
        rho=0.0,
        merging=False,
        geometric=False,
        diffusion=diffusion,
        diffusion_combine=combine,
        tau0=1.0,
        q=1.0,
    )
    r = plan(free, (3, 0), (3, 6), p)
    return r, free


@pytest.mark.parametrize("combine", ["sum", "max"])
def test_diffusion_spreads_to_free_neighbours(combine):
    r, free = _one_ant_field(combine, diffusion=True)
    on_path = np.zeros_like(free)
    on_path[tuple(r.path.T)] = True
    w = 1.0 / r.cost  # Q / L, eq (11)
    near = inflate(on_path, 1.5) & free  # the path and its 8-neighbours
    extra = r.pheromone - 1.0
    assert np.all(extra[~near] == 0)
    assert np.all(extra[near & ~on_path] >= 0.5 * w - 1e-12)
    if combine == "max":
        assert np.allclose(extra[on_path], w) and np.allclose(extra[near & ~on_path], 0.5 * w)
    else:
        assert np.all(extra[on_path] >= w * (1 + 0.5) - 1e-12)  # own 1 + a neighbour's 0.5


def test_without_diffusion_only_the_path_gets_pheromone():
    r, free = _one_ant_field("sum", diffusion=False)
    on_path = np.zeros_like(free)
    on_path[tuple(r.path.T)] = True
    extra = r.pheromone - 1.0
    assert np.allclose(extra[on_path], 1.0 / r.cost) and np.all(extra[~on_path] == 0)


def test_evaporation_eq4():
    # start and goal in the left part; a closed free pocket at the bottom right that no
    # ant can enter, nor any deposit or diffusion reach (all its neighbours are walls)
    free = np.ones((7, 7), dtype=bool)
    free[1:4, 2] = False
    free[4, 4:7] = False
    free[5:7, 4] = False
    pocket = np.zeros_like(free)
    pocket[5:7, 5:7] = True
    tau0 = 2.0
    left = {}
    for rho in (0.5, 0.2):
        for k in (1, 3):
            params = ColonyParams(seed=1, ants=2, iterations=k, rho=rho, tau0=tau0)
            r = plan(free, (0, 0), (6, 0), params)
            assert r.success and r.iterations == k
            # eq (4) alone: a cell nobody deposits on decays as tau0 * (1 - rho)^k
            assert np.allclose(r.pheromone[pocket], tau0 * (1 - rho) ** k, rtol=1e-12, atol=0)
            left[rho, k] = float(r.pheromone[pocket].max())
    # a larger rho evaporates faster, and each further iteration takes the same factor
    assert left[0.5, 3] < left[0.2, 3] < tau0
    assert left[0.5, 3] / left[0.5, 1] == pytest.approx(0.5**2)
    assert left[0.2, 3] / left[0.2, 1] == pytest.approx(0.8**2)


def test_callback_sees_every_iteration_and_improving_paths():
    free = classic("aco_G20_classic")
    seen = []
    plan(
        free,
        (0, 0),
        (19, 19),
        ColonyParams(seed=4, iterations=8),
        callback=lambda i, p, c: seen.append((i, None if p is None else p.copy(), c)),
    )
    assert [s[0] for s in seen] == list(range(8))
    costs = [s[2] for s in seen]
    assert costs == sorted(costs, reverse=True)
    for _, p, _c in seen:
        assert p is not None and path_problem(free, p, (0, 0), (19, 19)) is None


@pytest.mark.parametrize("chunked", [True, False])
def test_callback_last_false_skips_the_iteration_that_ends_the_run(chunked):
    free = classic("aco_G20_classic")
    every, but_last = [], []
    p = ColonyParams(seed=4, iterations=8)
    kw = {} if chunked else {"cancel": lambda: False}  # a callable: one iteration per call
    plan(free, (0, 0), (19, 19), p, callback=lambda i, _p, _c: every.append(i), **kw)
    plan(
        free,
        (0, 0),
        (19, 19),
        p,
        callback=lambda i, _p, _c: but_last.append(i),
        callback_last=False,
        **kw,
    )
    assert every == list(range(8)) and but_last == list(range(7))
    # a run that stops itself: no callback for its stopping iteration
    seen = []
    r = plan(
        free,
        (0, 0),
        (19, 19),
        p.replace(heuristic="geodesic", stop_at_optimum=True),
        callback=lambda i, _p, _c: seen.append(i),
        callback_last=False,
        **kw,
    )
    assert r.stop_reason == "optimal" and seen == list(range(r.iterations - 1))


def test_cancel_stops_between_iterations():
    free = classic("aco_G20_classic")
    calls = []
    r = plan(
        free,
        (0, 0),
        (19, 19),
        ColonyParams(seed=1),
        callback=lambda i, p, c: calls.append(i),
        cancel=lambda: len(calls) >= 3,
    )
    assert r.stop_reason == "cancelled" and r.iterations == 3 and r.success


def test_time_budget_ends_the_run():
    free = np.ones((300, 300), dtype=bool)
    free[10:290, 150] = False
    plan(free[:20, :20], (0, 0), (19, 19), ColonyParams(seed=1, iterations=2))  # compiled
    r = plan(free, (0, 0), (299, 299), ColonyParams(seed=1, iterations=100000, time_budget=0.3))
    # a loaded machine may stop it a little late; a 2x overshoot fails (test_budgets.py)
    assert r.stop_reason == "time_budget" and r.iterations < 100000
    assert 0.3 <= r.time_s <= 0.3 * 1.6


def test_a_deadline_before_the_colony_leaves_no_pheromone():
    # the budget is spent before the colony begins: no path, and no pheromone to report
    # (shape (0, 0)), not an initial field that the deadline had no time to write
    free = np.ones((50, 50), dtype=bool)
    r = plan(free, (0, 0), (49, 49), ColonyParams(seed=1), deadline=time.perf_counter() - 1.0)
    assert r.stop_reason == "time_budget" and r.iterations == 0 and not r.success
    assert r.pheromone.shape == (0, 0)
    done = plan(free, (0, 0), (49, 49), ColonyParams(seed=1, iterations=2))
    assert done.pheromone.shape == (50, 50)  # a plan that ran reports its field


def test_the_initial_pheromone_stops_between_blocks(monkeypatch):
    from ehaco_ros.core import colony
    from ehaco_ros.core.prepared import PHEROMONE, PreparedGrid
    from ehaco_ros.core.workspace import Workspace

    monkeypatch.setattr(colony, "_TAU_BLOCK", 64)
    grid = PreparedGrid(np.ones((30, 30), dtype=bool), False)
    ws = Workspace(grid.free_p)
    calls = []

    def stop_after_three() -> str | None:
        calls.append(1)
        return "time_budget" if len(calls) >= 3 else None

    assert colony._initial_tau(grid, ws, 1.0, None, stop_after_three) is None
    assert len(calls) == 3  # one check between two blocks, none before the first
    part, holds = ws._arrays[PHEROMONE]
    assert holds is None, "kept, written in part: what it holds is not known"
    whole = colony._initial_tau(grid, ws, 2.0, None, lambda: None)
    assert whole is part and np.array_equal(whole, grid.free_p * 2.0), "the blocks make it up"


def test_unreachable_goal_fails_fast():
    free = np.ones((20, 20), dtype=bool)
    free[:, 10] = False
    r = plan(free, (0, 0), (0, 19), ColonyParams(seed=1))
    assert not r.success and r.stop_reason == "unreachable" and r.iterations == 0
    assert r.cost == math.inf and r.path.shape == (0, 2)


def test_diagonal_gap_is_unreachable_without_corner_cutting():
    free = text_grid(
        """
        .#
        #.
        """
    )
    assert not plan(free, (0, 0), (1, 1)).success
    assert plan(free, (0, 0), (1, 1), ColonyParams(allow_corner_cutting=True)).cost == (
        pytest.approx(math.sqrt(2))
    )


def test_start_equals_goal():
    r = plan(np.ones((3, 3), dtype=bool), (1, 1), (1, 1))
    assert r.success and r.cost == 0 and r.path.tolist() == [[1, 1]]


def test_bad_inputs_raise_input_error():
    free = np.ones((4, 4), dtype=bool)
    free[0, 3] = False
    with pytest.raises(InputError, match="obstacle"):
        plan(free, (0, 0), (0, 3))
    with pytest.raises(InputError, match="outside"):
        plan(free, (0, 0), (4, 0))
    with pytest.raises(InputError, match="bool"):
        plan(free.astype(int), (0, 0), (1, 1))
    with pytest.raises(InputError, match="shape"):
        plan(free, (0, 0), (1, 1), initial_pheromone=np.ones((2, 2)))
    with pytest.raises(InputError, match="ants"):
        plan(free, (0, 0), (1, 1), ColonyParams(ants=0))


def test_warm_start_uses_the_given_field():
    free = classic("aco_G20_classic")
    cold = plan(free, (0, 0), (19, 19), ColonyParams(seed=5, iterations=5))
    warm = plan(
        free, (0, 0), (19, 19), ColonyParams(seed=5, iterations=5), initial_pheromone=cold.pheromone
    )
    assert warm.ant_steps != cold.ant_steps or not np.array_equal(warm.pheromone, cold.pheromone)
    bad = np.full(free.shape, np.nan)
    nan_start = plan(
        free, (0, 0), (19, 19), ColonyParams(seed=5, iterations=5), initial_pheromone=bad
    )
    assert nan_start.ant_steps == cold.ant_steps, "non-finite warm values fall back to tau0"


def test_reachable_and_nearest_free():
    free = np.ones((5, 5), dtype=bool)
    free[:, 2] = False
    m = reachable(free, (0, 0))
    assert m[:, :2].all() and not m[:, 2:].any()
    assert nearest_free(m, (2, 4), 3.0) == (2, 1)
    assert nearest_free(m, (2, 4), 2.0) is None
    assert nearest_free(m, (-3, 0), 3.0) == (0, 0)


def test_iteration_best_is_per_iteration_and_bounds_the_running_best():
    free = classic("aco_G20_classic")
    r = plan(free, (0, 0), (19, 19), ColonyParams(seed=8, iterations=12, merging=False))
    assert len(r.iteration_best) == len(r.history) == 12
    assert np.allclose(np.minimum.accumulate(r.iteration_best), r.history)
    assert np.all(r.iteration_best >= r.history - 1e-12)


def _same_run(a, b) -> None:
    assert np.array_equal(a.path, b.path)
    assert np.array_equal(a.history, b.history)
    assert np.array_equal(a.iteration_best, b.iteration_best)
    assert np.array_equal(a.pheromone, b.pheromone)
    assert (a.ant_steps, a.lost_ants, a.successful_ants, a.visited_cells) == (
        b.ant_steps,
        b.lost_ants,
        b.successful_ants,
        b.visited_cells,
    )


@pytest.mark.parametrize(
    "algorithm, extra",
    [
        ("ehaco", {}),
        ("ehaco", {"heuristic": "geodesic"}),
        ("ehaco", {"diffusion_combine": "max", "alpha": 2.0}),
        ("aco", {}),
        ("aco-pdg", {}),
        ("two-stage", {}),
        ("two-stage", {"two_stage_reading": "B"}),
    ],
)
def test_results_are_identical_for_every_thread_count(monkeypatch, algorithm, extra):
    # Small maps walk in the calling thread; with the threshold at 0 every iteration uses
    # the walker threads, ants handed out one at a time in whatever order threads ask.
    from ehaco_ros.core import walkers
    from ehaco_ros.core.baselines import params_for

    free = classic("aco_G20_classic")
    p = params_for(algorithm, seed=21, iterations=8, **extra)
    inline = plan(free, (0, 0), (19, 19), p)
    assert inline.successful_ants > 0 or algorithm != "ehaco"
    monkeypatch.setattr(walkers, "INLINE_CELLS", 0)
    for threads in (1, 2, 3, 8):
        _same_run(inline, plan(free, (0, 0), (19, 19), p.replace(threads=threads)))


def test_chunked_iterations_give_the_same_run_as_one_at_a_time():
    # Without a cancel callable (or with a CancelToken) small maps run several iterations
    # per kernel call; a callable cancel is polled between single iterations.
    from ehaco_ros.core import CancelToken

    free = classic("aco_G20_classic")
    for p in (
        ColonyParams(seed=9, iterations=20),
        ColonyParams.geodesic(seed=9, iterations=20),
        ColonyParams(seed=9, iterations=20, stop_at_first_success=True),
    ):
        one_at_a_time = plan(free, (0, 0), (19, 19), p, cancel=lambda: False)
        for cancel in (None, CancelToken()):
            seen = []

            def record(i, path, c, seen=seen):
                seen.append((i, path, c))

            chunked = plan(free, (0, 0), (19, 19), p, cancel=cancel, callback=record)
            _same_run(one_at_a_time, chunked)
            assert chunked.stop_reason == one_at_a_time.stop_reason
            assert [i for i, _, _ in seen] == list(range(chunked.iterations))
            for (_, path, cost), h in zip(seen, chunked.history, strict=True):
                assert cost == h
                assert path is None or cell_path_length(path) == pytest.approx(cost)


def test_a_raised_cancel_token_stops_the_run():
    import threading

    from ehaco_ros.core import CancelToken

    free = classic("aco_G20_classic")
    token = CancelToken()
    token.cancel()
    r = plan(free, (0, 0), (19, 19), ColonyParams(seed=1), cancel=token)
    assert r.stop_reason == "cancelled" and r.iterations == 0  # before any work
    token = CancelToken()
    threading.Timer(0.2, token.cancel).start()  # from another thread, mid-run
    r = plan(free, (0, 0), (19, 19), ColonyParams(seed=1, iterations=10_000_000), cancel=token)
    assert r.stop_reason == "cancelled" and 1 <= r.iterations < 10_000_000


def test_prepared_working_arrays_include_the_pheromone_and_a_geodesic_plans_field():
    from ehaco_ros.core.colony import prepare_working_arrays
    from ehaco_ros.core.field import FIELD_SCRATCH, FIELD_VALUES
    from ehaco_ros.core.prepared import PHEROMONE, PreparedGrid
    from ehaco_ros.core.workspace import Workspace

    free = np.ones((30, 30), dtype=bool)
    plain, geo = PreparedGrid(free), PreparedGrid(free)
    plain_ws, ws = Workspace(plain.free_p), Workspace(geo.free_p)
    prepare_working_arrays(plain_ws, ColonyParams(seed=1, iterations=2))
    assert set(plain_ws._arrays) == {PHEROMONE}, "eq (8) with the Euclidean d reads no field"
    params = ColonyParams.geodesic(seed=1, iterations=2)
    prepare_working_arrays(ws, params)
    assert set(ws._arrays) == {PHEROMONE, FIELD_SCRATCH, FIELD_VALUES}
    tau, holds = ws._arrays[PHEROMONE]
    assert holds == params.tau0 and np.array_equal(tau, geo.free_p * params.tau0), "Step 1"
    scratch, clean = ws._arrays[FIELD_SCRATCH]
    assert clean == np.inf and np.all(scratch == np.inf), "as a band search leaves it"
    values = ws._arrays[FIELD_VALUES][0]
    r = plan(geo, (0, 0), (29, 29), params, workspace=ws)
    assert r.success and not np.shares_memory(r.pheromone, tau), "the result's own field"
    assert ws._arrays[PHEROMONE][0] is tau, "given back for the next plan"
    assert FIELD_VALUES not in ws._arrays and geo.fields.entries, "the field took its values"
    assert next(iter(geo.fields.entries.values()))[0] is values
    again = plan(PreparedGrid(free), (0, 0), (29, 29), params)
    assert np.array_equal(again.path, r.path) and np.array_equal(again.pheromone, r.pheromone)


def _same_run(a, b) -> None:
    assert np.array_equal(a.path, b.path) and a.cost == b.cost
    assert (a.iterations, a.ant_steps, a.visited_cells) == (
        b.iterations,
        b.ant_steps,
        b.visited_cells,
    )
    assert np.array_equal(a.pheromone, b.pheromone)


@pytest.mark.parametrize(
    "params",
    [
        ColonyParams.geodesic(seed=3, iterations=4, threads=2, merge_neighbours=True),
        ColonyParams(seed=4, iterations=3, threads=2, diffusion_combine="max"),
        ColonyParams(seed=5, iterations=3, algorithm="aco-pdg"),
        ColonyParams(seed=6, iterations=3, threads=1, merging=False),
    ],
    ids=["geodesic-widened", "diffuse-max", "aco-pdg", "no-merge"],
)
def test_a_plan_on_used_working_arrays_runs_as_on_fresh_ones(params):
    """The working arrays kept between plans are not cleared over the map: a settled plan
    leaves the deposits and the move graph zero, and the tabu stamps stay below the next
    plan's floor. Each plan runs bit for bit as on a freshly prepared grid, visited cells
    included, also when the stamps restart (int32 overflow) inside the plan."""
    from ehaco_ros.core.jit import INT32_MAX
    from ehaco_ros.core.prepared import PreparedGrid
    from ehaco_ros.core.workspace import Workspace

    rng = np.random.default_rng(2)
    free = rng.random((40, 40)) > 0.25
    free[0, 0] = free[39, 39] = free[0, 39] = free[39, 0] = True
    if not reachable(free, (0, 0))[39, 39] or not reachable(free, (0, 0))[0, 39]:
        pytest.skip("draw not connected")
    used = PreparedGrid(free, params.allow_corner_cutting)
    ws = Workspace(used.free_p)
    for start, goal in (((0, 0), (39, 39)), ((39, 0), (0, 39)), ((0, 0), (39, 39))):
        fresh = plan(PreparedGrid(free, params.allow_corner_cutting), start, goal, params)
        got = plan(used, start, goal, params, workspace=ws)
        _same_run(got, fresh)
        spare = ws._spare[1]
        assert not spare.delta.any() and not spare.moves.any(), "a settled plan leaves zeros"
        # the slots' lists count the cells whose stamps the plan raised to its floor
        reached = np.logical_or.reduce(
            [s >= b[1] for s, b in zip(spare.stamps, spare.bases, strict=True)]
        )
        assert got.visited_cells == np.count_nonzero(reached) > 0
    for base in spare.bases:  # the next ant claims past the int32 range: a restart
        base[0] = INT32_MAX - 50
    fresh = plan(PreparedGrid(free, params.allow_corner_cutting), (0, 39), (39, 0), params)
    _same_run(plan(used, (0, 39), (39, 0), params, workspace=ws), fresh)
    assert ws._spare[1].bases[0][0] < 2**20, "the stamps restarted (the first walker walks)"


def test_the_pheromone_goes_back_reset_and_each_plan_runs_as_on_a_fresh_grid():
    """A plan gives its pheromone array back with only the cells its deposits reached
    reset (`Colony.dirty`): after every plan the array is Step 1's (tau0 on the free cells,
    0 on the blocked ones), and each plan, whatever the last one's tau0, warm start or
    algorithm, runs bit for bit as on a freshly prepared grid; the result's field is its
    own and built only when read."""
    from ehaco_ros.core.prepared import PHEROMONE, PreparedGrid
    from ehaco_ros.core.workspace import Workspace

    rng = np.random.default_rng(5)
    free = rng.random((30, 30)) > 0.2
    free[0, 0] = free[29, 29] = True
    if not reachable(free, (0, 0))[29, 29]:
        pytest.skip("draw not connected")
    used = PreparedGrid(free)
    ws = Workspace(used.free_p)
    geo = ColonyParams.geodesic(seed=2, iterations=3)
    runs = [
        (geo, None),
        (geo.replace(tau0=2.5), None),
        (ColonyParams(seed=3, iterations=4, diffusion_combine="max"), None),
        (geo, "warm"),
        (ColonyParams(seed=4, iterations=3, algorithm="aco-pdg"), None),
        (geo, None),
    ]
    last = None
    for params, warm in runs:
        init = last.pheromone if warm else None
        fresh = plan(PreparedGrid(free), (0, 0), (29, 29), params, initial_pheromone=init)
        got = plan(used, (0, 0), (29, 29), params, initial_pheromone=init, workspace=ws)
        assert got.pheromone_field.size == free.size
        _same_run(got, fresh)
        kept = ws._arrays.get(PHEROMONE)
        if warm is None and params.algorithm != "aco-pdg":
            tau, holds = kept
            assert holds == params.tau0 and np.array_equal(tau, used.free_p * params.tau0)
            assert not np.shares_memory(got.pheromone, tau)
        else:  # any cell may have changed: the result keeps the array
            assert kept is None
        last = got
    lazy = plan(used, (29, 29), (0, 0), geo)
    assert lazy.pheromone_field._dense is None, "not built before it is read"
    assert lazy.pheromone is lazy.pheromone, "built once"
    assert np.all(lazy.pheromone[~free] == 0) and lazy.pheromone.max() > geo.tau0
