"""The warm-up's compile split over two processes: the node compiles part of a
configuration's kernels while a helper process compiles the rest into numba's on-disk
cache, and the node then loads the helper's part from there.

Why a process: numba's typing and lowering hold the GIL, so a second thread compiles
nothing in parallel; a second interpreter does. Numba looks a signature up in its disk
cache the first time a dispatcher compiles it in a process, so the node must not ask for
a helper kernel's signature before the helper has written it (`Helper.wait_for`).

Which kernels and which signatures: `record` runs the warm-up's steps once with every
kernel of `modules` swapped for its pure-Python function (milliseconds on the warm-up's
tiny map) and notes, per kernel called from Python, the numba types of its arguments
(`Dispatcher.typeof_pyval`, as a call from Python types them) and which other recorded
kernels it calls. Both processes record the same calls, so the helper needs only the
configuration and the names it compiles. A kernel that calls other recorded kernels (the
chunked form's `run_iterations`) compiles in the node once those are compiled; the
others are split by `COST_S`.

Both processes write numba's cache: `lock_cache_saves` makes numba's read-modify-write
of a kernel's cache index exclusive between them (a callee both halves compile, such
as `grow`, would otherwise race for one index file and data file number).

The helper (`python -m ehaco_ros.warmup_split`) prints one JSON line per kernel it
compiled, exits when its stdin closes (the node stopped or died: no orphan), and its
failure only costs time: every kernel it did not write compiles in the node. It needs a
core of its own (`CpuWindow`, `SPARE_CORES`): on a core shared with other processes its
half of the work takes longer than the node's and the node waits for it.
"""

from __future__ import annotations

import contextlib
import dataclasses
import fcntl
import inspect
import json
import os
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import ModuleType

import numba
import numpy as np
from numba.core import caching
from numba.core import types as nbtypes
from numba.core.dispatcher import Dispatcher

# Compile seconds per kernel of the node's default configuration, as the split compiles
# them (benchmarks/cold_start.py's "in two processes" figures, a quiet 2-core machine; a
# kernel's callees that an earlier kernel of its process compiled are not counted again,
# run_iterations loads walk_ants and settle_iteration): the split's weights. A kernel not
# listed weighs DEFAULT_COST_S; a wrong weight only unbalances the split.
COST_S = {
    "settle_iteration": 9.0,
    "walk_ants": 7.2,
    "run_iterations": 3.1,
    "_smooth_indices": 2.5,
    "geodesic_fill": 1.8,
    "_polyline_cost": 1.0,
    "bfs_steps": 0.7,
    "distance_lookup": 0.3,
    "legal_moves_into": 0.1,
}
DEFAULT_COST_S = 1.0
HELPER_START_S = 1.1  # the helper's interpreter, numpy, numba and ehaco_ros imports
HELPER_TIMEOUT_S = 600.0  # a helper still compiling then is stopped (the node compiles)


@dataclass
class Call:
    """A kernel as the warm-up calls it from Python."""

    name: str
    dispatcher: Dispatcher
    sigs: list[tuple] = field(default_factory=list)  # argument types, first call first
    calls: set[str] = field(default_factory=set)  # recorded kernels it calls

    def compile(self) -> None:
        """Compile (or load from numba's cache) every recorded signature."""
        for sig in self.sigs:
            self.dispatcher.compile(sig)

    def cached(self) -> bool:
        """Whether numba's disk cache holds every signature (read from its index, through
        numba's private cache API: the caller takes an error for "not cached")."""
        cache = self.dispatcher._cache
        index = cache._cache_file._load_index()
        codegen = self.dispatcher.targetctx.codegen()
        return all(cache._index_key(sig, codegen) in index for sig in self.sigs)


def kernels_of(modules: Iterable[ModuleType]) -> dict[int, tuple[str, Dispatcher]]:
    """The numba dispatchers defined in `modules`, by id."""
    return {
        id(d): (name, d)
        for mod in modules
        for name, d in vars(mod).items()
        if isinstance(d, Dispatcher)
    }


def _argument_types(d: Dispatcher, pysig: inspect.Signature, args: tuple, kw: dict) -> tuple:
    """The types numba compiles a Python call of `d` for: omitted defaults as Omitted."""
    bound = pysig.bind(*args, **kw)
    return tuple(
        d.typeof_pyval(bound.arguments[name])
        if name in bound.arguments
        else nbtypes.Omitted(p.default)
        for name, p in pysig.parameters.items()
    )


