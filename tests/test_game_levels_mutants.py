"""AssistanceGame validation: second-round mutants (issue 14, docs/MUTANTS.md).

Bad labels must raise GameError naming the bad field (anchored messages); the labels a
game is given as lists must be stored as the validated tuples; edge cases that are valid
must be accepted. The levels' survivors of this round are all equivalent (argued there).
"""

from __future__ import annotations

import math

import pytest
from game_fixtures import make

from ppbr.errors import GameError
from ppbr.game import PRIOR_ATOL, AssistanceGame


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        # An empty string is a str: only the "non-empty" half of the check rejects it.
        ({"goals": ("a", "")}, r"^goals has a label that is not a non-empty string: ''$"),
        # A truthy non-string: only the "is a str" half of the check rejects it.
        ({"goals": ("a", 3)}, r"^goals has a label that is not a non-empty string: 3$"),
        (
            {"human_actions": ("x", "")},
            r"^human_actions has a label that is not a non-empty string: ''$",
        ),
        (
            {"human_actions": ("x", 7)},
            r"^human_actions has a label that is not a non-empty string: 7$",
        ),
        (
            {"robot_actions": (("p", ""), ("p",))},
            r"^robot_actions\['x'\] has a label that is not a non-empty string: ''$",
        ),
        (
            {"robot_actions": (("p", "q"), (1.5,))},
            r"^robot_actions\['y'\] has a label that is not a non-empty string: 1\.5$",
        ),
    ],
)
def test_labels_must_be_non_empty_strings(changes: dict[str, object], message: str) -> None:
    with pytest.raises(GameError, match=message):
        make(**changes)


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_q_h0_error_names_nan_and_inf(bad: float) -> None:
    # The message is the user's only hint; it spells NaN as Python and NumPy print it.
    message = r"^q_h0 must be finite \(no NaN or inf\): every human action is available$"
    with pytest.raises(GameError, match=message):
        make(q_h0=[[1.0, 0.0], [bad, 1.0]])


def test_labels_given_as_lists_are_stored_as_tuples() -> None:
    game = make(goals=["a", "b"], human_actions=["x", "y"], robot_actions=[["p", "q"], ["p"]])
    # Tuples, not the lists passed in: the game is a frozen value (hashable labels, and a
    # caller mutating its list afterwards cannot change the game).
    assert type(game.goals) is tuple and game.goals == ("a", "b")
    assert type(game.human_actions) is tuple and game.human_actions == ("x", "y")
    assert type(game.robot_actions) is tuple
    assert game.robot_actions == (("p", "q"), ("p",))
    assert all(type(row) is tuple for row in game.robot_actions)


def test_a_caller_mutating_its_label_lists_leaves_the_game_unchanged() -> None:
    goals, human = ["a", "b"], ["x", "y"]
    robot = [["p", "q"], ["p"]]
    game = make(goals=goals, human_actions=human, robot_actions=robot)
    goals.append("c")
    human[0] = "z"
    robot[1].append("r")
    assert game.goals == ("a", "b")
    assert game.human_actions == ("x", "y")
    assert game.robot_actions == (("p", "q"), ("p",))


def test_prior_sum_tolerance_from_both_sides() -> None:
    # Half the tolerance off 1 is accepted, twice the tolerance off is rejected (both signs).
    for sign in (1.0, -1.0):
        accepted = make(prior=[0.25, 0.75 + sign * PRIOR_ATOL / 2])
        assert abs(float(accepted.prior.sum()) - 1.0) <= PRIOR_ATOL
        with pytest.raises(GameError, match=r"^prior must sum to 1 within 1e-09, sums to "):
            make(prior=[0.25, 0.75 + sign * 2 * PRIOR_ATOL])


def test_smallest_game_is_accepted() -> None:
    # One goal, one human action, one robot action: every axis at its minimum length.
    game = AssistanceGame(
        goals=("g",),
        human_actions=("h",),
        robot_actions=(("r",),),
        q_team=[[[0.0]]],
        q_h0=[[0.0]],
        prior=[1.0],
    )
    assert (game.n_goals, game.n_human, game.n_robot_max) == (1, 1, 1)
    assert game.goals == ("g",) and game.robot_actions == (("r",),)
