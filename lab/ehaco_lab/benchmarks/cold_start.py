#!/usr/bin/env python3
"""Cold start: what a fresh install's first start costs, against a start with numba's cache.

    .venv/bin/python benchmarks/cold_start.py             # 2 cold + 2 warm runs of each part
    .venv/bin/python benchmarks/cold_start.py --repeats 1
    .venv/bin/python benchmarks/cold_start.py --parts node  # only the start of the node
    # the start after `colcon build` (the build filled numba's cache beside the install):
    source ws/install/setup.bash && EHACO_PLANNER=ws/install/lib/ehaco_ros/planner \
        .venv/bin/python benchmarks/cold_start.py --parts installed

A fresh install has no numba cache, so the node's first start compiles its kernels;
later starts load them from numba's on-disk cache. Every run is a fresh process with
NUMBA_CACHE_DIR set to a new empty directory (cold) or to one that a cold run filled
(warm, the same-run reference: what a start after `colcon build` or scripts/setup.sh
sees, both of which fill the cache). Parts (`--parts`, all by default):

* `node`: what a user sees. The installed `planner` executable (the console script
  next to this Python, as the ROS tests run it; EHACO_PLANNER overrides) starts with
  `map_yaml` set to a 60 x 60 map (--size) and its default parameters, on a private
  ROS_DOMAIN_ID (ROS_DOMAIN_ID if set) restricted to localhost. A client in this
  process sends one make_plan call (explicit start) as soon as the service is
  discovered (polled every 2 ms; rclpy's `wait_for_service` sleeps 0.25 s between
  looks); it is answered once the node is ready. Printed per run, from starting the
  process: its endpoints up (its first log line), service discovered and the lag
  between the two, the first readiness status on /diagnostics this client got (a
  volatile subscription: the WARN statuses come once a second), the `ready:` line,
  the first make_plan Success (a non-empty path);
  and what the node's warm-up log line says it compiled. Targets: first Success
  <= 25 s cold (a cache miss), <= 3 s warm. The reference of each repeat, in the same
  run and with the same client: a bare rclpy make_plan server (`BARE_SERVER`, a
  fresh process that imports rclpy, creates the service and answers with one pose),
  timed the same way; its lag is the client's DDS discovery alone.
* `installed`: the `node` part's start and make_plan call with numba's cache where the
  install keeps it (no NUMBA_CACHE_DIR unless set, nothing prepended to PYTHONPATH):
  for a planner built by colcon (EHACO_PLANNER, install/setup.bash sourced) or set up
  by scripts/setup.sh, whose build or setup filled the cache. Target: first Success
  <= 3 s. Not among the default parts.
* `warmup`: the node's warm-up alone (`ehaco_ros.warmup.warm` with the node's
  defaults), wall and CPU seconds, and for a cold run the kernel specialisations
  compiled.
* `all`: every kernel of every configuration (`ehaco_ros.core.warm`, `field.warm` and
  `smoothing.warm`), as the warm-up part.
* `kernels`: what a cache miss compiles: the node's warm-up (node defaults) in a fresh
  process with an empty cache, every specialisation it compiles (numba's documented
  event API, "numba:compile" events) with its own CPU seconds (its compile less the
  callees compiled inside it), the part of its own seconds spent in LLVM (numba's
  "numba:llvm_lock" events: lowering, optimising the module with every callee linked
  in, machine code) and its total, largest first. Not among the default parts. With
  `--against ROOT` (a folder holding another version's `ehaco_ros` package, e.g. from
  `git archive` of another commit), the same child runs for this checkout (A) and for
  ROOT (B) in turns, `--repeats` times each, and the mean own CPU seconds per kernel of
  both are printed side by side: an A/B of a compile-time change, back to back in the
  same machine state.

* `stop`: a stop while a kernel compiles. The node (`NODE_MAIN`, importing `ehaco_ros`
  from this checkout) starts with an empty cache, and SIGINT reaches it `--stop-after`
  seconds after its `ready:` line, while the warm-up's deferred step compiles the chunk
  driver (2-3 s; a run whose chunk driver was ready first is marked so). Printed per
  run: its exit status and how long the stop took; then how many exited 0. With
  `--against ROOT`, the same runs for ROOT (B) in turns with this checkout (A). Not
  among the default parts.

* `build`: `colcon build --merge-install` of this checkout's package into a new
  temporary workspace (`ehaco_lab.testing.colcon`), `--repeats` times each with
  EHACO_WARMUP_ON_INSTALL=0 (the build alone) and with the install step's warm-up into
  an empty cache (what the README's steps run): wall seconds of each. Not among the
  default parts.

Printed at the end: the load average and the share of the CPUs that other processes
kept busy during the run (compare figures only between quiet runs). Nothing is
asserted.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import TYPE_CHECKING

from ehaco_lab.experiments.common import cpu_ticks, own_cpu_s

if TYPE_CHECKING:
    from ehaco_lab.testing.dds import Probe

REPO = Path(__file__).resolve().parents[3]
PARTS = ("node", "installed", "warmup", "all", "kernels", "build", "stop")
# s from the start to the first make_plan Success
TARGETS = {"cold": 25.0, "warm": 3.0, "installed": 3.0}

_CHILD = """
import json, resource, sys, time
def cpu():
    return sum(r.ru_utime + r.ru_stime for r in
               (resource.getrusage(resource.RUSAGE_SELF),
                resource.getrusage(resource.RUSAGE_CHILDREN)))
