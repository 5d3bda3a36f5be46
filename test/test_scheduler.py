"""The ROS-free scheduler: lifecycle gating, preemption, re-plans, the warm-up, no DDS."""

from __future__ import annotations

import math
import threading
import time

import numpy as np
import pytest

from ehaco_lab.testing.geometry import grid_path_problem
from ehaco_ros import warmup
from ehaco_ros.mapgrid import MapGrid, Pose2D
from ehaco_ros.outcomes import Outcome
from ehaco_ros.pipeline import Pipeline
from ehaco_ros.scheduler import SERVICE_QUEUE, Request, RequestReport, Scheduler, Ticket
from ehaco_ros.settings import PARAMETERS, Settings

WAIT = 60.0  # safety net only

H, W = 40, 60


def grid() -> MapGrid:
    """40 x 60 cells of 0.1 m with a wall across column 30 and a gap at the top."""
    v = np.zeros((H, W), dtype=np.int8)
    v[: H - 6, 30] = 100
    return MapGrid(v, 0.1, 0.0, 0.0, 0.0, "map")


def settings(**over) -> Settings:
    values = {s.name: s.default for s in PARAMETERS}
    # no time budget unless a test sets one: a first plan may compile its kernels
    values.update(robot_radius=0.0, ants=8, iterations=10, seed=1, publish_pheromone=False)
    values.update(time_budget=0.0)
    values.update(over)
    return Settings.from_values(values)


def pose(row: float, col: float) -> Pose2D:
    """The centre of cell (row, col) of `grid()`, in metres."""
    return Pose2D((col + 0.5) * 0.1, (row + 0.5) * 0.1, 0.0, None, "map")


START, GOAL = pose(3, 5), pose(3, 55)


