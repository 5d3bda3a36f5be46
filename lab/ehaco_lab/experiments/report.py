"""RESULTS.md writer: every experiment's table, the paper's number beside ours, cost as a ratio
to the optimum, the machine, the date and the exact command. Generated, not hand-edited:
verdicts ("agrees" / "disagrees") are computed from the numbers in OUT/results/*.json.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any

from ehaco_lab.experiments.common import ALGORITHMS, GEODESIC, LABELS, RECONSTRUCTION_NOTE

UNBOUNDED = "ehaco-unbounded"
BASELINES_MD = Path(__file__).resolve().parents[3] / "docs" / "BASELINES.md"

ORDER = (
    "visibility",
    "diffusion",
    "backtracking",
    "merging",
    "compare",
    "liu",
    "movingai",
    "reuse",
    "sensitivity",
    "scaling",
    "clearance",
)
MOVINGAI_ROWS = (*ALGORITHMS, GEODESIC)
GEODESIC_NOTE = (
    "*EH-ACO (geodesic)* is not the paper's algorithm: EH-ACO with the d(g, target) of eq "
    "(8)/(9) replaced by the exact shortest-path distance around obstacles and epsilon "
    "0.05 (`ColonyParams.geodesic()`, the ROS node's default), same seeds as the other rows; "
    "every row labelled *EH-ACO (paper, Euclidean)* uses the paper's Euclidean d."
)


def f(x: Any, nd: int = 3, pct: bool = False) -> str:
    """Format a number (None/inf -> '–')."""
    if x is None:
        return "–"
    if isinstance(x, (int, float)) and not math.isfinite(x):
        return "–"
    if isinstance(x, int) and not isinstance(x, bool):
        return str(x)
    s = f"{x:.{nd}f}"
    return s + (" %" if pct else "")


def g(d: dict | None, *keys: str) -> Any:
    for k in keys:
        if d is None:
            return None
        d = d.get(k)
    return d


def table(header: list[str], rows: list[list[Any]]) -> str:
    out = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(out)


def red(before: float | None, after: float | None) -> float | None:
    if before is None or after is None or not before:
        return None
    return 100.0 * (before - after) / before


def verdict(ok: bool | None) -> str:
    return "n/a" if ok is None else ("**agrees**" if ok else "**disagrees**")


def claim_row(name: str, claim: str, algs: dict[str, Any], eh: str = "ehaco") -> list[str]:
    """One row of Exp. 5's claims table: the paper's claim, our numbers and the verdict,
    with `eh` standing for EH-ACO (the default or the unbounded-backtracking variant).

    "Better" means solving clearly more runs (> 5 points), else a lower median cost/opt.
    """

    def med(alg: str, key: str = "ratio_stats") -> float:
        v = algs[alg][key]["median"]
        return math.inf if v is None else v

    def better(a: str, b: str) -> bool:
        sa, sb = algs[a]["success_rate"], algs[b]["success_rate"]
        if abs(sa - sb) > 0.05:
            return sa > sb
        return med(a) < med(b)

    shown = (
        ("aco", "aco-pdg", "two-stage", eh) if name in ("general", "room") else ("two-stage", eh)
    )
    nums = "; ".join(
        f"{LABELS[a]} {100 * algs[a]['success_rate']:.0f} % solved, "
        f"x{f(algs[a]['ratio_stats']['median'])}, {f(algs[a]['time_stats']['median'], 3)} s"
        for a in shown
    )
    label = name if eh == "ehaco" else f"{name} ({LABELS[eh]})"
    t_ratio = med(eh, "time_stats") / med("two-stage", "time_stats")
    if name == "complex":
        c_ok = med(eh) < med("two-stage")
        slow = f"slower: {verdict(t_ratio > 1)} ({t_ratio:.1f} x"
        slow += ", more than 'a little')" if t_ratio > 2 else ")"
        return [label, claim, nums, f"cost: {verdict(c_ok)}; {slow}"]
    if name == "large":
        c_ok = med(eh) < med("two-stage")
        return [
            label,
            claim,
            nums,
            f"cost: {verdict(c_ok)}; time: {verdict(t_ratio < 1)} ({t_ratio:.1f} x)",
        ]
    ok = all(better(a, b) for a in ("two-stage", eh) for b in ("aco", "aco-pdg"))
    return [label, claim, nums, verdict(ok)]


class Report:
    def __init__(self, out: Path, md: Path) -> None:
        self.out = out
        self.md = md
        self.data: dict[str, dict[str, Any]] = {}
        self.summary: list[str] = []  # one line per claim checked, filled by the sections
        for name in ORDER:
            p = out / "results" / f"{name}.json"
            if p.exists():
                self.data[name] = json.loads(p.read_text())

    def rel(self, path: Path) -> str:
        return Path(os.path.relpath(path, self.md.parent)).as_posix()

    def fig(self, name: str) -> str:
        rel = os.path.relpath(self.out / "figures" / name, self.md.parent)
        return f"![{name}]({Path(rel).as_posix()})"

    def provenance(self, d: dict[str, Any]) -> str:
        q = " (quick form)" if d.get("quick") else ""
        return f"*Produced by* `{d['command']}`{q} *on {d['date']}, {d['wall_s']} s wall clock.*"

    # ------------------------------------------------------------------ sections

    def visibility(self, d: dict[str, Any]) -> str:
        s = [
            f"{d['map']}, start {tuple(d['start'])}, goal {tuple(d['goal'])}, optimum "
            f"{d['optimum']:.4f}. One ant, alpha 1, epsilon 0.5 (Euclidean d), backtracking on, "
            f"no diffusion/merging/shortcut, stop at the first arrival; {d['n_runs']} seeded "
            "runs per cell, means. *Distance cost* is the arriving ant's path (dead-end "
            "branches removed by backtracking), as the paper's numbers imply (cost ~ 1.2 x "
            "visited grids)."
        ]
        rows = []
        verdicts = []
        for beta in (1.0, 5.0):
            cs = {c["visibility"]: c for c in d["cases"] if c["beta"] == beta}
            pp = d["paper"][str(beta)]
            for key, label, nd in (
                ("visited", "visited grids", 1),
                ("time", "time [s]", 4),
                ("cost", "distance cost", 2),
                ("ratio", "cost / optimum", 3),
            ):
                o = g(cs, "original", "stats", key, "mean")
                i = g(cs, "improved", "stats", key, "mean")
                ours = red(o, i)
                paper = pp.get(key)
                rows.append(
                    [
                        f"beta={beta:g}",
                        label,
                        f(paper[0], nd) if paper else "–",
                        f(paper[1], nd) if paper else "–",
                        f(paper[2], 2, True) if paper else "–",
                        f(o, nd),
                        f(i, nd),
                        f(ours, 2, True),
                    ]
                )
                if paper and ours is not None and key != "time":
                    verdicts.append(
                        f"beta={beta:g}, {label}: paper -{paper[2]:.1f} %, ours "
                        f"{'-' if ours >= 0 else '+'}{abs(ours):.1f} % -> "
                        f"{verdict(ours > 0)} in direction; "
                        f"{'within' if abs(ours - paper[2]) <= 10 else 'not within'} 10 "
                        f"points of the paper's reduction"
                    )
        s.append(
            table(
                [
                    "beta",
                    "metric",
                    "paper original",
                    "paper improved",
                    "paper reduced",
                    "ours original (eq 8)",
                    "ours improved (eq 9)",
                    "ours reduced",
                ],
                rows,
            )
        )
        s.append(
            "Times are not comparable with the paper's (single-threaded MATLAB on an "
            "i5 2.3 GHz vs compiled numba here); only the reduction is."
        )
        s.append("\n".join(f"- {v}" for v in verdicts))
        self.summary += [f"Exp. 1 (Table 2), {v}" for v in verdicts]
        s.append(self.fig("visibility_paths.png"))
        return "\n\n".join(s)

    def _toggle(self, d: dict[str, Any], switch: str, paper_key_note: str, tag: str) -> str:
        opt = d["optimum"]
        p = d["paper"]
        s = [
            f"{d['map']}, start {tuple(d['start'])}, goal {tuple(d['goal'])}, Dijkstra optimum "
            f"**{opt:.4f}**. {d['n_runs']} seeded runs per row. *isolated*: eq (9) + "
            f"backtracking, only {switch} toggled; *full EH-ACO*: every other strategy on "
            "(merging, shortcut, diffusion as applicable)."
        ]
        rows = []
        for vname in ("isolated", "full EH-ACO"):
            for state in ("off", "on"):
                r = d["results"][f"{vname}/{state}"]
                rows.append(
                    [
                        vname,
                        state,
                        f(p[state], 4),
                        f(p[state] / opt, 3) + "*",
                        f(r["cost_stats"]["mean"], 4),
                        f(r["cost_stats"]["median"], 4),
                        f(r["ratio_stats"]["median"], 3),
                        f(r["ratio_stats"]["p95"], 3),
                        f"{r['hit_optimum']}/{r['cost_stats']['n']}",
                        f(r["time_stats"]["median"], 4),
                    ]
                )
        s.append(
            table(
                [
                    "variant",
                    switch,
                    "paper final cost",
                    "paper / our optimum",
                    "ours mean",
                    "ours median",
                    "cost/opt median",
                    "cost/opt p95",
                    "runs at optimum",
                    "time median [s]",
                ],
                rows,
            )
        )
        lines = []
        for vname in ("isolated", "full EH-ACO"):
            o = d["results"][f"{vname}/off"]["cost_stats"]["mean"]
            n = d["results"][f"{vname}/on"]["cost_stats"]["mean"]
            ours = red(o, n)
            r_off, r_on = d["results"][f"{vname}/off"], d["results"][f"{vname}/on"]
            lines.append(
                f"- {vname}: paper {switch} on reduces the final cost by "
                f"{p['reduced']:.2f} %; ours (means) {f(ours, 2, True)} -> "
                f"{verdict(None if ours is None else ours > 0)} (test: ours > 0; runs at "
                f"the optimum: off {r_off['hit_optimum']}, on {r_on['hit_optimum']} of "
                f"{r_on['cost_stats']['n']})"
            )
        s.append("\n".join(lines))
        self.summary += [f"{tag} {ln[2:]}" for ln in lines]
        s.append(
            f"\\* The paper's map is not published: its costs are on its own map, ours on "
            f"ours; the ratio column divides the paper's cost by *our* optimum only to "
            f"show the scale. {paper_key_note}"
        )
        return "\n\n".join(s)

    def diffusion(self, d: dict[str, Any]) -> str:
        s = self._toggle(
            d,
            "diffusion",
            "The paper's text gives 37.4588, its Fig. 7 caption 37.4558 (= 12 + 18 sqrt 2).",
            "Exp. 2 (Fig. 7)",
        )
        return (
            s
            + "\n\n"
            + self.fig("diffusion_pheromone.png")
            + "\n\n"
            + self.fig("diffusion_convergence.png")
        )

    def merging(self, d: dict[str, Any]) -> str:
        s = self._toggle(d, "merging", "", "Exp. 4 (Fig. 8)")
        return (
            s
            + "\n\n"
            + self.fig("merging_paths.png")
            + "\n\n"
            + self.fig("merging_convergence.png")
        )

    def backtracking(self, d: dict[str, Any]) -> str:
        s = [
            f"Success rate, eq (14), of 50 ants in one iteration; alpha 50, beta 1, eq (9) "
            f"with epsilon 0.5; maps from Exp. 2's generator at three sizes; mean "
            f"(sd) over {d['n_runs']} seeded runs."
        ]
        rows = []
        lines = []
        for size, r in d["results"].items():
            pp = d["paper"][size]
            off, on = r["off"]["rate"], r["on"]["rate"]
            rows.append(
                [
                    f"{size}x{size}",
                    r["map"],
                    f"{pp[0]} %",
                    f"{f(off['mean'], 1)} % ({f(off['sd'], 1)})",
                    f"{pp[1]} %",
                    f"{f(on['mean'], 1)} % ({f(on['sd'], 1)})",
                ]
            )
            lines.append(
                f"- {size}x{size}: with backtracking {f(on['mean'], 1)} % (paper 100 %) "
                f"-> {verdict(on['mean'] >= 99.999)}; without {f(off['mean'], 1)} % "
                f"(paper {pp[0]} %) -> {verdict(abs(off['mean'] - pp[0]) <= 10)} "
                f"(test: within 10 points)"
            )
        s.append(
            table(
                [
                    "map",
                    "our map",
                    "paper no backtracking",
                    "ours no backtracking",
                    "paper backtracking",
                    "ours backtracking",
                ],
                rows,
            )
        )
        s.append("\n".join(lines))
        self.summary += [f"Exp. 3 (Table 3) {ln[2:]}" for ln in lines]
        s.append(
            "The level of the no-backtracking rate depends entirely on the map (how many "
            "concave traps a goal-directed ant meets); the paper's maps are not published, "
            "so only the trend (falling with map size, 100 % with backtracking) is "
            "comparable."
        )
        s.append(self.fig("backtracking_success.png"))
        return "\n\n".join(s)

    def compare(self, d: dict[str, Any]) -> str:
        claims = self._claims(d)
        self.summary += [f"Exp. 5 (Fig. 10), map {r[0]}: {r[1]} -> {r[3]}" for r in claims]
        s = [
            f"Table 4 parameters (10 ants, 50 iterations; alpha/beta per column; epsilon 0.5 "
            f"for EH-ACO), start top-left, goal bottom-right, {d['runs']} seeded runs per "
            f"algorithm ({d['large_runs']} on the large map). *time* is the whole run "
            f"(50 iterations, preprocessing included); *time to best* is when the final "
            f"path was first found. *EH-ACO* uses the core's adaptive step budget (an ant "
            f"that walks more than 4 x the mean walk of the arrived ants counts as lost); "
            f"*EH-ACO, unbounded backtracking* is the paper's algorithm without that budget "
            f"({d.get('large_runs_unbounded', '–')} runs on the large map). "
            f"{GEODESIC_NOTE} {RECONSTRUCTION_NOTE}"
        ]
        for m in d["maps"]:
            rows = []
            for alg in (a for a in (*ALGORITHMS, GEODESIC, UNBOUNDED) if a in m["algorithms"]):
                a = m["algorithms"][alg]
                rows.append(
                    [
                        LABELS[alg],
                        f"{100 * a['success_rate']:.0f} %",
                        f(a["ratio_stats"]["median"]),
                        f(a["ratio_stats"]["p95"]),
                        f(a["ratio_stats"]["max"]),
                        f"{a['hit_optimum']}/{len(a['cost'])}",
                        f(a["time_stats"]["median"], 4),
                        f(a["time_to_best_stats"]["median"], 4),
                        f(sum(a["lost_ants"]) / len(a["lost_ants"]), 1),
                    ]
                )
            s.append(
                f"**Map ({'abcd'[d['maps'].index(m)]}) {m['name']}**: {m['description']}; "
                f"optimum {m['optimum']:.4f}.\n\n"
                + table(
                    [
                        "algorithm",
                        "success",
                        "cost/opt median",
                        "p95",
                        "max",
                        "runs at optimum",
                        "time median [s]",
                        "time to best [s]",
                        "lost ants / run (of 500)",
                    ],
                    rows,
                )
            )
        s.append(
            "**The paper's claims (Sect. 4.2, Fig. 10) against our numbers:**\n\n"
            + table(["map", "paper's claim", "our numbers", "verdict"], claims)
        )
        s.append(self.fig("compare_maps.png"))
        s.append(self.fig("compare_scatter.png"))
        return "\n\n".join(s)

    @staticmethod
    def _claims(d: dict[str, Any]) -> list[list[str]]:
        rows = []
        for m in d["maps"]:
            for eh in ("ehaco", UNBOUNDED):
                if eh in m["algorithms"]:
                    rows.append(claim_row(m["name"], d["claims"][m["name"]], m["algorithms"], eh))
        return rows

    def liu(self, d: dict[str, Any]) -> str:
        opt = d["optimum"]
        s = [
            f"`{d['map']}` (Liu et al. 2017 Fig. 13), start {tuple(d['start'])}, goal "
            f"{tuple(d['goal'])}; Dijkstra optimum {opt:.4f} (Liu: {d['paper_optimum']}). "
            f"Table 4 parameters, 50 iterations, {d['runs']} seeded runs. Liu's metrics "
            f"(1-based iterations): x1 = first iteration with the optimum, x2 = iteration "
            f"from which every iteration finds it, x3 = iteration of convergence, l2 = "
            f"converged length. {RECONSTRUCTION_NOTE}"
        ]
        rows = []
        ib = any(a.get("iteration_best_available") for a in d["algorithms"].values())
        for alg in ALGORITHMS:
            a = d["algorithms"][alg]
            rows.append(
                [
                    LABELS[alg],
                    f(a["x1"]["mean"], 2),
                    f(a["x2"]["mean"], 2),
                    f(a["x3"]["mean"], 2),
                    f(a["l2"]["mean"], 4),
                    f(a["l2"]["mean"] / opt if a["l2"]["mean"] else None, 4),
                    f"{a['optimum_runs']}/{d['runs']}",
                    f"{a['success_runs']}/{d['runs']}",
                    f(a["time"]["median"], 4),
                ]
            )
        for name, p in d["paper"].items():
            rows.append(
                [
                    f"*Liu: {name}*",
                    p["x1"],
                    p["x2"],
                    p["x3"],
                    f(p["l2"], 4),
                    f(p["l2"] / opt, 4),
                    p["optimum_runs"],
                    "–",
                    "–",
                ]
            )
        s.append(
            table(
                [
                    "algorithm",
                    "x1 (mean)",
                    "x2 (mean)",
                    "x3 (mean)",
                    "l2 (mean)",
                    "l2 / opt",
                    "runs reaching the optimum",
                    "runs with a path",
                    "time median [s]",
                ],
                rows,
            )
        )
        if not ib:
            s.append(
                "x2 is not reported: it needs each iteration's own best path, and the core "
                "reports only the best-so-far (`PlanResult.history`); with an elitist "
                "best-so-far x2 = x1 by construction. Here x3 is the iteration of the "
                "last improvement and l2 the final best-so-far. x1 is averaged over the "
                "runs that reach the optimum. Liu's rows use Liu's own settings "
                "(alpha 1.1, beta 12, rho 0.5, 200 iterations, 10 trials), ours Table 4's "
                "(alpha 2.1, beta 12, rho 0.1, 50 iterations)."
            )
        pdg = d["algorithms"]["aco-pdg"]
        line = (
            f"Liu: ACO-PDG reaches the optimum in 10/10 runs; ours {pdg['optimum_runs']}/"
            f"{d['runs']} -> {verdict(pdg['optimum_runs'] >= 0.9 * d['runs'])} (>= 90 %)"
        )
        self.summary.append(f"Exp. 6 (Liu 2017 Table 1) {line}")
        s.append(
            f"- {line}.\n"
            f"- Liu: standard ACO in 3/10; ours {d['algorithms']['aco']['optimum_runs']}/"
            f"{d['runs']} (Table 4's beta 12 with eq (8) makes traditional ACO strongly "
            f"goal-directed on this small map)."
        )
        s.append(self.fig("liu.png"))
        return "\n\n".join(s)

    def movingai(self, d: dict[str, Any]) -> str:
        st = d["settings"]
        s = [
            f"Moving AI maps (`data/movingai`, see `data/ATTRIBUTION.md`): for each map, "
            f"{st['k_small']} scenario rows (maps <= 256 cells a side, {st['seeds_small']} "
            f"seeds each) or {st['k_large']} rows (larger maps, {st['seeds_large']} seeds "
            f"each), buckets spread from shortest to longest (rule in "
            f"`lab/ehaco_lab/experiments/movingai.py`); optimum = the .scen file's optimal length. "
            f"ROS maps (`config/maps`): {st['ros_pairs']} random start/goal pairs per map "
            f"(seed {st['ros_pair_seed']} + map index, largest component, no inflation), "
            f"optimum = Dijkstra. Table 4 parameters for every algorithm. Cost/opt "
            f"statistics are over solved runs only. {GEODESIC_NOTE} {RECONSTRUCTION_NOTE}"
        ]
        for key, title in (("movingai", "Moving AI, all maps"), ("ros", "ROS map_server maps")):
            rows = []
            for alg in MOVINGAI_ROWS:
                a = d[key]["overall"].get(alg)
                if a is None:
                    continue
                self.summary.append(
                    f"Exp. 7 ({title}, no paper claim): {LABELS[alg]} solved "
                    f"{100 * a['success_rate']:.1f} % of {a['runs']} runs, cost/opt median "
                    f"{f(a['ratio']['median'], 4)}, p95 {f(a['ratio']['p95'], 4)}, max "
                    f"{f(a['ratio']['max'], 4)}, median time {f(a['time']['median'], 3)} s"
                )
                rows.append(
                    [
                        LABELS[alg],
                        a["runs"],
                        f"{100 * a['success_rate']:.1f} %",
                        f(a["ratio"]["median"], 4),
                        f(a["ratio"]["p95"], 4),
                        f(a["ratio"]["max"], 4),
                        f(a["time"]["median"], 4),
                        f(a["time"]["p95"], 4),
                        f(a["time"]["max"], 3),
                    ]
                )
            s.append(
                f"**{title}**\n\n"
                + table(
                    [
                        "algorithm",
                        "runs",
                        "success",
                        "cost/opt median",
                        "p95",
                        "max",
                        "time median [s]",
                        "time p95 [s]",
                        "time max [s]",
                    ],
                    rows,
                )
            )
            rows = []
            for mname, per in d[key]["per_map"].items():
                cells = [mname]
                for alg in MOVINGAI_ROWS:
                    a = per.get(alg)
                    cells.append(
                        "–"
                        if a is None
                        else f"{100 * a['success_rate']:.0f} % / {f(a['ratio']['median'], 3)}"
                        f" / {f(a['time']['median'], 3)} s"
                    )
                rows.append(cells)
            s.append(
                f"Per map ({title}): success / median cost/opt / median time\n\n"
                + table(["map", *(LABELS[a] for a in MOVINGAI_ROWS)], rows)
            )
        s.append(self.fig("movingai.png"))
        return "\n\n".join(s)

    def reuse(self, d: dict[str, Any]) -> str:
        s = [
            f"{d['map']}. Change (a): a 3x3 block on the middle of the optimal path; "
            f"(b): goal moved by {tuple(d['goal_shift'])} to the nearest free cell. Cold = "
            f"tau0 everywhere; warm = the original run's final pheromone. Target = the cold "
            f"run's final cost. {d['runs']} seeded runs; Table 4 parameters. Iterations "
            f"and times are medians over the runs that reach the target."
        ]
        rows = []
        for sname, sc in d["scenarios"].items():
            a = sc["algorithms"]["ehaco"]
            self.summary.append(
                f"Exp. 8 ({sname} change, no paper claim): warm EH-ACO reached the cold run's "
                f"final cost in {a['warm_reached']}/{a['cold_solved']} runs, median "
                f"{f(a['warm_iters']['median'], 1)} iterations vs "
                f"{f(a['cold_iters']['median'], 1)} cold"
            )
            for alg in ALGORITHMS:
                a = sc["algorithms"][alg]
                rows.append(
                    [
                        sname,
                        LABELS[alg],
                        f"{a['cold_solved']}/{a['runs']}",
                        f(a["cold_iters"]["median"], 1),
                        f(a["warm_iters"]["median"], 1),
                        f"{a['warm_reached']}/{a['cold_solved']}",
                        f(a["cold_time"]["median"], 4),
                        f(a["warm_time"]["median"], 4),
                        f(a["cold_ratio"]["median"], 4),
                        f(a["warm_ratio"]["median"], 4),
                        f"{a['warm_better']}/{a['warm_worse']}",
                    ]
                )
        s.append(
            table(
                [
                    "change",
                    "algorithm",
                    "cold solved",
                    "cold iters to final",
                    "warm iters to cold final",
                    "warm reached it",
                    "cold time [s]",
                    "warm time [s]",
                    "cold cost/opt",
                    "warm cost/opt",
                    "warm better / worse",
                ],
                rows,
            )
        )
        s.append("The paper makes no claim here (it lists pheromone reuse as further work).")
        s.append(self.fig("reuse.png"))
        return "\n\n".join(s)

    def sensitivity(self, d: dict[str, Any]) -> str:
        v = d["visibility"]
        s = [
            f"(a) Exp. 1's protocol ({v['map']}, one ant, first arrival), {d['runs']} runs "
            f"per row, means. eq (8) has no epsilon."
        ]
        rows = []
        for c in v["cases"]:
            rows.append(
                [
                    f"{c['beta']:g}",
                    c["heuristic"],
                    "eq 8" if c["visibility"] == "original" else f"eq 9, eps={c['epsilon']:g}",
                    f(c["stats"]["visited"]["mean"], 1),
                    f(c["stats"]["ratio"]["mean"], 3),
                    f(c["stats"]["time"]["mean"], 5),
                ]
            )
        s.append(
            table(["beta", "metric", "visibility", "visited grids", "cost/opt", "time [s]"], rows)
        )
        m = d["movingai"]
        s.append(
            f"(b) Full EH-ACO (Table 4) on the Moving AI maps <= 256 cells a side, "
            f"{m['problems']} scenario rows x {m['seeds']} seeds per variant."
        )
        rows = []
        for name, a in m["overall"].items():
            rows.append(
                [
                    name,
                    a["runs"],
                    f"{100 * a['success_rate']:.1f} %",
                    f(a["ratio"]["median"], 4),
                    f(a["ratio"]["p95"], 4),
                    f(a["ratio"]["max"], 4),
                    f"{a['optimal_runs']}/{a['runs']}",
                    f(a["time"]["median"], 4),
                ]
            )
        s.append(
            table(
                [
                    "metric / epsilon",
                    "runs",
                    "success",
                    "cost/opt median",
                    "p95",
                    "max",
                    "runs at optimum",
                    "time median [s]",
                ],
                rows,
            )
        )
        s.append(self.fig("sensitivity.png"))
        return "\n\n".join(s)

    def scaling(self, d: dict[str, Any]) -> str:
        algs = d["algorithms"]
        s = [
            f"Square generated maps, sides {', '.join(str(x) for x in d['sides'])}; kinds: "
            + "; ".join(f"*{k}* `mapgen.{v}`" for k, v in d["kinds"].items())
            + ". Start/goal: the free cells nearest the opposite corners "
            "(`common.corner_cells`). Table 4 parameters (10 ants, 50 iterations) for "
            f"{', '.join(LABELS[a] for a in algs)}; {d['seeds_full']} seeds per point up to "
            f"side 1000, {d['seeds_huge']} above; every colony run capped with `time_budget` "
            f"= {d['time_budget_s']:g} s (a capped run reports its best path so far; the "
            "*capped* column counts them). *Dijkstra* is one scipy "
            "`csgraph.dijkstra` call computing the full single-source tree from the start on "
            "`ehaco_lab.oracle.grid_graph` (the same move graph); building that graph is "
            "timed separately (*graph build*) and not included. Times are wall-clock "
            f"seconds on a shared machine (medians over seeds). {GEODESIC_NOTE} "
            f"{RECONSTRUCTION_NOTE}"
        ]
        rows = []
        for p in d["points"]:
            cells = [p["kind"], p["side"], f"{p['cells']:,}", f(p["optimum"], 1)]
            cells += [f(p["graph_build_s"], 3), f(p["dijkstra_s"], 3)]
            capped: dict[str, int] = {}
            for alg in algs:
                a = p["algorithms"][alg]
                n_cap = sum(1 for r in a["stop_reason"] if r == "time_budget")
                if n_cap:
                    capped[LABELS[alg]] = n_cap
                cells += [f(a["time_stats"]["median"], 3), f(a["ratio_stats"]["median"], 4)]
            cells.append(
                f"{sum(capped.values())}/{p['seeds'] * len(algs)}"
                + "".join(f" ({n} {lab})" for lab, n in capped.items())
            )
            rows.append(cells)
            for lab, n in capped.items():
                self.summary.append(
                    f"Exp. 10 ({p['kind']} {p['side']}x{p['side']}, no paper claim): {n} of "
                    f"{p['seeds']} {lab} runs stopped at the {d['time_budget_s']:g} s time "
                    "budget; their time and cost/opt are the capped run's"
                )
        header = ["kind", "side", "cells", "optimum", "graph build [s]", "Dijkstra [s]"]
        for alg in algs:
            header += [f"{LABELS[alg]} time [s]", f"{LABELS[alg]} cost/opt"]
        header.append("capped runs")
        s.append(table(header, rows))
        s.append(self.fig("scaling.png"))
        return "\n\n".join(s)

    def clearance(self, d: dict[str, Any]) -> str:
        st = d["settings"]
        tw, tc, tl = st["default_weight"], st["target_clearance_m"], st["target_length_ratio"]
        s = [
            "The ROS node's request without ROS (`lab/ehaco_lab/experiments/clearance.py`): "
            f"`Pipeline.plan_cells` with robot_radius {st['robot_radius_m']:g} m, "
            f"inflation_radius {st['inflation_radius_m']:g} m, cost_scaling_factor "
            f"{st['cost_scaling_factor']:g}, occupied_threshold {st['occupied_threshold']}; "
            "EH-ACO (geodesic) with the node's colony defaults (10 ants, 50 iterations, no "
            f"time budget, seeds {', '.join(str(x) for x in st['seeds'])}); the node's final "
            "path `resample(smooth_path(free, path, cost, cost_weight), 1.0)`. Maps: *room* "
            "(hand-made 10 m x 5 m room, a shelf and three pillars, two fixed diagonal "
            "crossings), *rooms* / *offices* (seeded `mapgen.room_map` layouts at 0.05 m/cell), "
            f"and the ROS maps of `config/maps` with {st['pairs_per_map']} seeded start/goal "
            f"pair(s) each (seed {st['pair_seed']} + map index, largest region of the inflated "
            f"mask, >= {st['pair_separation']:g} x its larger side apart). *Clearance*: "
            "distance from the path to the nearest obstacle cell's square (occupied or "
            f"unknown), sampled every {st['sample_step_cells']:g} cell, the first and last "
            f"{st['trim_m']:g} m left out. *Where wide*: samples that some free disc of "
            f"diameter {st['wide_m']:g} m inside the map contains (the free space's opening "
            "by that disc: in a corridor at least that wide, wherever across it). "
            "*length/shortest*: the final path's length over the 8-connected grid optimum "
            "on the inflated mask (any-angle smoothing can go below 1). *time/w0*: plan time "
            "over the weight-0 plan's time on the same pair and seed. Per map and weight: "
            "medians (length, time) and maxima of length over pairs, minima of clearances, "
            "means of mean clearance and of the share >= "
            f"{tc:g} m. *optimum*: the same metrics for the weighted optimum (Dijkstra on the "
            "planner's own weighted move cost, smoothed the same way)."
        ]
        rows = []
        for a in d["summary"]:
            rows.append(
                [
                    a["map"],
                    f"{a['weight']:g}",
                    a["runs"],
                    f(a["length_ratio"]["median"]),
                    f(a["length_ratio"]["max"]),
                    f(a["min_clearance_m"]),
                    f(a["min_clearance_wide_m"]),
                    f(a["mean_clearance_m"]),
                    f(None if a["share_ge_target"] is None else 100 * a["share_ge_target"], 1)
                    + " %",
                    f(a["time_s"]["median"], 3),
                    f(a["time_ratio"]["median"], 2),
                    f(a["optimum_min_clearance_wide_m"]),
                    f(a["optimum_length_ratio"]["max"]),
                ]
            )
        s.append(
            table(
                [
                    "map",
                    "cost_weight",
                    "runs",
                    "length/shortest median",
                    "max",
                    "min clearance [m]",
                    "min clearance where wide [m]",
                    "mean clearance [m]",
                    f"share >= {tc:g} m",
                    "plan time median [s]",
                    "time/w0 median",
                    "optimum: min where wide [m]",
                    "optimum: length/shortest max",
                ],
                rows,
            )
        )
        target = [a for a in d["summary"] if a["weight"] == tw]
        met = [a["map"] for a in target if a["target_met"]]
        missed = [a["map"] for a in target if not a["target_met"]]
        line = (
            f"Target at cost_weight {tw:g} (the node's default; min clearance where wide >= "
            f"{tc:g} m and length <= {tl:g} x shortest on every pair): met on "
            f"{', '.join(met) or 'none'}; missed on {', '.join(missed) or 'none'}"
        )
        self.summary.append(f"Exp. 11 (no paper claim): {line}")
        s.append(line + ".")
        rows = []
        for r in d["rows"]:
            if r["weight"] != tw:
                continue
            ok = (
                r["min_clearance_wide_m"] is not None
                and r["min_clearance_wide_m"] >= tc - 1e-9
                and r["length_ratio"] <= tl + 1e-9
            )
            rows.append(
                [
                    r["map"],
                    r["pair"],
                    r["seed"],
                    "yes" if ok else "**no**",
                    f(r["length_ratio"]),
                    f(r["min_clearance_wide_m"]),
                    f(r["optimum_length_ratio"]),
                    f(r["optimum_min_clearance_wide_m"]),
                    f(r["worst_free_width_m"], 2),
                    f(r["worst_from_start_m"], 2),
                    f(r["worst_from_goal_m"], 2),
                    f(r["start_clearance_m"], 2),
                    f(r["goal_clearance_m"], 2),
                ]
            )
        s.append(
            f"Every run at cost_weight {tw:g}, with what explains a miss: the weighted "
            "optimum's numbers (if it misses too, the cost model and not the colony sets the "
            "path), the narrowest free chord through the sample that sets the min clearance "
            "where wide, that sample's distance to the start and goal, and their own "
            "clearance.\n\n"
            + table(
                [
                    "map",
                    "pair",
                    "seed",
                    "target met",
                    "length/shortest",
                    "min where wide [m]",
                    "optimum length/shortest",
                    "optimum min where wide [m]",
                    "free chord at worst [m]",
                    "worst to start [m]",
                    "worst to goal [m]",
                    "start clearance [m]",
                    "goal clearance [m]",
                ],
                rows,
            )
        )
        s.append(
            "Figures: the map (black occupied, dark grey unknown, light grey the robot_radius "
            "inflation, row 0 at the bottom as in RViz), the final path for each cost_weight, "
            "start red, goal green."
        )
        s += [self.fig(x) for x in d["figures"]]
        return "\n\n".join(s)

    # ------------------------------------------------------------------ document

    def render(self) -> str:
        titles = {
            "visibility": "1. Visibility enhancement (Sect. 4.1.1, Table 2)",
            "diffusion": "2. Pheromone diffusion (Sect. 4.1.2, Fig. 7)",
            "backtracking": "3. Backtracking (Sect. 4.1.3, Table 3)",
            "merging": "4. Path merging (Sect. 4.1.4, Fig. 8)",
            "compare": "5. The four algorithms (Sect. 4.2, Table 4, Fig. 9/10)",
            "liu": "6. Liu et al. 2017's 20x20 map",
            "movingai": "7. Moving AI and ROS maps against the optimum",
            "reuse": "8. Pheromone reuse when re-planning",
            "sensitivity": "9. Sensitivity to epsilon and the metric",
            "scaling": "10. Scaling with the map size",
            "clearance": "11. Clearance of the node's path vs cost_weight",
        }
        any_d = next(iter(self.data.values()), None)
        mach = any_d["machine"] if any_d else {}
        parts = [
            "# EH-ACO: reproduced experiments and benchmarks",
            "*Generated by `python -m ehaco_lab` (`lab/ehaco_lab/experiments/report.py`) from "
            "`results/*.json` next to this file; do not edit by hand. Re-run any section with "
            "the command shown under it.*",
            "**Machine**: " + ", ".join(f"{k} {v}" for k, v in mach.items()) if mach else "",
            "**Conventions.** Cells are (row, col), row 0 at the top; start/goal at opposite "
            "corners (the paper's (1, N) -> (N, 1)). Moves: 8-connected, cost 1 / sqrt 2, no "
            "corner cutting, for every algorithm and for the optimum (Dijkstra, "
            "`scipy.sparse.csgraph`, or the Moving AI .scen optimum, which uses the same "
            "rule). *cost/opt* = path length / optimum (1.000 = optimal). Times are wall-clock "
            "seconds per run on the machine above, taken on a shared machine (2 cores shared "
            "with other jobs, including other benchmarks, so treat them as +-20 %), including "
            "each algorithm's preprocessing. The paper's maps are "
            "not public: ours are generated with documented seeds "
            "(`lab/ehaco_lab/experiments/mapgen.py`) or bundled with attribution. "
            "Every choice where "
            f"the sources are silent is in [BASELINES.md]({self.rel(BASELINES_MD)}). "
            + RECONSTRUCTION_NOTE,
        ]
        if self.data:
            rows = [
                [
                    titles[n].split(" (")[0],
                    f"`{d['command']}`" + (" (quick)" if d["quick"] else ""),
                    d["date"],
                    f"{d['wall_s']} s",
                ]
                for n, d in self.data.items()
            ]
            parts.append(
                "**Runs in this file**\n\n"
                + table(["experiment", "command", "date", "wall time"], rows)
            )
        sections = []
        for name in ORDER:
            sections.append(f"## {titles[name]}")
            d = self.data.get(name)
            if d is None:
                sections.append(f"*Not run yet:* `python -m ehaco_lab {name}`.")
                continue
            sections.append(self.provenance(d))
            sections.append(getattr(self, name)(d))
        if self.summary:
            parts.append(
                "## Summary: the paper's claims against our numbers\n\n"
                'Each line is computed from the tables below ("agrees" / "disagrees" are '
                "tests stated in the line, not judgement calls).\n\n"
                + "\n".join(f"- {ln}" for ln in self.summary)
            )
        parts += sections
        return "\n\n".join(p for p in parts if p) + "\n"


def write_report(out: Path, md: Path | None = None) -> Path:
    """Render OUT/results/*.json into `md` (default OUT/RESULTS.md); returns the path."""
    md = md if md is not None else out / "RESULTS.md"
    md.parent.mkdir(parents=True, exist_ok=True)
    md.write_text(Report(out, md).render())
    return md
