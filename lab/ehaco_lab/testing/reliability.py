"""Load and soak runs, shared by the CI tests and the long-form benchmark scripts.

`run_load` and `run_soak` drive one planner (a `dds.PlannerProcess`) through
a `TrackedProbe`, check every path with the shared invariants, and return the
figures; test/ros/test_load.py and test/ros/test_soak_short.py run the short
forms and assert bounds, benchmarks/load.py and benchmarks/soak.py the long
forms and print them.
"""

from __future__ import annotations

import contextlib
import datetime
import math
import os
import platform
import statistics
import sys
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ehaco_lab.testing import dds
from ehaco_lab.testing.dds import REPO, GridMap, map_queries, pose
from ehaco_lab.testing.invariants import (
    Geometry,
    TrackedProbe,
    final_path,
    goal_match,
    proc_status,
    scenario_values,
    to_pose2d,
)


def machine() -> str:
    """CPU, CPU count and Python version, for the long-form runs' report header."""
    from ehaco_lab.experiments.common import cpu_model

    return f"{cpu_model()}, {os.cpu_count()} CPUs, Python {platform.python_version()}"


@dataclass
class PlannerRun:
    """The planner subprocess and the tracked client of a long-form run (`planner_run`);
    `rc` is the planner's exit code once the run has ended."""

    planner: dds.PlannerProcess
    probe: TrackedProbe
    rc: int | None = None


@contextlib.contextmanager
def planner_run(name: str, ros_args: list[str], robot_radius: float) -> Iterator[PlannerRun]:
    """A long-form run's frame: print its header (`name`, the time, the machine, the load,
    the command and the planner's parameters), start the planner with `ros_args` on a
    private DDS domain and a client checking the invariants for `robot_radius` (m); at the
    end close the client, stop the planner (exit code in `rc`) and shut rclpy down."""
    import rclpy

    print(
        f"{name}: {datetime.datetime.now().isoformat(timespec='seconds')} on {machine()}, "
        f"load average {os.getloadavg()[0]:.2f}"
    )
    print(f"command: {' '.join([Path(sys.executable).name, *sys.argv])}")
    print(f"planner parameters: {' '.join(ros_args)}")
    dds.isolate_dds()  # before rclpy.init: private domain, localhost only
    rclpy.init(args=[sys.argv[0]])
    planner = dds.start_planner(*ros_args)
    probe = None
    run = None
    try:
        probe = TrackedProbe(Geometry(robot_radius=robot_radius))
        probe.wait_matched()
        run = PlannerRun(planner, probe)
        yield run
    finally:
        if probe is not None:
            probe.close()
        rc = planner.stop()
        if run is not None:
            run.rc = rc
        rclpy.try_shutdown()


BAD_LOG = ("Traceback", " failed: ", "Unknown: ", "Exception")


def log_problems(output: str) -> list[str]:
    """Lines of the planner's output that show an exception or a bug (Unknown outcome)."""
    return [line for line in output.splitlines() if any(b in line for b in BAD_LOG)]


class Sampler:
    """Samples /proc/PID/status (Threads, VmRSS) every `period` s in a thread."""

    def __init__(self, pid: int, period: float = 0.1) -> None:
        self.pid, self.period = pid, period
        self.samples: list[tuple[float, int, int]] = []  # (t, threads, rss kB)
        self._stop = threading.Event()
        self._t = threading.Thread(target=self._run, daemon=True)

    def _run(self) -> None:
        while not self._stop.is_set():
            try:
                s = proc_status(self.pid)
            except OSError:
                return
            self.samples.append((time.monotonic(), s["Threads"], s["VmRSS"]))
            self._stop.wait(self.period)

    def __enter__(self) -> Sampler:
        self._t.start()
        return self

    def __exit__(self, *exc) -> None:
        self._stop.set()
        self._t.join(5)

    def threads(self) -> list[int]:
        return [n for _, n, _ in self.samples]