# Threads whose kernel calls belong to `record`'s run besides its own: the colony's
# walker pool (colony._walk_pool), on which the walker-thread form walks.
RUN_THREADS = "ehaco-walk"
# How long another thread's kernel call waits for `record` to end before it runs as
# Python too (a thread of the run that RUN_THREADS does not name: no deadlock).
OTHER_THREAD_WAIT_S = 10.0


def record(run: Callable[[], object], modules: Iterable[ModuleType]) -> dict[str, Call]:
    """Run `run` with every kernel of `modules` as its Python function, in every
    ehaco_ros module that refers to it, and return the kernels it called from Python
    (outside a kernel), in first-call order. Compiles nothing; restores the kernels
    even when `run` raises. A kernel call from another thread meanwhile (the node's map
    worker preparing a map) waits for the end (the kernels' globals are not numba's
    while `run` runs, so nothing may compile) and then runs compiled."""
    found = kernels_of(modules)
    calls: dict[str, Call] = {}
    local = threading.local()  # the walker threads call kernels too
    lock = threading.Lock()
    runner, over = threading.current_thread(), threading.Event()

    def python_mode(name: str, d: Dispatcher) -> Callable:
        py, pysig = d.py_func, inspect.signature(d.py_func)

        def call(*args: object, **kw: object) -> object:
            t = threading.current_thread()
            ours = t is runner or t.name.startswith(RUN_THREADS)
            if not ours and over.wait(OTHER_THREAD_WAIT_S):
                return d(*args, **kw)
            stack = local.__dict__.setdefault("stack", [])
            if stack:
                with lock:
                    calls[stack[0]].calls.add(name)
            else:
                sig = _argument_types(d, pysig, args, kw)
                with lock:
                    c = calls.setdefault(name, Call(name, d))
                    if sig not in c.sigs:
                        c.sigs.append(sig)
            stack.append(name)
            try:
                # unsigned arithmetic wraps in the kernels; numpy scalars warn about it
                with np.errstate(all="ignore"):
                    return py(*args, **kw)
            finally:
                stack.pop()

        return call

    swapped = {key: python_mode(*nd) for key, nd in found.items()}
    patched = []
    for modname, mod in list(sys.modules.items()):
        if not modname.startswith("ehaco_ros") or mod is None:
            continue
        space = vars(mod)
        for attr, value in list(space.items()):
            if id(value) in swapped and value is found[id(value)][1]:
                patched.append((space, attr, value))
                space[attr] = swapped[id(value)]
    try:
        run()
    finally:
        for space, attr, value in patched:
            space[attr] = value
        over.set()
    # a kernel's calls of recorded kernels (called from Python elsewhere too)
    for c in calls.values():
        c.calls &= set(calls)
        c.calls.discard(c.name)
    return calls


@dataclass
class Plan:
    """Who compiles what: `here` in order (callers after what they call), `helper` in
    order (what a caller here needs first)."""

    here: list[str]
    helper: list[str]


def split(calls: dict[str, Call], start_s: float = HELPER_START_S) -> Plan:
    """Longest first to the process that is free first (the helper starts `start_s`
    late); kernels that call recorded kernels compile here."""
    callers = [n for n, c in calls.items() if c.calls]
    needed = {m for n in callers for m in calls[n].calls}
    cost = {n: COST_S.get(n, DEFAULT_COST_S) for n in calls}
    load_here, load_helper = sum(cost[n] for n in callers), start_s
    here, helper = [], []
    for n in sorted((n for n in calls if n not in callers), key=lambda n: -cost[n]):
        if load_helper <= load_here:
            helper.append(n)
            load_helper += cost[n]
        else:
            here.append(n)
            load_here += cost[n]

    def needed_first(names: list[str]) -> list[str]:
        return [n for n in names if n in needed] + [n for n in names if n not in needed]

    here = needed_first(here)
    n_needed = sum(1 for n in here if n in needed)
    return Plan(here[:n_needed] + callers + here[n_needed:], needed_first(helper))


# --- a spare core ----------------------------------------------------------------

