"""Gymnasium environments for one player; ours plays the other.

- `RobotEnv` (`ppbr-sim/Robot-v0`): you are the robot; the scenario's human model (h2, h0,
  scripted or noisy, with its options) plays the human and draws from the env's `np_random`.
  A step is your placement (or abstention) and then the human's next placement; its reward is
  the sum of their team rewards. The human's first placement happens in `reset`.
- `HumanEnv` (`ppbr-sim/Human-v0`): you are the human (your observation holds your goal);
  the scenario's robot model responds to what it perceives of your placement. `info["belief"]`
  is that robot's belief b_t.

Both are seeded through `reset(seed=...)`: the true goal's draw (when it is drawn from the
prior), the model's draws and the physical world's seed (an unseeded reset draws one). A
masked action index ends the episode truncated, with `info["invalid_action"]` (the checkers
sample unmasked actions; use `observation["action_mask"]`).
"""

from __future__ import annotations

from typing import Any, SupportsFloat

import gymnasium
import numpy as np

from ppbr.policies import Human, make_human
from scenarios.envs.config import RENDER_MODES, EnvConfig, as_config, check_render_mode
from scenarios.envs.game import BlockGame, Outcome
from scenarios.envs.spaces import action_space, observation_space
from scenarios.scenario import Scenario

INVALID_ACTION_REWARD = 0.0
"""A masked action places nothing: no team reward, and the episode ends truncated."""


class _OnePlayerEnv(gymnasium.Env):
    """What the two environments share: the game, the spaces, seeding, rendering."""

    metadata = {"render_modes": list(RENDER_MODES), "render_fps": 1}
    player = "robot"

    def __init__(
        self,
        scenario: str | Scenario = "corrigibility",
        world: str = "symbolic",
        render_mode: str | None = None,
        config: EnvConfig | None = None,
        **overrides: Any,
    ) -> None:
        self.render_mode = check_render_mode(render_mode)
        self.config = as_config(config, scenario, world, overrides)
        self.game = BlockGame(self.config)
        self.action_space = action_space(self.config)
        self.observation_space = observation_space(self.config, self.player)
        self._seed: int | None = None

    def _start(self, seed: int | None) -> None:
        if seed is not None:
            self._seed = int(seed)
        self.game.reset(self.np_random, self._seed if seed is not None else None)

    def _obs(self) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        return self.game.observation(self.player), self.game.info(self.player)

    def _invalid(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        obs, info = self._obs()
        info["invalid_action"] = int(action)
        self.game.episode.fault = f"invalid action {int(action)}"
        self.game.end_world()
        return obs, INVALID_ACTION_REWARD, False, True, info

    def _result(self, reward: float, outcome: Outcome
                ) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        obs, info = self._obs()
        return obs, reward, outcome.done, outcome.fault is not None, info

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            return None
        return self.game.render_rgb()

    def close(self) -> None:
        self.game.close()


class RobotEnv(_OnePlayerEnv):
    """The robot's side; the scenario's human model plays the human."""

    player = "robot"

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._human: Human | None = None

    def _make_human(self, true_goal: str) -> Human:
        s = self.config.scenario
        options = {**s.model(), **dict(s.human_options)}
        return make_human(s.human, s.goals, true_goal, **options)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        super().reset(seed=seed)
        self._start(seed)
        self._human = self._make_human(self.game.episode.true_goal)
        self._human_turn()
        return self._obs()

    def _human_turn(self) -> Outcome:
        """Our human places (drawing from np_random) at the common-knowledge belief."""
        assert self._human is not None
        ep = self.game.episode
        action = self._human.act(ep.state, dict(ep.belief), self.np_random)
        labels = [a.label for a in self.game.legal("human")]
        return self.game.play("human", labels.index(action.label))

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        ep = self.game.episode
        if ep.done or ep.fault:
            raise RuntimeError("the episode is over: call reset()")
        index = int(action)
        if not 0 <= index < self.game.n_actions or not self.game.mask("robot")[index]:
            return self._invalid(action)
        outcome = self.game.play("robot", index)
        reward = outcome.reward
        if not (outcome.done or outcome.fault):
            outcome = self._human_turn()
            reward += outcome.reward
        return self._result(reward, outcome)


class HumanEnv(_OnePlayerEnv):
    """The human's side; the scenario's robot model responds."""

    player = "human"

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        super().reset(seed=seed)
        self._start(seed)
        self.game.robot_rng = self.np_random  # the scenario robot plays: its draws count
        return self._obs()

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        ep = self.game.episode
        if ep.done or ep.fault:
            raise RuntimeError("the episode is over: call reset()")
        index = int(action)
        if not 0 <= index < self.game.n_actions or not self.game.mask("human")[index]:
            return self._invalid(action)
        outcome = self.game.play("human", index)
        reward = outcome.reward
        if not (outcome.done or outcome.fault):
            decision = self.game.episode.decision
            if decision is None or decision.action is None:
                choice = self.game.abstain
            else:
                labels = [a.label for a in self.game.legal("robot")]
                choice = labels.index(decision.action.label)
            outcome = self.game.play("robot", choice)
            reward += outcome.reward
        return self._result(reward, outcome)
