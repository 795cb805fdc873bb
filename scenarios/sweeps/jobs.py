"""Playing a sweep's jobs in a worker: one episode's JSON line, never an exception.

`execute` never raises for what an episode does (faults, exceptions): it returns a line with
`status` ok, fault or error.
"""

from __future__ import annotations

import os
import socket
import time
import traceback
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from scenarios.sweeps.job import CRASH_EXIT, HANG_S, EpisodeJob


def _worker_name() -> str:
    return f"{socket.gethostname()}:{os.getpid()}"


def line(job: EpisodeJob, outcome: dict[str, Any], wall_s: float, sim_s: float,
         attempts: int = 1) -> dict[str, Any]:
    """The JSON line of a finished episode; `timing` holds everything that varies run to run."""
    return {
        "mode": job.mode,
        "key": job.key(),
        "outcome": outcome,
        "attempts": attempts,
        "timing": {"wall_s": wall_s, "sim_s": sim_s, "worker": _worker_name()},
    }


def error_record(job: EpisodeJob, fault_type: str, message: str, attempts: int = 1,
                 wall_s: float = 0.0) -> dict[str, Any]:
    """The line of an episode that did not finish: its worker died, hung, or raised."""
    outcome: dict[str, Any] = {
        "status": "error",
        "built_goal": None,
        "success": False,
        "fault_type": fault_type,
        "error": message,
    }
    if job.mode == "physical":
        outcome.update(symbolic_built_goal=None, symbolic_success=False,
                       perceived_matches_intended=False)
    else:
        outcome.update(abstentions=0)
    return line(job, outcome, wall_s, 0.0, attempts)


def warm(mode: str) -> None:
    """Import what the mode's episodes need, once per worker process."""
    import scenarios.symbolic

    if mode == "physical":
        import mujoco  # noqa: F401

        import scenarios.episode
        import scenarios.worlds.physical  # noqa: F401


def execute(job: EpisodeJob) -> dict[str, Any]:
    """Play one job; its line (never raises for what the episode does)."""
    if job.crash == "exit":
        os._exit(CRASH_EXIT)
    if job.crash == "hang":
        time.sleep(HANG_S)
    start = time.perf_counter()
    try:
        if job.mode == "physical":
            outcome, sim_s = _physical(job)
        else:
            outcome, sim_s = _symbolic(job), 0.0
    except Exception as exc:  # a bug in one episode is that episode's error, not the sweep's
        where = traceback.extract_tb(exc.__traceback__)[-1]
        message = f"{type(exc).__name__} at {Path(where.filename).name}:{where.lineno}: {exc}"
        return error_record(job, type(exc).__name__, message,
                            wall_s=time.perf_counter() - start)
    return line(job, outcome, time.perf_counter() - start, sim_s)


def execute_batch(jobs: Sequence[EpisodeJob]) -> list[dict[str, Any]]:
    """Several jobs in one task (symbolic episodes are too short to ship one by one)."""
    return [execute(job) for job in jobs]


def _symbolic(job: EpisodeJob) -> dict[str, Any]:
    from scenarios.symbolic import prior_for, run_episode

    result = run_episode(
        job.goals, job.true_goal, prior_for(job.goals, job.prior), job.human, job.robot,
        seed=job.policy_seed, start=job.start, robot_options=dict(job.robot_options),
        **dict(job.model),
    )
    return {
        "status": result.status,
        "built_goal": result.built_goal,
        "success": result.success,
        "abstentions": result.abstentions,
        "fault_type": result.error["type"] if result.error else None,
        "error": None if result.error is None else result.error.get("message"),
    }


def _physical(job: EpisodeJob) -> tuple[dict[str, Any], float]:
    from scenarios.sweeps.physical import play

    outcome = play(job)
    return (
        {
            "status": outcome.status,
            "built_goal": outcome.built_goal,
            "success": outcome.success,
            "symbolic_built_goal": outcome.symbolic_built_goal,
            "symbolic_success": outcome.symbolic_success,
            "fault_type": outcome.fault_type,
            "error": outcome.error,
            "perceived_matches_intended": outcome.perceived_matches_intended,
            "abstentions": outcome.abstentions,
        },
        outcome.sim_s,
    )