def own():
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime
c0, w0, o0 = cpu(), time.perf_counter(), own()
from ehaco_ros.core import smoothing
from ehaco_ros.warmup import KERNEL_MODULES
if sys.argv[1] == "warmup":
    from ehaco_ros.settings import node_colony
    from ehaco_ros.warmup import warm
    warm(node_colony(), True)
else:
    from ehaco_ros.core import field, warm
    warm()
    field.warm()
    smoothing.warm()
c1, w1, o1 = cpu(), time.perf_counter(), own()
sigs = {n: len(f.signatures) for m in KERNEL_MODULES for n, f in vars(m).items()
        if hasattr(f, "signatures")}
print(json.dumps({"wall_s": w1 - w0, "cpu_s": c1 - c0, "own_cpu_s": o1 - o0,
                  "specialisations": sum(sigs.values()),
                  "walk": sigs["walk"], "run_iterations": sigs["run_iterations"]}))
"""


# The node's warm-up in a fresh process, every "numba:compile" event recorded with the
# compiling thread's CPU clock (a compile runs in the thread that calls the kernel, LLVM
# included): one JSON line, a row per specialisation (kernel, argument types, own and
# total CPU seconds).
_KERNELS_CHILD = """
import json, time
from numba.core import event
from ehaco_ros.settings import node_colony
from ehaco_ros.warmup import warm
stack, rows, held = [], [], []
class Compiles(event.Listener):
    def on_start(self, ev):
        stack.append([time.thread_time(), [], 0.0])
    def on_end(self, ev):
        t0, inner, llvm = stack.pop()
        total = time.thread_time() - t0
        if stack:
            stack[-1][1].append(total)
        f = getattr(ev.data["dispatcher"], "py_func", None)
        name = f"{f.__module__}.{f.__qualname__}" if f else str(ev.data["dispatcher"])
        rows.append({"kernel": name, "args": str(ev.data["args"]),
                     "own_s": total - sum(inner), "total_s": total, "llvm_s": llvm})
class Llvm(event.Listener):  # LLVM's share: the outermost hold of numba's LLVM lock
    def on_start(self, ev):
        held.append(time.thread_time())
    def on_end(self, ev):
        t0 = held.pop()
        if stack and not held:
            stack[-1][2] += time.thread_time() - t0
c0 = time.process_time()
with event.install_listener("numba:compile", Compiles()):
    with event.install_listener("numba:llvm_lock", Llvm()):
        report = warm(node_colony(), True)
cpu = time.process_time() - c0
print(json.dumps({"summary": report.summary(), "rows": rows, "cpu_s": cpu}))
"""

# A trivial make_plan server, the reference of the `node` part: as fast a start as rclpy
# allows, then one pose per answer.
BARE_SERVER = """
import time
t0 = time.monotonic()
import rclpy
from nav_msgs.srv import GetPlan
from geometry_msgs.msg import PoseStamped
rclpy.init()
node = rclpy.create_node("bare_make_plan")
def answer(req, res):
    res.plan.poses = [PoseStamped()]
    return res
node.create_service(GetPlan, "make_plan", answer)
print(f"bare server up {time.monotonic() - t0:.3f}", flush=True)
try:
    rclpy.spin(node)
except BaseException:  # the SIGINT that stops it
    pass
