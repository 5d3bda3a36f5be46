"""Launch-free harness for the planner node: a real subprocess, real DDS on loopback.

Shared by the ROS tests (test/ros/) and the node benchmarks (benchmarks/node_latency.py,
load.py, soak.py). Importing this module changes no environment variable:

* `isolate_dds()` gives the process its own ROS_DOMAIN_ID (1..200, from the pid;
  EHACO_TEST_DOMAIN_ID or an explicit id overrides) and
  ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST, so concurrent runs do not see each
  other. Call it before rclpy.init (test/ros/conftest.py does; the benchmarks do
  in main()); the planner subprocess inherits the environment.
* The node under test is the `planner` console script next to the running
  Python (the file `pip install` generates; colcon installs the same entry
  point as lib/ehaco_ros/planner for `ros2 run`). Override with
  EHACO_PLANNER=/path/to/executable (shell words allowed).
* `Probe` is the client's own rclpy node: it publishes map / start / goal,
  records everything the planner publishes, and calls its services.
* `GridMap` builds OccupancyGrid messages independently of the node's converter;
  `map_queries` draws start / goal pairs on a map_server map as the node loads it.
"""

from __future__ import annotations

import math
import os
import shlex
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped
from nav_msgs.msg import OccupancyGrid
from nav_msgs.msg import Path as PathMsg
from nav_msgs.srv import GetPlan
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import GetParameters, SetParameters
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message

REPO = Path(__file__).resolve().parents[3]  # the checkout (an editable install)
# safety net: a start with a cold numba cache (a fresh install) compiles the kernels of
# its configuration, some 20 s on this project's 2-core machine (benchmarks/cold_start.py)
READY_TIMEOUT = 300.0
WAIT = 30.0  # generous safety net for one message to arrive

LATCHED = QoSProfile(
    depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
)


def isolate_dds(domain_id: int | None = None) -> int:
    """Put this process (and the planners it starts) on a private DDS domain, localhost only.

    The domain is `domain_id`, else $EHACO_TEST_DOMAIN_ID, else 1 + pid % 200. Forced, not
    a default: a developer's own ROS_DOMAIN_ID may be a live robot network. Must run before
    rclpy.init (the middleware reads the environment then); returns the domain id.
    """
    if rclpy.ok():
        raise RuntimeError("isolate_dds() must be called before rclpy.init()")
    if domain_id is None:
        domain_id = int(os.environ.get("EHACO_TEST_DOMAIN_ID", str(1 + os.getpid() % 200)))
    os.environ["ROS_DOMAIN_ID"] = str(domain_id)
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    return domain_id


def planner_command() -> list[str]:
    """The executable under test: $EHACO_PLANNER, else the console script of this Python."""
    override = os.environ.get("EHACO_PLANNER")
    if override:
        return shlex.split(override)
    exe = Path(sys.executable).parent / "planner"
    if not exe.exists():
        raise FileNotFoundError(
            f"{exe} not found: install the package (pip install -e .) or set EHACO_PLANNER"
        )
    return [str(exe)]


# --- the planner subprocess ---------------------------------------------------------


