"""The node's make_plan answers equal the recorded golden set (golden_node.py)."""

from __future__ import annotations

import json

import golden_node


def test_make_plan_answers_equal_the_golden_set() -> None:
    stored = json.loads(golden_node.GOLDEN.read_text())
    assert sum(len(v["paths"]) for v in stored.values()) >= 10
    assert all(p for v in stored.values() for p in v["paths"]), "every stored answer is a path"
    now = golden_node.replay(stored, own_context=False)
    for name, v in stored.items():
        for i, (want, got) in enumerate(zip(v["paths"], now[name]["paths"], strict=True)):
            assert got == want, f"{name} query {i}: {len(got)} poses, golden {len(want)}"