# --- load -----------------------------------------------------------------------------


def load_maps() -> tuple[GridMap, GridMap]:
    """The scenario map and a variant with one more block in the open (both connected)."""
    a = scenario_values()
    b = a.copy()
    b[30:34, 10:14] = 100
    return GridMap(a), GridMap(b)


LOAD_START = (5, 3)
LOAD_GOALS = [(5, 40), (36, 40), (36, 5), (20, 25), (2, 44), (38, 36), (30, 20), (14, 40)]
LOAD_FINAL = (24, 50)  # a goal no other goal of the burst shares


@dataclass
class LoadReport:
    duration_s: float
    goal_hz: float
    map_hz: float
    goals_sent: int = 0
    maps_sent: int = 0
    plans_received: int = 0  # Path messages on `plan`
    outcomes: dict[str, int] = field(default_factory=dict)
    service_calls: int = 0
    service_latency_s: list[float] = field(default_factory=list)
    service_empty: int = 0
    threads_before: int = 0
    threads_min: int = 0
    threads_max: int = 0
    threads_after: int = 0
    last_goal_ok: bool = False
    last_goal_s: float = math.nan  # last goal sent -> its Success outcome
    log_problems: list[str] = field(default_factory=list)
    paths_checked: int = 0
    goals_accepted: int = 0  # goal#N numbers the node gave the burst's goals
    goals_answered: int = 0  # of those, how many got an outcome
    duplicate_outcomes: int = 0  # second outcomes: a re-plan of the current goal on a new map

    def lines(self) -> list[str]:
        lat = self.service_latency_s
        med = statistics.median(lat) if lat else math.nan
        return [
            f"goals sent: {self.goals_sent} in {self.duration_s:g} s at {self.goal_hz:g} Hz; "
            f"maps sent: {self.maps_sent} at {self.map_hz:g} Hz (alternating two maps)",
            f"plans received (Path messages): {self.plans_received}; all {self.paths_checked} "
            "checked against the invariants",
            f"outcomes: {dict(sorted(self.outcomes.items()))}; goals accepted by the node "
            f"{self.goals_accepted}, answered {self.goals_answered}, re-planned after a map "
            f"update {self.duplicate_outcomes}",
            f"GetPlan during the burst: {self.service_calls} calls, latency max "
            f"{max(lat, default=math.nan):.3f} s, median {med:.3f} s, "
            f"{self.service_empty} empty answers",
            f"threads of the node: before {self.threads_before}, during min "
            f"{self.threads_min} max {self.threads_max}, after {self.threads_after}",
            f"last goal: {'Success' if self.last_goal_ok else 'NOT planned'} "
            f"{self.last_goal_s:.3f} s after it was sent",
            f"exceptions / bug lines in the log: {len(self.log_problems)}",
        ]


