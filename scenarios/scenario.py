"""Scenario files: TOML descriptions of one episode, validated before any simulation.

A scenario names the goal set, the true goal, the prior, the rationalities β^H and β^R, the
R1 convention, the human and robot models, the anchor pose (or ``"random"``, drawn from the
seed) and the seed. Every error names the file and the field it is about.
"""

from __future__ import annotations

import math
import os
import re
import tomllib
from collections.abc import Callable, Collection, Mapping
from dataclasses import dataclass, field, replace
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from ppbr.policies import HUMANS, ROBOTS
from scenarios.parsing import MAX_FINITE_BETA, cut, shown
from scenarios.records import MODEL_KEYS
from sim.layout import GRIPPERS, WORKSPACE
from sim.motor_noise import MotorNoise

CONVENTIONS: tuple[str, ...] = ("paper", "consistent")

WORKSPACE_X: tuple[float, float] = WORKSPACE.x
WORKSPACE_Y: tuple[float, float] = WORKSPACE.y

FILES_DIR = Path(__file__).resolve().parent / "files"

SOURCE_LIMIT = 60
"""Characters of a file name quoted as the source of an error; longer names are cut."""

NAME_PATTERN = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]{0,63}")
"""A scenario's `name`: it names the output folder out/<name>, so it is a plain name, never a
path (no separator, no '..', no NUL, nothing hidden)."""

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

MAX_LABEL_SIZE = 7
"""Goal sizes up to which `prefer` and `script` labels are checked against every label that
can occur (the enumeration of all smaller structures grows fast beyond this)."""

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


class ScenarioError(ValueError):
    """A scenario file that cannot be run; the message names the file and the field."""


@dataclass(frozen=True)
class Anchor:
    """Where the human's first block goes: world x, y (metres) and yaw (degrees)."""

    x: float
    y: float
    yaw_deg: float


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
            x=float(rng.uniform(*_inset(WORKSPACE_X))),
            y=float(rng.uniform(*_inset(WORKSPACE_Y))),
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
            changes["robot"] = _choice(robot, ROBOTS, self.source, "robot")
        if human is not None:
            changes["human"] = _choice(human, HUMANS, self.source, "human")
        if seed is not None:
            changes["seed"] = _integer(seed, self.source, "seed")
        if human_noise is not None:
            position_mm, yaw_deg = human_noise
            changes["human_motor"] = _motor(
                {**_motor_table(self.human_motor), "position_mm": position_mm,
                 "yaw_deg": yaw_deg}, self.source, "--human-noise")
        if gripper is not None:
            changes["gripper"] = _choice(gripper, GRIPPERS, self.source, "gripper")
        if true_goal is not None:
            if true_goal not in self.goals:
                raise ScenarioError(
                    f"{self.source}: field 'true_goal': {shown(true_goal)} is not one of the goals "
                    f"{list(self.goals)}"
                )
            changes["true_goal"] = true_goal
        if prior is not None:
            changes["prior"] = _first_goal_prior(prior, self.prior, self.source)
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


def _library_goal_size(goal: str) -> int | None:
    """The goal's number of blocks from the block-world library, or None if unknown."""
    from ppbr.blocks.errors import GoalError
    from ppbr.blocks.library import goal as library_goal

    try:
        return len(library_goal(goal))
    except GoalError:
        return None