class PlannerProcess:
    """The planner as a subprocess; its output lines are collected (rclpy logs to stderr)."""

    def __init__(self, cmd: list[str], env: dict[str, str] | None = None) -> None:
        self.cmd = cmd
        self.lines: list[str] = []
        self._cv = threading.Condition()
        self.proc = subprocess.Popen(
            cmd,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            env=env or dict(os.environ),
            cwd=str(REPO),
        )
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        for line in self.proc.stdout:
            with self._cv:
                self.lines.append(line.rstrip("\n"))
                self._cv.notify_all()
        with self._cv:
            self._cv.notify_all()

    def output(self) -> str:
        with self._cv:
            return "\n".join(self.lines)

    def wait_line(self, needle: str, timeout: float, start: int = 0) -> str:
        """The first line from `start` on that holds `needle`, waiting for it."""

        def found():
            return next((line for line in self.lines[start:] if needle in line), None)

        return self._wait_for(found, timeout, f"no line with {needle!r}")

    def wait_count(self, needle: str, count: int, timeout: float, start: int = 0) -> int:
        """Wait until `count` lines from `start` on hold `needle`; returns how many do."""

        def found():
            seen = sum(needle in line for line in self.lines[start:])
            return seen if seen >= count else None

        return self._wait_for(found, timeout, f"fewer than {count} lines with {needle!r}")

    def _wait_for(self, found, timeout: float, what: str):
        """Wait until `found()` (called with the lines' lock held) is not None and return
        it; AssertionError saying `what`, with the output, after `timeout` seconds or
        once the process has exited and all its output is read."""
        deadline = time.monotonic() + timeout
        with self._cv:
            while True:
                got = found()
                if got is not None:
                    return got
                left = deadline - time.monotonic()
                if left <= 0 or (self.proc.poll() is not None and not self._reader.is_alive()):
                    raise AssertionError(
                        f"{what} from {self.cmd} "
                        f"(exit code {self.proc.poll()}); output:\n{self.output_unlocked()}"
                    )
                self._cv.wait(min(left, 0.5))

    def output_unlocked(self) -> str:
        return "\n".join(self.lines[-60:])

    def alive(self) -> bool:
        return self.proc.poll() is None

    def stop(self, timeout: float = 15.0) -> int:
        """SIGINT (as Ctrl-C / ros2 launch do), then SIGKILL; returns the exit code."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(timeout)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(5)
        self._reader.join(5)
        return self.proc.returncode


def start_planner(*ros_args: str, cmd: list[str] | None = None, env=None) -> PlannerProcess:
    """Start the planner with `--ros-args *ros_args` and wait for its "ready" line."""
    args = (cmd or planner_command()) + (["--ros-args", *ros_args] if ros_args else [])
    p = PlannerProcess(args, env)
    try:
        p.wait_line("ready:", READY_TIMEOUT)
    except BaseException:
        p.stop()
        raise
    return p


# --- the probe node -----------------------------------------------------------------


@dataclass
class Stamped:
    t: float  # time.monotonic() when the message arrived
    msg: object


class RawPath:
    """A `plan` message as it arrived, deserialised on first use: a Python client spends
    ~50 us a pose on it, a quarter of a second for a long path on a large map, and
    while its executor does that the outcome behind it waits (the client's time would
    be read as the node's)."""

    __slots__ = ("t", "_raw", "_msg")

    def __init__(self, t: float, raw: bytes) -> None:
        self.t, self._raw, self._msg = t, raw, None

    @property
    def msg(self) -> PathMsg:
        if self._msg is None:
            self._msg = deserialize_message(self._raw, PathMsg)
            self._raw = b""
        return self._msg


@dataclass
class Outcome:
    """One DiagnosticStatus from the planner, flattened."""

    t: float
    level: int
    message: str
    values: dict[str, str] = field(default_factory=dict)

    @property
    def outcome(self) -> str:
        return self.values.get("outcome", "")

    def num(self, key: str) -> float:
        return float(self.values[key])


class Probe:
    """The client's node: publishers, recorders and service clients around one planner."""

    def __init__(
        self,
        planner_name: str = "ehaco_planner",
        namespace: str = "",
        plan_topic: str = "plan",
        pheromone: bool = True,
    ) -> None:
        """A client of the planner `planner_name` in `namespace` (its topics and services
        relative to it), the paths taken from `plan_topic` (a remapped `plan`).
        `pheromone` False: no pheromone_map subscription (the node then builds none)."""
        self.node = Node(f"ehaco_test_probe_{os.getpid()}_{id(self) % 10000}", namespace=namespace)
        n = self.node
        self._cv = threading.Condition()
        self.paths: list[RawPath] = []
        self.pheromone: list[Stamped] = []
        self.maps: list[Stamped] = []
        self.outcomes: list[Outcome] = []
        self.readiness: list[Outcome] = []  # the node's readiness statuses
        self.map_pub = n.create_publisher(OccupancyGrid, "map", LATCHED)
        self.goal_pub = n.create_publisher(PoseStamped, "goal_pose", 10)
        self.start_pub = n.create_publisher(PoseWithCovarianceStamped, "initialpose", 10)
        self.plan_sub = n.create_subscription(PathMsg, plan_topic, self._rec_raw_path, 10, raw=True)
        self.pher_sub = None
        if pheromone:
            self.pher_sub = n.create_subscription(
                OccupancyGrid, "pheromone_map", self._rec(self.pheromone), LATCHED
            )
        self.map_sub = n.create_subscription(OccupancyGrid, "map", self._rec(self.maps), LATCHED)
        self.diag_sub = n.create_subscription(DiagnosticArray, "/diagnostics", self._on_diag, 50)
        # A deep response queue: with the default (keep last 10), a burst of more than 10
        # calls in flight loses responses whenever this probe's spin thread falls behind,
        # and their futures never complete.
        deep = QoSProfile(
            depth=100, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE
        )
        self.make_plan = n.create_client(GetPlan, "make_plan", qos_profile=deep)
        node_path = f"{namespace.rstrip('/')}/{planner_name}"
        self.set_params = n.create_client(SetParameters, f"{node_path}/set_parameters")
        self.get_params = n.create_client(GetParameters, f"{node_path}/get_parameters")
        self.executor = SingleThreadedExecutor()
        self.executor.add_node(n)
        self._spin = threading.Thread(target=self.executor.spin, daemon=True)
        self._spin.start()

    def _rec_raw_path(self, raw: bytes) -> None:
        with self._cv:
            self.paths.append(RawPath(time.monotonic(), raw))
            self._cv.notify_all()

    def _rec(self, store: list) -> Callable:
        def cb(msg) -> None:
            with self._cv:
                store.append(Stamped(time.monotonic(), msg))
                self._cv.notify_all()

        return cb

    def _on_diag(self, msg: DiagnosticArray) -> None:
        with self._cv:
            for st in msg.status:
                # the node's readiness status (docs/NODE.md) is not a planning outcome
                ready = st.name.endswith(": readiness")
                if st.hardware_id != "ehaco_ros" and not ready:
                    continue
                values = {kv.key: kv.value for kv in st.values}
                level = st.level[0] if isinstance(st.level, bytes) else int(st.level)
                got = Outcome(time.monotonic(), level, st.message, values)
                (self.readiness if ready else self.outcomes).append(got)
            self._cv.notify_all()

    def close(self) -> None:
        self.executor.shutdown(timeout_sec=2)
        # shutdown() can return while spin() is still inside its wait. destroy_node() then
        # leaves the node's destruction to the spin thread, which (holding the GIL) can tear
        # down the DDS participant and hang in Fast DDS for good. So the spin thread must be
        # gone first.
        self._spin.join(10)
        self.node.destroy_node()

    # --- waiting ---------------------------------------------------------------------

    def wait(self, pred: Callable[[], object], timeout: float = WAIT, what="") -> object:
        """Wait until pred() (evaluated under the recorder lock) is truthy; return it.

        `what` (a string, or a callable giving one at timeout) names it in the error.
        """
        deadline = time.monotonic() + timeout
        with self._cv:
            while True:
                v = pred()
                if v:
                    return v
                left = deadline - time.monotonic()
                if left <= 0:
                    if callable(what):
                        what = what()
                    raise AssertionError(f"timed out after {timeout} s waiting for {what or pred}")
                self._cv.wait(min(left, 0.2))

    def wait_outcome(self, since: float, timeout: float = WAIT, **match: str) -> Outcome:
        """The first outcome after `since` whose values match every key=value given."""

        def find():
            for o in self.outcomes:
                if o.t >= since and all(o.values.get(k) == v for k, v in match.items()):
                    return o
            return None

        return self.wait(find, timeout, lambda: f"{match}; got {self.outcomes_since(since)}")

    def outcomes_since(self, since: float) -> list[tuple[str, str]]:
        return [(o.outcome, o.message) for o in self.outcomes if o.t >= since]

    def paths_since(self, since: float) -> list[PathMsg]:
        with self._cv:
            return [s.msg for s in self.paths if s.t >= since]

    def wait_matched(self, timeout: float = WAIT) -> None:
        """Wait until discovery has matched the planner with every endpoint of the probe."""
        endpoints = [self.map_pub, self.goal_pub, self.start_pub]
        subs = [s for s in (self.plan_sub, self.pher_sub, self.diag_sub) if s is not None]
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if all(p.get_subscription_count() > 0 for p in endpoints) and all(
                s.get_publisher_count() > 0 for s in subs
            ):
                if self.make_plan.wait_for_service(0.1) and self.set_params.wait_for_service(0.1):
                    return
            time.sleep(0.05)
        raise AssertionError("the planner's topics/services were not discovered")

    # --- actions --------------------------------------------------------------------

    def publish_map(self, msg: OccupancyGrid) -> float:
        t = time.monotonic()
        self.map_pub.publish(msg)
        return t

    def publish_start(self, x: float, y: float, yaw: float = 0.0, frame: str = "map") -> float:
        m = PoseWithCovarianceStamped()
        m.header.frame_id = frame
        m.pose.pose = pose(x, y, yaw).pose
        t = time.monotonic()
        self.start_pub.publish(m)
        return t

    def publish_goal(self, x: float, y: float, yaw: float = 0.0, frame: str = "map") -> float:
        t = time.monotonic()
        self.goal_pub.publish(pose(x, y, yaw, frame))
        return t

    def call(self, client, request, timeout: float = WAIT):
        if not client.wait_for_service(timeout):
            raise AssertionError(f"service {client.srv_name} not available")
        fut = client.call_async(request)
        done = threading.Event()
        fut.add_done_callback(lambda _f: done.set())
        if not done.wait(timeout):
            raise AssertionError(f"service {client.srv_name} did not answer in {timeout} s")
        return fut.result()

    def plan_service(self, goal: PoseStamped, start: PoseStamped | None = None, tol=0.0):
        req = GetPlan.Request()
        req.goal = goal
        if start is not None:
            req.start = start
        req.tolerance = float(tol)
        return self.call(self.make_plan, req).plan

    def set(self, **values) -> list:
        """Set planner parameters; returns the SetParametersResult list."""
        req = SetParameters.Request()
        for k, v in values.items():
            req.parameters.append(Parameter(name=k, value=param_value(v)))
        return self.call(self.set_params, req).results

    def set_ok(self, **values) -> None:
        results = self.set(**values)
        bad = [r.reason for r in results if not r.successful]
        assert not bad, f"setting {values} refused: {bad}"

    def get(self, *names: str) -> dict:
        req = GetParameters.Request(names=list(names))
        vals = self.call(self.get_params, req).values
        return {n: from_param_value(v) for n, v in zip(names, vals, strict=True)}


def param_value(v) -> ParameterValue:
    if isinstance(v, bool):
        return ParameterValue(type=ParameterType.PARAMETER_BOOL, bool_value=v)
    if isinstance(v, int):
        return ParameterValue(type=ParameterType.PARAMETER_INTEGER, integer_value=v)
    if isinstance(v, float):
        return ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=v)
    return ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=str(v))


