"""Our policies as agents of the environments: (observation, info) -> action index.

    robot = RobotAgent.for_env(env, "ppbr", rng=rng)
    human = HumanAgent.for_env(env, "h2", rng=rng)
    action = robot(observation, info)

A robot agent (ppbr, ioc, oracle, prior-only) reads the robot's info: the state before the
human's turn and the human's action as perceived (`state_before`, `human_action`); it abstains
(the last index) where the loop's robot would. A human agent (h2, h0, scripted, noisy) reads
its goal from the observation and the common-knowledge belief from `info["belief"]`. Both are
stateful over an episode (the robot's belief, the script's position) and start afresh when
the structure is no larger than at their previous call (a new episode), or on `reset()`.
Give both the same `rng` to reproduce the turn loop's draws (human, then robot).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ppbr.policies import Human, Robot, make_human, make_robot
from scenarios.envs.config import EnvConfig


def _config(env: Any) -> EnvConfig:
    config = getattr(getattr(env, "unwrapped", env), "config", None)
    if not isinstance(config, EnvConfig):
        raise TypeError(f"{env!r} is not one of the ppbr-sim environments (no EnvConfig)")
    return config


def _options(config: EnvConfig, own: Mapping[str, Any], extra: Mapping[str, Any]
             ) -> dict[str, Any]:
    options = {**config.model(), **dict(own), **dict(extra)}
    if isinstance(options.get("prefer"), list):
        options["prefer"] = tuple(options["prefer"])
    return options


class RobotAgent:
    """One of our robot models playing the robot."""

    def __init__(
        self,
        model: str,
        goals: Sequence[str],
        prior: Mapping[str, float],
        abstain_index: int,
        rng: np.random.Generator | None = None,
        **options: Any,
    ) -> None:
        self.model = model
        self.goals = tuple(goals)
        self.prior = dict(prior)
        self.abstain_index = abstain_index
        self.options = options
        self.rng = rng if rng is not None else np.random.default_rng()
        self._robot: Robot = make_robot(model, self.goals, self.prior, **options)
        self._seen = -1

    @classmethod
    def for_env(cls, env: Any, model: str | None = None,
                rng: np.random.Generator | None = None, **options: Any) -> RobotAgent:
        """The robot `model` (default: the scenario's) with the scenario's parameters and
        robot options (e.g. prefer); the oracle needs `true_goal=`."""
        config = _config(env)
        s = config.scenario
        return cls(model or s.robot, s.goals, s.prior_dict(), config.max_actions, rng,
                   **_options(config, s.robot_options, options))

    def reset(self) -> None:
        """A new episode: the belief back to the prior."""
        self._robot = make_robot(self.model, self.goals, self.prior, **self.options)
        self._seen = -1

    def __call__(self, observation: Mapping[str, Any], info: Mapping[str, Any]) -> int:
        state = info["state"]
        if len(state) <= self._seen:
            self.reset()
        self._seen = len(state)
        if info["must_abstain"] or info["human_action"] is None:
            return self.abstain_index
        from ppbr.blocks import action_by_label

        seen = action_by_label(info["state_before"], info["human_action"])
        decision = self._robot.respond(info["state_before"], seen, self.rng)
        if decision.action is None:
            return self.abstain_index
        return list(info["labels"]).index(decision.action.label)


class HumanAgent:
    """One of our human models playing the human (its goal from the observation)."""

    def __init__(self, model: str, goals: Sequence[str],
                 rng: np.random.Generator | None = None, **options: Any) -> None:
        self.model = model
        self.goals = tuple(goals)
        self.options = options
        self.rng = rng if rng is not None else np.random.default_rng()
        self._humans: dict[str, Human] = {}
        self._seen = -1

    @classmethod
    def for_env(cls, env: Any, model: str | None = None,
                rng: np.random.Generator | None = None, **options: Any) -> HumanAgent:
        """The human `model` (default: the scenario's) with the scenario's parameters and
        human options (e.g. script, epsilon)."""
        config = _config(env)
        s = config.scenario
        own = s.human_options if model in (None, s.human) else {}
        return cls(model or s.human, s.goals, rng, **_options(config, own, options))

    def reset(self) -> None:
        """A new episode (a scripted human starts its script again)."""
        self._humans.clear()
        self._seen = -1

    def __call__(self, observation: Mapping[str, Any], info: Mapping[str, Any]) -> int:
        state = info["state"]
        if len(state) <= self._seen:
            self.reset()
        self._seen = len(state)
        goal = self.goals[int(np.argmax(observation["goal"]))]
        if goal not in self._humans:
            self._humans[goal] = make_human(self.model, self.goals, goal, **self.options)
        action = self._humans[goal].act(state, info["belief"], self.rng)
        return list(info["labels"]).index(action.label)
