#!/usr/bin/env python3
"""Write what derives from the parameter table (ehaco_ros.settings): config/planner.yaml
and docs/NODE.md's parameter table (between its markers).

    .venv/bin/python scripts/write_parameters.py           # write both
    .venv/bin/python scripts/write_parameters.py --check   # exit 1 if either has drifted

test/test_settings.py runs the check, so a table change without this fails the tests.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ehaco_ros.settings import parameters_table, planner_yaml

REPO = Path(__file__).resolve().parents[1]
YAML = REPO / "config" / "planner.yaml"
NODE_MD = REPO / "docs" / "NODE.md"
BEGIN, END = "<!-- parameters: begin (scripts/write_parameters.py) -->", "<!-- parameters: end -->"


def expected() -> dict[Path, str]:
    """Each derived file's text as the table gives it."""
    yaml_text = YAML.read_text()
    md = NODE_MD.read_text()
    head, rest = md.split(BEGIN, 1)
    _old, tail = rest.split(END, 1)
    return {
        YAML: planner_yaml(yaml_text.split("/**:")[0]),
        NODE_MD: f"{head}{BEGIN}\n{parameters_table()}{END}{tail}",
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--check", action="store_true", help="only report drift (exit 1)")
    args = ap.parse_args(argv)
    drift = [p for p, text in expected().items() if p.read_text() != text]
    if args.check:
        for p in drift:
            print(f"{p.relative_to(REPO)} differs from the parameter table; run {sys.argv[0]}")
        return 1 if drift else 0
    for p, text in expected().items():
        p.write_text(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
