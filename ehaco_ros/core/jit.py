"""numba's options for every kernel of the core, and the small array helpers the stages'
kernels share (a growing buffer, a copy loop, a blocked fill with stop checks).

A constant passed to a kernel, or a variable's first value in a loop, types as a
Literal and compiles one more specialisation of the callee; such arguments are cast
(np.int64(0), np.bool_(True)). An array assigned to a slice compiles numba's
shape-mismatch message (see copy_into). np.zeros and np.full compile as numba kernels
of their own (np.empty and a fill) for each calling kernel, ndarray.max() as three;
np.empty and a scalar assigned to a slice (lowered in place) compile np.empty alone.
So every kernel compiles once per argument types (benchmarks/cold_start.py counts the
specialisations of a configuration).
"""

from __future__ import annotations

import numba as nb
import numpy as np

STOP_CHECK_STEPS = 1024  # a walk polls the stop flag once per this many steps
FILL_BLOCK = 1 << 22  # cells of a large per-plan array first written between stop checks
INT32_MAX = 2**31 - 1

# no_cfunc_wrapper: nothing calls a kernel through a C function pointer (numba's cfunc
# interface), and each kernel's C wrapper is compile time: about 1 s of CPU (5 %) of a
# cache miss's warm-up (benchmarks/cold_start.py --parts kernels --against). numba's
# njit accepts the option (a CPU target option) but its user docs do not list it; were
# it dropped, the first compile (the warm-up) would fail, naming it, before any plan.
JIT = dict(nogil=True, cache=True, no_cfunc_wrapper=True)


@nb.njit(**JIT)
def grow(buf: np.ndarray, need: int) -> np.ndarray:
    """`buf` if it holds `need` items, else a copy at least twice as large.

    Parameters
    ----------
    buf : ndarray, 1-D
        The buffer; its first buf.shape[0] items are kept.
    need : int
        Items it must hold.

    Returns
    -------
    ndarray, 1-D, of `buf`'s dtype
        `buf` or a larger copy (at least 64 items).
    """
    if need <= buf.shape[0]:
        return buf
    out = np.empty(max(need, 2 * buf.shape[0], 64), dtype=buf.dtype)
    copy_into(out, 0, buf, 0, buf.shape[0])
    return out


@nb.njit(inline="always", **JIT)
def copy_into(dst: np.ndarray, d0: int, src: np.ndarray, s0: int, n: int) -> None:
    """dst[d0:d0 + n] = src[s0:s0 + n] as a loop: an array assigned to a slice compiles
    numba's shape-mismatch message (string formatting), 3.7 s of a cold start.

    Parameters
    ----------
    dst : ndarray, 1-D
        Written at dst[d0:d0 + n].
    d0 : int
        Offset in `dst`.
    src : ndarray, 1-D
        Read at src[s0:s0 + n].
    s0 : int
        Offset in `src`.
    n : int
        Items to copy.
    """
    for i in range(n):
        dst[d0 + i] = src[s0 + i]


@nb.njit(**JIT)
def fill_inf(dist: np.ndarray, stop: np.ndarray) -> bool:
    """Write +inf into every cell of `dist`, in blocks of FILL_BLOCK with a stop check
    between them; False if `stop[0]` was raised first. On a 100 M-cell map this first
    touch of 800 MB takes seconds, as long as the node's whole time budget.

    Parameters
    ----------
    dist : ndarray of float, 1-D
        One per padded cell; written.
    stop : ndarray of uint8, shape (1,)
        The stop flag (non-zero = stop).

    Returns
    -------
    bool
        True if every cell was written.
    """
    n = dist.shape[0]
    for a in range(0, n, FILL_BLOCK):
        if a > 0 and stop[0] != 0:
            return False
        dist[a : min(n, a + FILL_BLOCK)] = np.inf
    return True
