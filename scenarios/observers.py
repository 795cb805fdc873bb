"""The loop's outputs as observers of its events: the Rerun recording, the MP4 video and the
progress line. Each one keeps its own state and sees the episode only through events."""

from __future__ import annotations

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

VIDEO_FPS = 30
"""The video's frame rate (as `scenarios.video.FPS`, not imported here: that loads mujoco)."""

ProgressFn = Callable[[int, int, str], None]
"""progress(blocks placed, blocks in all, text)."""

ROBOT_LABELS: dict[str, str] = {
    "ppbr": "PPBR (R3)",
    "ioc": "IOC (R1)",
    "oracle": "oracle",
    "prior-only": "prior-only",
}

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


DEFAULT_RECORD_HZ = 60.0
"""Body poses in the recording per simulated second (smooth in the viewer at a 30th of the
rows of every 3 ms physics step: a sample every 6 steps, 55.6 Hz)."""
CAMERA_IMAGE_HZ = 2.0
"""Camera images per simulated second, taken from the video's frames when a video is made
(a recording alone has no camera view: its own offscreen renderer cost about half a bare
episode's time, and the 3D scene view shows the same scene)."""
SCENE_EYE = ((1.45, -0.95, 1.0), (0.42, 0.0, 0.15))
"""The recording's 3D view: from the front right of the arm onto the table (as `front34`)."""


def _status_text(state: tuple[tuple[int, int, int], ...], owners: dict, decision: str,
                 outlines: list) -> str:
    cells = ", ".join(f"{c} {owners.get(c, '?')}" for c in state) or "empty table"
    fits = ", ".join(f"{o.name}{' (true)' if o.true else ''} {o.overlap}/{len(o.cells)}"
                     for o in outlines)
    return (f"**Symbolic state** ({len(state)} blocks): {cells}\n\n"
            f"**Best fit per goal**: {fits}\n\n**Last decision**: {decision}")