"""


def wait_service(client, deadline: float) -> bool:
    """Poll `client.service_is_ready()` every 2 ms until `deadline` (time.monotonic)."""
    while not client.service_is_ready():
        if time.monotonic() >= deadline:
            return False
        time.sleep(0.002)
    return True


def child_env(cache: str) -> dict[str, str]:
    env = {**os.environ, "NUMBA_CACHE_DIR": cache}
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(REPO), env.get("PYTHONPATH")) if p)
    return env


def warmup_run(part: str, cache: str) -> dict:
    """One fresh process running the `part` warm-up with NUMBA_CACHE_DIR=cache."""
    out = subprocess.run(
        [sys.executable, "-c", _CHILD, part],
        env=child_env(cache),
        capture_output=True,
        text=True,
        check=True,
        cwd=tempfile.gettempdir(),
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def write_map(folder: Path, size: int) -> tuple[str, tuple[float, float], tuple[float, float]]:
    """A size x size map_server map (0.1 m cells, origin 0): a wall across the middle with
    a gap at its right end. Returns (yaml path, start, goal) in metres."""
    import numpy as np
    import yaml
    from PIL import Image

    occ = np.zeros((size, size), dtype=bool)  # row 0 = the bottom row (y = 0)
    occ[size // 2, : size - size // 6] = True
    gray = np.where(occ, 0, 254).astype(np.uint8)
    Image.fromarray(np.flipud(gray), mode="L").save(folder / "cold_start.pgm")
    doc = {
        "image": "cold_start.pgm",
        "resolution": 0.1,
        "origin": [0.0, 0.0, 0.0],
        "negate": 0,
        "occupied_thresh": 0.65,
        "free_thresh": 0.196,
    }
    (folder / "cold_start.yaml").write_text(yaml.safe_dump(doc))
    near, far = 0.1 * 5.5, 0.1 * (size - 4.5)
    return str(folder / "cold_start.yaml"), (near, near), (near, far)


def node_run(
    probe: Probe,
    cache: str,
    map_yaml: str,
    start: tuple[float, float],
    goal: tuple[float, float],
    timeout: float,
    env: dict[str, str] | None = None,
) -> dict:
    """Start the planner with NUMBA_CACHE_DIR=cache (`env` instead, if given); seconds
    from its start to: its first log line (endpoints up), the make_plan service
    discovered, the `ready:` line, the first make_plan Success. Also the planner's CPU
    seconds (until it is stopped) and the latencies of parameter reads sent while it
    was not ready yet."""
    from nav_msgs.srv import GetPlan

    from ehaco_lab.testing.dds import PlannerProcess, planner_command, pose

    req = GetPlan.Request(start=pose(*start), goal=pose(*goal), tolerance=0.0)
    marks: dict = {"param_s": []}
    cpu0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.monotonic()
    proc = PlannerProcess(
        planner_command() + ["--ros-args", "-p", f"map_yaml:={map_yaml}"],
        env=env if env is not None else child_env(cache),
    )

    def watch(needle: str, key: str) -> None:
        try:
            marks[key + "_line"] = proc.wait_line(needle, timeout)
            marks[key] = time.monotonic() - t0
        except AssertionError:
            pass

    watchers = [
        threading.Thread(target=watch, args=a, daemon=True)
        for a in (
            ("loading the numba kernels", "up"),
            ("ready:", "ready"),
            ("specialisations compiled", "kernels"),
        )
    ]
    for w in watchers:
        w.start()

    def read_parameters() -> None:
        """The executor serves while the kernels compile: time parameter reads."""
        while "ready" not in marks and "success" not in marks and len(marks["param_s"]) < 40:
            t = time.monotonic()
            probe.get("ants")
            if "ready" not in marks:
                marks["param_s"].append(time.monotonic() - t)
            time.sleep(0.25)

    try:
        if not wait_service(probe.make_plan, t0 + timeout):
            raise RuntimeError(f"no make_plan service within {timeout} s:\n{proc.output()}")
        marks["service"] = time.monotonic() - t0
        reader = threading.Thread(target=read_parameters, daemon=True)
        reader.start()
        deadline = t0 + timeout
        while "success" not in marks and time.monotonic() < deadline:
            fut = probe.make_plan.call_async(req)
            while not fut.done() and time.monotonic() < deadline:
                time.sleep(0.002)
            if fut.done() and fut.result().plan.poses:
                marks["success"] = time.monotonic() - t0
            elif fut.done():
                time.sleep(0.1)  # answered without a path (not planned yet): ask again
        for w in (*watchers, reader):
            w.join(5)
    finally:
        proc.stop()
    cpu1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    marks["cpu_s"] = cpu1.ru_utime + cpu1.ru_stime - cpu0.ru_utime - cpu0.ru_stime
    status = next((o for o in list(probe.readiness) if o.t >= t0), None)
    if status is not None:  # the first readiness status this client got
        marks["status"] = (status.t - t0, {0: "OK", 1: "WARN"}.get(status.level, status.level))
    wait_gone(probe)
    if "success" not in marks:
        raise RuntimeError(f"no make_plan Success within {timeout} s:\n{proc.output()}")
    return marks


def wait_gone(probe: Probe) -> None:
    """Until the last server's make_plan is out of the client's graph (10 s at most), so
    that the next run does not find it."""
    gone = time.monotonic() + 10
    while probe.make_plan.service_is_ready() and time.monotonic() < gone:
        time.sleep(0.05)


def bare_run(probe: Probe, env: dict[str, str], timeout: float) -> dict:
    """The reference: `BARE_SERVER` in a fresh process with `env`, timed as `node_run`
    times the planner (endpoints up, service discovered, the first answer)."""
    from nav_msgs.srv import GetPlan

    from ehaco_lab.testing.dds import PlannerProcess, pose

    marks: dict = {}
    t0 = time.monotonic()
    proc = PlannerProcess([sys.executable, "-c", BARE_SERVER], env=env)

    def watch() -> None:
        try:
            proc.wait_line("bare server up", timeout)
            marks["up"] = time.monotonic() - t0
        except AssertionError:
            pass

    watcher = threading.Thread(target=watch, daemon=True)
    watcher.start()
    try:
        if not wait_service(probe.make_plan, t0 + timeout):
            raise RuntimeError(f"no bare make_plan service within {timeout} s:\n{proc.output()}")
        marks["service"] = time.monotonic() - t0
        fut = probe.make_plan.call_async(GetPlan.Request(start=pose(0, 0), goal=pose(1, 1)))
        while not fut.done() and time.monotonic() < t0 + timeout:
            time.sleep(0.002)
        if fut.done():
            marks["success"] = time.monotonic() - t0
        watcher.join(timeout)
    finally:
        proc.stop()
    wait_gone(probe)
    return marks


def kernels_run(root: Path = REPO) -> dict:
    """`_KERNELS_CHILD` in a fresh process with an empty cache, importing `ehaco_ros`
    from `root`: its JSON (the warm-up's summary, a row per compile, its CPU seconds)."""
    cache = tempfile.mkdtemp(prefix="ehaco-numba-cold-")
    env = child_env(cache)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(root), env["PYTHONPATH"]) if p)
    try:
        out = subprocess.run(
            [sys.executable, "-c", _KERNELS_CHILD],
            env=env,
            capture_output=True,
            text=True,
            check=True,
            cwd=tempfile.gettempdir(),
        )
    finally:
        shutil.rmtree(cache, ignore_errors=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def print_compare(other: Path, repeats: int, top: int = 30) -> None:
    """The `kernels` part with `--against`: this checkout (A) and `other` (B) in turns,
    back to back; the mean own CPU seconds per kernel (every specialisation of a kernel
    summed) of A and B, and B - A, largest first."""
    runs: dict[str, list[dict]] = {"A": [], "B": []}
    print(f"\ncompile A/B, the node's warm-up with an empty cache: A = {REPO}, B = {other}")
    for i in range(repeats):
        for key, root in (("A", REPO), ("B", other)):
            got = kernels_run(root)
            runs[key].append(got)
            n = sum(1 for r in got["rows"] if r["kernel"].startswith("ehaco_ros."))
            print(
                f"  run {i + 1} {key}: warm-up CPU {got['cpu_s']:6.2f} s, {n} of the "
                f"package's specialisations; load average {os.getloadavg()[0]:.2f}"
            )
    mean: dict[str, dict[str, float]] = {"A": {}, "B": {}}
    for key, got_runs in runs.items():
        for got in got_runs:
            for r in got["rows"]:
                name = r["kernel"].removeprefix("ehaco_ros.core.")
                mean[key][name] = mean[key].get(name, 0.0) + r["own_s"] / repeats
    names = sorted(set(mean["A"]) | set(mean["B"]), key=lambda k: -mean["A"].get(k, 0.0))
    total = {k: sum(v.values()) for k, v in mean.items()}
    print(
        f"  own CPU s per kernel, mean of {repeats}: all compiles A {total['A']:.2f}, "
        f"B {total['B']:.2f}, B - A {total['B'] - total['A']:+.2f}"
    )
    for name in names[:top]:
        a, b = mean["A"].get(name, 0.0), mean["B"].get(name, 0.0)
        print(f"  {a:6.2f} {b:6.2f} {b - a:+6.2f}  {name}")


def print_kernels(width: int = 150) -> None:
    """The `kernels` part: every specialisation a cache miss of the node's warm-up
    compiles, own seconds first (see _KERNELS_CHILD)."""
    got = kernels_run()
    rows = sorted(got["rows"], key=lambda r: -r["own_s"])
    ours = [r for r in rows if r["kernel"].startswith("ehaco_ros.")]
    print(f"\nthe node's warm-up with an empty cache, fresh process: {got['summary']}")
    print(
        f"  {len(rows)} compiles: {len(ours)} of the package's kernels "
        f"({sum(r['own_s'] for r in ours):.2f} s own), {len(rows) - len(ours)} of numba's "
        f"own overloads ({sum(r['own_s'] for r in rows) - sum(r['own_s'] for r in ours):.2f}"
        f" s), {sum(r['llvm_s'] for r in rows):.2f} s of all in LLVM; CPU s own, of it in "
        "LLVM, CPU s total (callees compiled inside included), kernel, argument types"
    )
    for r in rows:
        name = r["kernel"].removeprefix("ehaco_ros.core.")
        own = f"{r['own_s']:6.2f} {r['llvm_s']:6.2f} {r['total_s']:6.2f}"
        print(f"  {own}  {name} {r['args']}"[:width])


def print_warmup(part: str, rows: list[tuple[str, dict]]) -> None:
    what = {
        "warmup": "the node's warm-up (ehaco_ros.warmup.warm, node defaults)",
        "all": "every kernel (core.warm + field.warm + smoothing.warm)",
    }
    print(f"\n{what[part]}, fresh process per run")
    for kind, r in rows:
        counts = ""
        if kind == "cold":
            counts = (
                f", {r['specialisations']} specialisations (walk {r['walk']}, "
                f"run_iterations {r['run_iterations']})"
            )
        print(
            f"  {kind}: wall {r['wall_s']:6.2f} s, CPU {r['cpu_s']:6.2f} s "
            f"(this process {r['own_cpu_s']:5.2f} s){counts}"
        )
    cold = statistics.median(r["wall_s"] for k, r in rows if k == "cold")
    warm = statistics.median(r["wall_s"] for k, r in rows if k == "warm")
    print(f"  median: cold {cold:.2f} s, warm (reference) {warm:.2f} s, {cold / warm:.0f}x")


def run_node_part(repeats: int, size: int, timeout: float, installed: bool = False) -> None:
    import rclpy

    from ehaco_lab.testing.dds import Probe, isolate_dds

    isolate_dds(int(os.environ["ROS_DOMAIN_ID"]) if os.environ.get("ROS_DOMAIN_ID") else None)
    rclpy.init()
    folder = Path(tempfile.mkdtemp(prefix="ehaco-cold-start-map-"))
    probe = Probe()
    rows = []
    env = dict(os.environ)  # `installed`: the cache wherever numba finds it for the install
    try:
        map_yaml, start, goal = write_map(folder, size)
        for _ in range(repeats):
            rows.append(("bare", bare_run(probe, env, timeout)))  # the same run's reference
            if installed:  # the install's own cache, filled by its build or setup
                rows.append(("installed", node_run(probe, "", map_yaml, start, goal, timeout, env)))
                continue
            cache = tempfile.mkdtemp(prefix="ehaco-numba-cold-")
            args = (probe, cache, map_yaml, start, goal, timeout)
            try:
                rows.append(("cold", node_run(*args)))
                rows.append(("warm", node_run(*args)))  # the cache the cold run filled
            finally:
                shutil.rmtree(cache, ignore_errors=True)
    finally:
        probe.close()
        rclpy.try_shutdown()
        shutil.rmtree(folder, ignore_errors=True)
    print(
        f"\nstart of the installed planner to the first make_plan Success ({size} x {size} "
        "map via map_yaml, the call sent as soon as the service is discovered)"
    )
    nan = float("nan")
    for kind, m in rows:
        lag = m["service"] - m.get("up", nan)
        if kind == "bare":
            print(
                f"  bare rclpy server (reference): endpoints up {m.get('up', nan):5.2f} s, "
                f"service discovered {m['service']:5.2f} s (lag {lag:5.2f} s), first answer "
                f"{m.get('success', nan):5.2f} s"
            )
            continue
        line = m.get("kernels_line", "")
        said = line[line.find("ready in") :] if "ready in" in line else "(no warm-up line)"
        lat = m["param_s"]
        reads = (
            f"{len(lat)} parameter reads meanwhile, median {statistics.median(lat) * 1e3:.0f} "
            f"ms, max {max(lat) * 1e3:.0f} ms"
            if lat
            else "no parameter read before ready"
        )
        seen = "no readiness status seen"
        if "status" in m:
            seen = f"first readiness status seen {m['status'][0]:5.2f} s ({m['status'][1]})"
        print(
            f"  {kind}: endpoints up {m.get('up', nan):5.2f} s, service "
            f"discovered {m['service']:5.2f} s (lag {lag:5.2f} s), {seen}, ready "
            f"{m.get('ready', nan):5.2f} s, first Success {m['success']:5.2f} s; planner CPU "
            f"{m['cpu_s']:5.2f} s; {reads}\n"
            f"        node: {said}"
        )
    for kind in ("bare", "installed") if installed else ("bare", "cold", "warm"):
        lags = [m["service"] - m["up"] for k, m in rows if k == kind and "up" in m]
        if lags:
            print(
                f"  {kind}: lag from endpoints up to service discovered, median "
                f"{statistics.median(lags):.2f} s, max {max(lags):.2f} s"
            )
    for kind in ("installed",) if installed else ("cold", "warm"):
        med = statistics.median(m["success"] for k, m in rows if k == kind)
        verdict = "PASS" if med <= TARGETS[kind] else "MISS"
        ref = " (the same-run reference)" if kind == "warm" else ""
        print(
            f"  median {kind}: first Success {med:.2f} s, target <= {TARGETS[kind]:g} s: "
            f"{verdict}{ref}"
        )


# the planner's entry point, run with the `ehaco_ros` that PYTHONPATH puts first
NODE_MAIN = "import sys; from ehaco_ros.ros.node import main; sys.exit(main())"
CHUNK_READY = "the chunk driver of small maps ready"


def stop_run(root: Path, after: float, timeout: float) -> dict:
    """One start of the node from `root` with an empty cache, SIGINT `after` s after its
    `ready:` line: its exit status, the stop's seconds, whether the chunk driver was
    still compiling when the signal went, and the node's last line."""
    from ehaco_lab.testing.dds import PlannerProcess

    cache = tempfile.mkdtemp(prefix="ehaco-numba-cold-")
    env = child_env(cache)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(root), env["PYTHONPATH"]) if p)
    # -P: no current folder on sys.path, whose ehaco_ros would come before `root`'s
    node = PlannerProcess([sys.executable, "-P", "-c", NODE_MAIN], env)
    try:
        node.wait_line("ready:", timeout)
        time.sleep(after)
        compiling = CHUNK_READY not in node.output()
        t0 = time.perf_counter()
        rc = node.stop()
        seconds = time.perf_counter() - t0
    finally:
        node.stop()
        shutil.rmtree(cache, ignore_errors=True)
    lines = node.output().strip().splitlines()
    return {"rc": rc, "s": seconds, "compiling": compiling, "last": lines[-1] if lines else ""}


