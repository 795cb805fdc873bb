"""The validated options of a sweep, shared by the symbolic and the physical sweep."""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass, field
from typing import Any

from ppbr.blocks import BlocksError, goal_set
from ppbr.blocks.library import parse_state
from ppbr.errors import PPBRError
from ppbr.policies import HUMANS, ROBOTS
from scenarios.parsing import CliError, parse_beta, parse_gamma, shown, split_names
from scenarios.scenario_fields import MAX_LABEL_SIZE, action_labels

DEFAULT_PRIORS = (
    "0.05,0.1,0.15,0.2,0.25,0.3,0.35,0.4,0.45,0.5,0.55,0.6,0.65,0.7,0.75,0.8,0.85,0.9,0.95"
)
# A physical episode costs seconds, a symbolic one microseconds: smaller default grids there.
DEFAULTS = {
    "symbolic": {"priors": DEFAULT_PRIORS, "humans": "h2,h0", "episodes": 20, "workers": 1},
    "physical": {"priors": "0.2,0.5,0.8", "humans": "h2", "episodes": 1, "workers": 2},
}


@dataclass(frozen=True)
class SweepSpec:
    """The validated sweep options (also usable by the physical sweep)."""

    goal_sets: tuple[tuple[str, ...], ...]
    true_goals: tuple[str, ...] | None
    priors: tuple[float, ...]
    humans: tuple[str, ...]
    robots: tuple[str, ...]
    episodes: int
    seed: int
    workers: int
    start: tuple
    model: dict[str, Any]  # both players: beta_h, beta_r, convention, gamma
    robot_options: dict[str, Any] = field(default_factory=dict)  # the robot alone: prefer
    human_noise: tuple[tuple[float, float], ...] = ((0.0, 0.0),)
    """Physical sweeps: the hand's motor noise levels, (position σ mm, yaw σ degrees) each."""
    gripper: str = "jaws"
    """Physical sweeps: the robot's end effector."""


def parse_spec(args: argparse.Namespace) -> SweepSpec:
    """Validate the namespace (CliError naming the first bad value)."""
    mode = "physical" if getattr(args, "physical", False) else "symbolic"
    for name, value in DEFAULTS[mode].items():
        if getattr(args, name, None) is None:
            setattr(args, name, value)
    try:
        sets = tuple(goal_set(split_names(t, "--goals"))[0] for t in args.goals.split(";"))
        start = parse_state(args.state)
    except (BlocksError, PPBRError) as exc:
        raise CliError(str(exc)) from exc
    for names in sets:
        if len(names) < 2:
            raise CliError(f"--goals: a goal set needs at least two goals, got {list(names)}")
        if len(start) >= len(goal_set(names)[1][0]):
            raise CliError(f"--state {args.state!r} is already as large as the goals")
    truths = (
        None if args.true_goals is None else tuple(split_names(args.true_goals, "--true-goals"))
    )
    for t in truths or ():
        if not any(t in s for s in sets):
            raise CliError(f"--true-goals: {t!r} is in no goal set")
    priors = []
    for text in split_names(args.priors, "--priors"):
        try:
            p = float(text)
        except ValueError:
            raise CliError(f"--priors: {text!r} is not a number") from None
        if not 0.0 <= p <= 1.0 or math.isnan(p):
            raise CliError(f"--priors: {text!r} is not a probability in [0, 1]")
        priors.append(p)
    humans = tuple(split_names(args.humans, "--humans"))
    robots = tuple(split_names(args.robots, "--robots"))
    for h in humans:
        if h not in HUMANS:
            raise CliError(f"--humans: unknown human model {h!r}; choose from {HUMANS}")
        if h == "scripted":
            raise CliError("--humans: 'scripted' needs a script; sweep h2, h0 or noisy")
    for r in robots:
        if r not in ROBOTS:
            raise CliError(f"--robots: unknown robot model {r!r}; choose from {ROBOTS}")
    if args.episodes < 1:
        raise CliError(f"--episodes must be at least 1, got {args.episodes}")
    if args.seed < 0:
        raise CliError(f"--seed must be a non-negative integer, got {args.seed}")
    if args.workers < 1:
        raise CliError(f"--workers must be at least 1, got {args.workers}")
    if args.convention not in ("paper", "consistent"):
        raise CliError(f"--convention must be 'paper' or 'consistent', got {args.convention!r}")
    model = {
        "beta_h": parse_beta(args.beta_h, "--beta-h"),
        "beta_r": parse_beta(args.beta_r, "--beta-r"),
        "convention": args.convention,
        "gamma": parse_gamma(args.gamma),
    }
    text = args.robot_prefer
    prefer = tuple(split_names(text, "--robot-prefer")) if text.strip() else ()
    for names in sets:
        size = len(goal_set(names)[1][0])
        known = action_labels(size) if size <= MAX_LABEL_SIZE else frozenset()
        for label in prefer:
            if known and label not in known:
                raise CliError(f"--robot-prefer: {shown(label)} is no action label of the goals' "
                               "states (e.g. up, side)")
    noise = parse_noise_levels(getattr(args, "human_noise", None) or "0")
    gripper = getattr(args, "gripper", None) or "jaws"
    if mode == "symbolic" and (noise != ((0.0, 0.0),) or gripper != "jaws"):
        raise CliError("--human-noise and --gripper are physical: add --physical")
    return SweepSpec(
        sets,
        truths,
        tuple(priors),
        humans,
        robots,
        args.episodes,
        args.seed,
        args.workers,
        start,
        model,
        {"prefer": prefer},
        noise,
        gripper,
    )


