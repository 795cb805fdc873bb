"""A scenario in physics: the physical world, the outputs a run asked for, and the turn loop.

`run_episode` assembles; `scenarios.loop.play` plays. The policies draw from
`numpy.random.default_rng(policy_seed)` (default: the scenario's seed), as the symbolic
runner's do, so the two worlds can be compared step by step.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

from scenarios.events import Observer
from scenarios.loop import play
from scenarios.observers import (
    DEFAULT_RECORD_HZ,
    ProgressFn,
    ProgressObserver,
    RecordingObserver,
    VideoObserver,
)
from scenarios.records import EpisodeResult, EpisodeSetup
from scenarios.scenario import Scenario
from scenarios.worlds.physical import PhysicalWorld
from sim.layout import GRIPPERS, Gripper


def setup_of(scenario: Scenario) -> EpisodeSetup:
    """The game a scenario describes."""
    return EpisodeSetup(
        goals=scenario.goals,
        true_goal=scenario.true_goal,
        prior=scenario.prior_dict(),
        human=scenario.human,
        robot=scenario.robot,
        model=scenario.model(),
        human_options=dict(scenario.human_options),
        robot_options=dict(scenario.robot_options),
        name=scenario.name,
    )


def physical_world(scenario: Scenario) -> PhysicalWorld:
    """The scenario's physical world: its seed and its anchor."""
    anchor = scenario.anchor_pose()
    return PhysicalWorld(scenario.seed, (anchor.x, anchor.y), math.radians(anchor.yaw_deg),
                         gripper=_gripper(scenario.gripper), human_motor=scenario.human_motor)


def _gripper(name: str) -> Gripper:
    for gripper in GRIPPERS:
        if gripper == name:
            return gripper
    raise ValueError(f"unknown gripper {name!r}; choose from {GRIPPERS}")


def run_episode(
    scenario: Scenario,
    *,
    rrd_path: str | Path | None = None,
    video_path: str | Path | None = None,
    progress: ProgressFn | None = None,
    policy_seed: int | tuple[int, ...] | None = None,
    record_hz: float = DEFAULT_RECORD_HZ,
    extra_observers: Sequence[Observer] = (),
) -> EpisodeResult:
    """Play one scenario in physics, with the outputs asked for (never raises for faults).

    `record_hz`: body poses per simulated second in the recording; `extra_observers` (e.g. the
    run's step journal) see the episode after the built-in ones.
    """
    observers: list[Observer] = []
    video = VideoObserver(video_path) if video_path is not None else None
    if video is not None:
        observers.append(video)  # first: the recorder reuses its frames
    if rrd_path is not None:
        observers.append(RecordingObserver(rrd_path, video.last_frame if video else None,
                                           tick_hz=record_hz))
    if progress is not None:
        observers.append(ProgressObserver(progress))
    observers.extend(extra_observers)
    seed = scenario.seed if policy_seed is None else policy_seed
    result = play(setup_of(scenario), physical_world(scenario), seed=seed, observers=observers)
    files = {k: str(v) for k, v in (("rrd", rrd_path), ("video", video_path)) if v is not None}
    result.files.update(files)
    return result