def run_stop_part(repeats: int, after: float, timeout: float, other: Path | None) -> None:
    """The `stop` part: `repeats` stops of this checkout's node (A), and of `other`'s (B)
    in turns with it if given."""
    from ehaco_lab.testing.dds import isolate_dds

    isolate_dds(int(os.environ["ROS_DOMAIN_ID"]) if os.environ.get("ROS_DOMAIN_ID") else None)
    roots = {"A": REPO} if other is None else {"A": REPO, "B": other.resolve()}
    names = ", ".join(f"{k} = {v}" for k, v in roots.items())
    print(f"\nSIGINT {after:g} s after ready, empty cache: {names}")
    runs: dict[str, list[dict]] = {k: [] for k in roots}
    for i in range(repeats):
        for key, root in roots.items():
            r = stop_run(root, after, timeout)
            runs[key].append(r)
            when = "the chunk driver compiling" if r["compiling"] else "the chunk driver ready"
            last = "" if r["rc"] == 0 else f"; last line: {r['last'][:160]}"
            print(f"  run {i + 1} {key}: exit {r['rc']}, stop {r['s']:.2f} s ({when}){last}")
    for key, got in runs.items():
        ok = sum(1 for r in got if r["rc"] == 0)
        during = sum(1 for r in got if r["compiling"])
        print(f"  {key}: {ok} of {len(got)} exited 0 ({during} stopped while compiling)")


