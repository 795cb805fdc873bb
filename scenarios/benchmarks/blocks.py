"""Benchmark `blocks`: the n = 4 all-pairs analysis and a 1,000-episode symbolic sweep.

Both are timed cold (every memo cleared) and warm, and reported as ratios against baselines
measured in the same run: one canonicalisation of T (unmemoised) and one cold DP solve of
V^O(empty; T) from scratch.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable

from ppbr.blocks import clear_caches, goal, v_team
from ppbr.blocks.group import _canonical
from scenarios.commands.analyze import all_pairs
from scenarios.sweeps.cells import cells
from scenarios.sweeps.grid import sweep

SWEEP_PRIORS: tuple[float, ...] = (0.1, 0.25, 0.4, 0.6, 0.85)
SWEEP_EPISODES = 25  # 5 priors × 2 true goals × 2 humans × 2 robots × 25 = 1,000 episodes


def _clear_all() -> None:
    """Block-world memos and the policies' per-game level memos."""
    from ppbr import policies

    clear_caches()
    policies._levels.cache_clear()
    policies._algorithm1.cache_clear()


def _timed(fn: Callable[[], object], repeat: int, cold: bool) -> float:
    """Minimum wall time of `repeat` calls, clearing every memo before each when cold."""
    best = float("inf")
    for _ in range(repeat):
        if cold:
            _clear_all()
        start = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - start)
    return best


def _per_call(fn: Callable[[], object], calls: int) -> float:
    start = time.perf_counter()
    for _ in range(calls):
        fn()
    return (time.perf_counter() - start) / calls


def run(args: argparse.Namespace) -> dict:
    """Time everything; print a table unless args.json; return the JSON-able result."""
    repeat = getattr(args, "repeat", None) or 3
    t_cells = frozenset({(0, 0, 0), (1, 0, 0), (2, 0, 0), (1, 0, 1)})
    canon = min(_per_call(lambda: _canonical.__wrapped__(t_cells), 2000) for _ in range(repeat))
    t_goal = goal("T")
    dp = _timed(lambda: v_team((), t_goal), repeat, cold=True)

    def pairs() -> dict:
        return all_pairs(4, 0.5, float("inf"), 1.0, "paper", 1.0)

    pairs_cold = _timed(pairs, repeat, cold=True)
    pairs_warm = _timed(pairs, repeat, cold=False)
    n_games = len(pairs()["rows"])

    cell_list = cells([("T", "L")], SWEEP_PRIORS, ["h2", "h0"], ["ioc", "ppbr"], SWEEP_EPISODES)
    episodes = sum(c.episodes for c in cell_list)
    sweep_cold = _timed(lambda: sweep(cell_list), repeat, cold=True)
    sweep_warm = _timed(lambda: sweep(cell_list), repeat, cold=False)
    result = {
        "baseline_canonical_s": canon,
        "baseline_dp_solve_s": dp,
        "all_pairs_n4": {
            "games": n_games,
            "cold_s": pairs_cold,
            "warm_s": pairs_warm,
            "cold_over_dp_solve": pairs_cold / dp,
            "warm_over_canonical": pairs_warm / canon,
        },
        "sweep": {
            "episodes": episodes,
            "cold_s": sweep_cold,
            "warm_s": sweep_warm,
            "cold_over_dp_solve": sweep_cold / dp,
            "per_episode_warm_over_canonical": sweep_warm / episodes / canon,
        },
        "repeat": repeat,
    }
    if not getattr(args, "json", False):
        _print(result)
    return result


def _print(r: dict) -> None:
    print("blocks benchmark (best of", r["repeat"], "runs; cold = every memo cleared)")
    print(f"  baseline: one canonicalisation of T  {r['baseline_canonical_s'] * 1e6:10.1f} µs")
    print(f"  baseline: one cold DP solve V^O(T)   {r['baseline_dp_solve_s'] * 1e3:10.2f} ms")
    p, s = r["all_pairs_n4"], r["sweep"]
    print(
        f"  all pairs n=4 ({p['games']} games): cold {p['cold_s']:.3f} s "
        f"({p['cold_over_dp_solve']:.0f} DP solves), warm {p['warm_s']:.3f} s "
        f"({p['warm_over_canonical']:.0f} canonicalisations)"
    )
    print(
        f"  sweep ({s['episodes']} episodes): cold {s['cold_s']:.3f} s "
        f"({s['cold_over_dp_solve']:.0f} DP solves), warm {s['warm_s']:.3f} s "
        f"({s['per_episode_warm_over_canonical']:.1f} canonicalisations per episode)"
    )