def run_load(
    planner,
    probe: TrackedProbe,
    duration_s: float,
    goal_hz: float = 50.0,
    map_hz: float = 2.0,
    service_period_s: float = 0.5,
) -> LoadReport:
    """Goals at goal_hz and maps at map_hz for duration_s, make_plan calls meanwhile."""
    maps = load_maps()
    base = maps[0]
    rep = LoadReport(duration_s, goal_hz, map_hz)
    probe.publish_map(base.msg())
    probe.publish_start(*base.world(*LOAD_START))
    time.sleep(0.5)
    warm = probe.publish_goal(*base.world(*LOAD_GOALS[0]))
    w = probe.wait_outcome(warm, outcome="Success", **goal_match(*base.world(*LOAD_GOALS[0])))
    warm_rid = int(w.values["request"].split("#")[1])
    rep.threads_before = proc_status(planner.proc.pid)["Threads"]

    stop = threading.Event()
    answers: list[tuple[object, object]] = []

    def service_loop() -> None:
        i = 0
        while not stop.is_set():
            g = pose(*base.world(*LOAD_GOALS[i % len(LOAD_GOALS)]), 0.1 * i)
            t = time.monotonic()
            path = probe.plan_service(g, pose(*base.world(*LOAD_START)))
            rep.service_latency_s.append(time.monotonic() - t)
            answers.append((g, path))
            i += 1
            stop.wait(service_period_s)

    t0 = time.monotonic()
    with Sampler(planner.proc.pid) as sampler:
        svc = threading.Thread(target=service_loop, daemon=True)
        svc.start()
        n_goals = max(1, int(duration_s * goal_hz))
        next_map = t0 + 1.0 / map_hz
        last_t = t0
        for k in range(n_goals):
            due = t0 + k / goal_hz
            now = time.monotonic()
            if due > now:
                time.sleep(due - now)
            if time.monotonic() >= next_map:
                rep.maps_sent += 1
                probe.publish_map(maps[rep.maps_sent % 2].msg())
                next_map += 1.0 / map_hz
            cell = LOAD_FINAL if k == n_goals - 1 else LOAD_GOALS[k % len(LOAD_GOALS)]
            last_t = probe.publish_goal(*base.world(*cell), 0.01 * k)
            rep.goals_sent += 1
        stop.set()
        svc.join(120)
        # the last goal gets its plan
        fx, fy = base.world(*LOAD_FINAL)
        try:
            o = probe.wait_outcome(last_t, 120.0, outcome="Success", **goal_match(fx, fy))
            rep.last_goal_ok = True
            rep.last_goal_s = o.t - last_t
            final_path(probe, last_t, o)
        except AssertionError:
            rep.last_goal_ok = False
        time.sleep(1.0)
    rep.threads_after = proc_status(planner.proc.pid)["Threads"]
    threads = sampler.threads()
    rep.threads_min, rep.threads_max = min(threads), max(threads)
    rep.service_calls = len(answers)
    for g, path in answers:
        if not path.poses:
            rep.service_empty += 1
            continue
        start = to_pose2d(pose(*base.world(*LOAD_START)).pose, "map", "start")
        probe.tracker.check_service_path(path, start, to_pose2d(g.pose, "map", "goal"), 0.0)
    rep.plans_received = len(probe.paths_since(t0))
    rep.paths_checked = probe.check_paths()
    rids = []
    for o in probe.outcomes:
        if o.t >= t0:
            rep.outcomes[o.outcome] = rep.outcomes.get(o.outcome, 0) + 1
            if o.values.get("source") == "goal_pose" and "#" in o.values.get("request", ""):
                rids.append(int(o.values["request"].split("#")[1]))
    burst = [r for r in rids if r > warm_rid]
    if burst:
        rep.goals_accepted = max(burst) - min(burst) + 1
        rep.goals_answered = len(set(burst))
        rep.duplicate_outcomes = len(burst) - len(set(burst))
    rep.log_problems = log_problems(planner.output())
    return rep


# --- soak -----------------------------------------------------------------------------

TB3_YAML = REPO / "config" / "maps" / "turtlebot3_world.yaml"


