"""Human and robot models on the symbolic block world (pure: no mujoco), for every runner.

Humans (`make_human`): `h2` pedagogic (π^H2 at the common-knowledge belief b_t), `h0` literal
(π^H0), `scripted` (a list of action labels), `noisy` (ε-noisy H2: a uniform action with
probability ε). Robots (`make_robot`): `ppbr` (R3 at the given β; at β^H = inf and a finite
β^R > 0 that is Algorithm 1, whose leverage map names the goal where the game is separable),
`ioc` (R1), `oracle` (knows the true goal), `prior-only` (ignores the human). Every robot
reports the R1 and R3 posteriors of the observed action, and abstains (action None) on an
action that is off-model for its level.

Shared options: beta_h (default inf), beta_r (1), convention ("paper"), gamma (1); the robots
execute the argmax of their expected team value. Exact ties go to the first label of the
robot's `prefer` list found among the tied actions (no draw), else uniformly at random from
`rng`; the paper's robot places `up` on its uninformative first move (`prefer=("up",)`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import lru_cache
from typing import Any, Protocol

import numpy as np

from ppbr import levels
from ppbr.analysis import PPBRResult, ppbr
from ppbr.blocks import (
    NONE_LABEL,
    Action,
    Canonical,
    GoalError,
    PlacementError,
    action_by_label,
    actions,
    build_game,
    canonical,
    goal_set,
    prior_vector,
    robot_actions,
)
from ppbr.game import AssistanceGame
from ppbr.logspace import check_beta

HUMANS: tuple[str, ...] = ("h2", "h0", "scripted", "noisy")
ROBOTS: tuple[str, ...] = ("ppbr", "ioc", "oracle", "prior-only")

Belief = Mapping[str, float]

__all__ = [
    "HUMANS",
    "ROBOTS",
    "Action",
    "Human",
    "ModelParams",
    "PolicyError",
    "Robot",
    "RobotDecision",
    "make_human",
    "make_robot",
]


class PolicyError(ValueError):
    """An unknown model name or option, or a scripted action that is not available."""


class RandomSource(Protocol):
    """Anything with `random() -> float in [0, 1)`: numpy Generators and random.Random."""

    def random(self) -> float: ...


@dataclass(frozen=True)
class ModelParams:
    """β^H, β^R, the R1 convention inside Q^H2, and the discount γ of the block world."""

    beta_h: float = math.inf
    beta_r: float = 1.0
    convention: str = "paper"
    gamma: float = 1.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "beta_h", check_beta(self.beta_h, "beta_h"))
        object.__setattr__(self, "beta_r", check_beta(self.beta_r, "beta_r"))
        levels.check_convention(self.convention)
        gamma = float(self.gamma)
        if not 0.0 <= gamma <= 1.0:
            raise PolicyError(f"gamma must be in [0, 1], got {self.gamma!r}")
        object.__setattr__(self, "gamma", gamma)


@dataclass(frozen=True)
class RobotDecision:
    """What the robot did after one human action, and why."""

    action: Action | None  # None: abstain
    r1_posterior: dict[str, float]
    r3_posterior: dict[str, float]
    belief: dict[str, float]  # carried to the next turn
    off_model: bool
    reason: str
    value: float | None = None
    """E_belief[Q^O(s, a^H, a^R; θ)] of the executed action (of `none` once the goal size is
    reached; None when the robot abstains)."""


class Human(Protocol):
    """A human model: one placement at the state, given the robot's belief b_t."""

    def act(self, state: Canonical, belief: Belief, rng: RandomSource) -> Action: ...


class Robot(Protocol):
    """A robot model: observes the human's action, updates its belief, then chooses."""

    belief: dict[str, float]

    def respond(
        self, state_before: Canonical, human_action: Action, rng: RandomSource
    ) -> RobotDecision: ...


def _pick(probs: np.ndarray, rng: RandomSource) -> int:
    """An index drawn from a probability vector with one uniform number."""
    cumulative = np.cumsum(probs)
    u = float(rng.random()) * float(cumulative[-1])
    return min(int(np.searchsorted(cumulative, u, side="right")), len(probs) - 1)


def _params(options: dict[str, Any]) -> ModelParams:
    keys = ("beta_h", "beta_r", "convention", "gamma")
    return ModelParams(**{k: options.pop(k) for k in keys if k in options})


def _no_more(options: dict[str, Any], name: str) -> None:
    if options:
        raise PolicyError(f"model {name!r} has no option(s) {sorted(options)}")


def _game(goals: tuple[str, ...], state: Canonical, belief: Belief, gamma: float) -> AssistanceGame:
    return build_game(goals, state, [float(belief[g]) for g in goals], gamma)