def _library_names() -> str:
    from ppbr.blocks.library import named_goals

    return ", ".join(named_goals()) + ", or n<size>-<k>"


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
    name = _name(_required(raw, "name", source), source)
    goals = _goal_list(_required(raw, "goals", source), source, known_goals)
    if goal_sizes is None and known_goals is None:
        goal_sizes = _library_goal_size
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
    true_goal = _string(_required(raw, "true_goal", source), source, "true_goal")
    if true_goal not in goals:
        raise ScenarioError(
            f"{source}: field 'true_goal': {shown(true_goal)} is not one of the goals {list(goals)}"
        )
    prior = _prior(_required(raw, "prior", source), goals, source)
    anchor = _anchor(raw.get("anchor", "random"), source)
    scenario = Scenario(
        name=name,
        goals=goals,
        true_goal=true_goal,
        prior=prior,
        beta_h=_beta(raw.get("beta_h", math.inf), source, "beta_h"),
        beta_r=_beta(raw.get("beta_r", 1.0), source, "beta_r"),
        convention=_choice(raw.get("convention", "paper"), CONVENTIONS, source, "convention"),
        gamma=_unit_interval(raw.get("gamma", 1.0), source, "gamma"),
        human=_choice(_required(raw, "human", source), HUMANS, source, "human"),
        robot=_choice(_required(raw, "robot", source), ROBOTS, source, "robot"),
        anchor=anchor,
        seed=_integer(raw.get("seed", 0), source, "seed"),
        description=_string(raw.get("description", ""), source, "description", allow_empty=True),
        human_options=_table(raw.get("human_options", {}), source, "human_options"),
        robot_options=_table(raw.get("robot_options", {}), source, "robot_options"),
        source=source,
        robots=_robot_list(raw.get("robots", []), source),
        gripper=_choice(raw.get("gripper", "jaws"), GRIPPERS, source, "gripper"),
        human_motor=_motor(raw.get("human_motor", {}), source),
    )
    if known_goals is None:  # the library's goals: the players can be built and checked
        check_players(scenario)
    return scenario


MOTOR_KEYS: tuple[str, ...] = ("position_mm", "yaw_deg", "sloppy_p", "drop_mm")


def _motor_table(noise: MotorNoise) -> dict[str, float]:
    return {k: float(getattr(noise, k)) for k in MOTOR_KEYS}


def _motor(value: Any, source: str, key: str = "human_motor") -> MotorNoise:
    """The [human_motor] table as a `sim.motor_noise.MotorNoise` (every key checked)."""
    if not isinstance(value, Mapping):
        raise ScenarioError(f"{source}: field {key!r}: expected a table of "
                            f"{', '.join(MOTOR_KEYS)}, got {shown(value)}")
    extra = sorted(set(value) - set(MOTOR_KEYS))
    if extra:
        raise ScenarioError(f"{source}: field '{key}.{cut(str(extra[0]))}': unknown key; "
                            f"keys are {', '.join(MOTOR_KEYS)}")
    numbers = {k: _number(v, source, f"{key}.{k}") for k, v in value.items()}
    try:
        return MotorNoise(**numbers)
    except ValueError as exc:
        raise ScenarioError(f"{source}: field {key!r}: {exc}") from None


def _name(value: Any, source: str) -> str:
    name = _string(value, source, "name")
    if not NAME_PATTERN.fullmatch(name) or ".." in name:
        raise ScenarioError(
            f"{source}: field 'name': {shown(name)} is not a plain name: 1 to 64 letters, "
            "digits, '-', '_' or '.', starting with a letter or digit, no '..' (it names the "
            "output folder out/<name>)"
        )
    return name


@lru_cache(maxsize=8)
def action_labels(size: int) -> frozenset[str]:
    """Every action label that can occur while building a structure of `size` blocks: the
    labels of A(s) at every buildable structure s of fewer blocks."""
    from ppbr.blocks import actions, enumerate_structures

    return frozenset(
        a.label for k in range(size) for s in enumerate_structures(k) for a in actions(s)
    )


def _labels(value: Any, source: str, key: str, size: int | None) -> list[str]:
    """A non-empty list of action labels, each one that can occur at goals of `size`."""
    if not isinstance(value, list) or not value or not all(isinstance(v, str) for v in value):
        raise ScenarioError(
            f"{source}: field {key!r}: expected a non-empty list of action labels, "
            f"got {shown(value)}"
        )
    if size is not None and size <= MAX_LABEL_SIZE:
        known = action_labels(size)
        for label in value:
            if label not in known:
                some = ", ".join(sorted(known, key=lambda x: (len(x), x))[:6])
                raise ScenarioError(
                    f"{source}: field {key!r}: {shown(label)} is no action label of these "
                    f"goals' states (e.g. {some}; `ppbr-sim analyze --goals ... --state ...` "
                    "lists the actions of a state)"
                )
    return list(value)


def _model_keys_refused(options: Mapping[str, Any], source: str, key: str) -> None:
    repeated = sorted(set(options) & set(MODEL_KEYS))
    if repeated:
        raise ScenarioError(
            f"{source}: field '{key}.{repeated[0]}': set {', '.join(MODEL_KEYS)} at the top "
            f"level of the file (both players share them), not in {key}"
        )