@dataclass
class SoakReport:
    plans: int
    warmup: int
    successes: int = 0
    failures: dict[str, int] = field(default_factory=dict)
    service_plans: int = 0
    rss_kb: list[tuple[int, int]] = field(default_factory=list)  # (plans done, VmRSS kB)
    threads: list[int] = field(default_factory=list)
    seconds: float = 0.0
    paths_checked: int = 0
    log_problems: list[str] = field(default_factory=list)

    @property
    def rss_warm_mb(self) -> float:
        return next(kb for n, kb in self.rss_kb if n >= self.warmup) / 1024

    @property
    def rss_end_mb(self) -> float:
        return self.rss_kb[-1][1] / 1024

    @property
    def growth_mb(self) -> float:
        return self.rss_end_mb - self.rss_warm_mb

    def slope_kb_per_plan(self) -> float:
        pts = [(n, kb) for n, kb in self.rss_kb if n >= self.warmup]
        if len(pts) < 2:
            return math.nan
        x, y = np.array(pts, dtype=float).T
        return float(np.polyfit(x, y, 1)[0])

    def lines(self, target_mb: float = 20.0) -> list[str]:
        verdict = "PASS" if self.growth_mb < target_mb else "MISS"
        return [
            f"plans: {self.plans} ({self.service_plans} of them make_plan), "
            f"{self.successes} Success, other outcomes {self.failures}",
            f"time: {self.seconds:.1f} s, {self.plans / self.seconds:.2f} plans/s",
            f"resident memory (VmRSS) after plan {self.warmup}: {self.rss_warm_mb:.1f} MB, "
            f"at the end: {self.rss_end_mb:.1f} MB",
            f"growth after warm-up: {self.growth_mb:+.2f} MB (target < {target_mb:g} MB: "
            f"{verdict}); trend {self.slope_kb_per_plan():+.3f} kB/plan",
            f"threads: min {min(self.threads)}, max {max(self.threads)}",
            f"paths checked against the invariants: {self.paths_checked}; exception / bug "
            f"lines in the log: {len(self.log_problems)}",
        ]


def run_soak(
    planner,
    probe: TrackedProbe,
    plans: int,
    warmup: int = 50,
    robot_radius: float = 0.1,
    seed: int = 0,
    every_service: int = 10,
    sample_every: int = 10,
    progress=None,
) -> SoakReport:
    """`plans` consecutive plans on the TurtleBot3 map (the node loads it via map_yaml):
    topic goals, a new start every 20 plans, every `every_service`-th plan a make_plan
    call with its own start. Each plan waits for its outcome before the next."""
    grid, _free, pairs = map_queries(TB3_YAML, plans, seed, robot_radius, min_dist_m=1.0)
    rep = SoakReport(plans, warmup)
    pid = planner.proc.pid
    # the map the node loaded and published (latched): the tracker needs it
    probe.wait(lambda: probe.maps, 60.0, "the map the node publishes from map_yaml")
    probe.tracker.sent_map(probe.maps[-1].msg)
    t0 = time.monotonic()
    start = None
    for i, (s, g) in enumerate(pairs):
        (sx, sy), (gx, gy) = grid.cells_to_world(np.array([s, g], dtype=float))
        if every_service and i % every_service == every_service - 1:
            path = probe.plan_checked(pose(gx, gy, 0.3), pose(sx, sy), 0.0)
            rep.service_plans += 1
            ok = bool(path.poses)
            outcome = "Success" if ok else "empty make_plan answer"
        else:
            if i % 20 == 0 or start is None:
                start = (sx, sy)
                probe.publish_start(sx, sy)
                time.sleep(0.3)
            t = probe.publish_goal(gx, gy, 0.3)
            o = probe.wait_outcome(t, 120.0, **goal_match(gx, gy))
            outcome = o.outcome
            if outcome == "Success":
                final_path(probe, t, o)
        if outcome == "Success":
            rep.successes += 1
        else:
            rep.failures[outcome] = rep.failures.get(outcome, 0) + 1
        done = i + 1
        if done % sample_every == 0 or done == warmup or done == plans:
            st = proc_status(pid)
            rep.rss_kb.append((done, st["VmRSS"]))
            rep.threads.append(st["Threads"])
            rep.paths_checked += probe.check_paths()
            with probe._cv:  # keep the probe's own memory flat on long runs
                del probe.paths[: probe._next]
                probe._next = 0
                del probe.pheromone[:]
                keep = [x for x in probe.outcomes if x.t >= time.monotonic() - 5]
                probe.outcomes[:] = keep
            if progress:
                progress(done, rep)
    rep.seconds = time.monotonic() - t0
    rep.paths_checked += probe.check_paths()
    rep.log_problems = log_problems(planner.output())
    return rep


def output_file(name: str) -> Path:
    out = REPO / "out"
    out.mkdir(exist_ok=True)
    return out / name
