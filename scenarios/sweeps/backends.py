"""Where a sweep's tasks run: in this process, in a pool of worker processes, or on Ray.

A task is a tuple of jobs (one physical episode; a batch of symbolic ones). Every backend hands
each finished job's line to `on_done` as soon as its task returns, in no fixed order, and never
lets one job stop the sweep:
- a job that raises is an `error` line already (`jobs.execute` catches it);
- a worker that dies under a task (segfault, os._exit, a lost Ray node) gets that task tried
  once more on a fresh worker (`MAX_ATTEMPTS`; a batch is split into single jobs first), then
  each job left is an `error` line of type `WorkerDied`; retries are counted;
- a task that runs past `timeout_s` per job has its worker killed; a batch is retried as single
  jobs, a single job becomes an `error` line of type `EpisodeTimeout` (it would hang again).
Workers are long-lived: each imports MuJoCo once (`jobs.warm`) and plays task after task.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import signal
import sys
import time
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from multiprocessing.connection import Connection, wait
from typing import Any, Protocol

from scenarios.sweeps.job import EpisodeJob
from scenarios.sweeps.jobs import error_record, execute, execute_batch, warm

Task = tuple[EpisodeJob, ...]
OnDone = Callable[[list[dict[str, Any]]], None]

MAX_ATTEMPTS = 2
"""Tries of a task whose worker died: a lost worker may be the machine's fault (a Ray node
gone), a second death under the same job is the job's."""
POLL_S = 0.25  # how often the dispatch loops look at timeouts when nothing finishes
BACKENDS: tuple[str, ...] = ("pool", "ray")


class Backend(Protocol):
    """Runs tasks, hands every job's line to `on_done`; counts `retries` (jobs requeued)."""

    name: str
    workers: int
    retries: int

    def run(self, tasks: Sequence[Task], on_done: OnDone) -> None: ...


def _with_attempts(lines: list[dict[str, Any]], attempts: int) -> list[dict[str, Any]]:
    for one in lines:
        one["attempts"] = attempts
    return lines


def _died(task: Task, attempts: int, how: str) -> list[dict[str, Any]]:
    return [error_record(j, "WorkerDied", f"WorkerDied: {how} (attempt {attempts})", attempts)
            for j in task]


def _timed_out(task: Task, attempts: int, limit_s: float) -> list[dict[str, Any]]:
    return [error_record(j, "EpisodeTimeout",
                         f"EpisodeTimeout: no result after {limit_s:.0f} s; worker killed",
                         attempts, wall_s=limit_s)
            for j in task]


def _retry(task: Task, attempts: int) -> list[tuple[Task, int]]:
    """A died task, requeued: a batch as single jobs, so one bad job takes only itself down."""
    return [((job,), attempts + 1) for job in task]


class InlineBackend:
    """Each job in this process, one after another (symbolic sweeps on one worker)."""

    name = "inline"
    workers = 1

    def __init__(self) -> None:
        self.retries = 0

    def run(self, tasks: Sequence[Task], on_done: OnDone) -> None:
        for task in tasks:
            for job in task:
                on_done([execute(replace(job, crash=None))])  # no crashing the driver


