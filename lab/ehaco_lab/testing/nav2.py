"""The nav2_msgs test fixture for the planner subprocess and the test's own client.

scripts/setup.sh builds test/fixtures/nav2_msgs into `<venv>/nav2_fixture/install`
(scripts/build_nav2_fixture.sh). Nothing here changes the environment on import:

* `fixture_env()` is the environment for a planner subprocess that imports the fixture:
  its Python packages first on PYTHONPATH, its libraries first on LD_LIBRARY_PATH (the
  middleware finds a type support library by name there, at run time);
* `import_fixture()` makes this process import it, for the client side: sys.path, and
  its libraries loaded by path (the middleware then finds them by their names, which
  LD_LIBRARY_PATH, read only at a process's start, would otherwise have to give);
* `Nav2Client` calls the node's actions and is_path_valid from a `dds.Probe`'s node.
"""

from __future__ import annotations

import ctypes
import os
import sys
import sysconfig
import threading
import time
from dataclasses import dataclass
from pathlib import Path

from ehaco_lab.testing.dds import WAIT, Probe

INSTALL = Path(sys.prefix) / "nav2_fixture" / "install"


def fixture_site() -> Path:
    """The fixture's site-packages (AssertionError naming the fix if it is not built)."""
    site = INSTALL / "lib" / f"python{sysconfig.get_python_version()}" / "site-packages"
    if not (site / "nav2_msgs").is_dir():
        raise AssertionError(
            f"the nav2_msgs test fixture is not built ({site}): run scripts/setup.sh"
        )
    return site


def fixture_env(base: dict[str, str] | None = None) -> dict[str, str]:
    """A copy of `base` (default: this process's environment) in which a Python process
    imports the fixture's nav2_msgs."""
    env = dict(os.environ if base is None else base)
    _prepend(env, "PYTHONPATH", str(fixture_site()))
    _prepend(env, "LD_LIBRARY_PATH", str(INSTALL / "lib"))
    return env


def _prepend(env: dict[str, str], name: str, path: str) -> None:
    parts = [p for p in env.get(name, "").split(os.pathsep) if p and p != path]
    env[name] = os.pathsep.join([path, *parts])


def import_fixture():
    """Import the fixture's nav2_msgs in this process; returns (ComputePathToPose,
    ComputePathThroughPoses, IsPathValid)."""
    site = str(fixture_site())
    if site not in sys.path:
        sys.path.insert(0, site)
    for lib in sorted((INSTALL / "lib").glob("libnav2_msgs__*.so")):
        ctypes.CDLL(str(lib), mode=ctypes.RTLD_GLOBAL)
    from nav2_msgs.action import ComputePathThroughPoses, ComputePathToPose
    from nav2_msgs.srv import IsPathValid

    return ComputePathToPose, ComputePathThroughPoses, IsPathValid


@dataclass
class ActionOutcome:
    """How one goal ended: accepted or not, its final status and its result."""

    accepted: bool
    status: int = 0  # action_msgs/GoalStatus (4 succeeded, 5 canceled, 6 aborted)
    result: object = None
    t_sent: float = 0.0  # time.monotonic() when the goal was sent
    t_done: float = 0.0  # and when its result arrived


class Nav2Client:
    """Action and service clients on `probe`'s node (spun by the probe's executor)."""

    def __init__(self, probe: Probe) -> None:
        from rclpy.action import ActionClient

        self.to_pose_type, self.through_type, self.valid_type = import_fixture()
        n = probe.node
        self.probe = probe
        self.to_pose = ActionClient(n, self.to_pose_type, "compute_path_to_pose")
        self.through = ActionClient(n, self.through_type, "compute_path_through_poses")
        self.is_valid = n.create_client(self.valid_type, "is_path_valid")

    def wait_servers(self, timeout: float = WAIT) -> None:
        for c in (self.to_pose, self.through):
            if not c.wait_for_server(timeout):
                raise AssertionError(f"action server {c._action_name} not discovered")
        if not self.is_valid.wait_for_service(timeout):
            raise AssertionError("service is_path_valid not discovered")

    def _on_executor(self, call):
        """Run `call()` (an rclpy call returning a Future) on the probe's executor and
        return a Future of its result. rclpy's ActionClient records a request only after
        sending it, so a response taken by the executor's thread in between is dropped;
        on the executor's own (single) thread nothing can come in between."""

        async def run():
            return await call()

        return self.probe.executor.create_task(run)

    def send(self, client, goal) -> tuple[object, float]:
        """Send a goal; (its goal handle, the time it was sent). Waits for acceptance."""
        t = time.monotonic()
        fut = self._on_executor(lambda: client.send_goal_async(goal))
        _wait(fut, WAIT, "a goal response")
        return fut.result(), t

    def cancel(self, handle):
        """Request the cancel of a goal (a Future of the response)."""
        return self._on_executor(handle.cancel_goal_async)

    def result(self, handle, t_sent: float, timeout: float = WAIT) -> ActionOutcome:
        """Wait for the result of an accepted goal."""
        if not handle.accepted:
            return ActionOutcome(False, t_sent=t_sent, t_done=time.monotonic())
        fut = self._on_executor(handle.get_result_async)
        _wait(fut, timeout, "a goal's result")
        r = fut.result()
        return ActionOutcome(True, r.status, r.result, t_sent, time.monotonic())

    def to_pose_goal(self, goal, start=None, planner_id: str = ""):
        g = self.to_pose_type.Goal()
        g.goal, g.planner_id = goal, planner_id
        if start is not None:
            g.start, g.use_start = start, True
        return g

    def through_goal(self, goals: list, start=None, planner_id: str = ""):
        g = self.through_type.Goal()
        g.goals, g.planner_id = list(goals), planner_id
        if start is not None:
            g.start, g.use_start = start, True
        return g

    def plan(self, client, goal, timeout: float = WAIT) -> ActionOutcome:
        """Send a goal and, in the same coroutine on the probe's executor, ask for its
        result as soon as it is accepted (as an action client that only wants the
        result does); the outcome, timed from the goal sent to the result taken."""

        async def run():
            handle = await client.send_goal_async(goal)
            if not handle.accepted:
                return handle, None
            return handle, await handle.get_result_async()

        t = time.monotonic()
        fut = self.probe.executor.create_task(run)
        _wait(fut, timeout, "a goal's result")
        handle, r = fut.result()
        if r is None:
            return ActionOutcome(False, t_sent=t, t_done=time.monotonic())
        return ActionOutcome(True, r.status, r.result, t, time.monotonic())

    def plan_to_pose(self, goal, start=None, planner_id: str = "", timeout: float = WAIT):
        return self.plan(self.to_pose, self.to_pose_goal(goal, start, planner_id), timeout)

    def plan_through(self, goals: list, start=None, planner_id: str = "", timeout=WAIT):
        return self.plan(self.through, self.through_goal(goals, start, planner_id), timeout)

    def check_path(self, path):
        req = self.valid_type.Request()
        req.path = path
        return self.probe.call(self.is_valid, req)


def _wait(fut, timeout: float, what: str) -> None:
    done = threading.Event()
    fut.add_done_callback(lambda _f: done.set())
    if not done.wait(timeout):
        raise AssertionError(f"no {what} within {timeout} s")
