"""Run the jobs that have no line yet, stream each line to the store, report progress."""

from __future__ import annotations

import math
import sys
import time
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, TextIO

from scenarios.sweeps.backends import Backend, Task
from scenarios.sweeps.job import EpisodeJob, key_id
from scenarios.sweeps.store import Store

TASKS_PER_WORKER = 8
"""Symbolic batches per worker: enough to balance uneven batches, few enough that shipping a
task (~ms on Ray) stays small beside the batch's work (an episode is ~0.2 ms)."""
MAX_BATCH = 2000  # symbolic episodes per task at most: a lost task loses at most this many
PROGRESS_EVERY_S = 0.5  # progress redraws at most this often (a tty)
PROGRESS_LOG_EVERY_S = 10.0  # ... and this often when stderr is a file


@dataclass(frozen=True)
class RunStats:
    """What this invocation did (the lines themselves are in the store or in `lines`)."""

    total: int
    resumed: int  # episodes that already had a line
    ran: int
    retries: int
    wall_s: float


def batches(jobs: Sequence[EpisodeJob], mode: str, workers: int) -> list[Task]:
    """Physical: one task per episode. Symbolic: batches, TASKS_PER_WORKER per worker."""
    if mode == "physical" or not jobs:
        return [(j,) for j in jobs]
    size = max(1, min(MAX_BATCH, math.ceil(len(jobs) / (max(1, workers) * TASKS_PER_WORKER))))
    return [tuple(jobs[i : i + size]) for i in range(0, len(jobs), size)]


class Progress:
    """done/total, rate, ETA and faults so far, on stderr."""

    def __init__(self, label: str, total: int, resumed: int, stream: TextIO | None = None):
        self.label = label
        self.total = total
        self.done = resumed
        self.resumed = resumed
        self.faults: Counter[str] = Counter()
        self.stream = stream or sys.stderr
        self.start = time.monotonic()
        self._last = 0.0
        self._tty = bool(getattr(self.stream, "isatty", lambda: False)())

    def update(self, lines: list[dict[str, Any]], retries: int = 0) -> None:
        self.done += len(lines)
        for one in lines:
            fault = one["outcome"].get("fault_type")
            if fault:
                self.faults[fault] += 1
        now = time.monotonic()
        final = self.done >= self.total
        every = PROGRESS_EVERY_S if self._tty else PROGRESS_LOG_EVERY_S
        if not final and now - self._last < every:
            return
        self._last = now
        self.stream.write(("\r" if self._tty else "") + self.line(retries)
                          + ("\n" if final or not self._tty else ""))
        self.stream.flush()

    def line(self, retries: int = 0) -> str:
        ran = self.done - self.resumed
        elapsed = time.monotonic() - self.start
        rate = ran / elapsed if elapsed > 0 else 0.0
        left = self.total - self.done
        eta = f"{left / rate:.0f} s" if rate > 0 else "?"
        faults = sum(self.faults.values())
        kinds = ", ".join(f"{k} {v}" for k, v in self.faults.most_common(3))
        text = (f"[{self.label}] {self.done}/{self.total} episodes, {rate:.2f}/s, ETA {eta}, "
                f"faults {faults}" + (f" ({kinds})" if kinds else ""))
        if retries:
            text += f", retries {retries}"
        return text


def run(
    jobs: Sequence[EpisodeJob],
    backend: Backend,
    store: Store | None,
    progress: Progress | None = None,
    sink: list[dict[str, Any]] | None = None,
) -> RunStats:
    """Run the jobs the store has no line for; every finished line goes to the store at once
    (and to `sink`, when given). Ctrl-C stops the backend's workers and propagates."""
    mode = jobs[0].mode if jobs else "symbolic"
    done = store.done() if store is not None else set()
    pending = [j for j in jobs if key_id(j.key()) not in done]
    resumed = len(jobs) - len(pending)
    start = time.monotonic()

    def on_done(lines: list[dict[str, Any]]) -> None:
        for one in lines:
            if store is not None:
                store.append(one)
            if sink is not None:
                sink.append(one)
        if progress is not None:
            progress.update(lines, backend.retries)

    if store is not None:
        store.open()
    try:
        if pending:
            connect = getattr(backend, "connect", None)
            if connect is not None:  # Ray: the pool's size is the cluster's, known once joined
                connect()
            backend.run(batches(pending, mode, backend.workers or 1), on_done)
    finally:
        if store is not None:
            store.close()
    return RunStats(len(jobs), resumed, len(pending), backend.retries, time.monotonic() - start)
