"""`ppbr-sim analyze`: the one-step PPBR analysis of a game, or of every 4-block goal pair.

`--game paper` is the paper's hand-written matrices; `--goals T,L --state up` derives the game
from the block world; `--all-pairs --size N` checks action separability for every pair of
buildable N-block goals at every 2-block state (where the human makes its second placement).
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
from typing import Any

from ppbr.analysis import action_separable, leverage_map
from ppbr.blocks import BlocksError, build_game, canonical, enumerate_structures, library
from ppbr.blocks.library import STATES, parse_state
from ppbr.errors import PPBRError
from ppbr.game import AssistanceGame
from ppbr.levels import CONVENTIONS
from ppbr.report import analysis_report
from scenarios.commands.posterior import make_game
from scenarios.parsing import (
    CliError,
    parse_beta,
    parse_gamma,
    parse_prior,
    shown,
    split_names,
)


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser(
        "analyze",
        help="IOC ceilings, leverage map and action separability of a game",
        description=(
            "Print the H0-optimal sets, IOC ceilings, H2-optimal sets, the pedagogic leverage "
            "map and action separability, for the paper's game (--game paper), a block-world "
            "game (--goals T,L --state up), or every goal pair of a size (--all-pairs)."
        ),
    )
    parser.add_argument("--game", default=None, help="a named game: 'paper'")
    parser.add_argument("--goals", default=None, help="block-world goals, e.g. T,L")
    parser.add_argument(
        "--state",
        default="up",
        help="state: empty, one, up, side, or cells 'x,y,z;x,y,z;...' (default: up)",
    )
    parser.add_argument(
        "--all-pairs", action="store_true", help="every pair of buildable goals of --size"
    )
    parser.add_argument("--size", type=int, default=4, help="goal size for --all-pairs (4)")
    parser.add_argument(
        "--prior", default="0.5", help="prior of the first goal; the rest share 1 - P (0.5)"
    )
    parser.add_argument("--beta-h", default="inf", help="human rationality β^H, or inf (inf)")
    parser.add_argument("--beta-r", default="1", help="robot rationality β^R, or inf (1)")
    parser.add_argument(
        "--convention", default="paper", help="R1 inside Q^H2: 'paper' or 'consistent'"
    )
    parser.add_argument("--gamma", default="1", help="discount γ per round in [0, 1] (1)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.set_defaults(func=_run)


def prior_list(first: float, n: int) -> list[float]:
    """b(first goal) = P, the other n − 1 goals share 1 − P equally."""
    return [first] + [(1.0 - first) / (n - 1)] * (n - 1)


def block_game(goals: list[str], state_text: str, first: float, gamma: float) -> AssistanceGame:
    """The block-world game at a named or listed state (CliError for bad values)."""
    if len(goals) < 2:
        raise CliError(f"--goals needs at least two goals, got {goals}")
    try:
        state = parse_state(state_text)
        return build_game(goals, state, prior_list(first, len(goals)), gamma)
    except (BlocksError, PPBRError) as exc:
        raise CliError(str(exc)) from exc


def separability(
    game: AssistanceGame, beta_h: float, beta_r: float, convention: str
) -> tuple[bool, dict[str, list[str]]]:
    """Def. 4 at (β^H, β^R, convention), as `analysis_report` decides it, and the leverage."""
    leverage = leverage_map(game, beta_r, beta_h, convention)
    separable = action_separable(game, leverage)
    ordered = {g: [a for a in game.human_actions if a in leverage[g]] for g in game.goals}
    return bool(separable), ordered


def all_pairs(
    size: int, first: float, beta_h: float, beta_r: float, convention: str, gamma: float
) -> dict[str, Any]:
    """Every pair of buildable goals of `size` at every 2-block state."""
    if not 3 <= size <= 6:
        raise CliError(f"--size must be between 3 and 6 (two blocks placed first), got {size}")
    names = library(size)
    rows = []
    for a, b in itertools.combinations(names, 2):
        for state in enumerate_structures(2):
            game = build_game([a, b], state, [first, 1.0 - first], gamma)
            separable, leverage = separability(game, beta_h, beta_r, convention)
            rows.append(
                {
                    "goals": [a, b],
                    "state": [list(c) for c in state],
                    "state_name": _state_name(state),
                    "actions": list(game.human_actions),
                    "action_separable": separable,
                    "leverage": leverage,
                }
            )
    return {
        "structures": len(names),
        "pairs": len(names) * (len(names) - 1) // 2,
        "separable": sum(r["action_separable"] for r in rows),
        "rows": rows,
    }


def _state_name(state: tuple) -> str:
    for name, cells in STATES.items():
        if canonical(cells) == state:
            return name
    return ";".join(",".join(map(str, c)) for c in state)


def analysis(args: argparse.Namespace) -> dict[str, Any]:
    """The command's JSON object."""
    if args.convention not in CONVENTIONS:
        raise CliError(
            f"--convention: unknown convention {shown(args.convention)}; "
            f"choose from {', '.join(CONVENTIONS)}"
        )
    beta_h = parse_beta(args.beta_h, "--beta-h")
    beta_r = parse_beta(args.beta_r, "--beta-r")
    first = parse_prior(args.prior)
    gamma = parse_gamma(args.gamma)
    chosen = sum(x for x in (args.game is not None, args.goals is not None, args.all_pairs))
    if chosen > 1:
        raise CliError("choose one of --game, --goals and --all-pairs")
    try:
        if args.all_pairs:
            return all_pairs(args.size, first, beta_h, beta_r, args.convention, gamma)
        if args.goals is not None:
            game = block_game(split_names(args.goals, "--goals"), args.state, first, gamma)
            report = analysis_report(game, beta_r, beta_h, args.convention)
            state = parse_state(args.state)
            report["state"] = [list(c) for c in state]
            report["gamma"] = gamma
            return report
        game = make_game(args.game or "paper", first)
        return analysis_report(game, beta_r, beta_h, args.convention)
    except PPBRError as exc:
        raise CliError(str(exc)) from exc


