"""Scenario files: TOML descriptions of one episode, validated before any simulation.

A scenario names the goal set, the true goal, the prior, the rationalities β^H and β^R, the
R1 convention, the human and robot models, the anchor pose (or ``"random"``, drawn from the
seed) and the seed. Every error names the file and the field it is about.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Callable, Collection, Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from ppbr.policies import HUMANS, ROBOTS
from sim.layout import GRIPPERS, WORKSPACE

CONVENTIONS: tuple[str, ...] = ("paper", "consistent")

WORKSPACE_X: tuple[float, float] = WORKSPACE.x
WORKSPACE_Y: tuple[float, float] = WORKSPACE.y

FILES_DIR = Path(__file__).resolve().parent / "files"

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
        if gripper is not None:
            changes["gripper"] = _choice(gripper, GRIPPERS, self.source, "gripper")
        if true_goal is not None:
            if true_goal not in self.goals:
                raise ScenarioError(
                    f"{self.source}: field 'true_goal': {true_goal!r} is not one of the goals "
                    f"{list(self.goals)}"
                )
            changes["true_goal"] = true_goal
        if prior is not None:
            changes["prior"] = _first_goal_prior(prior, self.prior, self.source)
        return replace(self, **changes)


def _inset(bounds: tuple[float, float], margin: float = 0.03) -> tuple[float, float]:
    return bounds[0] + margin, bounds[1] - margin


def scenario_path(name_or_path: str) -> Path:
    """Resolve a shipped scenario name (``corrigibility``) or a path to a TOML file."""
    candidate = Path(name_or_path)
    if candidate.suffix == ".toml" or candidate.exists():
        if not candidate.is_file():
            raise ScenarioError(f"scenario file {name_or_path!r} does not exist")
        return candidate
    shipped = FILES_DIR / f"{name_or_path}.toml"
    if not shipped.is_file():
        raise ScenarioError(
            f"unknown scenario {name_or_path!r}; shipped scenarios: {', '.join(shipped_names())}"
        )
    return shipped


def shipped_names() -> list[str]:
    """Names of the scenarios shipped in scenarios/files/."""
    return sorted(p.stem for p in FILES_DIR.glob("*.toml"))


def load(name_or_path: str, known_goals: Collection[str] | None = None) -> Scenario:
    """Read and validate a scenario by shipped name or path."""
    path = scenario_path(name_or_path)
    try:
        raw = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{path.name}: not valid TOML: {exc}") from exc
    return from_dict(raw, source=path.name, known_goals=known_goals)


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
            f"{source}: unknown field {unknown[0]!r}; fields are {', '.join(sorted(_KNOWN_KEYS))}"
        )
    name = _string(_required(raw, "name", source), source, "name")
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
    true_goal = _string(_required(raw, "true_goal", source), source, "true_goal")
    if true_goal not in goals:
        raise ScenarioError(
            f"{source}: field 'true_goal': {true_goal!r} is not one of the goals {list(goals)}"
        )
    prior = _prior(_required(raw, "prior", source), goals, source)
    anchor = _anchor(raw.get("anchor", "random"), source)
    return Scenario(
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
    )


def _robot_list(value: Any, source: str) -> tuple[str, ...]:
    if not isinstance(value, list):
        raise ScenarioError(f"{source}: field 'robots': expected a list of robot models")
    robots = tuple(_choice(r, ROBOTS, source, "robots") for r in value)
    if len(set(robots)) != len(robots):
        raise ScenarioError(f"{source}: field 'robots': duplicate robot in {list(robots)}")
    return robots


def _required(raw: Mapping[str, Any], key: str, source: str) -> Any:
    if key not in raw:
        raise ScenarioError(f"{source}: missing field {key!r}")
    return raw[key]


def _string(value: Any, source: str, key: str, allow_empty: bool = False) -> str:
    if not isinstance(value, str) or (not value and not allow_empty):
        raise ScenarioError(f"{source}: field {key!r}: expected a non-empty string, got {value!r}")
    return value


def _choice(value: Any, options: tuple[str, ...], source: str, key: str) -> str:
    if value not in options:
        raise ScenarioError(
            f"{source}: field {key!r}: unknown value {value!r}; choose from {', '.join(options)}"
        )
    return str(value)


def _number(value: Any, source: str, key: str) -> float:
    if isinstance(value, str) and value.strip().lower() in ("inf", "+inf", "infinity"):
        return math.inf
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ScenarioError(f"{source}: field {key!r}: expected a number, got {value!r}")
    if math.isnan(value):
        raise ScenarioError(f"{source}: field {key!r}: NaN is not allowed")
    return float(value)


def _beta(value: Any, source: str, key: str) -> float:
    beta = _number(value, source, key)
    if beta < 0:
        raise ScenarioError(f"{source}: field {key!r}: must be in [0, inf], got {beta}")
    return beta


def _unit_interval(value: Any, source: str, key: str) -> float:
    number = _number(value, source, key)
    if not 0.0 <= number <= 1.0:
        raise ScenarioError(f"{source}: field {key!r}: must be in [0, 1], got {number}")
    return number


def _integer(value: Any, source: str, key: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise ScenarioError(f"{source}: field {key!r}: expected an integer >= 0, got {value!r}")
    return int(value)


def _table(value: Any, source: str, key: str) -> dict[str, Any]:
    if not isinstance(value, Mapping):
        raise ScenarioError(f"{source}: field {key!r}: expected a table, got {value!r}")
    return dict(value)


def _goal_list(value: Any, source: str, known: Collection[str] | None) -> tuple[str, ...]:
    if not isinstance(value, list) or len(value) < 2:
        raise ScenarioError(
            f"{source}: field 'goals': expected a list of at least two goal names, got {value!r}"
        )
    goals = tuple(_string(g, source, "goals") for g in value)
    if len(set(goals)) != len(goals):
        raise ScenarioError(f"{source}: field 'goals': duplicate goal in {list(goals)}")
    for goal in goals:
        found = goal in known if known is not None else _library_goal_size(goal) is not None
        if not found:
            choices = ", ".join(sorted(known)) if known is not None else _library_names()
            raise ScenarioError(
                f"{source}: field 'goals': unknown goal {goal!r}; the library has {choices}"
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
            f"{source}: field 'prior': expected a table goal = p or a list, got {value!r}"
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
        raise ScenarioError(f"{source}: --prior must be a probability in [0, 1], got {p!r}")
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
            f"got {value!r}"
        )
    extra = sorted(set(value) - {"x", "y", "yaw_deg"})
    if extra:
        raise ScenarioError(f"{source}: field 'anchor': unknown key {extra[0]!r}")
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
