"""Maps on which a planner can go wrong, problems on them drawn from a seeded stream,
and a counter of the examples a property actually checked.

hypothesis' `arrays(...)` with its default fill draws a few cells independently and
gives every other cell one value, so its maps are nearly open or nearly blocked. These
draw dense random obstacle fields, rooms joined by doors, maze corridors, and traversal
cost fields with real variation (smooth hills, noise, walls' inflation); `_problem` then
picks a start and a goal in the same connected region (scipy's labelling, not the
planner's), at least a few cells apart, or rejects the draw. The properties that count
their examples run on `check_seeded`'s fixed cases (`Seeded` says why not hypothesis').
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from ehaco_lab.testing.geometry import reachable_from

KINDS = ("dense", "rooms", "corridors")


def dense(rng: np.random.Generator, h: int, w: int, density: float) -> np.ndarray:
    """Independent obstacles with the given probability per cell (True = free)."""
    return rng.random((h, w)) >= density


def rooms(rng: np.random.Generator, h: int, w: int, size: int) -> np.ndarray:
    """Rooms of about `size` cells on a side behind one-cell walls, each wall between two
    rooms with a door of 1-2 cells or (one in four) none; a few obstacles inside."""
    free = np.ones((h, w), dtype=bool)
    rows = list(range(size, h - 1, size + 1))
    cols = list(range(size, w - 1, size + 1))
    for r in rows:
        free[r, :] = False
    for c in cols:
        free[:, c] = False
    r_edges = [0, *(r + 1 for r in rows), h + 1]
    c_edges = [0, *(c + 1 for c in cols), w + 1]
    for r in rows:  # doors in horizontal walls, one per room column
        for c0, c1 in zip(c_edges[:-1], c_edges[1:], strict=True):
            span = min(c1 - 1, w) - c0
            if span > 0 and rng.random() > 0.25:
                d = c0 + int(rng.integers(span))
                free[r, d : d + int(rng.integers(1, 3))] = True
    for c in cols:
        for r0, r1 in zip(r_edges[:-1], r_edges[1:], strict=True):
            span = min(r1 - 1, h) - r0
            if span > 0 and rng.random() > 0.25:
                d = r0 + int(rng.integers(span))
                free[d : d + int(rng.integers(1, 3)), c] = True
    free &= rng.random((h, w)) >= 0.08
    return free


def corridors(rng: np.random.Generator, h: int, w: int) -> np.ndarray:
    """A maze of one-cell corridors (a random depth-first maze on the odd cells), with a
    few extra openings so that it has loops."""
    free = np.zeros((h, w), dtype=bool)
    nodes_r, nodes_c = range(0, h, 2), range(0, w, 2)
    seen = np.zeros((len(nodes_r), len(nodes_c)), dtype=bool)
    stack = [(0, 0)]
    seen[0, 0] = True
    free[0, 0] = True
    while stack:
        i, j = stack[-1]
        nxt = [
            (i + di, j + dj)
            for di, dj in ((0, 1), (1, 0), (0, -1), (-1, 0))
            if 0 <= i + di < seen.shape[0]
            and 0 <= j + dj < seen.shape[1]
            and not seen[i + di, j + dj]
        ]
        if not nxt:
            stack.pop()
            continue
        a, b = nxt[int(rng.integers(len(nxt)))]
        seen[a, b] = True
        free[2 * a, 2 * b] = True
        free[i + a, j + b] = True  # the wall cell between (2i, 2j) and (2a, 2b)
        stack.append((a, b))
    free |= rng.random((h, w)) < 0.06
    return free


def cost_field(rng: np.random.Generator, free: np.ndarray, kind: str) -> np.ndarray:
    """uint8 percent 0..99 with variation: smooth hills, cell noise, or the walls' decay."""
    h, w = free.shape
    if kind == "hills":
        f = ndimage.gaussian_filter(rng.random((h, w)), sigma=2.0, mode="wrap")
        f = (f - f.min()) / max(f.max() - f.min(), 1e-12)
        return np.round(99 * f).astype(np.uint8)
    if kind == "noise":
        return rng.integers(0, 100, (h, w)).astype(np.uint8)
    d = ndimage.distance_transform_edt(free) if (~free).any() else np.full((h, w), 9.0)
    return np.clip(np.round(99 * np.exp(-0.7 * (d - 1))), 0, 99).astype(np.uint8)