def run_build_part(repeats: int) -> None:
    """`colcon build` of the package, without and with the install step's warm-up."""
    from ehaco_lab.testing.colcon import build_env, build_workspace

    print("\ncolcon build --merge-install of the package into a new temporary workspace")
    for label, env in (
        (
            "without the warm-up (EHACO_WARMUP_ON_INSTALL=0)",
            build_env(EHACO_WARMUP_ON_INSTALL="0"),
        ),
        ("with the install step's warm-up, empty cache", build_env()),
    ):
        times = []
        for _ in range(repeats):
            ws = Path(tempfile.mkdtemp(prefix="ehaco-colcon-"))
            try:
                r, seconds = build_workspace(ws, env)
                times.append(
                    f"{seconds:.1f} s" if r.returncode == 0 else f"failed ({r.returncode})"
                )
            finally:
                shutil.rmtree(ws, ignore_errors=True)
        load = os.getloadavg()[0]
        print(f"  {label}: {' / '.join(times)} (load average {load:.2f})")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument(
        "--parts",
        nargs="+",
        choices=PARTS,
        default=[p for p in PARTS if p not in ("installed", "kernels", "build", "stop")],
    )
    ap.add_argument("--size", type=int, default=60, help="side of the node's map in cells")
    ap.add_argument("--timeout", type=float, default=300.0, help="safety net per node run, s")
    ap.add_argument(
        "--against",
        type=Path,
        help="`kernels`, `stop` parts: compare with the ehaco_ros package under this folder",
    )
    ap.add_argument(
        "--stop-after", type=float, default=1.0, help="`stop` part: s from ready to SIGINT"
    )
    args = ap.parse_args(argv)
    ticks0, own0 = cpu_ticks(), own_cpu_s()
    print(
        f"cold start, {os.cpu_count()} CPUs, load average at start "
        + " ".join(f"{x:.2f}" for x in os.getloadavg())
    )
    if "node" in args.parts:
        run_node_part(args.repeats, args.size, args.timeout)
    if "installed" in args.parts:
        run_node_part(args.repeats, args.size, args.timeout, installed=True)
    for part in ("warmup", "all"):
        if part not in args.parts:
            continue
        rows = []
        warm_dir = tempfile.mkdtemp(prefix="ehaco-numba-warm-")
        try:
            for _ in range(args.repeats):
                cold_dir = tempfile.mkdtemp(prefix="ehaco-numba-cold-")
                try:
                    rows.append(("cold", warmup_run(part, cold_dir)))
                finally:
                    shutil.rmtree(cold_dir, ignore_errors=True)
            warmup_run(part, warm_dir)  # fills the warm cache; not counted
            rows += [("warm", warmup_run(part, warm_dir)) for _ in range(args.repeats)]
        finally:
            shutil.rmtree(warm_dir, ignore_errors=True)
        print_warmup(part, rows)
    if "build" in args.parts:
        run_build_part(args.repeats)
    if "stop" in args.parts:
        run_stop_part(args.repeats, args.stop_after, args.timeout, args.against)
    if "kernels" in args.parts:
        if args.against is not None:
            print_compare(args.against.resolve(), args.repeats)
        else:
            print_kernels()
    ticks1, own1 = cpu_ticks(), own_cpu_s()
    other = "n/a"
    if ticks0 and ticks1 and ticks1[1] > ticks0[1]:
        busy = ticks1[0] - ticks0[0] - (own1 - own0)
        other = f"{max(0.0, busy / (ticks1[1] - ticks0[1])):.0%}"
    print(
        f"\nload average at end {' '.join(f'{x:.2f}' for x in os.getloadavg())}; other "
        f"processes kept {other} of the CPUs busy during the run (0% = quiet machine)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