def check_players(scenario: Scenario, robots: tuple[str, ...] | None = None) -> None:
    """Check the human's and every robot's options, then build each model with
    `ppbr.policies.make_human/make_robot` exactly as the loop will: a scenario that passes
    cannot fail on its options once the simulation runs."""
    from ppbr.policies import make_human, make_robot

    source = scenario.source
    size = _library_goal_size(scenario.goals[0])
    human_opts = dict(scenario.human_options)
    _model_keys_refused(human_opts, source, "human_options")
    allowed = HUMAN_OPTIONS.get(scenario.human, ())
    for key in human_opts:
        if key not in allowed:
            takes = ", ".join(allowed) or "no options"
            raise ScenarioError(
                f"{source}: field 'human_options.{cut(str(key))}': human "
                f"{scenario.human!r} takes {takes}"
            )
    if scenario.human == "noisy" and "epsilon" in human_opts:
        _unit_interval(human_opts["epsilon"], source, "human_options.epsilon")
    if scenario.human == "scripted":
        if "script" not in human_opts:
            raise ScenarioError(
                f"{source}: field 'human_options.script': the scripted human needs "
                "script = [action labels, one per human turn]"
            )
        _labels(human_opts["script"], source, "human_options.script", size)
    robot_opts = dict(scenario.robot_options)
    _model_keys_refused(robot_opts, source, "robot_options")
    if "prefer" in robot_opts:
        _labels(robot_opts["prefer"], source, "robot_options.prefer", size)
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


def _robot_list(value: Any, source: str) -> tuple[str, ...]:
    if not isinstance(value, list):
        raise ScenarioError(f"{source}: field 'robots': expected a list of robot models")
    robots = tuple(_choice(r, ROBOTS, source, "robots") for r in value)
    if len(set(robots)) != len(robots):
        raise ScenarioError(f"{source}: field 'robots': duplicate robot in {shown(list(robots))}")
    return robots


def _required(raw: Mapping[str, Any], key: str, source: str) -> Any:
    if key not in raw:
        raise ScenarioError(f"{source}: missing field {key!r}")
    return raw[key]


def _string(value: Any, source: str, key: str, allow_empty: bool = False) -> str:
    if not isinstance(value, str) or (not value and not allow_empty):
        raise ScenarioError(
            f"{source}: field {key!r}: expected a non-empty string, got {shown(value)}"
        )
    return value


def _choice(value: Any, options: tuple[str, ...], source: str, key: str) -> str:
    if value not in options:
        raise ScenarioError(
            f"{source}: field {key!r}: unknown value {shown(value)}; "
            f"choose from {', '.join(options)}"
        )
    return str(value)


def _number(value: Any, source: str, key: str) -> float:
    if isinstance(value, str) and value.strip().lower() in ("inf", "+inf", "infinity"):
        return math.inf
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ScenarioError(f"{source}: field {key!r}: expected a number, got {shown(value)}")
    if math.isnan(value):
        raise ScenarioError(f"{source}: field {key!r}: NaN is not allowed")
    return float(value)


def _beta(value: Any, source: str, key: str) -> float:
    beta = _number(value, source, key)
    if beta < 0:
        raise ScenarioError(f"{source}: field {key!r}: must be in [0, inf], got {beta}")
    if MAX_FINITE_BETA < beta < math.inf:
        raise ScenarioError(
            f"{source}: field {key!r}: must be at most {MAX_FINITE_BETA:g} or inf (beyond it "
            f"a finite β is the rational limit in double precision), got {beta}"
        )
    return beta


def _unit_interval(value: Any, source: str, key: str) -> float:
    number = _number(value, source, key)
    if not 0.0 <= number <= 1.0:
        raise ScenarioError(f"{source}: field {key!r}: must be in [0, 1], got {number}")
    return number


