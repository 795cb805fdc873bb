"""What an episode is and what it leaves: its setup, one record per turn, and its result.

The same keys for both worlds. `action` is always what the robot's input (the world's
perception) says happened; `intended_action` is what the acting player meant. The physical
world fills its own fields (block, cell, placement error, wall time); the symbolic world leaves
them None, and no field changes meaning between the two.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field
from typing import Any

from ppbr.blocks import Canonical

MODEL_KEYS: tuple[str, ...] = ("beta_h", "beta_r", "convention", "gamma")
"""The model parameters both players share."""

STATUSES: tuple[str, ...] = ("ok", "fault", "error", "interrupted")
"""ok: the structure reached the goals' size; fault: physics or perception ended the episode
(typed); error: an unexpected exception (its traceback is kept); interrupted: stopped by the
user."""


@dataclass(frozen=True)
class EpisodeSetup:
    """The game of one episode: goals, truth, prior, the two models and their parameters."""

    goals: tuple[str, ...]
    true_goal: str
    prior: dict[str, float]
    human: str = "h2"
    robot: str = "ppbr"
    model: Mapping[str, Any] = field(default_factory=dict)
    """beta_h, beta_r, convention, gamma of both players (missing keys: the models' defaults)."""
    human_options: Mapping[str, Any] = field(default_factory=dict)
    robot_options: Mapping[str, Any] = field(default_factory=dict)
    start: Canonical = ()
    name: str = ""

    def __post_init__(self) -> None:
        unknown = set(self.model) - set(MODEL_KEYS)
        if unknown:
            raise ValueError(f"unknown model option(s) {sorted(unknown)}; use {MODEL_KEYS}")


@dataclass(frozen=True)
class StepRecord:
    """One turn: who acted, what they meant, what perception saw, what the robot believed."""

    step: int
    actor: str  # "human" | "robot"
    action: str | None
    """The perceived quotient action's label; None: abstained, or no single placement seen."""
    intended_action: str | None
    """The label the actor chose; None when the robot abstained."""
    state_before: Canonical
    state_after: Canonical
    decision: str  # "place" | "abstain" | "fault" (decided, but the world failed)
    r1_posterior: dict[str, float] | None = None  # robot turns only
    r3_posterior: dict[str, float] | None = None
    belief: dict[str, float] | None = None
    """The robot's belief after this turn (the one the human sees next)."""
    off_model: bool = False
    reason: str = ""
    block: str | None = None  # physical world only, as are the fields below
    cell: tuple[int, int, int] | None = None
    placement_error_mm: float | None = None
    sim_time: float | None = None
    wall_s: float | None = None


@dataclass(frozen=True)
class EpisodeResult:
    """The outcome of one episode, in either world."""

    world: str  # "symbolic" | "physical"
    scenario: str
    goals: tuple[str, ...]
    true_goal: str
    prior: dict[str, float]
    human: str
    robot: str
    model: dict[str, Any]
    steps: tuple[StepRecord, ...]
    final_state: Canonical
    built_goal: str | None
    success: bool
    status: str
    abstentions: int
    perceived_matches_intended: bool
    """Whether every placement was perceived as the action its actor chose."""
    sim_seconds: float
    wall_seconds: float
    faults: tuple[dict[str, Any], ...] = ()
    error: dict[str, str] | None = None
    seed: int | None = None  # physical: the world's seed (anchor, supply jitter)
    anchor: dict[str, float] | None = None
    robot_placer: str | None = None
    gripper: str | None = None  # physical: the robot's end effector, "jaws" or "suction"
    files: dict[str, str] = field(default_factory=dict)
    mujoco_warnings: dict[str, int] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        """A strict-JSON dict: cells as lists, inf as the string "inf"."""
        out = asdict(self)
        out["final_state"] = [list(c) for c in self.final_state]
        out["goals"] = list(self.goals)
        out["faults"] = list(out["faults"])
        out["model"] = {k: _finite(v) for k, v in self.model.items()}
        steps = []
        for step in out["steps"]:
            step["state_before"] = [list(c) for c in step["state_before"]]
            step["state_after"] = [list(c) for c in step["state_after"]]
            if step["cell"] is not None:
                step["cell"] = list(step["cell"])
            steps.append(step)
        out["steps"] = steps
        return out


def _finite(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    return value
