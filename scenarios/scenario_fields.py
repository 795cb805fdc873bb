"""The fields of a scenario file, one validator each: every error names the file and the
field, echoes at most ~100 characters of the bad value, and comes before any simulation."""

from __future__ import annotations

import math
import re
from collections.abc import Collection, Mapping
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

from ppbr.policies import ROBOTS
from scenarios.parsing import MAX_FINITE_BETA, cut, shown
from scenarios.records import MODEL_KEYS
from sim.layout import WORKSPACE
from sim.motor_noise import MotorNoise

WORKSPACE_X: tuple[float, float] = WORKSPACE.x


WORKSPACE_Y: tuple[float, float] = WORKSPACE.y


NAME_PATTERN = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]{0,63}")


"""A scenario's `name`: it names the output folder out/<name>, so it is a plain name, never a
path (no separator, no '..', no NUL, nothing hidden)."""


MAX_LABEL_SIZE = 7


"""Goal sizes up to which `prefer` and `script` labels are checked against every label that
can occur (the enumeration of all smaller structures grows fast beyond this)."""


class ScenarioError(ValueError):
    """A scenario file that cannot be run; the message names the file and the field."""


@dataclass(frozen=True)
class Anchor:
    """Where the human's first block goes: world x, y (metres) and yaw (degrees)."""

    x: float
    y: float
    yaw_deg: float


def library_goal_size(goal: str) -> int | None:
    """The goal's number of blocks from the block-world library, or None if unknown."""
    from ppbr.blocks.errors import GoalError
    from ppbr.blocks.library import goal as library_goal

    try:
        return len(library_goal(goal))
    except GoalError:
        return None


def library_names() -> str:
    from ppbr.blocks.library import named_goals

    return ", ".join(named_goals()) + ", or n<size>-<k>"


MOTOR_KEYS: tuple[str, ...] = ("position_mm", "yaw_deg", "sloppy_p", "drop_mm")


def motor_table(noise: MotorNoise) -> dict[str, float]:
    return {k: float(getattr(noise, k)) for k in MOTOR_KEYS}


def motor(value: Any, source: str, key: str = "human_motor") -> MotorNoise:
    """The [human_motor] table as a `sim.motor_noise.MotorNoise` (every key checked)."""
    if not isinstance(value, Mapping):
        raise ScenarioError(f"{source}: field {key!r}: expected a table of "
                            f"{', '.join(MOTOR_KEYS)}, got {shown(value)}")
    extra = sorted(set(value) - set(MOTOR_KEYS))
    if extra:
        raise ScenarioError(f"{source}: field '{key}.{cut(str(extra[0]))}': unknown key; "
                            f"keys are {', '.join(MOTOR_KEYS)}")
    numbers = {k: number(v, source, f"{key}.{k}") for k, v in value.items()}
    try:
        return MotorNoise(**numbers)
    except ValueError as exc:
        raise ScenarioError(f"{source}: field {key!r}: {exc}") from None


def name(value: Any, source: str) -> str:
    name = string(value, source, "name")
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


def labels(value: Any, source: str, key: str, size: int | None) -> list[str]:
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


def model_keys_refused(options: Mapping[str, Any], source: str, key: str) -> None:
    repeated = sorted(set(options) & set(MODEL_KEYS))
    if repeated:
        raise ScenarioError(
            f"{source}: field '{key}.{repeated[0]}': set {', '.join(MODEL_KEYS)} at the top "
            f"level of the file (both players share them), not in {key}"
        )


def robot_list(value: Any, source: str) -> tuple[str, ...]:
    if not isinstance(value, list):
        raise ScenarioError(f"{source}: field 'robots': expected a list of robot models")
    robots = tuple(choice(r, ROBOTS, source, "robots") for r in value)
    if len(set(robots)) != len(robots):
        raise ScenarioError(f"{source}: field 'robots': duplicate robot in {shown(list(robots))}")
    return robots


def required(raw: Mapping[str, Any], key: str, source: str) -> Any:
    if key not in raw:
        raise ScenarioError(f"{source}: missing field {key!r}")
    return raw[key]


def string(value: Any, source: str, key: str, allow_empty: bool = False) -> str:
    if not isinstance(value, str) or (not value and not allow_empty):
        raise ScenarioError(
            f"{source}: field {key!r}: expected a non-empty string, got {shown(value)}"
        )
    return value


