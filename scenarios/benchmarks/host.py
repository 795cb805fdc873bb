"""What the host withheld, and what a process used.

Steal time is the CPU time a virtual machine's host ran something else while this machine's
CPUs wanted to run (Linux's `/proc/stat`, its 8th number per CPU). A process's CPU time
(`/proc/PID/stat`) counts all its threads, those that ended too: a recording's writer starts
and ends Rerun's threads with each file.

On a shared virtual machine, work on one CPU can cost another: here, with the episode's thread
held to one CPU, a bare episode beside a process that worked 2 ms of every 10 on the other CPU
ran 138 ms slower (of 529 ms), of which 130 ms was steal on the episode's own CPU. Timings
taken while the host withholds time say more about the host than about the code.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

PROC_STAT = Path("/proc/stat")
PROC_PID_STAT = "/proc/{pid}/stat"
STEAL_FIELD = 8
"""The steal column's place on a `cpu` line (after the name: user nice system idle iowait
irq softirq steal)."""
UTIME_FIELD = 11
"""`utime`'s place after a `/proc/PID/stat` line's command name (field 14 of the line; `stime`
follows)."""


def steal_seconds(stat_text: str, ticks_per_second: float) -> float | None:
    """All CPUs' steal time so far, from `/proc/stat`'s text (its first, all-CPU line), in
    seconds; None if the text has no such column (an older kernel, not Linux)."""
    for line in stat_text.splitlines():
        fields = line.split()
        if fields and fields[0] == "cpu":
            if len(fields) <= STEAL_FIELD:
                return None
            try:
                return int(fields[STEAL_FIELD]) / ticks_per_second
            except ValueError:
                return None
    return None


def _read_in_ticks(path: Path, parse: Callable[[str, float], float | None]) -> float | None:
    """`parse` of a `/proc` file's text and the clock ticks per second, or None where the file
    or the tick rate cannot be read."""
    try:
        text = path.read_text()
        ticks = float(os.sysconf("SC_CLK_TCK"))
    except (OSError, ValueError, AttributeError):
        return None
    return parse(text, ticks)


def host_steal_s() -> float | None:
    """This machine's steal time so far (seconds, all CPUs, in clock ticks: 10 ms here), or
    None where the system does not report it."""
    return _read_in_ticks(PROC_STAT, steal_seconds)


def process_cpu_seconds(stat_text: str, ticks_per_second: float) -> float | None:
    """A process's user and system CPU time so far, all its threads, from its
    `/proc/PID/stat` text, in seconds; None if the text is not such a line. The fields are
    counted after the command name's closing parenthesis: the name may hold spaces and
    parentheses itself."""
    _, closing, rest = stat_text.rpartition(")")
    fields = rest.split()
    if not closing or len(fields) <= UTIME_FIELD + 1:
        return None
    try:
        return (int(fields[UTIME_FIELD]) + int(fields[UTIME_FIELD + 1])) / ticks_per_second
    except ValueError:
        return None


def process_cpu_s(pid: int) -> float | None:
    """The CPU time process `pid` has used so far (seconds, in clock ticks: 10 ms here), or
    None where it is gone or the system does not say."""
    return _read_in_ticks(Path(PROC_PID_STAT.format(pid=pid)), process_cpu_seconds)
