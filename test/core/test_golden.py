"""Every golden configuration (test/core/golden.py) gives exactly its recorded result."""

from __future__ import annotations

import json

import pytest

from test.core import golden

RECORDED = json.loads(golden.GOLDEN.read_text())


@pytest.fixture(scope="module")
def current() -> dict:
    return golden.outputs()


def test_golden_covers_every_configuration() -> None:
    assert sorted(RECORDED) == sorted(cid for cid, _m, _f in golden.configurations())
    assert len(RECORDED) >= 40


@pytest.mark.parametrize("cid", sorted(RECORDED))
def test_golden_output_unchanged(current: dict, cid: str) -> None:
    assert current[cid] == RECORDED[cid]
