"""Scenario files: TOML descriptions of one episode, validated before any simulation.

A scenario names the goal set, the true goal, the prior, the rationalities β^H and β^R, the
R1 convention, the human and robot models, the anchor pose (or ``"random"``, drawn from the
seed) and the seed. Every error names the file and the field it is about.
"""

from __future__ import annotations

import math
import os
import tomllib
from collections.abc import Callable, Collection, Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from ppbr.policies import HUMANS, ROBOTS
from scenarios import scenario_fields as fields
from scenarios.parsing import cut, shown
from scenarios.scenario_fields import Anchor, ScenarioError
from sim.layout import GRIPPERS
from sim.motor_noise import MotorNoise

CONVENTIONS: tuple[str, ...] = ("paper", "consistent")


FILES_DIR = Path(__file__).resolve().parent / "files"

SOURCE_LIMIT = 60
"""Characters of a file name quoted as the source of an error; longer names are cut."""


HUMAN_OPTIONS: dict[str, tuple[str, ...]] = {
    "h2": (),
    "h0": (),
    "noisy": ("epsilon",),
    "scripted": ("script",),
}
"""The options each human model takes in `human_options` (ppbr.policies.make_human)."""

ROBOT_OPTIONS: tuple[str, ...] = ("prefer", "abstain_off_model")
"""The options every robot model takes in `robot_options` (the oracle also takes
`true_goal`, by default the scenario's)."""


_KNOWN_KEYS: frozenset[str] = frozenset(
    {
        "name",
        "description",
        "goals",
        "true_goal",
        "prior",
        "beta_h",
        "beta_r",
        "convention",
        "gamma",
        "human",
        "robot",
        "robots",
        "human_options",
        "robot_options",
        "anchor",
        "seed",
        "gripper",
        "human_motor",
    }
)


@dataclass(frozen=True)
class Scenario:
    """One validated episode description."""

    name: str
    goals: tuple[str, ...]
    true_goal: str
    prior: tuple[float, ...]
    beta_h: float
    beta_r: float
    convention: str
    gamma: float
    human: str
    robot: str
    anchor: Anchor | None  # None: drawn from the seed
    seed: int
    description: str = ""
    human_options: Mapping[str, Any] = field(default_factory=dict)
    robot_options: Mapping[str, Any] = field(default_factory=dict)
    source: str = "<memory>"
    robots: tuple[str, ...] = ()
    """Robots `ppbr-sim run` plays side by side when the command line names none."""
    human_motor: MotorNoise = field(default_factory=MotorNoise)
    """The human hand's motor noise (table [human_motor]: position_mm, yaw_deg, sloppy_p,
    drop_mm); zero by default, so the hand places as precisely as it can."""
    gripper: str = "jaws"
    """The robot's end effector: "jaws" (parallel, friction grasp) or "suction" (vacuum cup:
    places corner cells too)."""

    def run_robots(self) -> tuple[str, ...]:
        """The robots to run by default: `robots` if the file lists them, else `robot`."""
        return self.robots or (self.robot,)

    def model(self) -> dict[str, Any]:
        """beta_h, beta_r, convention and gamma, as both players use them."""
        return {"beta_h": self.beta_h, "beta_r": self.beta_r, "convention": self.convention,
                "gamma": self.gamma}

    def prior_dict(self) -> dict[str, float]:
        """The prior as goal -> probability."""
        return dict(zip(self.goals, self.prior, strict=True))

    def anchor_pose(self) -> Anchor:
        """The anchor pose: the file's, or one drawn in the workspace from the seed."""
        if self.anchor is not None:
            return self.anchor
        rng = np.random.default_rng([self.seed, 0xA4C])
        return Anchor(
            x=float(rng.uniform(*_inset(fields.WORKSPACE_X))),
            y=float(rng.uniform(*_inset(fields.WORKSPACE_Y))),
            yaw_deg=float(rng.uniform(-180.0, 180.0)),
        )

    def with_overrides(
        self,
        *,
        robot: str | None = None,
        prior: float | None = None,
        seed: int | None = None,
        human: str | None = None,
        true_goal: str | None = None,
        gripper: str | None = None,
        human_noise: tuple[float, float] | None = None,
    ) -> Scenario:
        """A copy with command-line overrides, validated like the file's own fields.

        ``prior`` is the prior of the first goal; the rest keeps the file's proportions.
        """
        changes: dict[str, Any] = {}
        if robot is not None:
            changes["robot"] = fields.choice(robot, ROBOTS, self.source, "robot")
        if human is not None:
            changes["human"] = fields.choice(human, HUMANS, self.source, "human")
        if seed is not None:
            changes["seed"] = fields.integer(seed, self.source, "seed")
        if human_noise is not None:
            position_mm, yaw_deg = human_noise
            changes["human_motor"] = fields.motor(
                {**fields.motor_table(self.human_motor), "position_mm": position_mm,
                 "yaw_deg": yaw_deg}, self.source, "--human-noise")
        if gripper is not None:
            changes["gripper"] = fields.choice(gripper, GRIPPERS, self.source, "gripper")
        if true_goal is not None:
            if true_goal not in self.goals:
                raise ScenarioError(
                    f"{self.source}: field 'true_goal': {shown(true_goal)} is not one of the goals "
                    f"{list(self.goals)}"
                )
            changes["true_goal"] = true_goal
        if prior is not None:
            changes["prior"] = fields.first_goal_prior(prior, self.prior, self.source)
        # Not re-checked against the options here (a caller may replace them next): runners
        # call `check_players` on the scenario they will play.
        return replace(self, **changes)