def _serve(conn: Connection, mode: str) -> None:
    """A pool worker: import once, then play tasks until told to stop (None) or orphaned."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the driver's to handle
    warm(mode)
    conn.send("ready")  # episode timeouts count from here, not from the imports
    while True:
        try:
            task = conn.recv()
        except (EOFError, OSError):
            return
        if task is None:
            return
        conn.send(execute_batch(task))


@dataclass
class _Slot:
    """A pool worker and the task it is playing, if any."""

    process: Any  # multiprocessing's SpawnProcess
    conn: Connection
    task: Task | None = None
    attempts: int = 0
    started: float = 0.0
    ready: bool = False


class WorkerStartError(RuntimeError):
    """A worker process died before it could play anything: the sweep cannot run."""


class ProcessBackend:
    """A pool of spawned worker processes (one EGL context and one MuJoCo import each)."""

    name = "pool"

    def __init__(self, workers: int, mode: str, timeout_s: float | None) -> None:
        self.workers = workers
        self.mode = mode
        self.timeout_s = timeout_s
        self.retries = 0
        self._ctx = multiprocessing.get_context("spawn")

    def _spawn(self) -> _Slot:
        parent, child = self._ctx.Pipe()
        process = self._ctx.Process(target=_serve, args=(child, self.mode), daemon=True)
        process.start()
        child.close()
        return _Slot(process, parent)

    def run(self, tasks: Sequence[Task], on_done: OnDone) -> None:
        queue: deque[tuple[Task, int]] = deque((t, 1) for t in tasks)
        slots = [self._spawn() for _ in range(min(self.workers, len(queue)))]
        try:
            while queue or any(s.task is not None for s in slots):
                for s in slots:
                    if not s.ready and s.conn.poll(POLL_S / 10):
                        try:
                            s.ready = s.conn.recv() == "ready"
                        except (EOFError, OSError):
                            raise WorkerStartError(
                                f"a sweep worker died while starting (exit status "
                                f"{s.process.exitcode}); see its output above"
                            ) from None
                    if s.ready and s.task is None and queue:
                        s.task, s.attempts = queue.popleft()
                        s.started = time.monotonic()
                        s.conn.send(s.task)
                busy = [s for s in slots if s.task is not None or not s.ready]
                wait([s.conn for s in busy] + [s.process.sentinel for s in busy], POLL_S)
                kept: list[_Slot] = []
                for s in slots:
                    if s.task is None:
                        kept.append(s)
                        continue
                    task, attempts = s.task, s.attempts
                    if s.conn.poll():
                        try:
                            lines = s.conn.recv()
                        except (EOFError, OSError):
                            pass  # it died; handled below
                        else:
                            s.task = None
                            on_done(_with_attempts(lines, attempts))
                            kept.append(s)
                            continue
                    limit = None if self.timeout_s is None else self.timeout_s * len(task)
                    if s.process.is_alive() and (
                        limit is None or time.monotonic() - s.started < limit
                    ):
                        kept.append(s)
                        continue
                    if s.process.is_alive():  # past its time: kill it, record the timeout
                        s.process.kill()
                        s.process.join()
                        if len(task) > 1:
                            self.retries += len(task)
                            queue.extendleft(reversed(_retry(task, attempts)))
                        else:
                            on_done(_timed_out(task, attempts, self.timeout_s or 0.0))
                    else:
                        s.process.join()
                        how = f"worker process exited with status {s.process.exitcode}"
                        if attempts < MAX_ATTEMPTS:
                            self.retries += len(task)
                            queue.extendleft(reversed(_retry(task, attempts)))
                        else:
                            on_done(_died(task, attempts, how))
                    s.conn.close()
                    if queue:
                        kept.append(self._spawn())
                slots = kept
        finally:
            for s in slots:
                try:
                    s.conn.send(None)
                except OSError:
                    pass
            for s in slots:
                s.process.join(timeout=2.0)
                if s.process.is_alive():
                    s.process.kill()
                    s.process.join()
                s.conn.close()


class _RayWorker:
    """A Ray actor: imports once, then plays the tasks it is sent."""

    def __init__(self, mode: str) -> None:
        warm(mode)

    def ready(self) -> int:
        return os.getpid()

    def run(self, task: Task) -> list[dict[str, Any]]:
        return execute_batch(task)


class RayBackend:
    """Ray actors, one per CPU the sweep uses; a local instance unless `address` is given."""

    name = "ray"

    def __init__(self, workers: int | None, mode: str, timeout_s: float | None,
                 address: str | None) -> None:
        self.workers = workers or 0  # 0: as many as the cluster has CPUs (known after init)
        self.mode = mode
        self.timeout_s = timeout_s
        self.address = address
        self.retries = 0
        self.restarts = 0
        self._owns = False  # this backend called ray.init, so it calls ray.shutdown

    def connect(self) -> None:
        """Start or join Ray; size the pool of actors."""
        import logging

        import ray

        os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")  # no reporting home from sweeps
        if not ray.is_initialized():  # else: a caller's instance (tests share one)
            self._owns = True
            if self.address:
                try:
                    ray.init(address=self.address, logging_level=logging.WARNING)
                except Exception as exc:  # refused, unreachable, wrong token: one line, exit 2
                    from scenarios.parsing import CliError

                    first = (str(exc).strip().splitlines() or [type(exc).__name__])[0]
                    raise CliError(f"--address {self.address!r}: cannot join the Ray cluster: "
                                   f"{first}") from None
            else:
                # "local": a new instance, never one found in /tmp/ray or RAY_ADDRESS
                ray.init(address="local", num_cpus=self.workers or os.cpu_count() or 1,
                         include_dashboard=False, logging_level=logging.WARNING)
        if not self.workers:
            self.workers = max(1, int(ray.cluster_resources().get("CPU", 1)))

    def run(self, tasks: Sequence[Task], on_done: OnDone) -> None:
        # Ray prints its own notices (a worker died, ...) on stdout: keep stdout for --json
        with contextlib.redirect_stdout(sys.stderr):
            self._run(tasks, on_done)

    def _run(self, tasks: Sequence[Task], on_done: OnDone) -> None:
        import ray
        from ray.exceptions import RayActorError, RayTaskError

        self.connect()
        actor_class: Any = ray.remote(num_cpus=1, max_restarts=0, max_task_retries=0)(_RayWorker)
        queue: deque[tuple[Task, int]] = deque((t, 1) for t in tasks)
        count = min(self.workers, len(queue))
        idle: list[Any] = [actor_class.remote(self.mode) for _ in range(count)]
        ray.get([a.ready.remote() for a in idle])  # timeouts count from here, not the imports
        actors = list(idle)
        flying: dict[Any, tuple[Any, Task, int, float]] = {}

        def lost(actor: Any) -> None:
            actors.remove(actor)
            ray.kill(actor, no_restart=True)
            if queue or flying:
                self.restarts += 1
                fresh = actor_class.remote(self.mode)
                ray.get(fresh.ready.remote())
                actors.append(fresh)
                idle.append(fresh)

        try:
            while queue or flying:
                while idle and queue:
                    actor = idle.pop()
                    task, attempts = queue.popleft()
                    flying[actor.run.remote(task)] = (actor, task, attempts, time.monotonic())
                ready, _ = ray.wait(list(flying), num_returns=1, timeout=POLL_S)
                for ref in ready:
                    actor, task, attempts, _started = flying.pop(ref)
                    try:
                        lines = ray.get(ref)
                    except RayActorError as exc:
                        if attempts < MAX_ATTEMPTS:
                            self.retries += len(task)
                            queue.extendleft(reversed(_retry(task, attempts)))
                        else:
                            on_done(_died(task, attempts, f"Ray actor died ({type(exc).__name__})"))
                        lost(actor)
                    except RayTaskError as exc:  # execute() catches episodes' errors: a bug
                        on_done([error_record(j, type(exc.cause).__name__, str(exc.cause),
                                              attempts) for j in task])
                        idle.append(actor)
                    else:
                        on_done(_with_attempts(lines, attempts))
                        idle.append(actor)
                if self.timeout_s is not None:
                    now = time.monotonic()
                    for ref, (actor, task, attempts, started) in list(flying.items()):
                        if now - started > self.timeout_s * len(task):
                            del flying[ref]
                            if len(task) > 1:
                                self.retries += len(task)
                                queue.extendleft(reversed(_retry(task, attempts)))
                            else:
                                on_done(_timed_out(task, attempts, self.timeout_s))
                            lost(actor)
        finally:
            for actor in actors:
                ray.kill(actor, no_restart=True)
            if self._owns:
                ray.shutdown()


def make_backend(name: str, workers: int, mode: str, timeout_s: float | None,
                 address: str | None, workers_given: bool) -> Backend:
    """The backend a sweep asked for: `pool` (inline for one symbolic worker) or `ray`."""
    if name == "ray":
        return RayBackend(workers if workers_given else None, mode, timeout_s, address)
    if mode == "symbolic" and workers <= 1:
        return InlineBackend()
    return ProcessBackend(workers, mode, timeout_s)
