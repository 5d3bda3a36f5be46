"""Exp. 2 and 4 (Sect. 4.1.2 / 4.1.4, Fig. 7 / 8): one strategy off and on, alone and in
the full EH-ACO."""

from __future__ import annotations

from typing import Any

from ehaco_lab.experiments.report.page import Page, number, reduction, table, verdict


def toggle_section(
    d: dict[str, Any], page: Page, switch: str, paper_key_note: str, tag: str
) -> str:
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
                    number(p[state], 4),
                    number(p[state] / opt, 3) + "*",
                    number(r["cost_stats"]["mean"], 4),
                    number(r["cost_stats"]["median"], 4),
                    number(r["ratio_stats"]["median"], 3),
                    number(r["ratio_stats"]["p95"], 3),
                    f"{r['hit_optimum']}/{r['cost_stats']['n']}",
                    number(r["time_stats"]["median"], 4),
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
        ours = reduction(o, n)
        r_off, r_on = d["results"][f"{vname}/off"], d["results"][f"{vname}/on"]
        lines.append(
            f"- {vname}: paper {switch} on reduces the final cost by "
            f"{p['reduced']:.2f} %; ours (means) {number(ours, 2, True)} -> "
            f"{verdict(None if ours is None else ours > 0)} (test: ours > 0; runs at "
            f"the optimum: off {r_off['hit_optimum']}, on {r_on['hit_optimum']} of "
            f"{r_on['cost_stats']['n']})"
        )
    s.append("\n".join(lines))
    page.summary += [f"{tag} {ln[2:]}" for ln in lines]
    s.append(
        f"\\* The paper's map is not published: its costs are on its own map, ours on "
        f"ours; the ratio column divides the paper's cost by *our* optimum only to "
        f"show the scale. {paper_key_note}"
    )
    return "\n\n".join(s)


def diffusion(d: dict[str, Any], page: Page) -> str:
    s = toggle_section(
        d,
        page,
        "diffusion",
        "The paper's text gives 37.4588, its Fig. 7 caption 37.4558 (= 12 + 18 sqrt 2).",
        "Exp. 2 (Fig. 7)",
    )
    return (
        s
        + "\n\n"
        + page.fig("diffusion_pheromone.png")
        + "\n\n"
        + page.fig("diffusion_convergence.png")
    )


def merging(d: dict[str, Any], page: Page) -> str:
    s = toggle_section(d, page, "merging", "", "Exp. 4 (Fig. 8)")
    return s + "\n\n" + page.fig("merging_paths.png") + "\n\n" + page.fig("merging_convergence.png")