def from_param_value(v: ParameterValue):
    return {
        ParameterType.PARAMETER_BOOL: v.bool_value,
        ParameterType.PARAMETER_INTEGER: v.integer_value,
        ParameterType.PARAMETER_DOUBLE: v.double_value,
        ParameterType.PARAMETER_STRING: v.string_value,
    }.get(v.type)


def pose(x: float, y: float, yaw: float = 0.0, frame: str = "map") -> PoseStamped:
    p = PoseStamped()
    p.header.frame_id = frame
    p.pose.position.x = float(x)
    p.pose.position.y = float(y)
    p.pose.orientation.z = math.sin(yaw / 2)
    p.pose.orientation.w = math.cos(yaw / 2)
    return p


# --- maps (built independently of the node's converter) -----------------------------


@dataclass
class GridMap:
    """values: int8 (H, W), row 0 = first row of OccupancyGrid.data (y = origin.y)."""

    values: np.ndarray
    resolution: float = 0.1
    origin: tuple[float, float, float] = (-2.0, -1.0, 0.0)
    frame: str = "map"

    def msg(self) -> OccupancyGrid:
        m = OccupancyGrid()
        m.header.frame_id = self.frame
        h, w = self.values.shape
        m.info.width, m.info.height = w, h
        m.info.resolution = self.resolution
        m.info.origin.position.x, m.info.origin.position.y = self.origin[0], self.origin[1]
        m.info.origin.orientation.z = math.sin(self.origin[2] / 2)
        m.info.origin.orientation.w = math.cos(self.origin[2] / 2)
        m.data = self.values.astype(np.int8).ravel().tolist()
        return m

    def world(self, row: float, col: float) -> tuple[float, float]:
        """Centre of cell (row, col) in the map frame."""
        lx, ly = (col + 0.5) * self.resolution, (row + 0.5) * self.resolution
        c, s = math.cos(self.origin[2]), math.sin(self.origin[2])
        return self.origin[0] + c * lx - s * ly, self.origin[1] + s * lx + c * ly

    def cell(self, x: float, y: float) -> tuple[int, int]:
        dx, dy = x - self.origin[0], y - self.origin[1]
        c, s = math.cos(self.origin[2]), math.sin(self.origin[2])
        lx, ly = c * dx + s * dy, -s * dx + c * dy
        return math.floor(ly / self.resolution + 1e-9), math.floor(lx / self.resolution + 1e-9)

    def free(
        self, radius_m: float = 0.0, threshold: int = 65, inflate_unknown: bool = False
    ) -> np.ndarray:
        """Free mask with a disc inflation (independent re-implementation): unknown cells
        are blocked, and inflated only with `inflate_unknown` (Nav2's convention)."""
        v = self.values
        blocked = ~((v >= 0) & (v < threshold))
        sources = blocked if inflate_unknown else blocked & (v >= 0)
        r = radius_m / self.resolution
        out = blocked.copy()
        h, w = v.shape
        for dr in range(-math.floor(r), math.floor(r) + 1):
            for dc in range(-math.floor(r), math.floor(r) + 1):
                if dr * dr + dc * dc > r * r + 1e-9:
                    continue
                src = np.zeros_like(blocked)
                src[max(0, dr) : h + min(0, dr), max(0, dc) : w + min(0, dc)] = sources[
                    max(0, -dr) : h + min(0, -dr), max(0, -dc) : w + min(0, -dc)
                ]
                out |= src
        return ~out


