"""Environments in the ecosystem's conventions (needs the `envs` extra: pettingzoo, gymnasium).

- `scenarios.envs.blocks_v0`: the PettingZoo AEC environment (`env(...)`, `raw_env(...)`).
- Gymnasium IDs `ppbr-sim/Robot-v0` (the robot alone, our human model plays the human) and
  `ppbr-sim/Human-v0` (the human alone, our robot model plays the robot), registered when this
  package is imported: `gymnasium.make("scenarios.envs:ppbr-sim/Robot-v0", scenario=...)`.
- `scenarios.envs.agents`: our policies as agents (observation, info) -> action index.
"""

from __future__ import annotations

ROBOT_ID = "ppbr-sim/Robot-v0"
HUMAN_ID = "ppbr-sim/Human-v0"


def register_envs() -> None:
    """Register the Gymnasium IDs (once; importing this package does it)."""
    import gymnasium

    for env_id, entry in ((ROBOT_ID, "scenarios.envs.gym_envs:RobotEnv"),
                          (HUMAN_ID, "scenarios.envs.gym_envs:HumanEnv")):
        if env_id not in gymnasium.registry:
            gymnasium.register(id=env_id, entry_point=entry, disable_env_checker=False)


register_envs()
