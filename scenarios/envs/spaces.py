"""The environments' spaces: the same for every state of a configuration (fixed sizes, masks)."""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from scenarios.envs.config import EnvConfig


def action_space(config: EnvConfig) -> spaces.Discrete:
    """Index i < max_actions: the i-th action of `actions(state)`; max_actions: abstain."""
    return spaces.Discrete(config.max_actions + 1)


def observation_space(config: EnvConfig, agent: str) -> spaces.Dict:
    """Occupancy in the size³ box, the placement history, the action mask; the human's also
    holds its goal (one-hot over the goal set)."""
    n = config.size
    parts: dict[str, spaces.Space] = {
        "observation": spaces.Box(0, 1, (n, n, n), dtype=np.int8),
        "history": spaces.Box(-1, config.max_actions, (n, 2), dtype=np.int16),
        "action_mask": spaces.Box(0, 1, (config.max_actions + 1,), dtype=np.int8),
    }
    if agent == "human":
        parts["goal"] = spaces.Box(0, 1, (len(config.goals),), dtype=np.int8)
    return spaces.Dict(parts)