def yaw_of(q) -> float:
    return math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))


def paths_with_yaw(probe: Probe, yaw: float) -> list[RawPath]:
    """The paths `probe` received whose last pose carries `yaw` (radians), oldest first: a
    path's last pose has its goal's orientation, so a test that gives each goal its own
    yaw tells their paths apart."""
    out = []
    for p in list(probe.paths):
        poses = p.msg.poses
        if poses and angle_diff(yaw_of(poses[-1].pose.orientation), yaw) < 1e-6:
            out.append(p)
    return out


def angle_diff(a: float, b: float) -> float:
    return abs((a - b + math.pi) % (2 * math.pi) - math.pi)


def map_queries(
    yaml_path: str | Path,
    n: int,
    seed: int,
    robot_radius: float,
    min_dist_m: float,
    occupied_threshold: int = 65,
) -> tuple:
    """A map_server map as the node loads it, its free mask after robot_radius as the
    node's pipeline builds it (the node's other defaults), and n random (start, goal) cell
    pairs in its largest reachable region, >= min_dist_m apart.

    Returns (grid, free, pairs); the draw is seeded, so a seed gives the same pairs.
    """
    from ehaco_ros.core import reachable
    from ehaco_ros.maps import read_map_yaml
    from ehaco_ros.pipeline import MaskOptions, Pipeline

    grid = read_map_yaml(yaml_path)
    options = MaskOptions(occupied_threshold=occupied_threshold, robot_radius=robot_radius)
    _key, _raw, free = Pipeline(grid).masks(options)
    rng = np.random.default_rng(seed)
    cells = np.argwhere(free)
    # the largest reachable region: flood from a few random cells, keep the biggest
    best = None
    for i in rng.choice(len(cells), size=min(8, len(cells)), replace=False):
        r = reachable(free, tuple(cells[i]))
        if best is None or r.sum() > best.sum():
            best = r
    region = np.argwhere(best)
    out = []
    while len(out) < n:
        s, g = region[rng.integers(len(region))], region[rng.integers(len(region))]
        if math.dist(s, g) * grid.resolution >= min_dist_m:
            out.append(((int(s[0]), int(s[1])), (int(g[0]), int(g[1]))))
    return grid, free, out


def large_map_msg(h: int, w: int, resolution: float = 0.05) -> OccupancyGrid:
    """An h x w map at the origin (0, 0), free but for a wall across the middle row with a
    gap at its far end. Built fast: the data as bytes, not a Python list."""
    import array

    v = np.zeros((h, w), dtype=np.int8)
    v[h // 2, : w - w // 10] = 100
    m = OccupancyGrid()
    m.header.frame_id = "map"
    m.info.width, m.info.height, m.info.resolution = w, h, resolution
    m.info.origin.orientation.w = 1.0
    m.data = array.array("b", v.tobytes())
    return m


def large_map_world(row: int, col: int, resolution: float = 0.05) -> tuple[float, float]:
    """The centre of cell (row, col) of a `large_map_msg` map, in metres."""
    return (col + 0.5) * resolution, (row + 0.5) * resolution
