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


PID_STAT = ("4242 (python (rrd) writer) S 4200 4242 4200 0 -1 4194304 35513 0 12 0 "
            "731 52 0 0 20 0 9 0 1234 567890 4321 18446744073709551615\n")


def test_a_process_s_cpu_time_is_utime_and_stime_after_its_name() -> None:
    """Fields 14 and 15, counted after the name's last parenthesis (the name holds some)."""
    assert host.process_cpu_seconds(PID_STAT, 100.0) == pytest.approx(7.83)
    assert host.process_cpu_seconds(PID_STAT, 1000.0) == pytest.approx(0.783)


@pytest.mark.parametrize("text", [
    "4242 (python) S 4200 4242",  # cut short
    "4242 python S 4200 4242 4200 0 -1 4194304 35513 0 12 0 731 52 0 0",  # no name
    "4242 (python) S 4200 4242 4200 0 -1 4194304 35513 0 12 0 x 52 0 0",  # not a number
    "",
])
def test_no_process_line_is_none(text: str) -> None:
    assert host.process_cpu_seconds(text, 100.0) is None


def test_this_process_s_cpu_time_grows_or_is_unreported() -> None:
    import os

    first = host.process_cpu_s(os.getpid())
    sum(i * i for i in range(200_000))  # some CPU time
    second = host.process_cpu_s(os.getpid())
    if first is None:
        assert second is None
    else:
        assert second is not None and 0.0 < first <= second
    assert host.process_cpu_s(2**22 + 1) is None  # above Linux's largest pid: no such process
