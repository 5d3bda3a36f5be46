"""The per-ant random streams: one independent xorshift64* stream per (run, iteration,
ant), seeded by splitmix64, so a plan's result depends on neither chunks nor threads.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from ehaco_ros.core.jit import JIT


@nb.njit(**JIT)
def splitmix64(x: np.uint64) -> np.uint64:
    """One splitmix64 step: seeds one independent stream per (run, iteration, ant).

    Parameters
    ----------
    x : uint64
        The state (any value).

    Returns
    -------
    uint64
        The mixed value.
    """
    x = x + np.uint64(0x9E3779B97F4A7C15)
    z = x
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return z ^ (z >> np.uint64(31))


@nb.njit(inline="always", **JIT)
def next_uniform(x: np.uint64) -> tuple:
    """xorshift64*: the next state and a float in [0, 1). The state stays in a register.

    Parameters
    ----------
    x : uint64
        The stream's state, non-zero.

    Returns
    -------
    tuple of (uint64, float)
        The next state (non-zero) and a float64 in [0, 1) with 53 random bits.
    """
    x ^= x >> np.uint64(12)
    x ^= x << np.uint64(25)
    x ^= x >> np.uint64(27)
    r = (x * np.uint64(2685821657736338717)) >> np.uint64(11)
    return x, float(r) * (1.0 / 9007199254740992.0)


@nb.njit(**JIT)
def ant_stream(seed: np.uint64, iteration: int, ant: int) -> np.uint64:
    """The seed of ant `ant` in `iteration`: depends on nothing else (not chunks, threads).

    Parameters
    ----------
    seed : uint64
        The plan's random seed.
    iteration : int
        The iteration's index, 0-based.
    ant : int
        The ant's index within the iteration, 0-based.

    Returns
    -------
    uint64
        The stream's first state, non-zero (xorshift64* needs that).
    """
    s = splitmix64(seed ^ splitmix64(np.uint64(iteration) * np.uint64(1000003) + np.uint64(ant)))
    return s if s != np.uint64(0) else np.uint64(1)
