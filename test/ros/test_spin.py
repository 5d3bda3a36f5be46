"""ros/spin.py: how the planner process runs (the malloc arena limit and the end of the
process here; signals and the executor thread are exercised by every test that starts
and stops the planner, a stop during a compile by test_cold_start.py)."""

from __future__ import annotations

import platform
import subprocess
import sys

import pytest

from ehaco_ros.ros import spin


@pytest.mark.skipif(platform.libc_ver()[0] != "glibc", reason="mallopt is glibc's")
def test_glibc_takes_the_arena_limit() -> None:
    assert spin.limit_malloc_arenas() is True


def test_a_limit_the_library_cannot_take_is_reported_not_raised(monkeypatch) -> None:
    def no_libc(_name):
        raise OSError("no C library")

    monkeypatch.setattr(spin.ctypes, "CDLL", no_libc)
    assert spin.limit_malloc_arenas() is False


# A process whose main thread ends with `end_process(3)`, with or without another thread
# still at work (a sleep stands in for a compile that no flag interrupts).
_ENDS = """
import sys, threading, time
from ehaco_ros.ros.spin import end_process
if sys.argv[1] == "busy":
    threading.Thread(target=time.sleep, args=(60,), daemon=True).start()
print("before", end="")
code = end_process(3)
print(" returned", code)
sys.exit(code)
"""


@pytest.mark.parametrize("other", ["busy", "idle"])
def test_the_process_ends_with_its_status_whether_or_not_a_thread_is_busy(other) -> None:
    r = subprocess.run(
        [sys.executable, "-c", _ENDS, other], capture_output=True, text=True, timeout=30
    )
    assert r.returncode == 3, r.stderr
    # busy: ended inside end_process, with what was printed before it flushed; idle:
    # returned, and the interpreter ended as usual
    assert r.stdout == ("before" if other == "busy" else "before returned 3\n"), r.stdout
