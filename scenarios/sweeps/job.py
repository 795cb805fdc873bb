"""One episode of a sweep cell, named: its job, its key, the jobs of a grid.

Episode k of cell c draws its policies from the seed sequence (seed, c, k) in both worlds, so
every physical episode has a symbolic twin with the same draws. `execute` never raises for what
an episode does (faults, exceptions): it returns a line with `status` ok, fault or error.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from scenarios.sweep_spec import SweepSpec
from scenarios.sweeps.cells import SweepCell, cells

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
