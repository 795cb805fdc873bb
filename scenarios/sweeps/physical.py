"""Physical sweep episodes: one job played in MuJoCo beside its symbolic twin, and the rows
(dispatch, streaming and resume: `scenarios.sweeps`; this module plays one job and tabulates).

Each episode k of cell c draws its policies from the seed sequence (seed, c, k), exactly as the
symbolic sweep does, so every physical episode has a symbolic twin: the two must build the
same structure unless physics faulted. Faulted episodes (planner errors, perception faults,
unexplained changes) are counted apart and left out of the physical success rate.
Anchors are drawn at random in the workspace from each episode's own seed.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from scenarios.sweeps.job import EpisodeJob


class Cell(Protocol):
    """What the rows read of a cell (`sweeps.cells.SweepCell` or a cell named by its lines)."""

    @property
    def index(self) -> int: ...
    @property
    def goals(self) -> tuple[str, ...]: ...
    @property
    def true_goal(self) -> str: ...
    @property
    def prior(self) -> float: ...
    @property
    def human(self) -> str: ...
    @property
    def robot(self) -> str: ...


@dataclass(frozen=True)
class EpisodeOutcome:
    """What one physical episode did, beside its symbolic twin."""

    cell: int
    k: int
    status: str
    built_goal: str | None
    success: bool
    symbolic_built_goal: str | None
    symbolic_success: bool
    fault_type: str | None  # the exception's class name when the episode faulted or erred
    error: str | None  # "Type at where: message"
    perceived_matches_intended: bool
    wall_s: float
    sim_s: float
    abstentions: int = 0


def world_seed(seed: tuple[int, ...]) -> int:
    """An integer seed for the world and the random anchor, from the episode's sequence."""
    return int(np.random.SeedSequence(list(seed)).generate_state(1)[0])


def play(job: EpisodeJob) -> EpisodeOutcome:
    """Run one job in physics and symbolically (a worker process calls this); its .rrd and
    .mp4 go where the job says."""
    from scenarios.episode import run_episode
    from scenarios.scenario import Scenario
    from scenarios.symbolic import prior_for
    from scenarios.symbolic import run_episode as run_symbolic
    from sim.motor_noise import MotorNoise

    model = dict(job.model)
    robot_options = dict(job.robot_options)
    prior = prior_for(job.goals, job.prior)
    scenario = Scenario(
        name=f"sweep-c{job.cell}-k{job.k}",
        goals=job.goals,
        true_goal=job.true_goal,
        prior=tuple(prior[g] for g in job.goals),
        beta_h=model["beta_h"],
        beta_r=model["beta_r"],
        convention=model["convention"],
        gamma=model["gamma"],
        human=job.human,
        robot=job.robot,
        anchor=None,
        seed=world_seed(job.policy_seed),
        robot_options=robot_options,
        gripper=job.gripper,
        human_motor=MotorNoise(position_mm=job.human_noise[0], yaw_deg=job.human_noise[1]),
    )
    for path in (job.rrd_path, job.video_path):
        if path is not None:
            Path(path).parent.mkdir(parents=True, exist_ok=True)
    result = run_episode(scenario, rrd_path=job.rrd_path, video_path=job.video_path,
                         policy_seed=job.policy_seed)
    twin = run_symbolic(
        job.goals, job.true_goal, prior, job.human, job.robot, seed=job.policy_seed,
        robot_options=robot_options, **model,
    )
    error = None
    if result.error is not None:
        error = f"{result.error['type']} at {result.error['where']}: {result.error['message']}"
    return EpisodeOutcome(
        cell=job.cell,
        k=job.k,
        status=result.status,
        built_goal=result.built_goal,
        success=result.success,
        symbolic_built_goal=twin.built_goal,
        symbolic_success=twin.success,
        fault_type=result.error["type"] if result.error is not None else None,
        error=error,
        perceived_matches_intended=result.perceived_matches_intended,
        wall_s=result.wall_seconds,
        sim_s=result.sim_seconds,
        abstentions=result.abstentions,
    )


def rows(cell_list: Sequence[Cell], outcomes: Sequence[EpisodeOutcome]) -> list[dict[str, Any]]:
    by_cell: dict[int, list[EpisodeOutcome]] = {}
    for outcome in outcomes:
        by_cell.setdefault(outcome.cell, []).append(outcome)
    rows = []
    for cell in cell_list:
        mine = by_cell.get(cell.index, [])
        done = [o for o in mine if o.status == "ok"]
        agree = sum(o.built_goal == o.symbolic_built_goal for o in done)
        rows.append(
            {
                "goals": list(cell.goals),
                "true_goal": cell.true_goal,
                "prior": cell.prior,
                "human": cell.human,
                "robot": cell.robot,
                "episodes": len(mine),
                "completed": len(done),
                "faults": len(mine) - len(done),
                "success_rate": (sum(o.success for o in done) / len(done)) if done else None,
                "symbolic_success_rate": sum(o.symbolic_success for o in mine) / len(mine)
                if mine
                else None,
                "agree": agree,
                "disagree": len(done) - agree,
            }
        )
    return rows


def _rate(value: float | None) -> str:
    return "   -" if value is None else f"{value:4.2f}"


def format_table(result: dict[str, Any]) -> str:
    """Physical success beside symbolic success per cell, then faults and agreement."""
    wide = max([len(",".join(r["goals"])) + 1 for r in result["rows"]] + [10])
    true = max([len(r["true_goal"]) + 1 for r in result["rows"]] + [6])
    lines = [
        "physical success (completed episodes) beside symbolic success (same seeds); "
        "faults counted apart",
        f"{'goals':<{wide}}{'true':<{true}}{'prior':>6}  {'human':<7}{'robot':<11}"
        f"{'phys':>6}{'symb':>6}{'done':>6}{'fault':>6}{'agree':>7}",
    ]
    noisy = any(any(row.get("human_noise", (0, 0))) for row in result["rows"])
    if noisy:
        lines[1] = f"{'σ mm/deg':<10}" + lines[1]
    for row in result["rows"]:
        level = row.get("human_noise", (0.0, 0.0))
        lines.append(
            (f"{f'{level[0]:g}/{level[1]:g}':<10}" if noisy else "")
            + f"{','.join(row['goals']):<{wide}}{row['true_goal']:<{true}}{row['prior']:>6.2f}  "
            f"{row['human']:<7}{row['robot']:<11}{_rate(row['success_rate']):>6}"
            f"{_rate(row['symbolic_success_rate']):>6}{row['completed']:>6}{row['faults']:>6}"
            f"{row['agree']:>4}/{row['completed']:<2}"
        )
    agreement = result["agreement"]
    lines.append(
        f"agreement with the symbolic twin where physics did not fault: "
        f"{agreement['agree']}/{agreement['compared']}"
    )
    if result["faults"]:
        lines.append("faults: " + ", ".join(f"{k} x{v}" for k, v in result["faults"].items()))
        for detail in result["fault_details"][:10]:
            lines.append(f"  cell {detail['cell']} #{detail['k']}: {detail['error']}")
    else:
        lines.append("faults: none")
    if len(result.get("noise", [])) > len({r["robot"] for r in result["noise"]}):
        from scenarios.sweeps.noise import format_noise

        lines.append(format_noise(result["noise"]))
    wall = result.get("wall_seconds")
    lines.append(
        f"{result['episodes']} episodes, {result['sim_seconds']:.0f} s simulated"
        + ("" if wall is None else f"; this run {wall:.0f} s wall")
        + (f"; {result['retries']} episode(s) retried on a fresh worker"
           if result.get("retries") else "")
    )
    return "\n".join(lines)