def _integer(value: Any, source: str, key: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise ScenarioError(
            f"{source}: field {key!r}: expected an integer >= 0, got {shown(value)}"
        )
    return int(value)


def _table(value: Any, source: str, key: str) -> dict[str, Any]:
    if not isinstance(value, Mapping):
        raise ScenarioError(f"{source}: field {key!r}: expected a table, got {shown(value)}")
    return dict(value)


def _goal_list(value: Any, source: str, known: Collection[str] | None) -> tuple[str, ...]:
    if not isinstance(value, list) or len(value) < 2:
        raise ScenarioError(
            f"{source}: field 'goals': expected a list of at least two goal names, "
            f"got {shown(value)}"
        )
    goals = tuple(_string(g, source, "goals") for g in value)
    if len(set(goals)) != len(goals):
        raise ScenarioError(f"{source}: field 'goals': duplicate goal in {shown(list(goals))}")
    for goal in goals:
        found = goal in known if known is not None else _library_goal_size(goal) is not None
        if not found:
            choices = ", ".join(sorted(known)) if known is not None else _library_names()
            raise ScenarioError(
                f"{source}: field 'goals': unknown goal {shown(goal)}; the library has {choices}"
            )
    return goals


def _prior(value: Any, goals: tuple[str, ...], source: str) -> tuple[float, ...]:
    if isinstance(value, Mapping):
        missing = [g for g in goals if g not in value]
        extra = [k for k in value if k not in goals]
        if missing or extra:
            raise ScenarioError(
                f"{source}: field 'prior': keys must be the goals {list(goals)}; "
                f"missing {missing}, extra {extra}"
            )
        numbers = [_number(value[g], source, f"prior.{g}") for g in goals]
    elif isinstance(value, list):
        if len(value) != len(goals):
            raise ScenarioError(
                f"{source}: field 'prior': {len(value)} numbers for {len(goals)} goals"
            )
        numbers = [_number(v, source, "prior") for v in value]
    else:
        raise ScenarioError(
            f"{source}: field 'prior': expected a table goal = p or a list, got {shown(value)}"
        )
    if any(not (0.0 <= p < math.inf) for p in numbers):
        raise ScenarioError(f"{source}: field 'prior': probabilities must be >= 0, got {numbers}")
    if abs(sum(numbers) - 1.0) > 1e-9:
        raise ScenarioError(
            f"{source}: field 'prior': must sum to 1 (within 1e-9), sums to {sum(numbers):.12g}"
        )
    return tuple(numbers)


def _first_goal_prior(p: float, prior: tuple[float, ...], source: str) -> tuple[float, ...]:
    if not isinstance(p, int | float) or math.isnan(p) or not 0.0 <= p <= 1.0:
        raise ScenarioError(f"{source}: --prior must be a probability in [0, 1], got {shown(p)}")
    rest = prior[1:]
    total = sum(rest)
    shares = [r / total for r in rest] if total > 0 else [1.0 / len(rest)] * len(rest)
    return (float(p), *((1.0 - p) * s for s in shares))


def _anchor(value: Any, source: str) -> Anchor | None:
    if value == "random":
        return None
    if not isinstance(value, Mapping):
        raise ScenarioError(
            f"{source}: field 'anchor': expected \"random\" or a table {{x, y, yaw_deg}}, "
            f"got {shown(value)}"
        )
    extra = sorted(set(value) - {"x", "y", "yaw_deg"})
    if extra:
        raise ScenarioError(f"{source}: field 'anchor': unknown key {shown(extra[0])}")
    x = _number(_required(value, "x", f"{source}: anchor"), source, "anchor.x")
    y = _number(_required(value, "y", f"{source}: anchor"), source, "anchor.y")
    yaw = _number(value.get("yaw_deg", 0.0), source, "anchor.yaw_deg")
    if not WORKSPACE_X[0] <= x <= WORKSPACE_X[1]:
        raise ScenarioError(
            f"{source}: field 'anchor.x': {x} is outside the build workspace {list(WORKSPACE_X)}"
        )
    if not WORKSPACE_Y[0] <= y <= WORKSPACE_Y[1]:
        raise ScenarioError(
            f"{source}: field 'anchor.y': {y} is outside the build workspace {list(WORKSPACE_Y)}"
        )
    if not math.isfinite(yaw):
        raise ScenarioError(f"{source}: field 'anchor.yaw_deg': must be finite, got {yaw}")
    return Anchor(x=x, y=y, yaw_deg=yaw)
