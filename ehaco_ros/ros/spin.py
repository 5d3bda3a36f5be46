"""How the planner process runs: stopped by the first SIGINT or SIGTERM, its node spun
on an executor thread."""

from __future__ import annotations

import signal
import threading

import rclpy
from rclpy.executors import (
    ExternalShutdownException,
    MultiThreadedExecutor,
    ShutdownException,
)
from rclpy.node import Node

EXECUTOR_THREADS = 4  # make_plan calls wait as coroutines, holding no thread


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
