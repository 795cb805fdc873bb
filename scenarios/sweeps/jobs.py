"""One episode of a sweep cell, and the JSON line it leaves.

Episode k of cell c draws its policies from the seed sequence (seed, c, k) in both worlds, so
every physical episode has a symbolic twin with the same draws. `execute` never raises for what
an episode does (faults, exceptions): it returns a line with `status` ok, fault or error.
"""

from __future__ import annotations

import json
import math
import os
import socket
import time
import traceback
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

from scenarios.sweep_spec import SweepSpec

if TYPE_CHECKING:
    from scenarios.symbolic import SweepCell

MODES: tuple[str, ...] = ("symbolic", "physical")
CRASH_ENV = "PPBR_SWEEP_CRASH"
"""Test hook: `cell:k[:hang][,...]` episodes whose worker process exits at once (os._exit, as
a segfault would) or, with `:hang`, never returns; read by the driver and carried in the job,
so every backend sees it."""
HANG_S = 3600.0  # how long a `:hang` episode sleeps: past any timeout a test sets
CRASH_EXIT = 70  # the exit status of a worker the hook kills (EX_SOFTWARE)


@dataclass(frozen=True)
class EpisodeJob:
    """One episode: the cell's settings, its index k, and where its optional files go."""

    mode: str  # "symbolic" | "physical"
    cell: int
    k: int
    goals: tuple[str, ...]
    true_goal: str
    prior: float  # of the first named goal
    human: str
    robot: str
    seed: int
    start: tuple[tuple[int, int, int], ...]
    model: tuple[tuple[str, Any], ...]
    robot_options: tuple[tuple[str, Any], ...] = ()
    rrd_path: str | None = None
    video_path: str | None = None
    crash: str | None = None  # the CRASH_ENV test hook: "exit" or "hang"
    human_noise: tuple[float, float] = (0.0, 0.0)  # position σ mm, yaw σ degrees
    gripper: str = "jaws"
    grid_cell: int | None = None
    """The cell's index in the goal/prior/model grid, shared by its noise levels (None: the
    cell index): every noise level replays the same policy draws."""

    @property
    def policy_seed(self) -> tuple[int, int, int]:
        grid = self.cell if self.grid_cell is None else self.grid_cell
        return (self.seed, grid, self.k)

    def key(self) -> dict[str, Any]:
        """Everything that names this episode (strict JSON): its line's `key`."""
        return {
            "goals": list(self.goals),
            "true_goal": self.true_goal,
            "prior": self.prior,
            "human": self.human,
            "robot": self.robot,
            "human_options": {},
            "model": {k: finite(v) for k, v in self.model},
            "robot_options": {k: _plain(v) for k, v in self.robot_options},
            "start": [list(c) for c in self.start],
            "human_noise": list(self.human_noise),
            "gripper": self.gripper,
            "seed": self.seed,
            "cell": self.cell,
            "k": self.k,
        }


def key_id(key: dict[str, Any]) -> str:
    """The identity of an episode: its key as canonical JSON."""
    return json.dumps(key, sort_keys=True, separators=(",", ":"))


def finite(value: Any) -> Any:
    """inf as the string "inf" (strict JSON has no infinities)."""
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    return value


def _plain(value: Any) -> Any:
    return list(value) if isinstance(value, tuple) else value


def crash_set(text: str | None) -> dict[tuple[int, int], str]:
    """The CRASH_ENV value as {(cell, k): "exit" | "hang"}; empty when unset."""
    found = {}
    for part in (text or "").split(","):
        if part.strip():
            cell, k, *how = part.split(":")
            found[(int(cell), int(k))] = how[0] if how else "exit"
    return found


def episode_file(out: Path, job_cell: int, k: int, suffix: str) -> Path:
    """DIR/episodes/c<cell>-k<k><suffix>."""
    return out / "episodes" / f"c{job_cell}-k{k}{suffix}"


def jobs_for(
    spec: SweepSpec,
    mode: str,
    out: Path | None = None,
    record: bool = False,
    video: bool = False,
) -> list[EpisodeJob]:
    """Every episode of the sweep, cell by cell, in order."""
    from scenarios.symbolic import cells

    cell_list = cells(
        spec.goal_sets, spec.priors, spec.humans, spec.robots, spec.episodes, spec.seed,
        spec.true_goals, spec.start, spec.model, spec.robot_options,
    )
    if mode != "physical":
        return jobs_of_cells(cell_list, mode, out, record, video)
    jobs: list[EpisodeJob] = []
    for level, noise in enumerate(spec.human_noise):  # whole grid per level, in order
        shifted = [replace(c, index=c.index + level * len(cell_list)) for c in cell_list]
        jobs.extend(
            replace(job, human_noise=noise, gripper=spec.gripper,
                    grid_cell=job.cell - level * len(cell_list))
            for job in jobs_of_cells(shifted, mode, out, record, video)
        )
    return jobs


def jobs_of_cells(
    cell_list: Sequence[SweepCell],
    mode: str,
    out: Path | None = None,
    record: bool = False,
    video: bool = False,
) -> list[EpisodeJob]:
    """Every episode of these cells, in order (the CRASH_ENV hook applied)."""
    crash = crash_set(os.environ.get(CRASH_ENV))
    jobs = []
    for c in cell_list:
        model = tuple(sorted(c.model.items()))
        options = tuple(sorted(c.robot_options.items()))
        for k in range(c.episodes):
            rrd = str(episode_file(out, c.index, k, ".rrd")) if out and record else None
            mp4 = str(episode_file(out, c.index, k, ".mp4")) if out and video else None
            jobs.append(
                EpisodeJob(mode, c.index, k, c.goals, c.true_goal, c.prior, c.human, c.robot,
                           c.seed, tuple(c.start), model, options, rrd, mp4,
                           crash.get((c.index, k)))
            )
    return jobs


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
    from scenarios.physical_sweep import play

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