class Recorder:
    """Outputs that record what the scheduler sends, with the time it was sent."""

    def __init__(self) -> None:
        self.lock = threading.Lock()
        self.paths: list[tuple[float, str]] = []  # (time, rid)
        self.outcomes: list[RequestReport] = []
        self.pheromones: list[str] = []
        self.maps: list[str] = []
        self.lines: list[tuple[str, str]] = []

    def path_message(self, report, path, pooled):
        return (report.request.rid, len(path.points))

    def publish_path(self, msg) -> None:
        with self.lock:
            self.paths.append((time.monotonic(), msg[0]))

    def publish_outcome(self, report) -> None:
        with self.lock:
            self.outcomes.append(report)

    def log_outcome(self, report) -> None:
        self.log("info", f"{report.request.rid} {report.outcome.label}")

    def pheromone_message(self, report):
        return report.request.rid

    def publish_pheromone(self, msg) -> None:
        self.pheromones.append(msg)

    def map_installed(self, grid, source) -> None:
        self.maps.append(source)

    def log(self, level: str, text: str) -> None:
        with self.lock:
            self.lines.append((level, text))

    def outcome(self, rid: str, timeout: float = WAIT) -> RequestReport:
        """The outcome of request `rid`, waiting for it."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            with self.lock:
                for r in self.outcomes:
                    if r.request.rid == rid:
                        return r
            time.sleep(0.01)
        raise AssertionError(f"no outcome for {rid}: {[r.request.rid for r in self.outcomes]}")


class Answers:
    """The on_done side of `Scheduler.submit`: every report, in order, per request id."""

    def __init__(self) -> None:
        self.cond = threading.Condition()
        self.reports: list[RequestReport] = []

    def __call__(self, report: RequestReport) -> None:
        with self.cond:
            self.reports.append(report)
            self.cond.notify_all()

    def of(self, rid: str, timeout: float = WAIT) -> RequestReport:
        """The answer to `rid`, waiting for it (and checking there is only one)."""
        with self.cond:
            ok = self.cond.wait_for(
                lambda: any(r.request.rid == rid for r in self.reports), timeout
            )
            assert ok, f"no answer for {rid}: {[r.request.rid for r in self.reports]}"
            got = [r for r in self.reports if r.request.rid == rid]
        assert len(got) == 1, f"{rid} answered {len(got)} times"
        return got[0]


def submit(
    s: Scheduler,
    rid: str,
    goal: Pose2D,
    start: Pose2D | None,
    tol: float | None,
    answers: Answers | None = None,
) -> tuple[Ticket, Answers]:
    """Submit a make_plan request; its answers go to `answers` (a new one by default)."""
    answers = answers if answers is not None else Answers()
    return s.submit(Request("make_plan", rid, goal, start, tol), answers), answers


def plan(s: Scheduler, rid: str, goal: Pose2D, start: Pose2D | None, tol: float) -> RequestReport:
    """Submit a make_plan request and wait for its one answer."""
    _ticket, answers = submit(s, rid, goal, start, tol)
    return answers.of(rid)


@pytest.fixture
def run():
    """A started scheduler on `grid()` with the start set, and its recorder."""
    made = []

    def make(active: bool = True, warm_up=None, **over) -> tuple[Scheduler, Recorder]:
        out = Recorder()
        s = Scheduler(settings(**over), out)
        s.start(warm_up)
        s.install_map(grid(), "map")
        s.set_start(START)
        if active:
            s.activate()
        made.append(s)
        return s, out

    yield make
    for s in made:
        s.stop()


def test_an_active_scheduler_plans_a_goal_and_publishes_path_then_outcome(run):
    s, out = run()
    s.set_goal(GOAL)
    r = out.outcome("goal#1")
    assert r.outcome is Outcome.NONE, r.detail
    assert out.paths and out.paths[-1][1] == "goal#1"
    assert math.isfinite(r.path_cost) and r.path_cost > 0
    assert out.maps == ["map"]


def test_while_inactive_goals_get_planner_inactive_and_nothing_is_published(run):
    s, out = run(active=False)
    s.set_goal(GOAL)
    r = out.outcome("goal#1")
    assert r.outcome is Outcome.INACTIVE and r.outcome.label == "PlannerInactive"
    assert 250 <= int(r.outcome) < 260
    rep = plan(s, s.next_service_rid(), GOAL, None, 0.0)
    assert rep.outcome is Outcome.INACTIVE and rep.path is None
    # activated, the same goal plans: its paths are the first ever published (the goal
    # worker publishes in order, so one of goal#1 would have come before)
    s.activate()
    s.set_goal(GOAL)
    assert out.outcome("goal#2").outcome is Outcome.NONE
    assert out.paths and {rid for _t, rid in out.paths} == {"goal#2"}


def test_make_plan_answers_with_the_path_it_published_as_outcome(run):
    s, out = run()
    rid = s.next_service_rid()
    rep = plan(s, rid, GOAL, pose(30, 5), 0.0)
    assert rep.outcome is Outcome.NONE, rep.detail
    assert rep.path[0] == rid and rep.path[1] >= 2
    assert out.outcome(rid) is rep
    assert out.paths == []  # a service answer is not published on `plan`


def _slow(**over):
    """Settings for a plan that runs until cancelled (thousands of iterations)."""
    return {"iterations": 100000, "stop_at_optimum": False, "time_budget": 0.0, **over}


def first_path(out: Recorder, rid: str) -> None:
    """Wait until a path of request `rid` has been published (its plan is under way)."""
    end = time.monotonic() + WAIT
    while not any(r == rid for _t, r in out.paths):
        assert time.monotonic() < end, f"no path for {rid}"
        time.sleep(0.005)


def test_a_new_goal_preempts_the_plan_in_progress_and_no_path_of_it_follows(run):
    s, out = run(**_slow())
    s.set_goal(GOAL)
    first_path(out, "goal#1")  # planning goal#1
    s.set_goal(pose(30, 55))
    first = out.outcome("goal#1")
    assert first.outcome is Outcome.CANCELLED and "new goal" in first.detail
    first_path(out, "goal#2")
    rids = [rid for _t, rid in out.paths]
    assert "goal#1" not in rids[rids.index("goal#2") :], "a path of goal#1 after goal#2's"
    s.deactivate()
    assert out.outcome("goal#2").outcome is Outcome.CANCELLED


def test_deactivate_cancels_the_plan_in_progress_and_publishes_nothing_more(run):
    s, out = run(**_slow())
    s.set_goal(GOAL)
    first_path(out, "goal#1")
    s.deactivate()
    after = time.monotonic()
    r = out.outcome("goal#1")
    assert r.outcome is Outcome.CANCELLED and r.detail == "the planner was deactivated"
    # the outcome is the plan's last message (its worker publishes it after its paths)
    assert not [t for t, _rid in out.paths if t > after]
    assert not s.active


def test_deactivate_cancels_a_make_plan_in_progress(run):
    s, out = run(**_slow())
    _t, answers = submit(s, "make_plan#1", GOAL, None, 0.0)
    time.sleep(0.5)
    assert not answers.reports
    s.deactivate()
    got = answers.of("make_plan#1")
    assert got.outcome is Outcome.CANCELLED and got.path is None
    assert got.detail == "the planner was deactivated"


def test_requests_wait_for_the_warm_up_and_are_timed_from_its_end(run):
    release = threading.Event()
    config = settings()

    def warm_up() -> None:
        release.wait(WAIT)
        warmup.warm(config.colony, config.smoothing)  # compiled: the budget is for planning

    s, out = run(warm_up=warm_up, time_budget=0.5)
    s.set_goal(GOAL)
    time.sleep(0.8)  # longer than the time budget
    assert out.outcomes == [] and not s.ready
    release.set()
    r = out.outcome("goal#1")
    assert r.outcome is Outcome.NONE, r.detail  # not PlannerTimedOut: timed from ready


def test_a_failing_warm_up_is_logged_and_planning_goes_on(run):
    def broken() -> None:
        raise RuntimeError("boom")

    s, out = run(warm_up=broken)
    s.set_goal(GOAL)
    assert out.outcome("goal#1").outcome is Outcome.NONE
    assert ("error", "kernel warm-up failed: RuntimeError: boom") in out.lines


def test_planner_frequency_replans_from_the_newest_start_until_within_tolerance(run):
    s, out = run(planner_frequency=20.0)
    s.set_goal(GOAL)
    out.outcome("goal#1/replan#2")
    s.set_start(pose(3, 54))  # within goal_tolerance (0.5 m) of the goal
    end = time.monotonic() + WAIT
    while not any("re-planning stops" in t for _lvl, t in out.lines):
        assert time.monotonic() < end, out.lines
        time.sleep(0.02)
    n = len(out.outcomes)
    time.sleep(0.3)
    assert len(out.outcomes) == n, "no re-plan after the stop"
    replans = [r for r in out.outcomes if r.request.source == "replan"]
    assert all(r.outcome is Outcome.NONE for r in replans)


def test_stop_answers_a_waiting_make_plan_request(run):
    s, _out = run(warm_up=lambda: time.sleep(WAIT))
    _t, answers = submit(s, "make_plan#1", GOAL, None, 0.0)
    time.sleep(0.2)
    assert not answers.reports  # waiting for the warm-up
    s.stop("the planner was cleaned up")
    got = answers.of("make_plan#1", timeout=1.0)
    assert got.outcome is Outcome.CANCELLED and got.detail == "the planner was cleaned up"


def test_clear_forgets_the_map_and_the_start(run):
    s, out = run()
    s.clear()
    assert s.grid is None
    rep = plan(s, "make_plan#1", GOAL, None, 0.0)
    assert rep.outcome is Outcome.NO_MAP
    # the map back, the start is still forgotten: NoStart, until a start is set again
    s.install_map(grid(), "map")
    rep = plan(s, "make_plan#2", GOAL, None, 0.0)
    assert rep.outcome is Outcome.NO_START, rep.detail
    s.set_start(START)
    rep = plan(s, "make_plan#3", GOAL, None, 0.0)
    assert rep.outcome is Outcome.NONE, rep.detail


@pytest.mark.parametrize("refused", [False, True])
def test_a_make_plan_sent_while_the_first_map_is_prepared_waits_for_it(run, refused):
    s, out = run()
    s.clear()
    s.set_start(START)
    entered, release = threading.Event(), threading.Event()

    def slow_map() -> MapGrid:
        entered.set()
        assert release.wait(WAIT)
        if refused:
            raise ValueError("not a map")
        return grid()

    s.submit_map(slow_map, "map_yaml")
    assert entered.wait(WAIT)
    _ticket, answers = submit(s, "make_plan#1", GOAL, None, 0.0)
    time.sleep(0.3)  # it would be answered NoMap at once if it did not wait
    assert answers.reports == []
    release.set()
    rep = answers.of("make_plan#1")
    # planned on the map it waited for; a refused map leaves none: NoMap then
    assert rep.outcome is (Outcome.NO_MAP if refused else Outcome.NONE), rep.detail


def test_a_map_that_cannot_be_converted_gets_invalid_map_and_the_old_map_stays(run):
    s, out = run()

    def bad() -> MapGrid:
        raise ValueError("not a map")

    s.submit_map(bad, "map")
    end = time.monotonic() + WAIT
    while not any(r.outcome is Outcome.INVALID_MAP for r in out.outcomes):
        assert time.monotonic() < end
        time.sleep(0.01)
    assert s.grid is not None
    rep = plan(s, "make_plan#1", GOAL, None, 0.0)
    assert rep.outcome is Outcome.NONE


def test_submit_never_blocks_and_answers_each_request_exactly_once(run):
    s, out = run(**_slow())
    answers = Answers()
    t0 = time.monotonic()
    tickets = [submit(s, f"make_plan#{i}", GOAL, None, 0.0, answers)[0] for i in range(5)]
    assert time.monotonic() - t0 < 0.5  # no plan ran on this thread
    time.sleep(0.3)
    assert not answers.reports  # the first plans until cancelled, the rest wait
    tickets[2].cancel("cancelled by its client")
    assert answers.of("make_plan#2", timeout=1.0).detail == "cancelled by its client"
    tickets[0].cancel("cancelled by its client")  # the one planning
    assert answers.of("make_plan#0", timeout=1.0).outcome is Outcome.CANCELLED
    tickets[0].cancel("again")  # answered already: nothing more
    s.deactivate()
    for i in (1, 3, 4):
        assert answers.of(f"make_plan#{i}", timeout=1.0).outcome is Outcome.CANCELLED
    time.sleep(0.3)  # the cancelled plan ends on the worker: its report is dropped
    assert len(answers.reports) == 5
    assert all(t.done for t in tickets)
    published = [r.request.rid for r in out.outcomes if r.request.source == "make_plan"]
    assert sorted(published) == sorted(f"make_plan#{i}" for i in range(5))


def test_beyond_the_queue_a_request_is_answered_busy_at_once(run):
    s, out = run(**_slow())
    answers = Answers()
    for i in range(SERVICE_QUEUE + 1):  # one plans, SERVICE_QUEUE wait
        submit(s, f"make_plan#{i}", GOAL, None, 0.0, answers)
        if i == 0:
            deadline = time.monotonic() + WAIT
            while s._service_ticket is None:  # the first is taken off the queue
                assert time.monotonic() < deadline
                time.sleep(0.01)
    assert not answers.reports
    ticket, _ = submit(s, "make_plan#busy", GOAL, None, 0.0, answers)
    busy = answers.of("make_plan#busy", timeout=0.0)  # answered before submit returned
    assert ticket.done and busy.outcome is Outcome.BUSY and busy.outcome.label == "PlannerBusy"
    assert int(busy.outcome) == 258 and "try again later" in busy.detail
    assert out.outcome("make_plan#busy").outcome is Outcome.BUSY
    s.stop()
    assert len(answers.reports) == SERVICE_QUEUE + 2


class Stall(threading.Event):
    """Set to release the stuck plans; `entered` is set once one is stuck."""

    def __init__(self) -> None:
        super().__init__()
        self.entered = threading.Event()


def stick(s: Scheduler, rid: str | None = None, after: bool = False) -> Stall:
    """Make every plan of `s` (or only request `rid`'s) block, as a stage that never
    checks the time would, until the returned event is set: before the plan, or with
    `after` once the plan has run (its intermediate paths published, its final path
    not yet)."""
    release = Stall()
    real = s._plan_request

    def stuck(ticket, snap, cancel, improved):
        if rid is not None and ticket.request.rid != rid:
            return real(ticket, snap, cancel, improved)
        release.entered.set()
        if not after:
            release.wait(WAIT)
        report = real(ticket, snap, cancel, improved)
        if after:
            release.wait(WAIT)
        return report

    s._plan_request = stuck
    return release


def test_a_plan_stuck_past_its_budget_is_answered_timed_out(run):
    """A stage that never checks the time cannot hold a request past its time budget +
    DEADLINE_GRACE, nor the requests queued behind it past theirs."""
    s, _out = run(time_budget=0.2)
    release = stick(s)
    answers = Answers()
    submit(s, "make_plan#1", GOAL, None, 0.0, answers)
    submit(s, "make_plan#2", GOAL, None, 0.0, answers)
    queued = answers.of("make_plan#2", timeout=5.0)
    assert not any(r.request.rid == "make_plan#1" for r in answers.reports)  # has its grace
    planning = answers.of("make_plan#1", timeout=5.0)
    release.set()
    for got in (queued, planning):
        assert got.outcome is Outcome.TIMEOUT and "time budget of 0.2 s" in got.detail
    time.sleep(0.2)
    assert len(answers.reports) == 2


def outcomes_of(out: Recorder, rid: str) -> list[RequestReport]:
    with out.lock:
        return [r for r in out.outcomes if r.request.rid == rid]


def paths_of(out: Recorder, rid: str) -> list[float]:
    with out.lock:
        return [t for t, r in out.paths if r == rid]


def test_a_topic_goal_stuck_past_its_budget_gets_one_timed_out_outcome(run):
    """A stage that ignores the clock after the colony has published paths: the goal is
    answered PlannerTimedOut at its budget + DEADLINE_GRACE, its best path so far stays
    the last one, and the next goal is planned once the stage returns."""
    s, out = run()
    s.set_goal(GOAL)  # compiles the kernels, with no budget
    assert out.outcome("goal#1").outcome is Outcome.NONE
    s.update_settings(settings(**_slow(time_budget=0.3)))
    release = stick(s, "goal#2", after=True)
    s.set_goal(pose(30, 55))
    timed_out = out.outcome("goal#2", timeout=5.0)
    assert timed_out.outcome is Outcome.TIMEOUT, timed_out.detail
    assert "time budget of 0.3 s" in timed_out.detail and timed_out.path is None
    published = paths_of(out, "goal#2")
    assert published, "the colony published no path before the stall"
    s.update_settings(settings(time_budget=5.0))
    s.set_goal(GOAL)  # arrives while goal#2's stage is still stuck
    release.set()
    assert out.outcome("goal#3").outcome is Outcome.NONE
    # goal#2's plan ended (goal#3 planned after it on the same worker): nothing of it
    # followed its outcome, neither a second outcome nor its final path
    assert outcomes_of(out, "goal#2") == [timed_out]
    assert paths_of(out, "goal#2") == published
    assert out.paths[-1][1] == "goal#3"


def test_a_stuck_topic_goal_superseded_meanwhile_gets_one_cancelled_outcome(run):
    """A goal preempted while a stage that ignores its cancel token holds it: its one
    outcome is PlannerCancelled at its deadline, not a time-out, and never a second."""
    s, out = run(time_budget=0.3)
    release = stick(s, "goal#1")
    s.set_goal(GOAL)
    assert release.entered.wait(WAIT)  # taken by the worker: preempted, not dropped
    s.set_goal(pose(30, 55))
    first = out.outcome("goal#1", timeout=5.0)
    assert first.outcome is Outcome.CANCELLED and "new goal" in first.detail
    s.update_settings(settings(time_budget=0.0))  # goal#2 may compile the kernels
    release.set()
    assert out.outcome("goal#2").outcome is Outcome.NONE
    assert outcomes_of(out, "goal#1") == [first] and not paths_of(out, "goal#1")


def test_on_done_that_raises_is_logged_and_the_scheduler_goes_on(run):
    s, out = run(active=False)

    def broken(_report: RequestReport) -> None:
        raise RuntimeError("caller bug")

    s.submit(Request("make_plan", "make_plan#1", GOAL, None, 0.0), broken)
    assert ("error", "make_plan#1: on_done failed: RuntimeError: caller bug") in out.lines
    s.activate()
    assert plan(s, "make_plan#2", GOAL, None, 0.0).outcome is Outcome.NONE


def test_planner_frequency_stops_at_an_outcome_no_new_start_can_change(run):
    s, out = run(planner_frequency=50.0)
    s.set_goal(Pose2D(GOAL.x, GOAL.y, 0.0, None, "odom"))  # the wrong frame
    assert out.outcome("goal#1").outcome is Outcome.INVALID_GOAL
    s.set_start(pose(3, 6))  # a new start cannot change it
    time.sleep(0.2)  # ten periods in which re-plans would come
    s.set_goal(GOAL)  # the event after which nothing more of goal#1 may come
    assert out.outcome("goal#2").outcome is Outcome.NONE
    firsts = [r for r in out.outcomes if r.request.rid.startswith("goal#1")]
    assert len(firsts) == 1, [r.request.rid for r in firsts]


def test_a_submitted_request_of_another_source_gets_its_own_path_message(run):
    s, _out = run()
    pooled = []
    real = s._out.path_message

    def path_message(report, path, pool):
        pooled.append((report.request.source, pool))
        return real(report, path, pool)

    s._out.path_message = path_message
    _t, answers = submit(s, "make_plan#1", GOAL, None, 0.0)
    answers.of("make_plan#1")
    ticket = s.submit(Request("compute_path_to_pose", "action#1", GOAL, None, 0.0), answers)
    assert answers.of("action#1").outcome is Outcome.NONE and ticket.done
    assert ("compute_path_to_pose", False) in pooled and ("make_plan", False) in pooled


def test_pheromone_reuse_warm_starts_from_the_last_plans_field_with_its_decay(run):
    """reuse_pheromone with pheromone_decay 0.25: each plan starts from 0.75 x the field
    of the plan just before it + 0.25 x tau0 (docs/NODE.md), not from an older one: the
    third plan's field is the pipeline's from that warm start, given the same seed."""
    s, out = run(reuse_pheromone=True, pheromone_decay=0.25)
    goals = [GOAL, pose(30, 55), pose(20, 50)]
    reports = []
    for i, g in enumerate(goals, 1):
        s.set_goal(g)
        r = out.outcome(f"goal#{i}")
        assert r.outcome is Outcome.NONE, r.detail
        reports.append(r)
    cfg = settings(reuse_pheromone=True, pheromone_decay=0.25)

    def third_from(previous: RequestReport | None) -> np.ndarray:
        """The third plan's field from the warm start of `previous` (None: cold)."""
        init = None
        if previous is not None:
            init = 0.75 * previous.planned.result.pheromone + 0.25 * cfg.colony.tau0
        planned = Pipeline(grid()).plan_world(
            (START.x, START.y),
            (goals[2].x, goals[2].y),
            cfg.colony,
            cfg.mask_options(),
            cfg.goal_tolerance,
            initial_pheromone=(lambda _key: init) if init is not None else None,
            smooth=cfg.smoothing,
        )
        return planned.result.pheromone

    got = reports[2].planned.result.pheromone
    assert np.array_equal(third_from(reports[1]), got), "not the last plan's field"
    assert not np.array_equal(third_from(reports[0]), got), "the older field gives the same"
    assert not np.array_equal(third_from(None), got), "the warm start changes nothing"


# a weak colony that improves its path over many iterations: a plan has intermediates
WEAK = {"ants": 2, "iterations": 60, "stop_at_optimum": False, "intermediate_min_period": 0.0}


def test_replans_publish_only_their_final_path(run):
    s, out = run(planner_frequency=20.0, **WEAK)
    s.set_goal(GOAL)
    last = out.outcome("goal#1/replan#4")
    s.set_goal(pose(30, 55))  # ends the re-plans of goal#1
    out.outcome("goal#2")
    assert len(paths_of(out, "goal#1")) > 1, "the first plan publishes intermediates"
    done = [
        r.request.rid
        for r in out.outcomes
        if r.request.rid.startswith("goal#1/replan#") and r.outcome is Outcome.NONE
    ]
    assert len(done) >= 4 and last.outcome is Outcome.NONE
    for rid in done:
        assert len(paths_of(out, rid)) == 1, f"{rid}: {len(paths_of(out, rid))} paths"


class SignallingPipeline(Pipeline):
    """The real pipeline, with an event set each time a plan starts on it."""

    def __init__(self, g: MapGrid) -> None:
        super().__init__(g)
        self.started = threading.Event()
        self.plans = 0

    def plan_world(self, *args, **kw):
        self.plans += 1
        self.started.set()
        return super().plan_world(*args, **kw)


def gap_at(rows: slice) -> MapGrid:
    """grid() with its wall's gap at `rows` instead."""
    v = grid().values.copy()
    v[:, 30] = 100
    v[rows, 30] = 0
    return MapGrid(v, 0.1, 0.0, 0.0, 0.0, "map")


LOW, MIDDLE = slice(0, 6), slice(17, 23)  # grid()'s own gap is the top rows 34..39


def test_a_make_plan_restarts_on_a_map_update_and_answers_on_the_new_map(run):
    s, _out = run(**_slow(time_budget=1.0))
    first = SignallingPipeline(gap_at(MIDDLE))
    s.install_map(first.grid, "map", first)
    got = []
    t = threading.Thread(target=lambda: got.append(plan(s, "make_plan#1", GOAL, None, 0.0)))
    t.start()
    assert first.started.wait(WAIT)  # planning on the first map
    second = SignallingPipeline(gap_at(LOW))
    s.install_map(second.grid, "map", second)
    t.join(WAIT)
    rep = got[0]
    assert rep.outcome is Outcome.NONE, rep.detail
    assert first.plans == 1 and second.plans == 1, "restarted once, on the new map"
    path = rep.planned.result.path
    free = second.grid.values == 0
    assert grid_path_problem(free, path) is None
    assert {int(r) for r, c in path if c == 30} <= set(range(LOW.start, LOW.stop))


def test_a_make_plan_on_a_map_that_keeps_changing_is_cancelled_after_10_restarts(run):
    s, _out = run(**_slow())
    maps = [SignallingPipeline(gap_at(MIDDLE if k % 2 == 0 else LOW)) for k in range(12)]
    s.install_map(maps[0].grid, "map", maps[0])
    got = []
    t = threading.Thread(target=lambda: got.append(plan(s, "make_plan#1", GOAL, None, 0.0)))
    t.start()
    for k in range(1, 12):  # each new map arrives while the plan on the last one runs
        if not maps[k - 1].started.wait(2.0):
            break
        s.install_map(maps[k].grid, "map", maps[k])
    t.join(WAIT)
    assert got[0].outcome is Outcome.CANCELLED, got[0].detail
    assert sum(m.plans for m in maps) == 10, [m.plans for m in maps]


def test_intermediate_min_period_spaces_the_intermediate_paths():
    """A 1.5 s plan of a weak colony on a dense 150 x 150 map, which keeps improving: with
    period 0 some intermediate paths come closer than 0.3 s; with 0.3 s none do (the
    final path is never held back)."""
    from test.core.hard_maps import dense

    free = dense(np.random.default_rng(3), 150, 150, 0.3)
    v = np.where(free, 0, 100).astype(np.int8)
    v[:3, :3] = v[-3:, -3:] = 0
    g = MapGrid(v, 0.1, 0.0, 0.0, 0.0, "map")
    weak = dict(ants=1, iterations=10**6, stop_at_optimum=False, time_budget=1.5)
    weak.update(heuristic="euclidean", alpha=0.5, beta=0.1, merging=False, geometric=False)
    gaps = {}
    for period in (0.0, 0.3):
        out = Recorder()
        s = Scheduler(settings(intermediate_min_period=period, **weak), out)
        try:
            s.start(None)
            s.install_map(g, "map")
            s.set_start(pose(0, 0))
            s.activate()
            s.set_goal(pose(149, 149))
            assert out.outcome("goal#1").outcome is Outcome.NONE
        finally:
            s.stop()
        times = paths_of(out, "goal#1")
        gaps[period] = np.diff(times[:-1])  # between intermediates: the last is the final
    assert len(gaps[0.3]) >= 1 and len(gaps[0.0]) >= 2, gaps
    assert gaps[0.0].min() < 0.2, "without a period paths come closer (contrast)"
    # the period runs from the scheduler's decision to publish, the recorder stamps the
    # message once built (its smoothing takes a few ms, not always the same)
    assert gaps[0.3].min() >= 0.3 - 0.05, gaps[0.3]


def test_the_plan_gets_the_schedulers_deadline_unchanged(run, monkeypatch):
    """One time budget: the pipeline is given the deadline the deadline thread answers
    by (the request's arrival + the budget it was submitted with), not one it
    recomputes."""
    seen = []
    real = Pipeline.plan_world

    def spy(self, *args, **kw):
        seen.append(kw["deadline"])
        return real(self, *args, **kw)

    monkeypatch.setattr(Pipeline, "plan_world", spy)
    s, _out = run(time_budget=3.0)
    ticket, answers = submit(s, "make_plan#1", GOAL, None, 0.0)
    assert answers.of("make_plan#1").outcome is Outcome.NONE
    received = ticket.request.received
    assert seen == [max(received, s._ready_at) + 3.0] == [s._plan_deadline(ticket)]


def test_a_request_plans_with_the_time_budget_it_was_submitted_with(run, monkeypatch):
    """time_budget changed while a make_plan request waits: its plan is given the budget
    it came with, as its deadline is, so a PlannerTimedOut names the budget it had."""
    seen, entered, release = [], threading.Event(), threading.Event()
    real = Pipeline.plan_world

    def spy(self, start, goal, params, *args, **kw):
        seen.append((params.time_budget, kw["deadline"]))
        if len(seen) == 1:  # the first request holds the service worker meanwhile
            entered.set()
            release.wait(WAIT)
        return real(self, start, goal, params, *args, **kw)

    monkeypatch.setattr(Pipeline, "plan_world", spy)
    s, _out = run(time_budget=30.0)
    answers = Answers()
    submit(s, "make_plan#1", GOAL, None, 0.0, answers)
    assert entered.wait(WAIT)
    ticket, _ = submit(s, "make_plan#2", GOAL, None, 0.0, answers)
    s.update_settings(settings(time_budget=20.0))
    release.set()
    assert answers.of("make_plan#2").outcome is Outcome.NONE
    assert seen[1] == (30.0, s._plan_deadline(ticket))
    # the contrast: a request submitted after the change has the new budget
    ticket3, _ = submit(s, "make_plan#3", GOAL, None, 0.0, answers)
    assert answers.of("make_plan#3").outcome is Outcome.NONE
    assert seen[2] == (20.0, s._plan_deadline(ticket3))


def test_plans_while_the_warm_ups_deferred_part_runs_ask_for_no_chunks(run, monkeypatch):
    """A warm-up that returns its deferred part (the chunk driver's compile after a cache
    miss) is ready before it: plans meanwhile get tokens without chunks of iterations,
    so none waits for that compile; plans after it get chunks again."""
    seen = []
    real = Pipeline.plan_world

    def spy(self, *args, **kw):
        seen.append(kw["cancel"].chunked)
        return real(self, *args, **kw)

    monkeypatch.setattr(Pipeline, "plan_world", spy)
    started, release = threading.Event(), threading.Event()

    def rest() -> None:
        started.set()
        release.wait(WAIT)

    s, _out = run(warm_up=lambda: rest)
    assert started.wait(WAIT) and s.ready
    assert plan(s, "make_plan#1", GOAL, None, 0.0).outcome is Outcome.NONE
    release.set()
    deadline = time.monotonic() + WAIT
    while not s._chunks_ready and time.monotonic() < deadline:
        time.sleep(0.01)
    assert plan(s, "make_plan#2", GOAL, None, 0.0).outcome is Outcome.NONE
    assert seen == [False, True]
