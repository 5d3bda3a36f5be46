"""ros/spin.py: how the planner process runs (the malloc arena limit here; signals and
the executor thread are exercised by every test that starts and stops the planner)."""

from __future__ import annotations

import platform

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