# The helper needs a core that this process does not use: the split gives it about half
# of the work, so on a fraction f of a core its half takes 1/f as long and the node waits
# for it. With less than this many cores idle (or running niced work, which yields to
# it) while this process records the kernels' calls, no helper starts (measured: 10-30 %
# longer than one process where other processes kept one of the two cores busy).
SPARE_CORES = 0.75
SAMPLE_S = 0.25  # the shortest window spare_cores measures (/proc/stat counts 10 ms)


def cpu_ticks() -> tuple[int, int] | None:
    """(ticks that other work cannot give up, all ticks) of all CPUs since boot from
    /proc/stat: niced work, idle and I/O wait count as free; None where unreadable."""
    try:
        with open("/proc/stat") as f:
            fields = [int(v) for v in f.readline().split()[1:9]]
    except (OSError, ValueError):
        return None
    user, nice, system, idle, iowait, irq, softirq, steal = (fields + [0] * 8)[:8]
    return user + system + irq + softirq + steal, sum(fields)


class CpuWindow:
    """What other processes left of `cores` cores from its creation to `spare()`."""

    def __init__(self, cores: int) -> None:
        self.cores = cores
        self.t0, self.own0, self.ticks0 = time.monotonic(), time.process_time(), cpu_ticks()

    def spare(self) -> float | None:
        """Cores free for a helper in the window (at least SAMPLE_S long: it waits the
        rest): `cores`, less the one this process compiles on, less what other
        processes ran; None where /proc/stat is unreadable."""
        time.sleep(max(0.0, self.t0 + SAMPLE_S - time.monotonic()))
        ticks1, own = cpu_ticks(), time.process_time() - self.own0
        wall = time.monotonic() - self.t0
        if self.ticks0 is None or ticks1 is None or wall <= 0:
            return None
        busy_s = (ticks1[0] - self.ticks0[0]) / os.sysconf("SC_CLK_TCK")
        others = max(0.0, busy_s - own) / wall
        return max(0.0, self.cores - 1 - others)


# --- numba's cache, shared by two processes ---------------------------------------

_locked = False


def lock_cache_saves() -> None:
    """Make numba's cache saves in this process exclusive (a flock on the cache
    directory) against other processes that do the same: a save reads the kernel's
    index, picks a free data file number and writes both. Idempotent."""
    global _locked
    if _locked:
        return
    save = caching.IndexDataCacheFile.save

    def locked_save(self: caching.IndexDataCacheFile, key: object, data: object) -> None:
        fd = os.open(self._cache_path, os.O_RDONLY)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX)
            save(self, key, data)
        finally:
            os.close(fd)  # releases the lock

    caching.IndexDataCacheFile.save = locked_save
    _locked = True


def cache_dir(d: Dispatcher) -> str:
    """Where numba's cache locator puts `d`'s cache in this process."""
    return str(d._cache.cache_path)


# --- the helper process -----------------------------------------------------------


def helper_env() -> dict[str, str]:
    """The helper's environment: this one, with this process's numba cache directory
    (also when it was set after numba was imported) and this ehaco_ros first on the
    path, so that both processes use one cache and one source (numba's cache index is
    per source file)."""
    env = dict(os.environ)
    if numba.config.CACHE_DIR:
        env["NUMBA_CACHE_DIR"] = str(numba.config.CACHE_DIR)
    root = str(Path(__file__).resolve().parents[1])
    env["PYTHONPATH"] = os.pathsep.join(p for p in (root, env.get("PYTHONPATH")) if p)
    return env


def helper_command() -> list[str]:
    """This Python running this module; -P keeps the working directory off the path
    (an ehaco_ros folder there would shadow this one, as -m puts it first)."""
    safe = ["-P"] if sys.version_info >= (3, 11) else []
    return [sys.executable, *safe, "-m", "ehaco_ros.warmup_split"]


