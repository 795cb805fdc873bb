"""The loop's outputs as observers of its events: the Rerun recording, the MP4 video and the
progress line. Each one keeps its own state and sees the episode only through events."""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from scenarios.events import (
    DecisionMade,
    EpisodeEnded,
    EpisodeStarted,
    Event,
    FaultRaised,
    PhysicsTick,
    PlacementDone,
    PlacementStarted,
)
from scenarios.records import EpisodeResult, EpisodeSetup

ProgressFn = Callable[[int, int, str], None]
"""progress(blocks placed, blocks in all, text)."""

ROBOT_LABELS: dict[str, str] = {
    "ppbr": "PPBR (R3)",
    "ioc": "IOC (R1)",
    "oracle": "oracle",
    "prior-only": "prior-only",
}

IMAGE_EVERY_STEPS = 500
"""A camera image in the recording every this many physics steps (1 s at the 2 ms step)."""
CAMERA_IMAGE_SIZE = (320, 240)
"""The recording's camera images when there is no video to reuse frames from."""
HOLD_DECISION_S = 1.0
"""Video seconds held on the robot's decision, so a viewer can read it."""
HOLD_PLACEMENT_S = 0.8
HOLD_END_S = 2.5
BUILD_AREA_REACH_CELLS = 3
"""The video's info panel keeps clear of this many cells around the anchor."""


def outcome_text(result: EpisodeResult) -> str:
    """One line on how the episode ended, for logs and the video's last frame."""
    if result.error is not None:
        return f"stopped ({result.status}) at {result.error['where']}: {result.error['type']}"
    if result.built_goal == result.true_goal:
        return f"built {result.built_goal}: the human's goal"
    return f"built {result.built_goal or 'no goal'}: NOT the human's goal {result.true_goal}"


def _turn_text(actor: str, label: str | None) -> str:
    return f"{actor}: {label or 'abstains'}"


class RecordingObserver:
    """Writes the episode's .rrd: body poses at every physics tick, events, beliefs, states."""

    tick_hz = math.inf  # every physics step

    def __init__(self, path: str | Path, frames: Callable[[], np.ndarray | None] | None = None
                 ) -> None:
        self.path = Path(path)
        self._frames = frames
        self._recorder: Any = None
        self._camera: Any = None

    def notify(self, event: Event) -> None:
        if isinstance(event, EpisodeStarted):
            self._start(event)
            return
        rec = self._recorder
        if rec is None:
            return
        if isinstance(event, PhysicsTick):
            rec.record_step(event.physics.data)
            if rec.step_count % IMAGE_EVERY_STEPS == 1:
                frame = self._frames() if self._frames is not None else None
                if frame is not None:
                    rec.log_image(frame[::2, ::2])
                elif self._camera is not None:
                    rec.log_image(self._camera.render(event.physics.data))
        elif isinstance(event, PlacementStarted):
            rec.log_event(f"{event.actor} places {event.block} for {event.action!r} at cell "
                          f"{event.cell}")
        elif isinstance(event, DecisionMade):
            decision = event.decision
            rec.log_beliefs(decision.r1_posterior, decision.r3_posterior)
            reply = decision.action.label if decision.action else "abstain"
            rec.log_event(f"robot belief {event.belief}; decides {reply}: {decision.reason}",
                          "WARN" if decision.action is None else "INFO")
        elif isinstance(event, PlacementDone):
            record = event.record
            if record.decision == "abstain":
                rec.log_event(f"robot abstains: {record.reason}", "WARN")
            rec.log_symbolic(event.state, f"after {_turn_text(record.actor, record.action)}")
        elif isinstance(event, FaultRaised):
            rec.log_event(f"{event.kind.upper()}: {event.type}: {event.message}", "ERROR")
        elif isinstance(event, EpisodeEnded):
            result = event.result
            rec.log_event(f"episode {outcome_text(result)}",
                          "INFO" if result.status == "ok" else "WARN")

    def _start(self, event: EpisodeStarted) -> None:
        from scenarios.recording import Recorder
        from scenarios.video import Camera, VideoError

        s = event.setup
        model = event.physics.model
        self._recorder = Recorder(self.path, model, recording_id=f"{s.name}-{s.robot}-{event.seed}",
                                  goals=s.goals)
        self._recorder.log_event(
            f"scenario {s.name}: robot {s.robot}, human {s.human}, true goal {s.true_goal}, "
            f"prior {s.prior}, seed {event.seed}")
        if self._frames is None:
            try:
                self._camera = Camera(model, "front34", *CAMERA_IMAGE_SIZE)
            except VideoError as exc:
                self._recorder.log_event(f"no camera images in this recording: {exc}", "WARN")

    def close(self) -> None:
        try:
            if self._recorder is not None:
                self._recorder.close()
        finally:
            if self._camera is not None:
                self._camera.close()


