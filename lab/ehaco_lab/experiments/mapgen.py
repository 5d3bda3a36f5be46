"""Seeded map generators for the experiments whose maps the paper does not publish.

Every generator is a pure function of its arguments (numpy `default_rng(seed)`), returns a
bool (H, W) free mask indexed (row, col), and guarantees that the two opposite corners
(0, 0) and (H-1, W-1) -- the paper's start/goal placement, (1, N) -> (N, 1) in its
1-based (x, y) notation -- are free and connected (8-connected, no corner cutting). If a
draw does not connect them, the generator draws again from the same stream, so the map
depends on the seed only. The seeds used are in `MAPS` below and in docs/RESULTS.md.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ehaco_ros.core import reachable

_MAX_DRAWS = 200


def _corners_ok(free: np.ndarray) -> bool:
    h, w = free.shape
    return bool(free[0, 0] and free[h - 1, w - 1] and reachable(free, (0, 0))[h - 1, w - 1])


def _clear_corners(blocked: np.ndarray, clear: int) -> None:
    blocked[:clear, :clear] = False
    blocked[-clear:, -clear:] = False


def _stamp_shape(blocked: np.ndarray, rng: np.random.Generator, lo: int, hi: int) -> None:
    """One random obstacle: a rectangle (60 %), an L (20 %) or a U (20 %) of side lo..hi cells,
    wall thickness 1..max(1, side // 4), at a random place and orientation. The L and U
    shapes are the concave traps that make ants without backtracking die (Sect. 3.3)."""
    h, w = blocked.shape
    bh = int(rng.integers(lo, hi + 1))
    bw = int(rng.integers(lo, hi + 1))
    r0 = int(rng.integers(0, max(1, h - bh + 1)))
    c0 = int(rng.integers(0, max(1, w - bw + 1)))
    kind = rng.random()
    shape = np.zeros((bh, bw), dtype=bool)
    if kind < 0.6 or bh < 3 or bw < 3:
        shape[:] = True
    else:
        t = int(rng.integers(1, max(1, min(bh, bw) // 4) + 1))
        if kind < 0.8:  # L
            shape[-t:, :] = True
            shape[:, :t] = True
        else:  # U, opening up
            shape[-t:, :] = True
            shape[:, :t] = True
            shape[:, -t:] = True
        shape = np.rot90(shape, int(rng.integers(0, 4)))
        bh, bw = shape.shape
        r0 = min(r0, max(0, h - bh))
        c0 = min(c0, max(0, w - bw))
    sub = blocked[r0 : r0 + bh, c0 : c0 + bw]
    sub |= shape[: sub.shape[0], : sub.shape[1]]


def obstacle_map(
    size: int, seed: int, fill: float = 0.25, max_block: int | None = None, clear: int = 2
) -> np.ndarray:
    """A size x size "obstacle map": random rectangles, L and U shapes until `fill` of the
    cells are blocked. Side lengths 1..max_block (default max(2, size // 8), so the layout
    looks the same at every size, as Sect. 4.1.3 asks); `clear` x `clear` corner squares
    stay free."""
    hi = max_block if max_block is not None else max(2, size // 8)
    rng = np.random.default_rng(seed)
    for _ in range(_MAX_DRAWS):
        blocked = np.zeros((size, size), dtype=bool)
        while blocked.mean() < fill:
            _stamp_shape(blocked, rng, 1, hi)
        _clear_corners(blocked, clear)
        if _corners_ok(~blocked):
            return ~blocked
    raise RuntimeError(f"obstacle_map({size}, seed={seed}): no connected draw")


def room_map(
    size: int, seed: int, room: int = 10, door: int = 2, open_walls: float = 0.1
) -> np.ndarray:
    """A size x size "room map": a grid of `room`-cell rooms separated by 1-cell walls, each
    wall segment between two rooms with one door of `door` cells at a random place, and a
    fraction `open_walls` of the segments removed entirely."""
    rng = np.random.default_rng(seed)
    for _ in range(_MAX_DRAWS):
        blocked = np.zeros((size, size), dtype=bool)
        lines = list(range(room, size - 1, room + 1))
        for r in lines:
            blocked[r, :] = True
        for c in lines:
            blocked[:, c] = True
        bounds = [0] + [x + 1 for x in lines] + [size]
        # horizontal wall rows: one door per segment between two vertical walls
        for r in lines:
            for a, b in zip(bounds[:-1], bounds[1:], strict=True):
                seg_end = b - 1 if b < size else b
                if rng.random() < open_walls:
                    blocked[r, a:seg_end] = False
                    continue
                if seg_end - a > door:
                    d0 = int(rng.integers(a, seg_end - door + 1))
                    blocked[r, d0 : d0 + door] = False
        for c in lines:
            for a, b in zip(bounds[:-1], bounds[1:], strict=True):
                seg_end = b - 1 if b < size else b
                if rng.random() < open_walls:
                    blocked[a:seg_end, c] = False
                    continue
                if seg_end - a > door:
                    d0 = int(rng.integers(a, seg_end - door + 1))
                    blocked[d0 : d0 + door, c] = False
        # a little furniture: small blocks inside rooms
        n_furn = (size // (room + 1)) ** 2
        for _k in range(n_furn):
            _stamp_shape(blocked, rng, 1, max(1, room // 4))
        _clear_corners(blocked, 2)
        if _corners_ok(~blocked):
            return ~blocked
    raise RuntimeError(f"room_map({size}, seed={seed}): no connected draw")


def complex_map(size: int, seed: int, traps: int | None = None, fill: float = 0.2) -> np.ndarray:
    """A size x size "complex" map: concave U traps opening towards the start (the top-left
    corner), so that a goal-directed ant walks into them, over a field of random obstacles
    (`obstacle_map` shapes) filling `fill`. Trap side 4..size // 5 cells, wall 1 cell."""
    rng = np.random.default_rng(seed)
    n_traps = traps if traps is not None else max(2, size // 10)
    for _ in range(_MAX_DRAWS):
        blocked = np.zeros((size, size), dtype=bool)
        for _k in range(n_traps):
            s = int(rng.integers(4, max(5, size // 5) + 1))
            r0 = int(rng.integers(2, max(3, size - s - 2)))
            c0 = int(rng.integers(2, max(3, size - s - 2)))
            # a U whose closed corner faces the goal: walls on the bottom and right sides
            blocked[r0 + s - 1, c0 : c0 + s] = True
            blocked[r0 : r0 + s, c0 + s - 1] = True
            if rng.random() < 0.5:
                blocked[r0, c0 : c0 + s] = True  # make it a U open to the left
            else:
                blocked[r0 : r0 + s, c0] = True  # or a U open to the top
        while blocked.mean() < fill:
            _stamp_shape(blocked, rng, 1, max(2, size // 12))
        _clear_corners(blocked, 2)
        if _corners_ok(~blocked):
            return ~blocked
    raise RuntimeError(f"complex_map({size}, seed={seed}): no connected draw")


@dataclass(frozen=True)
class MapSpec:
    """A named, reproducible generated map: `make()` rebuilds it from the documented seed."""

    name: str
    description: str
    build: Callable[[], np.ndarray]

    def make(self) -> np.ndarray:
        return self.build()


# Every generated map of the experiments. Changing a seed here changes published numbers.
MAPS: dict[str, MapSpec] = {
    "obstacle50": MapSpec(
        "obstacle50",
        "50x50 obstacle map, fill 0.25, seed 4001",
        lambda: obstacle_map(50, 4001),
    ),
    "obstacle25": MapSpec(
        "obstacle25",
        "25x25 obstacle map, fill 0.25, seed 4002",
        lambda: obstacle_map(25, 4002),
    ),
    "obstacle50_t3": MapSpec(
        "obstacle50_t3",
        "50x50 obstacle map, fill 0.25, seed 4002 (Exp. 2's generator)",
        lambda: obstacle_map(50, 4002),
    ),
    "obstacle100_t3": MapSpec(
        "obstacle100_t3",
        "100x100 obstacle map, fill 0.25, seed 4002 (Exp. 2's generator)",
        lambda: obstacle_map(100, 4002),
    ),
    "general": MapSpec(
        "general",
        "Map (a) general: 50x50 obstacle map, fill 0.2, seed 5001",
        lambda: obstacle_map(50, 5001, fill=0.2),
    ),
    "room": MapSpec(
        "room",
        "Map (b) room: 100x100, 10-cell rooms, 2-cell doors, seed 5002",
        lambda: room_map(100, 5002),
    ),
    "complex": MapSpec(
        "complex",
        "Map (c) complex: 100x100, U traps facing the start + obstacles 0.2, seed 5003",
        lambda: complex_map(100, 5003),
    ),
    "large": MapSpec(
        "large",
        "Map (d) large: 1000x1000 obstacle map, fill 0.25, blocks up to 40, seed 5004",
        lambda: obstacle_map(1000, 5004, max_block=40),
    ),
}