def _inset(bounds: tuple[float, float], margin: float = 0.03) -> tuple[float, float]:
    return bounds[0] + margin, bounds[1] - margin


def scenario_path(name_or_path: str) -> Path:
    """Resolve a shipped scenario name (``corrigibility``) or a path to a TOML file."""
    if "\0" in name_or_path:
        raise ScenarioError(f"scenario {shown(name_or_path)}: a name or path has no NUL byte")
    candidate = Path(name_or_path)
    try:
        exists, is_dir = candidate.exists(), candidate.is_dir()
    except OSError as exc:  # e.g. a name too long for the file system
        raise ScenarioError(
            f"scenario file {shown(name_or_path)}: {exc.strerror or exc}"
        ) from None
    if candidate.suffix == ".toml" or exists or os.sep in name_or_path:
        if is_dir:
            raise ScenarioError(f"scenario file {shown(name_or_path)} is a folder, not a file")
        if not exists:
            raise ScenarioError(f"scenario file {shown(name_or_path)} does not exist")
        return candidate
    shipped = FILES_DIR / f"{name_or_path}.toml"
    try:
        found = shipped.is_file()
    except OSError:
        found = False
    if not found:
        raise ScenarioError(
            f"unknown scenario {shown(name_or_path)}; shipped scenarios: "
            f"{', '.join(shipped_names())}, or a path to a .toml file"
        )
    return shipped


def shipped_names() -> list[str]:
    """Names of the scenarios shipped in scenarios/files/."""
    return sorted(p.stem for p in FILES_DIR.glob("*.toml"))


def load(name_or_path: str, known_goals: Collection[str] | None = None) -> Scenario:
    """Read and validate a scenario by shipped name or path (ScenarioError for any problem:
    unreadable, not UTF-8, not TOML, or a bad field)."""
    path = scenario_path(name_or_path)
    source = path.name if len(path.name) <= SOURCE_LIMIT else path.name[:SOURCE_LIMIT] + "..."
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise ScenarioError(f"{source}: cannot read the file: {exc.strerror or exc}") from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ScenarioError(
            f"{source}: not UTF-8 text (byte {exc.start}: {shown(data[exc.start:exc.start + 4])})"
        ) from None
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{source}: not valid TOML: {exc}") from None
    return from_dict(raw, source=source, known_goals=known_goals)


