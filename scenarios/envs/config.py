"""What an environment plays: a scenario file (or its name), the world, and field overrides.

The overrides are the scenario file's own fields (`goals`, `prior`, `true_goal`, `human`,
`robot`, `beta_h`, ..., `seed`, `anchor`), validated exactly as the file is. `true_goal=None`
draws the true goal from the prior at every reset. Overriding `goals` without `prior` gives
the uniform prior, and without `true_goal` (when the file's is not among them) draws it.
"""

from __future__ import annotations

import tomllib
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property
from typing import Any

from ppbr.blocks import Canonical, actions, enumerate_structures, goal_set
from scenarios.scenario import Scenario, ScenarioError, from_dict, load, scenario_path

WORLDS: tuple[str, ...] = ("symbolic", "physical")

SAMPLE = None
"""`true_goal=None`: the true goal is drawn from the prior at every reset."""


@dataclass(frozen=True)
class EnvConfig:
    """A validated scenario, the world it runs in, and whether the true goal is drawn."""

    scenario: Scenario
    world: str = "symbolic"
    sample_goal: bool = False

    @property
    def goals(self) -> tuple[str, ...]:
        return self.scenario.goals

    @cached_property
    def forms(self) -> tuple[Canonical, ...]:
        """The goals' canonical forms, in goal order."""
        return goal_set(self.goals)[1]

    @property
    def size(self) -> int:
        """Blocks in every goal: the episode ends when the structure has this many."""
        return len(self.forms[0])

    @cached_property
    def max_actions(self) -> int:
        """The most quotient actions any state below the goal size has (the action space)."""
        return max_actions(self.size)

    def model(self) -> dict[str, Any]:
        return self.scenario.model()


def max_actions(size: int) -> int:
    """max |A(s)| over every buildable state with fewer than `size` blocks."""
    return max(len(actions(s)) for k in range(size) for s in enumerate_structures(k))


def _raw(scenario: Scenario) -> dict[str, Any]:
    """A scenario as the table its file would hold (the inverse of `from_dict`)."""
    raw: dict[str, Any] = {
        "name": scenario.name,
        "description": scenario.description,
        "goals": list(scenario.goals),
        "true_goal": scenario.true_goal,
        "prior": scenario.prior_dict(),
        "beta_h": scenario.beta_h,
        "beta_r": scenario.beta_r,
        "convention": scenario.convention,
        "gamma": scenario.gamma,
        "human": scenario.human,
        "robot": scenario.robot,
        "human_options": dict(scenario.human_options),
        "robot_options": dict(scenario.robot_options),
        "seed": scenario.seed,
        "anchor": "random" if scenario.anchor is None else {
            "x": scenario.anchor.x, "y": scenario.anchor.y, "yaw_deg": scenario.anchor.yaw_deg},
    }
    if scenario.robots:
        raw["robots"] = list(scenario.robots)
    return raw


def make_config(
    scenario: str | Scenario = "corrigibility",
    world: str = "symbolic",
    **overrides: Any,
) -> EnvConfig:
    """The configuration of a scenario (shipped name, path, or Scenario) with overrides.

    A named file's own table is the base, so every field it has passes through to the
    validated Scenario (and so to the worlds), including fields this module does not know."""
    if world not in WORLDS:
        raise ScenarioError(f"world must be one of {', '.join(WORLDS)}, got {world!r}")
    if isinstance(scenario, str):
        base = load(scenario)  # validates the file alone first: its errors name the file
        raw = tomllib.loads(scenario_path(scenario).read_text(encoding="utf-8"))
    else:
        base, raw = scenario, _raw(scenario)
    changes = dict(overrides)
    if "goals" in changes:
        goals = changes["goals"]
        if not isinstance(goals, list | tuple):
            raise ScenarioError(f"{base.source}: override 'goals': expected a list, got {goals!r}")
        changes["goals"] = list(goals)
        if "prior" not in changes:
            changes["prior"] = {g: 1.0 / len(goals) for g in goals}
        if "true_goal" not in changes and base.true_goal not in goals:
            changes["true_goal"] = SAMPLE
    if isinstance(changes.get("prior"), Mapping):
        changes["prior"] = dict(changes["prior"])
    elif isinstance(changes.get("prior"), tuple):
        changes["prior"] = list(changes["prior"])
    sample = "true_goal" in changes and changes["true_goal"] is SAMPLE
    raw.update(changes)
    if sample:  # any goal validates the rest; the true goal is drawn at every reset
        raw["true_goal"] = raw["goals"][0] if isinstance(raw.get("goals"), list) else ""
    checked = from_dict(raw, source=f"{base.source} (with overrides)")
    return EnvConfig(checked, world, sample)


def as_config(config: EnvConfig | None, scenario: str | Scenario, world: str,
              overrides: Mapping[str, Any]) -> EnvConfig:
    """`config` itself, or one made from the keyword arguments (never both)."""
    if config is None:
        return make_config(scenario, world, **overrides)
    if overrides:
        raise ScenarioError(f"pass either config or overrides, not both: {sorted(overrides)}")
    return config


RENDER_MODES: tuple[str, ...] = ("rgb_array",)
"""How the environments render: an RGB array (the MuJoCo camera, or a drawing of the cells)."""


def check_render_mode(render_mode: str | None) -> str | None:
    """None or one of RENDER_MODES (ValueError naming it otherwise)."""
    if render_mode is not None and render_mode not in RENDER_MODES:
        raise ValueError(f"render_mode must be None or one of {RENDER_MODES}, "
                         f"got {render_mode!r}")
    return render_mode
