"""The paper's running example at s = PartialUp: goals T, L; actions side, up; γ = 0."""

from __future__ import annotations

import numpy as np

from ppbr.errors import GameError
from ppbr.game import AssistanceGame

GOALS: tuple[str, str] = ("T", "L")
ACTIONS: tuple[str, str] = ("side", "up")

# Q^O = R_θ(a^H, a^R): rows a^H in (side, up), columns a^R in (side, up); +1 per correct block.
R_T: tuple[tuple[float, float], ...] = ((2.0, 0.0), (0.0, -2.0))
R_L: tuple[tuple[float, float], ...] = ((0.0, 2.0), (2.0, 0.0))
# Q^H0 at γ = 0: the human's own placement, +1 correct / −1 incorrect.
H0_T: tuple[float, float] = (1.0, -1.0)  # side completes part of T; up never does
H0_L: tuple[float, float] = (1.0, 1.0)  # both placements are part of L


def paper_game(prior_t: float) -> AssistanceGame:
    """The two-goal game at PartialUp with prior b(T) = prior_t (in [0, 1])."""
    p = float(prior_t)
    if not 0.0 <= p <= 1.0:
        raise GameError(f"prior of T must be in [0, 1], got {prior_t!r}")
    return AssistanceGame(
        goals=GOALS,
        human_actions=ACTIONS,
        robot_actions=(ACTIONS, ACTIONS),
        q_team=np.array([R_T, R_L]),
        q_h0=np.array([H0_T, H0_L]),
        prior=np.array([p, 1.0 - p]),
    )
