"""One robot's episode of `ppbr-sim run`, as a worker plays it: the progress line, the step
journal, DIR/<robot>.json written atomically, and the record of an interrupted episode."""

from __future__ import annotations

import contextlib
import json
import signal
import sys
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TextIO

from scenarios.journal import (
    JOURNAL_SUFFIX,
    JournalObserver,
    jsonable,
    write_json,
)
from scenarios.observers import DEFAULT_RECORD_HZ


class ProgressBar:
    """One line on stderr per robot, redrawn in place on a terminal (one line per update when
    several robots play at once, so their lines do not overwrite each other)."""

    def __init__(
        self, label: str, stream: TextIO | None = None, width: int = 24, redraw: bool = True
    ) -> None:
        # Look sys.stderr up at call time: it is replaced under test capture and redirection.
        self.stream = stream if stream is not None else sys.stderr
        self.label, self.width = label, width
        self.tty = redraw and self.stream.isatty()
        self.start = time.perf_counter()
        self._last = ""

    def __call__(self, done: int, total: int, text: str) -> None:
        filled = int(self.width * done / max(total, 1))
        bar = "#" * filled + "-" * (self.width - filled)
        line = (
            f"[{self.label:>10}] |{bar}| {done}/{total} blocks  {text:<28.28}"
            f" {time.perf_counter() - self.start:6.1f} s"
        )
        if self.tty:
            self.stream.write("\r" + line)
        elif text != self._last:
            self.stream.write(line + "\n")
        self._last = text
        self.stream.flush()

    def finish(self, text: str) -> None:
        """End the line with the outcome."""
        if self.tty:
            self.stream.write("\n")
        self.stream.write(f"[{self.label:>10}] {text}\n")
        self.stream.flush()


class InterruptOnce:
    """A SIGINT/SIGTERM handler that raises KeyboardInterrupt once and ignores the rest, so a
    second signal (the terminal's Ctrl-C and the parent's forwarded one) cannot cut short the
    writing of the interrupted record."""

    def __init__(self) -> None:
        self.fired = False

    def __call__(self, signum: int, frame: Any) -> None:
        if not self.fired:
            self.fired = True
            raise KeyboardInterrupt


@contextlib.contextmanager
def interrupt_once() -> Iterator[None]:
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    handler = InterruptOnce()
    previous = {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for sig, old in previous.items():
            signal.signal(sig, old)


@dataclass(frozen=True)
class PlayJob:
    """One robot's episode of a `run`, as handed to a worker process."""

    scenario: Any  # scenarios.scenario.Scenario, with its robot set
    out: Path
    video: bool
    record: bool
    redraw: bool  # progress redrawn in place (only when robots play one after the other)
    record_hz: float = DEFAULT_RECORD_HZ  # body poses per simulated second in the recording


def json_path(job: PlayJob) -> Path:
    return job.out / f"{job.scenario.robot}.json"


def play(job: PlayJob) -> dict[str, Any]:
    """Play one episode, journal it step by step (DIR/<robot>.steps.jsonl), write
    DIR/<robot>.json atomically, and return its record. Interrupted (KeyboardInterrupt), it
    still writes the JSON, with status "interrupted" and where, then re-raises."""
    from scenarios.episode import run_episode

    robot = job.scenario.robot
    bar = ProgressBar(robot, redraw=job.redraw)
    journal = JournalObserver(job.out / f"{robot}{JOURNAL_SUFFIX}")
    with interrupt_once():
        try:
            result = run_episode(
                job.scenario,
                rrd_path=job.out / f"{robot}.rrd" if job.record else None,
                video_path=job.out / f"{robot}.mp4" if job.video else None,
                progress=bar,
                record_hz=job.record_hz,
                extra_observers=[journal],
            )
        except KeyboardInterrupt:
            journal.close()
            if journal.result is not None:
                record = record_of(job, journal.result)
            else:  # stopped before the loop began (or after it ended): what is known
                record = interrupted_record(job)
            write_json(json_path(job), record)
            bar.finish(outcome_line(record))
            raise
        finally:
            journal.close()
        record = record_of(job, result)
        try:
            write_json(json_path(job), record)
        except KeyboardInterrupt:  # the episode is over: its whole record, then stop
            write_json(json_path(job), record)
            raise
    bar.finish(outcome_line(record))
    return record


def record_of(job: PlayJob, result: Any) -> dict[str, Any]:
    record = result.to_json()
    robot = job.scenario.robot
    asked = {"rrd": job.record and job.out / f"{robot}.rrd",
             "video": job.video and job.out / f"{robot}.mp4"}
    # An interrupted episode's result never reached run_episode's own file list.
    files = {k: str(v) for k, v in asked.items() if v and Path(v).exists()}
    files["json"] = str(json_path(job))
    files["journal"] = str(job.out / f"{robot}{JOURNAL_SUFFIX}")
    record["files"] = files
    return record


def interrupted_record(job: PlayJob, status: str = "interrupted", where: str = "setup",
                        error_type: str = "KeyboardInterrupt",
                        message: str = "interrupted before the first turn") -> dict[str, Any]:
    """The record of an episode that never reached its first turn."""
    s = job.scenario
    return {
        "world": "physical", "scenario": s.name, "goals": list(s.goals),
        "true_goal": s.true_goal, "prior": s.prior_dict(), "human": s.human, "robot": s.robot,
        "model": jsonable(s.model()), "steps": [], "final_state": [], "built_goal": None,
        "success": False, "status": status, "seed": s.seed,
        "error": {"where": where, "type": error_type, "message": message},
        "files": {"json": str(json_path(job))},
    }  # fmt: skip


def read_record(job: PlayJob) -> dict[str, Any] | None:
    """A job's JSON as its worker wrote it (None: none written)."""
    try:
        return json.loads(json_path(job).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None


def missing_record(job: PlayJob) -> dict[str, Any]:
    """What the parent records for a worker that died without writing its JSON."""
    record = interrupted_record(
        job, status="error", where="worker", error_type="WorkerDied",
        message="the worker process ended without writing its record (see its output above)",
    )  # fmt: skip
    write_json(json_path(job), record)
    return record


def outcome_line(record: dict[str, Any]) -> str:
    """How an episode ended, in one line (never 'built no goal' for one that did not end)."""
    wall = f"{record.get('sim_seconds', 0.0):.1f} s simulated, "
    wall += f"{record.get('wall_seconds', 0.0):.1f} s wall"
    if record["status"] != "ok":
        error = record.get("error") or {}
        return f"{record['status']} at {error.get('where', '?')}: {error.get('type', '')} ({wall})"
    mark = "success" if record["success"] else "failure"
    return f"ok: built {record['built_goal'] or 'no goal'}, {mark} ({wall})"