@lru_cache(maxsize=1 << 14)
def _levels(game: AssistanceGame, p: ModelParams) -> dict[str, np.ndarray]:
    """Every level quantity the models use, once per (cached) game and parameters."""
    return {
        "h0": levels.h0_policy(game, p.beta_h),
        "h2": levels.h2_policy(game, p.beta_h, p.beta_r, p.convention),
        "r1": levels.r1_posterior(game, p.beta_h),
        "r3": levels.r3_posterior(game, p.beta_h, p.beta_r, p.convention),
        "off_r1": levels.off_model(game, "r1"),
        "off_r3": levels.off_model(game, "r3", p.beta_r, p.convention, p.beta_h),
    }


@lru_cache(maxsize=1 << 14)
def _algorithm1(game: AssistanceGame, beta_r: float) -> PPBRResult:
    return ppbr(game, beta_r)


# ---------------------------------------------------------------- humans


@dataclass(frozen=True)
class LevelHuman:
    """H0 or H2: samples π^Hk(· | s, b_t; θ*) at the common-knowledge belief."""

    goals: tuple[str, ...]
    true_goal: str
    level: str  # "h0" or "h2"
    params: ModelParams

    def policy(self, state: Canonical, belief: Belief) -> tuple[tuple[Action, ...], np.ndarray]:
        """A(s) and π^Hk over it under the true goal."""
        game = _game(self.goals, state, belief, self.params.gamma)
        row = _levels(game, self.params)[self.level][game.goal_index(self.true_goal)]
        return actions(state), row

    def act(self, state: Canonical, belief: Belief, rng: RandomSource) -> Action:
        """One placement drawn from the policy."""
        options, row = self.policy(canonical(state), belief)
        return options[_pick(row, rng)]


@dataclass(frozen=True)
class NoisyHuman:
    """ε-noisy H2: a uniformly random action with probability ε, else π^H2."""

    inner: LevelHuman
    epsilon: float

    def act(self, state: Canonical, belief: Belief, rng: RandomSource) -> Action:
        """One placement."""
        state = canonical(state)
        if float(rng.random()) < self.epsilon:
            options = actions(state)
            return options[_pick(np.ones(len(options)), rng)]
        return self.inner.act(state, belief, rng)


class ScriptedHuman:
    """Plays the given action labels in order (one per human turn)."""

    def __init__(self, script: Sequence[str]) -> None:
        self.script = tuple(script)
        self.turn = 0

    def act(self, state: Canonical, belief: Belief, rng: RandomSource) -> Action:
        """The next scripted placement (PolicyError if it is not available here)."""
        if self.turn >= len(self.script):
            raise PolicyError(f"the script {list(self.script)} has no action for turn {self.turn}")
        label = self.script[self.turn]
        self.turn += 1
        try:
            return action_by_label(state, label)
        except PlacementError:
            available = [a.label for a in actions(state)]
            raise PolicyError(
                f"scripted action {label!r} is not available at {state}: {available}"
            ) from None


def make_human(name: str, goals: Sequence[str], true_goal: str, **options: Any) -> Human:
    """A human model by name (see HUMANS); options: beta_h, beta_r, convention, gamma,
    `epsilon` (noisy, default 0.1), `script` (scripted: action labels)."""
    names, _ = goal_set(goals)
    if true_goal not in names:
        raise PolicyError(f"true goal {true_goal!r} is not in the goal set {list(names)}")
    opts = dict(options)
    params = _params(opts)
    if name in ("h2", "h0"):
        _no_more(opts, name)
        return LevelHuman(names, true_goal, name, params)
    if name == "noisy":
        epsilon = float(opts.pop("epsilon", 0.1))
        _no_more(opts, name)
        if not 0.0 <= epsilon <= 1.0:
            raise PolicyError(f"epsilon must be in [0, 1], got {epsilon!r}")
        return NoisyHuman(LevelHuman(names, true_goal, "h2", params), epsilon)
    if name == "scripted":
        script = opts.pop("script", None)
        _no_more(opts, name)
        if not script or isinstance(script, str):
            raise PolicyError("the scripted human needs `script`: a list of action labels")
        return ScriptedHuman([str(s) for s in script])
    raise PolicyError(f"unknown human model {name!r}; choose from {', '.join(HUMANS)}")


# ---------------------------------------------------------------- robots


def _as_dict(goals: tuple[str, ...], values: np.ndarray) -> dict[str, float]:
    return {g: float(v) for g, v in zip(goals, values, strict=True)}