def choice(value: Any, options: tuple[str, ...], source: str, key: str) -> str:
    if value not in options:
        raise ScenarioError(
            f"{source}: field {key!r}: unknown value {shown(value)}; "
            f"choose from {', '.join(options)}"
        )
    return str(value)


def number(value: Any, source: str, key: str) -> float:
    if isinstance(value, str) and value.strip().lower() in ("inf", "+inf", "infinity"):
        return math.inf
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ScenarioError(f"{source}: field {key!r}: expected a number, got {shown(value)}")
    if math.isnan(value):
        raise ScenarioError(f"{source}: field {key!r}: NaN is not allowed")
    return float(value)


def beta(value: Any, source: str, key: str) -> float:
    beta = number(value, source, key)
    if beta < 0:
        raise ScenarioError(f"{source}: field {key!r}: must be in [0, inf], got {beta}")
    if MAX_FINITE_BETA < beta < math.inf:
        raise ScenarioError(
            f"{source}: field {key!r}: must be at most {MAX_FINITE_BETA:g} or inf (beyond it "
            f"a finite β is the rational limit in double precision), got {beta}"
        )
    return beta


def unit_interval(value: Any, source: str, key: str) -> float:
    value_ = number(value, source, key)
    if not 0.0 <= value_ <= 1.0:
        raise ScenarioError(f"{source}: field {key!r}: must be in [0, 1], got {value_}")
    return value_


def integer(value: Any, source: str, key: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise ScenarioError(
            f"{source}: field {key!r}: expected an integer >= 0, got {shown(value)}"
        )
    return int(value)


def table(value: Any, source: str, key: str) -> dict[str, Any]:
    if not isinstance(value, Mapping):
        raise ScenarioError(f"{source}: field {key!r}: expected a table, got {shown(value)}")
    return dict(value)


def goal_list(value: Any, source: str, known: Collection[str] | None) -> tuple[str, ...]:
    if not isinstance(value, list) or len(value) < 2:
        raise ScenarioError(
            f"{source}: field 'goals': expected a list of at least two goal names, "
            f"got {shown(value)}"
        )
    goals = tuple(string(g, source, "goals") for g in value)
    if len(set(goals)) != len(goals):
        raise ScenarioError(f"{source}: field 'goals': duplicate goal in {shown(list(goals))}")
    for goal in goals:
        found = goal in known if known is not None else library_goal_size(goal) is not None
        if not found:
            choices = ", ".join(sorted(known)) if known is not None else library_names()
            raise ScenarioError(
                f"{source}: field 'goals': unknown goal {shown(goal)}; the library has {choices}"
            )
    return goals


def prior(value: Any, goals: tuple[str, ...], source: str) -> tuple[float, ...]:
    if isinstance(value, Mapping):
        missing = [g for g in goals if g not in value]
        extra = [k for k in value if k not in goals]
        if missing or extra:
            raise ScenarioError(
                f"{source}: field 'prior': keys must be the goals {list(goals)}; "
                f"missing {missing}, extra {extra}"
            )
        numbers = [number(value[g], source, f"prior.{g}") for g in goals]
    elif isinstance(value, list):
        if len(value) != len(goals):
            raise ScenarioError(
                f"{source}: field 'prior': {len(value)} numbers for {len(goals)} goals"
            )
        numbers = [number(v, source, "prior") for v in value]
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


def first_goal_prior(p: float, prior: tuple[float, ...], source: str) -> tuple[float, ...]:
    if not isinstance(p, int | float) or math.isnan(p) or not 0.0 <= p <= 1.0:
        raise ScenarioError(f"{source}: --prior must be a probability in [0, 1], got {shown(p)}")
    rest = prior[1:]
    total = sum(rest)
    shares = [r / total for r in rest] if total > 0 else [1.0 / len(rest)] * len(rest)
    return (float(p), *((1.0 - p) * s for s in shares))


def anchor(value: Any, source: str) -> Anchor | None:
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
    x = number(required(value, "x", f"{source}: anchor"), source, "anchor.x")
    y = number(required(value, "y", f"{source}: anchor"), source, "anchor.y")
    yaw = number(value.get("yaw_deg", 0.0), source, "anchor.yaw_deg")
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
