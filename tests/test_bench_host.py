"""The host's steal time, read from `/proc/stat`'s text."""

from __future__ import annotations

import pytest

from scenarios.benchmarks import host

STAT = """cpu  6033356 28561 620487 7152539 32421 0 12906 650601 0 0
cpu0 2584725 13656 288991 4040867 4672 0 1977 329883 0 0
cpu1 3448630 14905 331495 3111671 27748 0 10928 320718 0 0
intr 1 2 3
"""


def test_steal_is_the_all_cpu_line_s_eighth_number_in_seconds() -> None:
    assert host.steal_seconds(STAT, 100.0) == pytest.approx(6506.01)
    assert host.steal_seconds(STAT, 1000.0) == pytest.approx(650.601)


@pytest.mark.parametrize("text", [
    "cpu  1 2 3 4 5 6 7\n",  # a kernel without the steal column
    "cpu0 1 2 3 4 5 6 7 8\n",  # no all-CPU line
    "cpu  1 2 3 4 5 6 7 x\n",  # not a number
    "",
])
def test_no_steal_column_is_none_not_zero(text: str) -> None:
    assert host.steal_seconds(text, 100.0) is None


def test_this_machine_s_steal_time_grows_or_is_unreported() -> None:
    first = host.host_steal_s()
    second = host.host_steal_s()
    if first is None:
        assert second is None
    else:
        assert 0.0 <= first <= second
