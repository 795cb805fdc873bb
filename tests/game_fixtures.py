"""The small game the game tests vary one field of (imported by test_game*.py), and the
block states the policy tests start from."""

from __future__ import annotations

import math
from functools import cache

from ppbr.blocks import parse_state
from ppbr.blocks.group import Canonical
from ppbr.game import AssistanceGame


@cache
def state(name: str) -> Canonical:
    """A named block state, parsed when a test first asks: not at import, where a mutant that
    broke parsing would break collection instead of failing tests."""
    return parse_state(name)


def make(**changes: object) -> AssistanceGame:
    """Two goals, two human actions; 'y' has one robot action (the second is a -inf pad);
    `changes` replace fields."""
    fields: dict[str, object] = dict(
        goals=("a", "b"),
        human_actions=("x", "y"),
        robot_actions=(("p", "q"), ("p",)),
        q_team=[[[1.0, 0.0], [2.0, -math.inf]], [[0.0, 1.0], [0.5, -math.inf]]],
        q_h0=[[1.0, 0.0], [0.0, 1.0]],
        prior=[0.25, 0.75],
    )
    fields.update(changes)
    return AssistanceGame(**fields)  # type: ignore[arg-type]