class Helper:
    """A running helper process and what it reported: `done` maps a kernel to (compile
    seconds, its cache directory there)."""

    def __init__(
        self, params: dict, smoothing: bool, names: Sequence[str], command: Sequence[str]
    ) -> None:
        self.names = list(names)
        self.done: dict[str, tuple[float, str]] = {}
        self.failure = ""  # why it ended early ("" = it compiled every name)
        self._cond = threading.Condition()
        self._exited = False
        self._stderr: list[str] = []
        payload = json.dumps({"params": params, "smoothing": smoothing, "names": self.names})
        self.proc = subprocess.Popen(
            [*command, payload],
            stdin=subprocess.PIPE,  # its watchdog: EOF (this process ended) ends it
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            env=helper_env(),
            text=True,
        )
        self.pid = self.proc.pid
        self._drainer = threading.Thread(
            target=self._drain, name="ehaco-warmup-stderr", daemon=True
        )
        self._drainer.start()
        threading.Thread(target=self._read, name="ehaco-warmup-helper", daemon=True).start()

    def _read(self) -> None:
        assert self.proc.stdout is not None
        for line in self.proc.stdout:
            try:
                msg = json.loads(line)
            except ValueError:
                continue
            with self._cond:
                if "done" in msg:
                    self.done[msg["done"]] = (float(msg["seconds"]), str(msg["cache"]))
                self._cond.notify_all()
        rc = self.proc.wait()
        # its stderr ends with it: the reason the failure names is read to the end first
        # (bounded, in case something it started still holds the pipe)
        self._drainer.join(timeout=5.0)
        with self._cond:
            missing = [n for n in self.names if n not in self.done]
            if (rc != 0 or missing) and not self.failure:  # not stopped by wait_for
                last = self._stderr[-1].strip() if self._stderr else ""
                self.failure = f"exit status {rc}" + (f" ({last})" if last else "")
            self._exited = True
            self._cond.notify_all()

    def _drain(self) -> None:
        assert self.proc.stderr is not None
        for line in self.proc.stderr:
            if line.strip():
                self._stderr = [*self._stderr[-19:], line]

    def has(self, names: Iterable[str]) -> bool:
        """Whether the helper reported every one of `names` or has ended (waiting for
        it is then over)."""
        with self._cond:
            return self._exited or set(names) <= set(self.done)

    def wait_for(self, names: Iterable[str], timeout: float = HELPER_TIMEOUT_S) -> None:
        """Until the helper reported every one of `names`, ended, or `timeout` passed
        (then it is stopped)."""
        want = set(names)
        deadline = time.monotonic() + timeout
        with self._cond:
            while not want <= set(self.done) and not self._exited:
                left = deadline - time.monotonic()
                if left <= 0:
                    break
                self._cond.wait(left)
        if not want <= set(self.done) and not self._exited:
            self.stop()
            self.failure = f"still compiling after {timeout:g} s, stopped"

    def finish(self, timeout: float = HELPER_TIMEOUT_S) -> None:
        """Until it ended (stopped after `timeout`)."""
        self.wait_for(self.names, timeout)
        with self._cond:
            self._cond.wait_for(lambda: self._exited, timeout=5.0)

    def stop(self) -> None:
        """End it now (it writes nothing half: numba replaces cache files whole)."""
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(5.0)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()


@contextlib.contextmanager
def running(
    params: dict, smoothing: bool, names: Sequence[str], command: Sequence[str]
) -> Iterator[Helper]:
    """A Helper that is stopped on the way out, however the block ends."""
    h = Helper(params, smoothing, names, command)
    try:
        yield h
    finally:
        h.stop()
        if h.proc.stdin is not None:
            with contextlib.suppress(OSError):
                h.proc.stdin.close()


def _watch_stdin() -> None:
    """The helper ends when its stdin closes: the node ended, however."""
    sys.stdin.read()
    os._exit(3)


def main(argv: list[str]) -> int:
    """The helper: compile the named kernels of one configuration into numba's cache,
    one JSON line per kernel."""
    threading.Thread(target=_watch_stdin, daemon=True).start()
    from ehaco_ros.core import ColonyParams
    from ehaco_ros.warmup import recorded_calls

    job = json.loads(argv[0])
    lock_cache_saves()
    calls = recorded_calls(ColonyParams(**job["params"]).validate(), bool(job["smoothing"]))
    for name in job["names"]:
        t = time.perf_counter()
        calls[name].compile()
        msg = {"done": name, "seconds": time.perf_counter() - t}
        msg["cache"] = cache_dir(calls[name].dispatcher)
        print(json.dumps(msg), flush=True)
    return 0


def params_json(params: object) -> dict:
    """ColonyParams as the helper's JSON argument."""
    return dataclasses.asdict(params)  # type: ignore[arg-type]


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