def parse_noise_levels(text: str) -> tuple[tuple[float, float], ...]:
    """`--human-noise 0,1,2,4,8`: position σ (mm) per level, the yaw σ (degrees) the same
    number; `MM:DEG` gives a level's yaw σ apart (`2:1,4:2`)."""
    levels = []
    for item in split_names(text, "--human-noise"):
        mm, _, deg = item.partition(":")
        try:
            level = (float(mm), float(deg) if deg else float(mm))
        except ValueError:
            raise CliError(f"--human-noise: {shown(item)} is not MM or MM:DEG") from None
        if not all(0.0 <= v < math.inf for v in level):
            raise CliError(f"--human-noise: {shown(item)}: σ must be finite and >= 0")
        levels.append(level)
    if len(set(levels)) != len(levels):
        raise CliError(f"--human-noise: a level is repeated in {shown(text)}")
    return tuple(levels)


def spec_to_json(spec: SweepSpec, mode: str) -> dict[str, Any]:
    """The grid a sweep folder holds (DIR/sweep.json): everything but how it was run."""
    return {
        "mode": mode,
        "goal_sets": [list(g) for g in spec.goal_sets],
        "true_goals": None if spec.true_goals is None else list(spec.true_goals),
        "priors": list(spec.priors),
        "humans": list(spec.humans),
        "robots": list(spec.robots),
        "episodes": spec.episodes,
        "seed": spec.seed,
        "start": [list(c) for c in spec.start],
        "model": {k: _finite(v) for k, v in spec.model.items()},
        "robot_options": {k: list(v) if isinstance(v, tuple) else v
                          for k, v in spec.robot_options.items()},
        "human_noise": [list(level) for level in spec.human_noise],
        "gripper": spec.gripper,
    }


def spec_from_json(data: dict[str, Any], workers: int = 1) -> SweepSpec:
    """The SweepSpec of a DIR/sweep.json (what `sweep --summarize DIR` plots)."""
    return SweepSpec(
        tuple(tuple(g) for g in data["goal_sets"]),
        None if data["true_goals"] is None else tuple(data["true_goals"]),
        tuple(data["priors"]),
        tuple(data["humans"]),
        tuple(data["robots"]),
        data["episodes"],
        data["seed"],
        workers,
        tuple(tuple(c) for c in data["start"]),
        {k: float(v) if v in ("inf", "-inf") else v for k, v in data["model"].items()},
        {k: tuple(v) if isinstance(v, list) else v for k, v in data["robot_options"].items()},
        tuple((float(a), float(b)) for a, b in data.get("human_noise", [[0.0, 0.0]])),
        data.get("gripper", "jaws"),
    )


def _finite(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    return value