def _run(args: argparse.Namespace) -> int:
    result = analysis(args)
    if args.json:
        print(json.dumps(result, indent=2))
    elif "rows" in result:
        _print_pairs(result)
    else:
        _print_report(result)
    return 0


def _fmt(p: float) -> str:
    return f"{p:.3f}" if not math.isnan(p) else "nan"


def _print_report(r: dict[str, Any]) -> None:
    goals: list[str] = r["goals"]
    print(
        f"goals {', '.join(goals)}; prior "
        + ", ".join(f"{g}={_fmt(p)}" for g, p in r["prior"].items())
        + f"; beta_h={r['beta_h']} beta_r={r['beta_r']} convention={r['convention']}"
    )
    if "state" in r:
        print(f"state {r['state']}")
    head = f"{'action':<18}{'H0-opt for':<14}{'H2-opt for':<14}"
    head += "".join(f"{'ceil ' + g:>12}" for g in goals)
    head += "".join(f"{'R3 ' + g:>12}" for g in goals) + "  off-model"
    print(head)
    for a in r["actions"]:
        h0 = ",".join(g for g in goals if a in r["h0_optimal"][g]) or "-"
        h2 = ",".join(g for g in goals if a in r["h2_optimal"][g]) or "-"
        line = f"{a:<18}{h0:<14}{h2:<14}"
        line += "".join(f"{_fmt(r['ioc_ceiling'][a][g]):>12}" for g in goals)
        line += "".join(f"{_fmt(r['r3_posterior'][a][g]):>12}" for g in goals)
        print(line + f"  {'yes' if r['off_model'][a] else 'no'}")
    print("leverage: " + "; ".join(f"{g} -> {{{', '.join(r['leverage'][g])}}}" for g in goals))
    print(f"action-separable: {'yes' if r['action_separable'] else 'no'}")


def _print_pairs(result: dict[str, Any]) -> None:
    print(
        f"{result['structures']} structures, {result['pairs']} pairs, "
        f"{result['separable']} of {len(result['rows'])} (pair, state) games action-separable"
    )
    print(f"{'goals':<26}{'state':<8}{'separable':<11}leverage")
    for row in result["rows"]:
        signals = "; ".join(f"{g}: {', '.join(a) or '-'}" for g, a in row["leverage"].items())
        pair = " vs ".join(row["goals"])
        mark = "yes" if row["action_separable"] else "no"
        print(f"{pair:<26}{row['state_name']:<8}{mark:<11}{signals}")
