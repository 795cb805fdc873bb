"""PettingZoo AEC environment of the block-building assistance game (`blocks_v0`).

Agents `human` and `robot` take turns (the human first) until the structure has the goals'
size. Observations (dicts): `observation`, the canonical structure as a size³ occupancy array
in the anchor's frame; `history`, (actor, action index) per placement; `action_mask` over
`actions(state)` in order plus a last index, the robot's abstention; the human's also has
`goal`. Both agents get the team reward of each placement (SPEC §2). In the physical world the
state is what perception reports; a world fault truncates the episode (`info["fault"]`).

    from scenarios.envs import blocks_v0
    env = blocks_v0.env(scenario="corrigibility", world="symbolic", true_goal=None)

`env(...)` is `raw_env(...)` wrapped in PettingZoo's order-enforcing and bounds wrappers; both
take a scenario (shipped name, path or Scenario), the world, `render_mode`, and the scenario's
fields as overrides (see `scenarios.envs.config`).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces
from pettingzoo import AECEnv
from pettingzoo.utils import wrappers

from scenarios.envs.config import RENDER_MODES, EnvConfig, as_config, check_render_mode
from scenarios.envs.game import AGENTS, BlockGame
from scenarios.envs.spaces import action_space, observation_space
from scenarios.scenario import Scenario


class raw_env(AECEnv):  # lower case: PettingZoo's module convention
    """The unwrapped AEC environment."""

    metadata = {"name": "ppbr_blocks_v0", "render_modes": list(RENDER_MODES),
                "is_parallelizable": False, "render_fps": 1}

    def __init__(
        self,
        scenario: str | Scenario = "corrigibility",
        world: str = "symbolic",
        render_mode: str | None = None,
        config: EnvConfig | None = None,
        **overrides: Any,
    ) -> None:
        super().__init__()
        self.render_mode = check_render_mode(render_mode)
        self.config = as_config(config, scenario, world, overrides)
        self.game = BlockGame(self.config)
        self.possible_agents = list(AGENTS)
        self.agents = list(AGENTS)
        self._action_spaces = {a: action_space(self.config) for a in AGENTS}
        self._observation_spaces = {a: observation_space(self.config, a) for a in AGENTS}
        self._rng = np.random.default_rng()
        self._seed: int | None = None
        self.agent_selection = "human"
        self._blank()

    def _blank(self) -> None:
        self.rewards = {a: 0.0 for a in self.agents}
        self._cumulative_rewards = {a: 0.0 for a in self.agents}
        self.terminations = {a: False for a in self.agents}
        self.truncations = {a: False for a in self.agents}
        self.infos: dict[str, dict[str, Any]] = {a: {} for a in self.agents}

    def observation_space(self, agent: str) -> spaces.Space:
        return self._observation_spaces[agent]

    def action_space(self, agent: str) -> spaces.Space:
        return self._action_spaces[agent]

    def reset(self, seed: int | None = None, options: dict[str, Any] | None = None) -> None:
        """A new episode; `seed` seeds the true goal's draw and is the physical world's seed
        (an unseeded reset draws one from the generator the last seed started)."""
        if seed is not None:
            self._rng = np.random.default_rng(seed)
            self._seed = int(seed)
        world_seed = self._seed if seed is not None else None
        self.game.reset(self._rng, world_seed)
        self.agents = list(AGENTS)
        self._blank()
        self.agent_selection = "human"
        self._refresh_infos()

    def observe(self, agent: str) -> dict[str, np.ndarray]:
        return self.game.observation(agent)

    def _refresh_infos(self) -> None:
        self.infos = {a: self.game.info(a) for a in self.agents}

    def step(self, action: Any) -> None:
        agent = self.agent_selection
        if self.terminations[agent] or self.truncations[agent]:
            self._was_dead_step(action)
            return
        if action is None:
            raise ValueError(f"the {agent} must act (action None is for finished agents)")
        self._cumulative_rewards[agent] = 0.0
        outcome = self.game.play(agent, int(action))
        self.rewards = {a: outcome.reward for a in self.agents}
        if outcome.done:
            self.terminations = {a: True for a in self.agents}
        elif outcome.fault:
            self.truncations = {a: True for a in self.agents}
        self._refresh_infos()
        if outcome.done or outcome.fault:
            self.agent_selection = "robot" if agent == "human" else "human"
        else:
            self.agent_selection = self.game.episode.turn
        self._accumulate_rewards()

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            return None
        return self.game.render_rgb()

    def close(self) -> None:
        self.game.close()

    def __str__(self) -> str:
        return "ppbr_blocks_v0"


def env(**kwargs: Any) -> AECEnv:
    """The AEC environment wrapped: out-of-bounds actions and calls out of order are errors."""
    wrapped: AECEnv = raw_env(**kwargs)
    wrapped = wrappers.AssertOutOfBoundsWrapper(wrapped)
    return wrappers.OrderEnforcingWrapper(wrapped)