class VideoObserver:
    """Films the episode to MP4 with an info panel: beliefs, the last actions, the status."""

    tick_hz = math.inf  # the writer keeps its own frame clock and samples from every step

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self._video: Any = None
        self._setup: EpisodeSetup | None = None
        self._belief: dict[str, float] = {}
        self._actions: list[str] = []

    def last_frame(self) -> np.ndarray | None:
        """The most recent rendered frame (the recorder reuses it as its camera image)."""
        return None if self._video is None else self._video.last_frame

    def _overlay(self, status: str) -> None:
        from scenarios.video import Overlay

        s = self._setup
        assert s is not None and self._video is not None
        self._video.overlay = Overlay(
            title=f"{ROBOT_LABELS.get(s.robot, s.robot)}   true goal: {s.true_goal}",
            belief=self._belief,
            true_goal=s.true_goal,
            actions=list(self._actions),
            status=status,
        )

    def notify(self, event: Event) -> None:
        if isinstance(event, EpisodeStarted):
            from scenarios.video import VideoWriter

            self._setup = event.setup
            self._belief = dict(event.setup.prior)
            self._video = VideoWriter(self.path, event.physics.model, camera="front34",
                                      keep_clear=_build_area(event.anchor))
            self._overlay("starting")
            return
        video = self._video
        if video is None:
            return
        if isinstance(event, PhysicsTick):
            video.maybe_capture(event.physics.data)
        elif isinstance(event, DecisionMade):
            self._belief = dict(event.belief)
            reply = event.decision.action.label if event.decision.action else "abstain"
            self._overlay(f"robot decides: {reply}")
            video.hold(HOLD_DECISION_S)
        elif isinstance(event, PlacementDone):
            record = event.record
            if record.belief:
                self._belief = dict(record.belief)
            failed = " FAILED" if record.decision == "fault" else ""
            label = record.action or (record.intended_action if failed else None)
            self._actions.append(_turn_text(record.actor, label) + failed)
            self._overlay(f"after {_turn_text(record.actor, label)}")
            video.hold(HOLD_PLACEMENT_S)
        elif isinstance(event, EpisodeEnded):
            self._overlay(outcome_text(event.result))
            video.hold(HOLD_END_S)

    def close(self) -> None:
        if self._video is not None:
            self._video.close()


def _build_area(anchor: tuple[float, float, float] | None) -> np.ndarray | None:
    """World points around the anchor that the video's info panel should not hide."""
    if anchor is None:
        return None
    from sim.layout import BLOCK_EDGE

    x, y, _ = anchor
    reach = BUILD_AREA_REACH_CELLS * BLOCK_EDGE
    return np.array([
        [x + dx, y + dy, z]
        for dx in np.linspace(-reach, reach, 5)
        for dy in np.linspace(-reach, reach, 5)
        for z in (0.0, 2 * reach / 3, reach)
    ])


class ProgressObserver:
    """Calls `progress(blocks placed, blocks in all, text)` after every turn."""

    tick_hz = None

    def __init__(self, progress: ProgressFn) -> None:
        self.progress = progress

    def notify(self, event: Event) -> None:
        if isinstance(event, PlacementDone):
            record = event.record
            self.progress(len(event.state), event.size, _turn_text(record.actor, record.action))

    def close(self) -> None:
        return None
