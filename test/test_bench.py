"""The experiment harness (ehaco_lab.experiments): every experiment in --quick form writes its
JSON, CSV and PNG files and its RESULTS.md section; helpers compute what they claim."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from ehaco_lab.experiments import EXPERIMENTS, main
from ehaco_lab.experiments.common import corner_cells, largest_component, summary
from ehaco_lab.experiments.compare import liu_metrics
from ehaco_lab.experiments.mapgen import MAPS, obstacle_map
from ehaco_lab.experiments.movingai import ROS_MAP_INDEX, ros_problems, select_rows
from ehaco_lab.experiments.report import claim_row, write_report
from ehaco_ros.core import reachable
from ehaco_ros.maps import Scenario

REPO = Path(__file__).resolve().parents[1]
PNG = b"\x89PNG\r\n\x1a\n"
CSV_FOR = {
    "visibility": ["visibility"],
    "diffusion": ["diffusion"],
    "backtracking": ["backtracking"],
    "merging": ["merging"],
    "compare": ["compare"],
    "liu": ["liu"],
    "movingai": ["movingai"],
    "reuse": ["reuse"],
    "sensitivity": ["sensitivity_movingai"],
    "scaling": ["scaling"],
    "clearance": ["clearance"],
}


@pytest.fixture(scope="module")
def quick_out(tmp_path_factory) -> Path:
    """One quick run of every experiment (about 15-25 s on 2 cores)."""
    out = tmp_path_factory.mktemp("bench")
    assert main(["all", "--quick", "--out", str(out), "--no-progress"]) == 0
    return out


@pytest.mark.parametrize("name", list(EXPERIMENTS))
def test_quick_experiment_writes_json_csv_png(quick_out, name):
    doc = json.loads((quick_out / "results" / f"{name}.json").read_text())
    assert doc["experiment"] == name and doc["quick"] is True
    assert doc["command"].startswith("python -m ehaco_lab all --quick")
    assert doc["machine"]["cores"] >= 1 and doc["machine"]["cpu"]
    for csv_name in CSV_FOR[name]:
        lines = (quick_out / "results" / f"{csv_name}.csv").read_text().splitlines()
        assert len(lines) >= 2  # header + at least one run
    assert doc["figures"]
    for fig in doc["figures"]:
        data = (quick_out / "figures" / fig).read_bytes()
        assert data[:8] == PNG and len(data) > 5000, fig


def test_quick_report_has_every_section_and_existing_figures(quick_out):
    md = (quick_out / "RESULTS.md").read_text()
    for i in range(1, 11):
        assert f"\n## {i}. " in md
    assert "EH-ACO (geodesic)" in md and "EH-ACO (paper, Euclidean)" in md
    assert "Not run yet" not in md
    assert "Machine" in md and "python -m ehaco_lab" in md
    assert "reconstruction" in md  # Two-stage ACO labelled as ours wherever it appears
    links = [ln.split("](", 1)[1].rstrip(")") for ln in md.splitlines() if ln.startswith("![")]
    assert len(links) >= 10
    for link in links:
        assert (quick_out / link).exists(), link
    # the paper's numbers sit beside ours
    for paper_number in ("44.74", "41.2132", "98 %", "43.46", "30.3848"):
        assert paper_number in md, paper_number


def test_quick_results_are_sane(quick_out):
    r = lambda n: json.loads((quick_out / "results" / f"{n}.json").read_text())  # noqa: E731
    bt = r("backtracking")["results"]
    for size in ("25", "50", "100"):
        assert bt[size]["on"]["rate"]["mean"] == pytest.approx(100.0)  # backtracking: all arrive
    cmp_ = r("compare")
    for m in cmp_["maps"]:
        ts = m["algorithms"]["two-stage"]
        assert ts["success_rate"] == 1.0  # reading A cannot lose an ant
        for a in m["algorithms"].values():
            if a["ratio_stats"]["n"]:
                assert a["ratio_stats"]["min"] >= 1.0 - 1e-9  # never below the optimum
    mv = r("movingai")["movingai"]["overall"]
    assert set(mv) == {"aco", "aco-pdg", "two-stage", "ehaco", "ehaco-geodesic"}
    assert mv["ehaco"]["ratio"]["min"] >= 1.0 - 1e-6


def test_quick_geodesic_rows(quick_out):
    r = lambda n: json.loads((quick_out / "results" / f"{n}.json").read_text())  # noqa: E731
    for m in r("compare")["maps"]:
        geo = m["algorithms"]["ehaco-geodesic"]
        assert geo["params"]["heuristic"] == "geodesic" and geo["params"]["epsilon"] == 0.05
        assert m["algorithms"]["ehaco"]["params"]["heuristic"] == "euclidean"
        assert all(c is not None and math.isfinite(c) for c in geo["cost"]), m["name"]
        assert len(geo["cost"]) == len(m["algorithms"]["ehaco"]["cost"])
        assert geo["ratio_stats"]["min"] >= 1.0 - 1e-9
    doc = r("movingai")
    for key in ("movingai", "ros"):
        geo = doc[key]["overall"]["ehaco-geodesic"]
        assert geo["success_rate"] == 1.0, key
        assert geo["ratio"]["min"] >= 1.0 - 1e-6, key
        for per in doc[key]["per_map"].values():
            assert "ehaco-geodesic" in per
    md = (quick_out / "RESULTS.md").read_text()
    sec5 = md.split("\n## 5. ", 1)[1].split("\n## 6. ", 1)[0]
    sec7 = md.split("\n## 7. ", 1)[1].split("\n## 8. ", 1)[0]
    assert sec5.count("| EH-ACO (geodesic) |") == 4  # one row per map
    # a row of the Moving AI and the ROS overall tables, a column of both per-map tables
    assert sec7.count("| EH-ACO (geodesic) |") == 4


def test_quick_scaling(quick_out):
    doc = json.loads((quick_out / "results" / "scaling.json").read_text())
    pts = {(p["kind"], p["side"]): p for p in doc["points"]}
    assert set(pts) == {(k, n) for k in ("obstacle", "trap") for n in (64, 128)}
    for p in pts.values():
        assert set(p["algorithms"]) == {"ehaco", "ehaco-geodesic", "two-stage"}
        assert p["optimum"] > 0 and p["dijkstra_s"] >= 0 and p["graph_build_s"] >= 0
        for name, a in p["algorithms"].items():
            assert len(a["cost"]) == 1
            assert a["ratio_stats"]["n"] == 1, name  # finite cost
            assert a["ratio_stats"]["min"] >= 1.0 - 1e-9, name
    md = (quick_out / "RESULTS.md").read_text()
    sec = md.split("\n## 10. ", 1)[1]
    assert "scaling.png" in sec and "Dijkstra" in sec and "python -m ehaco_lab" in sec
    assert sec.count("\n| obstacle |") == 2 and sec.count("\n| trap |") == 2


def test_scaling_dijkstra_is_the_optimum():
    from ehaco_lab.experiments.common import optimal_cost
    from ehaco_lab.experiments.scaling import dijkstra_timed

    free = MAPS["general"].make()
    start, goal = corner_cells(free)
    dist, build_s, solve_s = dijkstra_timed(free, start)
    assert dist[goal] == pytest.approx(optimal_cost(free, start, goal))
    assert build_s >= 0 and solve_s >= 0 and np.isinf(dist[~free]).all()


def test_warehouse_is_a_ros_map_with_far_apart_pairs():
    assert ROS_MAP_INDEX["warehouse"] == 4
    assert ROS_MAP_INDEX["willow-2010-02-18-0.10"] == 3  # earlier maps keep their pairs
    probs = ros_problems(2, ("warehouse",))
    assert len(probs) == 2
    from ehaco_ros.maps import load_map

    free = load_map(REPO / "config" / "maps" / "warehouse.yaml").free
    assert free.shape == (1674, 1006)  # rows x columns
    comp = largest_component(free)
    for p in probs:
        assert p.map_name == "warehouse" and p.large
        assert comp[p.start] and comp[p.goal]
        assert math.isfinite(p.optimum) and p.optimum > 0
        assert np.hypot(p.start[0] - p.goal[0], p.start[1] - p.goal[1]) >= 1006 / 3 - 1


def test_report_on_an_empty_directory_lists_what_is_missing(tmp_path):
    assert main(["report", "--out", str(tmp_path)]) == 0
    md = (tmp_path / "RESULTS.md").read_text()
    assert md.count("Not run yet") == len(EXPERIMENTS)


def test_report_md_elsewhere_links_figures_relative_to_it(quick_out, tmp_path):
    md_path = tmp_path / "sub" / "R.md"
    write_report(quick_out, md_path)
    md = md_path.read_text()
    link = next(ln.split("](", 1)[1].rstrip(")") for ln in md.splitlines() if ln.startswith("!["))
    assert (md_path.parent / link).resolve().exists()


def test_published_results_md_is_what_the_report_renders_from_its_results():
    from ehaco_lab.experiments.report.document import render

    docs = REPO / "docs"
    assert render(docs, docs / "RESULTS.md") == (docs / "RESULTS.md").read_text()


def test_report_names_the_labs_command_for_results_of_the_former_one():
    from ehaco_lab.experiments.report.document import runnable

    former = "python -m ehaco_ros bench liu --out docs --no-progress"
    assert runnable(former) == "python -m ehaco_lab liu --out docs --no-progress"
    assert runnable("python -m ehaco_lab liu --quick") == "python -m ehaco_lab liu --quick"


def test_help_and_bad_arguments(capsys):
    with pytest.raises(SystemExit) as e:
        main(["--help"])
    assert e.value.code == 0
    out = capsys.readouterr().out
    for name in EXPERIMENTS:
        assert name in out
    assert "--quick" in out and "--runs" in out and "--out" in out
    assert main(["visibility", "--runs", "0", "--no-progress"]) == 2
    with pytest.raises(SystemExit) as e:
        main(["no-such-experiment"])
    assert e.value.code == 2


def test_python_m_ehaco_lab_help():
    p = subprocess.run(
        [sys.executable, "-m", "ehaco_lab", "--help"],
        capture_output=True,
        text=True,
        cwd=REPO,
        timeout=120,
    )
    assert p.returncode == 0, p.stderr
    assert p.stdout.startswith("usage: python -m ehaco_lab ")
    assert "visibility" in p.stdout and "sensitivity" in p.stdout


# --------------------------------------------------------------------------- helpers


def test_generated_maps_are_seeded_and_connect_the_corners():
    for spec in MAPS.values():
        if spec.name == "large":
            continue
        a, b = spec.make(), spec.make()
        assert np.array_equal(a, b), spec.name
        h, w = a.shape
        assert a[0, 0] and a[h - 1, w - 1] and reachable(a, (0, 0))[h - 1, w - 1], spec.name
        assert 0.1 < 1 - a.mean() < 0.35, spec.name
    assert not np.array_equal(obstacle_map(25, 1), obstacle_map(25, 2))


def test_liu_metrics():
    opt = 30.0
    h = np.array([math.inf, 40, 35, 30, 30, 30])
    m = liu_metrics(h, opt)
    assert (m["x1"], m["x2"], m["x3"], m["l2"]) == (4, None, 4, 30.0)
    m = liu_metrics(np.array([40.0, 33, 33]), opt)
    assert (m["x1"], m["x3"], m["l2"]) == (None, 2, 33.0)
    ib = np.array([40.0, 30, 35, 30, 30, 30])
    m = liu_metrics(np.minimum.accumulate(ib), opt, iteration_best=ib)
    assert (m["x1"], m["x2"], m["x3"], m["l2"]) == (2, 4, 4, 30.0)
    assert liu_metrics(np.array([math.inf, math.inf]), opt)["l2"] is None


def test_select_rows_spreads_over_buckets():
    rows = [Scenario(b, "m", 10, 10, (0, 0), (1, 1), 4.0 * b) for b in range(20) for _ in range(3)]
    picks = select_rows(rows, 5)
    assert [r.bucket for _, r in picks] == [0, 5, 10, 14, 19]
    assert all(rows[i] is r for i, r in picks)
    assert [i for i, _ in picks][0] == 0  # the first row of the bucket


def test_summary_and_components():
    s = summary([1.0, 2.0, math.inf, 3.0])
    assert s["n"] == 3 and s["median"] == 2.0 and s["max"] == 3.0
    assert summary([math.inf])["median"] is None
    free = np.zeros((6, 6), dtype=bool)
    free[0, 0:2] = True
    free[3:6, 3:6] = True
    comp = largest_component(free)
    assert comp.sum() == 9 and not comp[0, 0]
    assert corner_cells(free) == ((3, 3), (5, 5))


def test_claim_verdicts():
    def alg(success, ratio, t):
        return dict(success_rate=success, ratio_stats=dict(median=ratio), time_stats=dict(median=t))

    good = dict(
        aco=alg(0.0, None, 0.1),
        **{"aco-pdg": alg(0.2, 1.5, 0.1)},
        **{"two-stage": alg(1.0, 1.02, 0.2)},
        ehaco=alg(1.0, 1.01, 0.5),
    )
    assert claim_row("general", "c", good)[3] == "**agrees**"
    assert claim_row("complex", "c", good)[3] == (
        "cost: **agrees**; slower: **agrees** (2.5 x, more than 'a little')"
    )
    assert claim_row("large", "c", good)[3] == "cost: **agrees**; time: **disagrees** (2.5 x)"
    fast = dict(good, ehaco=alg(1.0, 1.01, 0.1))
    assert claim_row("large", "c", fast)[3] == "cost: **agrees**; time: **agrees** (0.5 x)"
    bad = dict(good, ehaco=alg(0.1, 1.0, 0.5))
    assert claim_row("room", "c", bad)[3] == "**disagrees**"