class RecordingObserver:
    """Writes the episode's .rrd: body poses at `tick_hz`, events, beliefs, the structure.

    Each completed turn but the last is checkpointed to the file without waiting for it, one
    checkpoint in flight at a time (the last turn's go with the close, which follows at
    once): a killed run keeps every completed turn but possibly the last.
    """

    def __init__(self, path: str | Path, frames: Callable[[], np.ndarray | None] | None = None,
                 tick_hz: float = DEFAULT_RECORD_HZ) -> None:
        if not tick_hz > 0:
            raise ValueError(f"the recording rate must be positive, got {tick_hz} Hz")
        self.path = Path(path)
        self.tick_hz = tick_hz
        self._frames = frames
        from scenarios.recording_writer import prestart

        prestart()  # the writer imports Rerun (~0.4 s) while the world is made
        self._recorder: Any = None
        self._physics: Any = None
        self._setup: EpisodeSetup | None = None
        self._forms: list[tuple[str, tuple[tuple[int, int, int], ...]]] = []
        self._placed: dict[tuple[int, int, int], str] = {}  # physical cell -> who placed it
        self._image_every = 1
        self._last_image: np.ndarray | None = None  # the video frame logged last
        self._decision = "none yet"
        self._size = 0  # blocks in a goal
        # In the last turn each batch of samples goes to the writer at once, which works the
        # placement's last out while the world settles and is perceived, not at the close
        self._last_turn = False
        self._status: tuple[Any, ...] = ((), {}, [], "")  # state, owners, outlines, last turn

    @property
    def takes_samples(self) -> bool:
        """Whether the physics may hand over its samples in batches (`PhysicsTick.samples`):
        not while camera images are taken from the video's frames, which come one a tick."""
        return self._frames is None

    def notify(self, event: Event) -> None:
        rec = self._recorder
        if isinstance(event, PhysicsTick):  # first: the event of every sample
            if rec is None:
                return
            if event.samples is not None:
                rec.record_samples(event.samples)
                if self._last_turn:  # sent now: the close, next, has less left to write
                    rec.flush()
                return
            rec.record_pose(event.physics.data)
            if self._frames is not None and rec.sample_count % self._image_every == 0:
                frame = self._frames()
                if frame is not None and frame is not self._last_image:  # reused: unchanged
                    self._last_image = frame
                    rec.log_image(frame[::2, ::2])
            return
        if isinstance(event, EpisodeStarted):
            self._start(event)
            return
        if rec is None:
            return
        self._sync()
        if isinstance(event, PlacementStarted):
            self._last_turn = len(self._placed) + 1 >= self._size
            rec.log_event(f"{event.actor} places {event.block} for {event.action!r} at cell "
                          f"{event.cell}")
        elif isinstance(event, DecisionMade):
            decision = event.decision
            rec.log_beliefs(decision.r1_posterior, decision.r3_posterior)
            reply = decision.action.label if decision.action else "abstain"
            belief = ", ".join(f"b({g})={p:.2f}" for g, p in event.belief.items())
            self._decision = f"robot ({belief}) decides **{reply}**: {decision.reason}"
            rec.log_event(f"DECISION: robot belief {belief}; decides {reply}: "
                          f"{decision.reason}", "WARN" if decision.action is None else "INFO")
            self._log_status()
        elif isinstance(event, PlacementDone):
            self._turn_done(event)
        elif isinstance(event, FaultRaised):
            rec.log_event(f"{event.kind.upper()}: {event.type}: {event.message}", "ERROR")
            rec.checkpoint()
        elif isinstance(event, EpisodeEnded):
            result = event.result
            rec.log_event(f"episode {outcome_text(result)}",
                          "INFO" if result.status == "ok" else "WARN")

    def _sync(self) -> None:
        """Events are logged at the physics' own time, with the poses of that moment."""
        if self._physics is not None:
            self._recorder.record_pose(self._physics.data)
            self._recorder.set_time(self._physics.time)

    def _turn_done(self, event: PlacementDone) -> None:
        from ppbr.blocks.group import to_canonical

        rec, record = self._recorder, event.record
        if record.decision == "abstain":
            rec.log_event(f"robot abstains: {record.reason}", "WARN")
        if record.decision == "place" and record.cell is not None:
            self._placed[record.cell] = record.actor
        owners: dict[tuple[int, int, int], str] = {}
        if self._placed:
            sigma = to_canonical(list(self._placed))
            owners = {sigma.apply(c): a for c, a in self._placed.items()}
        if set(owners) != set(event.state):  # perception saw other cells than were planned
            owners = {c: owners.get(c, "unknown") for c in event.state}
        outlines = rec.log_symbolic(owners, self._forms)
        label = _turn_text(record.actor, record.action)
        self._status = (event.state, owners, outlines, f"{label} ({record.decision})")
        self._log_status()
        if len(event.state) < event.size:  # the last turn's are written by the close, next
            rec.checkpoint(wait=False)  # on disk by the next turn's end (one in flight)

    def _log_status(self) -> None:
        state, owners, outlines, turn = self._status
        text = _status_text(state, owners, self._decision, outlines)
        self._recorder.log_status(text + (f"\n\n**Last turn**: {turn}" if turn else ""))

    def _start(self, event: EpisodeStarted) -> None:
        from ppbr.blocks import goal_set
        from scenarios.recording import Recorder

        s = event.setup
        self._setup, self._physics = s, event.physics
        names, forms = goal_set(s.goals)
        self._forms = list(zip(names, forms, strict=True))
        self._size = len(forms[0]) if forms else 0
        model = event.physics.model
        rec = self._recorder = Recorder(
            self.path, model, recording_id=f"{s.name}-{s.robot}-{event.seed}", goals=names,
            true_goal=s.true_goal, scene_eye=SCENE_EYE, camera=self._frames is not None)
        self._image_every = max(1, round(self.tick_hz / CAMERA_IMAGE_HZ))
        rec.record_pose(event.physics.data)  # the poses at t = 0
        rec.log_event(
            f"scenario {s.name}: robot {ROBOT_LABELS.get(s.robot, s.robot)}, human {s.human}, "
            f"true goal {s.true_goal}, prior {s.prior}, seed {event.seed}")
        rec.log_beliefs(s.prior, s.prior)
        self._status = ((), {}, rec.log_symbolic({}, self._forms), "")
        self._log_status()  # no checkpoint: the writer keeps what it was sent if we die

    def close(self) -> None:
        if self._recorder is not None:
            try:
                self._sync()
                self._recorder.hold_beliefs()
            finally:
                self._recorder.close()


class VideoObserver:
    """Films the episode to MP4 with an info panel: beliefs, the last actions, the status."""

    tick_hz = float(VIDEO_FPS)  # the writer keeps its own frame clock on these samples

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
            if record.decision == "fault":  # decided, but the world failed: say what failed
                text = f"{record.actor}: {record.intended_action} FAILED"
            else:
                text = _turn_text(record.actor, record.action)
            self.progress(len(event.state), event.size, text)

    def close(self) -> None:
        return None
