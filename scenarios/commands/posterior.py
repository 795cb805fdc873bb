"""`ppbr-sim posterior`: the R1 (IOC) and R3 (PPBR) posteriors after one observed action."""

from __future__ import annotations

import argparse
import json

from ppbr.errors import PPBRError
from ppbr.game import AssistanceGame
from ppbr.levels import CONVENTIONS, off_model, r1_posterior, r3_policy, r3_posterior
from ppbr.paper_game import paper_game
from ppbr.report import beta_json
from scenarios.parsing import CliError, parse_beta, parse_prior, shown

GAMES: tuple[str, ...] = ("paper",)


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser(
        "posterior",
        help="R1 (IOC) and R3 (pragmatic) posteriors after one human action",
        description=(
            "Print the IOC robot's posterior b^R1+ and the pragmatic robot's posterior b^R3+ "
            "after observing one human action, at the given rationalities. 'inf' is the exact "
            "rational limit."
        ),
    )
    parser.add_argument("--game", default="paper", help="game name (default: paper)")
    parser.add_argument("--prior", default="0.5", help="prior b(T) of the first goal (0.5)")
    parser.add_argument("--beta-h", default="inf", help="human rationality β^H, or inf (inf)")
    parser.add_argument("--beta-r", default="1", help="robot rationality β^R, or inf (1)")
    parser.add_argument("--action", default="side", help="observed human action (side)")
    parser.add_argument(
        "--convention",
        default="paper",
        help="R1 model inside Q^H2: 'paper' (β^H→∞ R1, default) or 'consistent' (same β^H)",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.set_defaults(func=_run)


def make_game(name: str, prior: float) -> AssistanceGame:
    """A named game at a prior."""
    if name not in GAMES:
        raise CliError(f"--game: unknown game {shown(name)}; choose from {', '.join(GAMES)}")
    return paper_game(prior)


def posterior_result(args: argparse.Namespace) -> dict[str, object]:
    """The command's JSON object."""
    if args.convention not in CONVENTIONS:
        raise CliError(
            f"--convention: unknown convention {shown(args.convention)}; "
            f"choose from {', '.join(CONVENTIONS)}"
        )
    beta_h = parse_beta(args.beta_h, "--beta-h")
    beta_r = parse_beta(args.beta_r, "--beta-r")
    game = make_game(args.game, parse_prior(args.prior))
    if args.action not in game.human_actions:
        raise CliError(
            f"--action: unknown action {shown(args.action)}; "
            f"choose from {', '.join(game.human_actions)}"
        )
    a = game.human_index(args.action)
    try:
        r1 = r1_posterior(game, beta_h)[a]
        r3 = r3_posterior(game, beta_h, beta_r, args.convention)[a]
        policy = r3_policy(game, beta_h, beta_r, args.convention)[a]
        off = off_model(game, "r3", beta_r, args.convention, beta_h)[a]
    except PPBRError as exc:
        raise CliError(str(exc)) from exc
    return {
        "game": args.game,
        "action": args.action,
        "prior": dict(zip(game.goals, map(float, game.prior), strict=True)),
        "beta_h": beta_json(beta_h),
        "beta_r": beta_json(beta_r),
        "convention": args.convention,
        "r1": dict(zip(game.goals, map(float, r1), strict=True)),
        "r3": dict(zip(game.goals, map(float, r3), strict=True)),
        "r3_policy": dict(zip(game.robot_actions[a], map(float, policy), strict=False)),
        "off_model": bool(off),
    }


def _run(args: argparse.Namespace) -> int:
    result = posterior_result(args)
    if args.json:
        print(json.dumps(result, indent=2))
        return 0
    print(
        f"game {result['game']}, observed action {result['action']!r}, "
        f"beta_h={result['beta_h']}, beta_r={result['beta_r']}, "
        f"convention={result['convention']}"
    )
    print(f"{'goal':<8}{'prior':>10}{'R1 (IOC)':>12}{'R3 (PPBR)':>12}")
    for goal, p in result["prior"].items():  # type: ignore[attr-defined]
        print(f"{goal:<8}{p:>10.4f}{result['r1'][goal]:>12.4f}{result['r3'][goal]:>12.4f}")  # type: ignore[index]
    if result["off_model"]:
        print("note: the action is optimal for no goal under H2 (off-model)")
    return 0
