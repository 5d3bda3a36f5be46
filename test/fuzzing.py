"""Shared pieces of the property-based fuzz tests (test/core/test_fuzz.py and
test/ros/test_fuzz_messages.py): the hypothesis settings, hostile floats, the one-line
error check.

`FUZZ_EXAMPLES` scales the number of examples (default 1).
"""

from __future__ import annotations

import os

from hypothesis import HealthCheck, settings
from hypothesis import strategies as st

SCALE = float(os.environ.get("FUZZ_EXAMPLES", "1"))


def fuzz(n: int):
    """Hypothesis settings: n examples (times FUZZ_EXAMPLES), no deadline (numba, load)."""
    return settings(
        max_examples=max(1, int(n * SCALE)),
        deadline=None,
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
    )


hostile = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -0.0, 1e-300, 5e-324, -1e-9, 1.7e308, -1.7e308, 3.4e38]),
)


def one_line(e: Exception) -> None:
    assert str(e) and "\n" not in str(e), repr(e)
