"""How the planner process runs: stopped by the first SIGINT or SIGTERM, its node spun
on an executor thread, with few malloc arenas, and ended at once if a thread is still
at work (a numba compile) when it stops."""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import signal
import sys
import threading

import rclpy
from rclpy.executors import (
    ExternalShutdownException,
    MultiThreadedExecutor,
    ShutdownException,
)
from rclpy.node import Node

EXECUTOR_THREADS = 4  # make_plan calls wait as coroutines, holding no thread
MALLOC_ARENAS = 2
_M_ARENA_MAX = -8  # glibc's mallopt parameter number (malloc.h)


def limit_malloc_arenas(arenas: int = MALLOC_ARENAS) -> bool:
    """Let glibc's malloc create at most `arenas` arenas from now on.

    Each plan allocates and frees a map-sized array or two (a new goal's field, the
    kernels' buffers) on whichever thread runs it, and glibc gives each thread an arena
    of its own, up to 8 per CPU. Freed chunks stay in those arenas: over 1000 plans on
    the TurtleBot3 map the node's resident memory grew 27 MB before it levelled off
    (`benchmarks/soak.py`), and 1.1 MB with two arenas. Plans and kernels hardly call
    malloc in their loops, so two arenas are enough (the soak ran no slower with them).

    Parameters
    ----------
    arenas : int, optional
        The most arenas (default MALLOC_ARENAS).

    Returns
    -------
    bool
        True if the C library took the limit; False where it has no `mallopt` (not
        glibc), which leaves its allocator as it is.
    """
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c"))
        return bool(libc.mallopt(_M_ARENA_MAX, int(arenas)))
    except (OSError, AttributeError, TypeError):
        return False


def stop_on_signals() -> threading.Event:
    """An event set by the first SIGINT or SIGTERM; later ones are ignored.

    `ros2 launch` sends SIGINT to the whole process group on Ctrl-C and then one of its
    own, and rclpy's handler raises KeyboardInterrupt at each one, wherever the main
    thread is; so the node stops on the first and ignores the rest (SIG_IGN also
    survives CPython's reset of its handlers at exit).

    Returns
    -------
    threading.Event
        Set by the first of them.
    """
    stop = threading.Event()

    def handler(_sig, _frame) -> None:
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, signal.SIG_IGN)
        stop.set()

    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, handler)
    return stop


def spin_until_stopped(node: Node, stop: threading.Event) -> None:
    """Spin on an executor thread until `stop` is set or the context shuts down.

    The main thread only waits for `stop` (a Python signal handler runs there, between
    bytecodes, so it polls every 0.1 s without ROS); the executor spins without a
    timeout. With a timeout it would wake every period, and each wake-up resumes every
    waiting make_plan coroutine once (rclpy resumes pending tasks before each wait), so
    waiting calls would cost CPU however idle the node; woken by events only, they cost
    nothing between them.

    Parameters
    ----------
    node : rclpy.node.Node
        Spun by a MultiThreadedExecutor of EXECUTOR_THREADS threads.
    stop : threading.Event
        Ends the spin when set (`stop_on_signals`).

    Raises
    ------
    BaseException
        What a callback raised out of the executor, once the executor is shut down.
    """
    executor = MultiThreadedExecutor(num_threads=EXECUTOR_THREADS)
    executor.add_node(node)

    failed: list[BaseException] = []  # what ended the spin, re-raised here

    def spin() -> None:
        try:
            executor.spin()
        except (ExternalShutdownException, ShutdownException):
            pass
        except BaseException as e:  # a callback's exception: main() reports it
            failed.append(e)

    t = threading.Thread(target=spin, name="ehaco-executor", daemon=True)
    t.start()
    try:
        while t.is_alive() and rclpy.ok() and not stop.wait(0.1):
            pass
    finally:
        executor.shutdown()
        t.join(5.0)
    if failed:
        raise failed[0]


def end_process(code: int) -> int:
    """Return `code` if no other Python thread is alive; else end the process with it
    here, without the interpreter's finalisation.

    A thread that outlives the node is one that could not be stopped: a numba compile
    (the warm-up's deferred step, a first use) runs in LLVM's C++ code, which no flag
    interrupts. Finalising the interpreter under it, then running the C++ library's
    static destructors, pulls LLVM's state from under that thread: a node stopped in
    the seconds after ready with an empty numba cache (the chunk driver compiling) often
    died of SIGSEGV or of an LLVM assertion's SIGABRT (`benchmarks/cold_start.py
    --parts stop`). By the time this is called the node is destroyed and rclpy is shut
    down; the standard streams are flushed here. Left behind: the compile's cache entry
    (the next start compiles it again) and the DDS participant's shared-memory files
    under /dev/shm (finalisation would free them; later Fast DDS starts remove stale
    ones, as they do a crashed process's).

    Parameters
    ----------
    code : int
        The exit status.

    Returns
    -------
    int
        `code`, when no other thread is alive (the process then exits as usual).
    """
    me = threading.current_thread()
    if not any(t is not me and t.is_alive() for t in threading.enumerate()):
        return code
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):  # closed, or a broken pipe: nothing more to say
            pass
    os._exit(code)
