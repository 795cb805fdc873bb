"""The symbolic block world of SPEC §2: lattice structures under the SE(2) lattice group,
quotient actions, goal libraries, the ±1 placement reward, exact DP and the one-step game.
"""

from ppbr.blocks.actions import (
    NONE_LABEL,
    Action,
    action_by_label,
    action_for_successor,
    actions,
    realizing_cells,
    successors,
)
from ppbr.blocks.builder import build_game, prior_vector, resolve_goals, robot_actions
from ppbr.blocks.caches import clear_caches
from ppbr.blocks.dp import q_alone, q_team, v_alone, v_team
from ppbr.blocks.errors import BlocksError, GoalError, PlacementError, StructureError
from ppbr.blocks.group import Canonical, Transform, canonical, rotate, to_canonical
from ppbr.blocks.lattice import Cell, Structure, is_buildable, is_supported, placements
from ppbr.blocks.library import (
    STATES,
    enumerate_structures,
    goal,
    goal_name,
    goal_set,
    library,
    named_goals,
    parse_state,
)
from ppbr.blocks.reward import placement_reward, score

__all__ = [
    "NONE_LABEL",
    "STATES",
    "Action",
    "BlocksError",
    "Canonical",
    "Cell",
    "GoalError",
    "PlacementError",
    "Structure",
    "StructureError",
    "Transform",
    "action_by_label",
    "action_for_successor",
    "actions",
    "build_game",
    "canonical",
    "clear_caches",
    "enumerate_structures",
    "goal",
    "goal_name",
    "goal_set",
    "is_buildable",
    "is_supported",
    "library",
    "named_goals",
    "parse_state",
    "placement_reward",
    "placements",
    "prior_vector",
    "q_alone",
    "q_team",
    "realizing_cells",
    "resolve_goals",
    "robot_actions",
    "rotate",
    "score",
    "successors",
    "to_canonical",
    "v_alone",
    "v_team",
]
