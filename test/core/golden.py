"""Golden outputs of the planning core: fixed (map, parameters, seed) configurations whose
path, cost, counters and pheromone digest are stored in data/golden.json.

`python -m test.core.golden --write` records them (only when a change is meant to alter
results, and the commit says why); test_golden.py checks every configuration against the
stored values, so a refactoring or a speed change shows that it changes no result.
"""

from __future__ import annotations

import argparse
import hashlib
import json
from pathlib import Path
from typing import Any

import numpy as np

from ehaco_lab.experiments import mapgen
from ehaco_ros.core import ColonyParams, plan
from ehaco_ros.core.baselines import params_for
from ehaco_ros.maps import read_movingai_map, read_text_grid

ROOT = Path(__file__).resolve().parents[2]
GOLDEN = Path(__file__).with_name("data") / "golden.json"


def _maps() -> dict[str, tuple[np.ndarray, tuple[int, int], tuple[int, int]]]:
    g20 = read_text_grid(ROOT / "data/classic/aco_G20_classic.txt")
    liu = read_text_grid(ROOT / "data/classic/liu2017_fig13.txt")
    room = read_movingai_map(ROOT / "data/movingai/room/room-32-32-4.map")
    maze = read_movingai_map(ROOT / "data/movingai/maze/maze-32-32-2.map")
    rnd = read_movingai_map(ROOT / "data/movingai/random/random-64-64-20.map")
    obst = mapgen.obstacle_map(60, seed=3)
    trap = mapgen.complex_map(80, seed=5)
    rooms = mapgen.room_map(70, seed=2)

    def corners(free: np.ndarray) -> tuple[tuple[int, int], tuple[int, int]]:
        cells = np.argwhere(free)
        a = cells[np.argmin(cells.sum(axis=1))]
        b = cells[np.argmax(cells.sum(axis=1))]
        return (int(a[0]), int(a[1])), (int(b[0]), int(b[1]))

    out = {}
    for name, free in (
        ("g20", g20),
        ("liu", liu),
        ("room32", room),
        ("maze32", maze),
        ("random64", rnd),
        ("obstacle60", obst),
        ("trap80", trap),
        ("rooms70", rooms),
    ):
        s, g = corners(free)
        out[name] = (free, s, g)
    return out


def configurations() -> list[tuple[str, str, dict[str, Any]]]:
    """(id, map name, ColonyParams fields) for every golden configuration."""
    base = dict(ants=8, iterations=12)
    variants: list[tuple[str, dict[str, Any]]] = [
        ("ehaco", dict()),
        ("ehaco-max", dict(diffusion_combine="max")),
        ("ehaco-octile", dict(heuristic="octile")),
        ("ehaco-cut", dict(allow_corner_cutting=True)),
        ("ehaco-alpha2", dict(alpha=2.0, beta=3.0)),
        ("ehaco-nomerge", dict(merging=False)),
        ("ehaco-eq8", dict(enhanced_visibility=False)),
        ("ehaco-unbounded", dict(step_budget_factor=0.0)),
    ]
    out = []
    for m in ("g20", "liu", "room32", "maze32", "random64", "obstacle60", "trap80", "rooms70"):
        for vid, extra in variants[:3] if m not in ("g20", "trap80") else variants:
            out.append((f"{m}/{vid}", m, dict(base, **extra)))
    for m in ("g20", "random64", "trap80", "rooms70"):
        for alg in ("aco", "aco-pdg", "two-stage"):
            out.append((f"{m}/{alg}", m, dict(base, algorithm=alg)))
        out.append(
            (f"{m}/two-stage-B", m, dict(base, algorithm="two-stage", two_stage_reading="B"))
        )
    return out


def params_of(fields: dict[str, Any], seed: int) -> ColonyParams:
    fields = dict(fields, seed=seed)
    alg = fields.pop("algorithm", "ehaco")
    if alg == "ehaco":
        return ColonyParams(**fields)
    return params_for(alg, **fields)


def digest(a: np.ndarray) -> str:
    return hashlib.sha256(np.ascontiguousarray(a, dtype=np.float64).tobytes()).hexdigest()[:24]


def outputs(seed: int = 11) -> dict[str, dict[str, Any]]:
    maps = _maps()
    out: dict[str, dict[str, Any]] = {}
    for cid, m, fields in configurations():
        free, s, g = maps[m]
        r = plan(free, s, g, params_of(fields, seed))
        out[cid] = dict(
            path=r.path.tolist(),
            cost=r.cost if r.success else None,
            history=[x if np.isfinite(x) else None for x in r.history.tolist()],
            lost_ants=r.lost_ants,
            successful_ants=r.successful_ants,
            visited_cells=r.visited_cells,
            ant_steps=r.ant_steps,
            pheromone=digest(r.pheromone),
        )
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write", action="store_true", help="record the golden file")
    args = ap.parse_args()
    data = outputs()
    if args.write:
        GOLDEN.write_text(json.dumps(data, indent=0, sort_keys=True) + "\n")
        print(f"wrote {len(data)} configurations to {GOLDEN}")
    else:
        print(json.dumps({k: v["cost"] for k, v in data.items()}, indent=1))


if __name__ == "__main__":
    main()