class LevelRobot:
    """One robot model: `ioc` (R1), `ppbr` (R3), `oracle` or `prior-only`."""

    def __init__(
        self,
        kind: str,
        goals: tuple[str, ...],
        prior: dict[str, float],
        params: ModelParams,
        true_goal: str | None = None,
        abstain_off_model: bool = True,
        prefer: tuple[str, ...] = (),
    ) -> None:
        self.kind = kind
        self.goals = goals
        self.belief = dict(prior)
        self.params = params
        self.true_goal = true_goal
        self.abstain_off_model = abstain_off_model
        self.prefer = prefer
        self.size = len(goal_set(goals)[1][0])

    def respond(
        self, state_before: Canonical, human_action: Action, rng: RandomSource
    ) -> RobotDecision:
        """Update the belief from the human's action, then choose a placement or abstain."""
        state = canonical(state_before)
        game = _game(self.goals, state, self.belief, self.params.gamma)
        legal = [a.successor for a in actions(state)]
        after = canonical(human_action.successor)
        if after not in legal:
            belief = dict(self.belief)
            return RobotDecision(None, belief, belief, belief, True, "not a legal placement")
        h = legal.index(after)
        table = _levels(game, self.params)
        r1 = _as_dict(self.goals, table["r1"][h])
        r3 = _as_dict(self.goals, table["r3"][h])
        posterior, off, why = self._posterior(game, table, h)
        self.belief = _as_dict(self.goals, posterior)
        if off and self.abstain_off_model:
            return RobotDecision(None, r1, r3, self.belief, True, f"abstain: {why}")
        options = robot_actions(after, self.size)
        values = levels.expected_team_values(game, np.tile(posterior, (game.n_human, 1)))[h]
        if len(options) == 1 and options[0].label == NONE_LABEL:
            reason = f"{why}; goal size reached"
            return RobotDecision(None, r1, r3, self.belief, off, reason, float(values[0]))
        choice = _tie_break(options, levels.softmax(values, math.inf), self.prefer, rng)
        value = float(values[choice])
        return RobotDecision(options[choice], r1, r3, self.belief, off, why, value)

    def _posterior(
        self, game: AssistanceGame, table: dict[str, np.ndarray], h: int
    ) -> tuple[np.ndarray, bool, str]:
        """The belief this model acts on, whether a^H is off-model for it, and why."""
        label = game.human_actions[h]
        if self.kind == "ioc":
            off = bool(table["off_r1"][h])
            return table["r1"][h], off, _why("R1", label, off)
        if self.kind == "ppbr":
            # The R3 posterior at the robot's own β^H. Algorithm 1 is its β^H → ∞ limit (the
            # same numbers there) and is defined for finite β^R > 0 only: it names the reason.
            off = bool(table["off_r3"][h])
            p = self.params
            if p.beta_h != math.inf or not 0.0 < p.beta_r < math.inf:
                return table["r3"][h], off, _why("R3", label, off)
            result = _algorithm1(game, p.beta_r)
            if not result.action_separable:
                return table["r3"][h], off, _why("R3 (not action-separable)", label, off)
            goal = result.inverse_leverage().get(label)
            why = f"algorithm 1: L^-1({label}) = {goal}" if goal else _why("H2", label, off)
            return table["r3"][h], off, why
        if self.kind == "oracle":
            known = np.array([1.0 if g == self.true_goal else 0.0 for g in self.goals])
            return known, False, f"oracle: the goal is {self.true_goal}"
        prior = np.array([self.belief[g] for g in self.goals])
        return prior, False, "prior-only: ignores the human"


def _tie_break(
    options: Sequence[Action], probs: np.ndarray, prefer: tuple[str, ...], rng: RandomSource
) -> int:
    """The first preferred label among the tied best actions, else a draw from `probs`."""
    tied = {options[i].label: i for i in np.flatnonzero(probs > 0).tolist()}
    if len(tied) > 1:
        for label in prefer:
            if label in tied:
                return tied[label]
    return _pick(probs, rng)


def _why(model: str, label: str, off: bool) -> str:
    if off:
        return f"{label!r} is off-model for {model}: optimal for no goal in the belief's support"
    return f"{model} update on {label!r}"


def make_robot(
    name: str, goals: Sequence[str], prior: Belief | Sequence[float], **options: Any
) -> Robot:
    """A robot model by name (see ROBOTS); options: beta_h, beta_r, convention, gamma,
    `true_goal` (oracle, required), `abstain_off_model` (default True), `prefer` (action
    labels, most preferred first, that break exact ties among the best actions; default ())."""
    names, _ = goal_set(goals)
    try:
        belief = dict(zip(names, prior_vector(prior, names), strict=True))
    except GoalError as exc:
        raise PolicyError(str(exc)) from None
    # Written as "not (ok)" so that a NaN entry, for which every comparison is false, fails.
    if not all(p >= 0 for p in belief.values()) or not abs(sum(belief.values()) - 1.0) <= 1e-9:
        raise PolicyError(f"prior {belief} is not a distribution")
    if name not in ROBOTS:
        raise PolicyError(f"unknown robot model {name!r}; choose from {', '.join(ROBOTS)}")
    opts = dict(options)
    params = _params(opts)
    true_goal = opts.pop("true_goal", None)
    abstain = bool(opts.pop("abstain_off_model", True))
    prefer = opts.pop("prefer", ())
    _no_more(opts, name)
    if not isinstance(prefer, tuple | list) or not all(isinstance(p, str) for p in prefer):
        raise PolicyError(f"prefer must be a sequence of action labels, got {prefer!r}")
    if name == "oracle" and true_goal not in names:
        raise PolicyError(f"the oracle robot needs true_goal in {list(names)}, got {true_goal!r}")
    oracle_goal = true_goal if name == "oracle" else None
    return LevelRobot(name, names, belief, params, oracle_goal, abstain, tuple(prefer))