def from_dict(
    raw: Mapping[str, Any],
    source: str = "<memory>",
    known_goals: Collection[str] | None = None,
    goal_sizes: Callable[[str], int | None] | None = None,
) -> Scenario:
    """Validate a parsed TOML table; every error names the field.

    ``known_goals`` defaults to the library's goal names; ``goal_sizes`` (name -> number of
    blocks) defaults to the library's and checks that every goal has the same size.
    """
    unknown = sorted(set(raw) - _KNOWN_KEYS)
    if unknown:
        raise ScenarioError(
            f"{source}: unknown field {shown(unknown[0])}; fields are "
            f"{', '.join(sorted(_KNOWN_KEYS))}"
        )
    name = fields.name(fields.required(raw, "name", source), source)
    goals = fields.goal_list(fields.required(raw, "goals", source), source, known_goals)
    if goal_sizes is None and known_goals is None:
        goal_sizes = fields.library_goal_size
    if goal_sizes is not None:
        sizes = {g: goal_sizes(g) for g in goals}
        if len(set(sizes.values())) != 1:
            raise ScenarioError(
                f"{source}: field 'goals': all goals must have the same number of blocks, "
                f"got {sizes}"
            )
    if known_goals is None:
        from ppbr.blocks import BlocksError, goal_set

        try:
            goal_set(goals)
        except BlocksError as exc:  # whatever else the goal library refuses in a set
            raise ScenarioError(f"{source}: field 'goals': {exc}") from None
    true_goal = fields.string(fields.required(raw, "true_goal", source), source, "true_goal")
    if true_goal not in goals:
        raise ScenarioError(
            f"{source}: field 'true_goal': {shown(true_goal)} is not one of the goals {list(goals)}"
        )
    prior = fields.prior(fields.required(raw, "prior", source), goals, source)
    anchor = fields.anchor(raw.get("anchor", "random"), source)
    scenario = Scenario(
        name=name,
        goals=goals,
        true_goal=true_goal,
        prior=prior,
        beta_h=fields.beta(raw.get("beta_h", math.inf), source, "beta_h"),
        beta_r=fields.beta(raw.get("beta_r", 1.0), source, "beta_r"),
        convention=fields.choice(raw.get("convention", "paper"), CONVENTIONS, source, "convention"),
        gamma=fields.unit_interval(raw.get("gamma", 1.0), source, "gamma"),
        human=fields.choice(fields.required(raw, "human", source), HUMANS, source, "human"),
        robot=fields.choice(fields.required(raw, "robot", source), ROBOTS, source, "robot"),
        anchor=anchor,
        seed=fields.integer(raw.get("seed", 0), source, "seed"),
        description=fields.string(raw.get("description", ""), source, "description",
                                  allow_empty=True),
        human_options=fields.table(raw.get("human_options", {}), source, "human_options"),
        robot_options=fields.table(raw.get("robot_options", {}), source, "robot_options"),
        source=source,
        robots=fields.robot_list(raw.get("robots", []), source),
        gripper=fields.choice(raw.get("gripper", "jaws"), GRIPPERS, source, "gripper"),
        human_motor=fields.motor(raw.get("human_motor", {}), source),
    )
    if known_goals is None:  # the library's goals: the players can be built and checked
        check_players(scenario)
    return scenario


def check_players(scenario: Scenario, robots: tuple[str, ...] | None = None) -> None:
    """Check the human's and every robot's options, then build each model with
    `ppbr.policies.make_human/make_robot` exactly as the loop will: a scenario that passes
    cannot fail on its options once the simulation runs."""
    from ppbr.policies import make_human, make_robot

    source = scenario.source
    size = fields.library_goal_size(scenario.goals[0])
    human_opts = dict(scenario.human_options)
    fields.model_keys_refused(human_opts, source, "human_options")
    allowed = HUMAN_OPTIONS.get(scenario.human, ())
    for key in human_opts:
        if key not in allowed:
            takes = ", ".join(allowed) or "no options"
            raise ScenarioError(
                f"{source}: field 'human_options.{cut(str(key))}': human "
                f"{scenario.human!r} takes {takes}"
            )
    if scenario.human == "noisy" and "epsilon" in human_opts:
        fields.unit_interval(human_opts["epsilon"], source, "human_options.epsilon")
    if scenario.human == "scripted":
        if "script" not in human_opts:
            raise ScenarioError(
                f"{source}: field 'human_options.script': the scripted human needs "
                "script = [action labels, one per human turn]"
            )
        fields.labels(human_opts["script"], source, "human_options.script", size)
    robot_opts = dict(scenario.robot_options)
    fields.model_keys_refused(robot_opts, source, "robot_options")
    if "prefer" in robot_opts:
        fields.labels(robot_opts["prefer"], source, "robot_options.prefer", size)
    if "abstain_off_model" in robot_opts and not isinstance(robot_opts["abstain_off_model"], bool):
        raise ScenarioError(
            f"{source}: field 'robot_options.abstain_off_model': expected true or false, "
            f"got {shown(robot_opts['abstain_off_model'])}"
        )
    players = robots if robots is not None else tuple(dict.fromkeys(
        (scenario.robot, *scenario.robots)))
    for key in robot_opts:
        if key == "true_goal" and set(players) == {"oracle"}:
            continue
        if key not in ROBOT_OPTIONS:
            takes = ", ".join(ROBOT_OPTIONS) + (" (the oracle also true_goal)")
            raise ScenarioError(
                f"{source}: field 'robot_options.{cut(str(key))}': the robots take {takes}"
            )
    model = scenario.model()
    try:
        make_human(scenario.human, scenario.goals, scenario.true_goal,
                   **{**model, **human_opts})
    except (ValueError, TypeError) as exc:
        raise ScenarioError(f"{source}: field 'human_options': {exc}") from None
    for robot in players:
        options = {**model, **robot_opts}
        if robot == "oracle":
            options.setdefault("true_goal", scenario.true_goal)
        try:
            make_robot(robot, scenario.goals, scenario.prior_dict(), **options)
        except (ValueError, TypeError) as exc:
            raise ScenarioError(
                f"{source}: field 'robot_options' (robot {robot!r}): {exc}"
            ) from None


