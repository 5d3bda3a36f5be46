"""The user-facing docs: README.md stays short, its Quick start stays two commands, and
README.md, docs/*.md and benchmarks/README.md speak of the project only (no machine
paths, issue numbers, sessions or hosting details). docs/RESULTS.md and docs/results/
are generated and CHANGELOG.md is a history, so they are not checked here."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
README = REPO / "README.md"
README_MAX_LINES = 200
QUICK_START = ["bash scripts/demo.sh", "bash scripts/test.sh"]

# Generated reports and the history are exempt.
EXEMPT = {REPO / "docs" / "RESULTS.md", REPO / "CHANGELOG.md"}

# A commit hash: a 7-40 digit hex word with at least one digit and one letter (so that
# plain numbers and English words such as "defaced" are not taken for one).
COMMIT_HASH = re.compile(r"\b(?=[0-9a-f]*[0-9])(?=[0-9a-f]*[a-f])[0-9a-f]{7,40}\b")

# What the docs must not say: machine paths, issue-tracker references, sessions, hosting.
FORBIDDEN = {
    "a /tmp/ path": re.compile(r"/tmp/"),
    "a /work/ path": re.compile(r"/work/"),
    "a /home/ path": re.compile(r"/home/"),
    "an issue number": re.compile(r"\bissue #", re.IGNORECASE),
    "a session": re.compile(r"\bsessions?\b", re.IGNORECASE),
    "the virtualisation host": re.compile(r"firecracker", re.IGNORECASE),
}


def user_docs() -> list[Path]:
    """README.md, docs/*.md (not under docs/results/) and benchmarks/README.md."""
    docs = [README, *sorted((REPO / "docs").glob("*.md")), REPO / "benchmarks" / "README.md"]
    return [p for p in docs if p not in EXEMPT]


def commit_hashes(text: str) -> list[str]:
    return COMMIT_HASH.findall(text)


def forbidden_phrases(text: str) -> list[tuple[int, str, str]]:
    """(line number, what, line) for every forbidden phrase in `text`."""
    found = []
    for number, line in enumerate(text.splitlines(), 1):
        for what, pattern in FORBIDDEN.items():
            if pattern.search(line):
                found.append((number, what, line.strip()))
    return found


def quick_start_commands(text: str) -> list[str]:
    """The commands of the first code block under '## Quick start' (comments dropped)."""
    section = re.search(r"^## Quick start\n(.*?)(?=^## |\Z)", text, re.MULTILINE | re.DOTALL)
    if section is None:
        return []
    block = re.search(r"^```[a-z]*\n(.*?)^```", section.group(1), re.MULTILINE | re.DOTALL)
    if block is None:
        return []
    commands = []
    for line in block.group(1).splitlines():
        command = line.split("#", 1)[0].strip()
        if command:
            commands.append(command)
    return commands


def test_readme_is_at_most_200_lines():
    lines = README.read_text(encoding="utf-8").splitlines()
    assert len(lines) <= README_MAX_LINES, f"README.md has {len(lines)} lines"


def test_readme_quotes_no_commit_hash():
    assert commit_hashes(README.read_text(encoding="utf-8")) == []


def test_readme_quick_start_is_the_two_commands():
    assert quick_start_commands(README.read_text(encoding="utf-8")) == QUICK_START


def readme_package_size(text: str) -> tuple[int, int] | None:
    """(physical, code) lines of the package as README.md's "Not met" item quotes them."""
    m = re.search(r"a\s+package\s+of\s+9,000\s+lines\s+\(([\d,]+);\s+([\d,]+)\s+of\s+code", text)
    return None if m is None else (int(m[1].replace(",", "")), int(m[2].replace(",", "")))


def test_readme_quotes_the_package_size_that_package_size_counts():
    out = subprocess.run(
        [sys.executable, str(REPO / "scripts" / "package_size.py"), "--top", "0"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    m = re.search(r"lines: ([\d,]+) physical \w+ \(([\d,]+) of them code\)", out)
    assert m is not None, out
    counted = (int(m[1].replace(",", "")), int(m[2].replace(",", "")))
    assert readme_package_size(README.read_text(encoding="utf-8")) == counted


def test_user_docs_are_checked():
    names = {p.relative_to(REPO).as_posix() for p in user_docs()}
    assert {"README.md", "docs/NODE.md", "docs/RELIABILITY.md", "benchmarks/README.md"} <= names
    assert "docs/RESULTS.md" not in names


@pytest.mark.parametrize("path", user_docs(), ids=lambda p: p.relative_to(REPO).as_posix())
def test_docs_speak_of_the_project_only(path):
    assert forbidden_phrases(path.read_text(encoding="utf-8")) == []


def test_checks_catch_bad_text():
    """Each check fails on a text that breaks it, so the tests above can fail."""
    assert commit_hashes("measured at 3d8094f on a quiet machine") == ["3d8094f"]
    assert commit_hashes("full hash 85b7f54aa0c1d2e3f4a5b6c7d8e9f0a1b2c3d4e5") != []
    assert commit_hashes("10 000 plans, 1367622 free cells, a defaced map") == []
    bad = (
        "run with --json /tmp/core.json\n"
        "see /work/main/out and /home/user/ws\n"
        "Reliability (issue #5)\n"
        "in the same session\n"
        "a shared Firecracker VM\n"
    )
    found = {what for _, what, _ in forbidden_phrases(bad)}
    assert found == set(FORBIDDEN)
    assert forbidden_phrases("Supersession uses a generation counter") == []
    long_quick_start = "## Quick start\n\n```bash\nbash scripts/demo.sh\npip install x\n```\n"
    assert quick_start_commands(long_quick_start) != QUICK_START
    assert quick_start_commands("## Quick start\n\nno block\n") == []
    good = "## Quick start\n\n```bash\nbash scripts/demo.sh  # a\nbash scripts/test.sh\n```\n"
    assert quick_start_commands(good) == QUICK_START
    assert readme_package_size("a package of 9,000 lines (17,097; 8,672 of code") == (17097, 8672)
    assert readme_package_size("a package of 9,000 lines") is None
