"""Direct calls into the core's kernels for the core tests and the cost benchmark: a
bare `rules.Colony` to run the merge (`merge.merge_paths`) or Step 8
(`settle.settle_iteration`, the deposits) on their own. Needs numpy and the core only, not rclpy."""

from __future__ import annotations

import numpy as np

from ehaco_ros.core.prepared import PreparedGrid
from ehaco_ros.core.rules import N_STATS, Colony


def bare_colony(
    n: int,
    moves: np.ndarray | None = None,
    combine_max: bool = False,
    steps: int = 1000,
) -> Colony:
    """A Colony over `n` padded cells before its first iteration: pheromone 1 everywhere,
    no deposits, no best path, the step budget `steps`, and the merge graph `moves`
    (uint8 (n,); none without)."""
    return Colony(
        tau=np.ones(n),
        sigma=np.ones(1),
        delta=np.zeros(n),
        dstamp=np.zeros(n if combine_max else 0, dtype=np.int64),
        moves=np.zeros(n, dtype=np.uint8) if moves is None else moves,
        parent=np.zeros(n, dtype=np.uint8),
        best_cost=np.full(1, np.inf),
        best_len=np.zeros(1, dtype=np.int64),
        stats=np.zeros(N_STATS, dtype=np.int64),
        iteration_best=np.full(1, np.inf),
        steps=np.array([steps, steps], dtype=np.int64),
        first=np.full(1, -1, dtype=np.int64),
        dirty=np.empty(n, dtype=np.int32),
        n_dirty=np.zeros(1, dtype=np.int64),
    )


def every_move_colony(grid: PreparedGrid) -> tuple[Colony, np.ndarray]:
    """A bare Colony whose merge graph is every legal move of `grid` (the union that every
    ant together could make), and its cells (int32 padded indices), for `merge_paths`."""
    touched = np.flatnonzero(grid.lmask != 0).astype(np.int32)
    moves = np.zeros(grid.cells, dtype=np.uint8)
    moves[touched] = grid.lmask[touched]
    return bare_colony(grid.cells, moves), touched
