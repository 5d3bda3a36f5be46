#!/usr/bin/env python3
"""The installed package's size: its lines, by kind, per module, against the project's
target of at most 9,000 lines (benchmarks/README.md, Summary).

Every `.py` file under `ehaco_ros/` is counted (what `colcon build` installs; the lab and
the tests are not). A line is one of: blank, a comment (its first non-blank character is
`#`), a docstring's (a module's, class's or function's leading string literal), or code.
The physical count, all four kinds, is what the target names. Not part of the lab:
the tests import every lab module, and Hypothesis draws from their constants.

    .venv/bin/python scripts/package_size.py [--top N]
"""

from __future__ import annotations

import argparse
import ast
import sys
from dataclasses import dataclass
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "ehaco_ros"
TARGET_LINES = 9000


@dataclass
class Count:
    """Lines of one module by kind."""

    path: str
    blank: int = 0
    comment: int = 0
    docstring: int = 0
    code: int = 0

    @property
    def physical(self) -> int:
        """Every line of the file."""
        return self.blank + self.comment + self.docstring + self.code


def docstring_lines(tree: ast.Module) -> set[int]:
    """The 1-based line numbers that docstrings span in `tree`.

    Parameters
    ----------
    tree : ast.Module
        A parsed module.

    Returns
    -------
    set of int
        Lines of the module's, its classes' and its functions' docstrings.
    """
    lines: set[int] = set()
    for node in ast.walk(tree):
        if not isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
            continue
        first = node.body[0] if node.body else None
        if (
            isinstance(first, ast.Expr)
            and isinstance(first.value, ast.Constant)
            and isinstance(first.value.value, str)
        ):
            lines.update(range(first.lineno, (first.end_lineno or first.lineno) + 1))
    return lines


def count(path: Path, root: Path = PACKAGE) -> Count:
    """The lines of one Python file by kind.

    Parameters
    ----------
    path : Path
        A `.py` file.
    root : Path, optional
        The folder its reported path is relative to.

    Returns
    -------
    Count
    """
    text = path.read_text(encoding="utf-8")
    docs = docstring_lines(ast.parse(text))
    got = Count(str(path.relative_to(root.parent)))
    for i, line in enumerate(text.splitlines(), 1):
        s = line.strip()
        if not s:
            got.blank += 1
        elif i in docs:
            got.docstring += 1
        elif s.startswith("#"):
            got.comment += 1
        else:
            got.code += 1
    return got


def main(argv: list[str] | None = None) -> int:
    """Print the package's lines by kind, its largest modules and the target.

    Parameters
    ----------
    argv : list of str, optional
        Command-line arguments (`--top N`).

    Returns
    -------
    int
        0.
    """
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--top", type=int, default=10, help="largest modules to list")
    args = ap.parse_args(argv)
    counts = [count(p) for p in sorted(PACKAGE.rglob("*.py"))]
    kinds = ("blank", "comment", "docstring", "code")
    total = Count("all", *(sum(getattr(c, k) for c in counts) for k in kinds))
    print(f"{len(counts)} modules under {PACKAGE.name}/")
    print(f"{'physical':>9} {'code':>6} {'docs':>6} {'comment':>7} {'blank':>6}  module")
    for c in [total, *sorted(counts, key=lambda c: -c.physical)[: args.top]]:
        print(f"{c.physical:9d} {c.code:6d} {c.docstring:6d} {c.comment:7d} {c.blank:6d}  {c.path}")
    verdict = "PASS" if total.physical <= TARGET_LINES else "MISS"
    print(
        f"target <= {TARGET_LINES:,} lines: {total.physical:,} physical {verdict} "
        f"({total.code:,} of them code)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