class Seeded:
    """The draws of the maps and problems, from one numpy stream: the same examples
    every run, whatever else is imported. (Derandomised hypothesis examples are not:
    its draws also pick constants mined from every imported module of the project, so
    an unrelated edit changes them, and with them the counts a property requires.)"""

    def __init__(self, rng: np.random.Generator) -> None:
        self.rng = rng

    def integer(self, lo: int, hi: int) -> int:
        return int(self.rng.integers(lo, hi, endpoint=True))

    def real(self, lo: float, hi: float) -> float:
        return float(self.rng.uniform(lo, hi))

    def choice(self, options):
        return options[int(self.rng.integers(len(options)))]

    def flip(self) -> bool:
        return bool(self.rng.integers(2))


def _map(pick: Seeded) -> np.ndarray:
    """A hard free mask (True = free), 6 to 24 cells a side."""
    kind = pick.choice(KINDS)
    h = pick.integer(6, 24)
    w = pick.integer(6, 24)
    rng = np.random.default_rng(pick.integer(0, 2**32 - 1))
    if kind == "dense":
        return dense(rng, h, w, pick.real(0.2, 0.45))
    if kind == "rooms":
        return rooms(rng, h, w, pick.integer(3, 7))
    return corridors(rng, h, w)


def _problem(pick: Seeded, cut: bool, min_sep: int):
    """(free, start, goal, cost): start and goal free, connected under the move rule (`cut`
    = corner cutting), at least `min_sep` cells apart (Chebyshev); cost None or a varied
    field. None for a draw with no such pair."""
    free = _map(pick)
    cells = np.argwhere(free)
    if len(cells) < 2:
        return None
    start = tuple(int(v) for v in cells[pick.integer(0, len(cells) - 1)])
    region = np.argwhere(reachable_from(free, start, cut))
    far = region[np.abs(region - start).max(axis=1) >= min_sep]
    if len(far) == 0:
        return None
    goal = tuple(int(v) for v in far[pick.integer(0, len(far) - 1)])
    cost = None
    if pick.flip():
        rng = np.random.default_rng(pick.integer(0, 2**32 - 1))
        cost = cost_field(rng, free, pick.choice(["hills", "noise", "walls"]))
    return free, start, goal, cost


def check_seeded(check, n: int, seed: int, cut: bool | None = False, min_sep: int = 4) -> None:
    """Call `check(pick, cut, problem)` on `n` problems (`_problem`) drawn from one numpy
    stream seeded with `seed` (`Seeded`: fixed examples, for properties that count them);
    `check` draws its other values from `pick`. `cut` None draws the move rule per case.
    A failure names its case."""
    pick = Seeded(np.random.default_rng(seed))
    done = 0
    while done < n:
        c = pick.flip() if cut is None else cut
        problem = _problem(pick, c, min_sep)
        if problem is None:  # no valid pair on this map: draw again
            continue
        try:
            check(pick, c, problem)
        except AssertionError as e:
            e.add_note(f"case {done} of check_seeded(n={n}, seed={seed})")
            raise
        done += 1


class Count:
    """Examples a property checked, by label; `require` fails when too few were."""

    def __init__(self) -> None:
        self.n: dict[str, int] = {}

    def add(self, label: str = "checked") -> None:
        self.n[label] = self.n.get(label, 0) + 1

    def require(self, label: str, at_least: int) -> None:
        got = self.n.get(label, 0)
        assert got >= at_least, f"only {got} examples were {label} (need {at_least}): {self.n}"
