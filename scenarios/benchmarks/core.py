"""Benchmark `core`: Algorithm 1 (PPBR) against solving the oracle values of the same game.

The paper claims both cost O(|Θ||A^H||A^R|). We time both on random games of growing size and
fit the log-log slope of time against |Θ||A^H||A^R| (1 means linear).
"""

from __future__ import annotations

import argparse
import math
import time
from collections.abc import Callable

import numpy as np

from ppbr.analysis import ppbr
from ppbr.game import AssistanceGame
from ppbr.logspace import softmax
from ppbr.random_game import random_game

CUBE_SIZES: tuple[int, ...] = (2, 4, 8, 16, 32, 64, 96, 128)
AXIS_SIZES: tuple[int, ...] = (8, 32, 128, 512, 1024, 2048)
AXIS_BASE = 8  # the other two dimensions while one grows
FIT_FROM = 32768  # fit slopes on games with at least this many (θ, a^H, a^R) entries


def oracle_solution(game: AssistanceGame) -> tuple[np.ndarray, np.ndarray]:
    """V^O(θ) and the oracle robot policy π^{R,O}(a^R | a^H; θ) (uniform on the argmax)."""
    return game.oracle_values(), softmax(game.q_team, math.inf, axis=2)


def best_time(fn: Callable[[], object], repeat: int) -> float:
    """Minimum over `repeat` rounds of the mean time per call, with enough calls per round."""
    fn()
    calls = 1
    while True:  # calibrate: a round lasts at least 20 ms
        start = time.perf_counter()
        for _ in range(calls):
            fn()
        if time.perf_counter() - start > 0.02 or calls >= 1 << 14:
            break
        calls *= 2
    rounds = []
    for _ in range(repeat):
        start = time.perf_counter()
        for _ in range(calls):
            fn()
        rounds.append((time.perf_counter() - start) / calls)
    return min(rounds)


def slope(sizes: list[int], times: list[float]) -> float:
    """Least-squares slope of log t against log size over sizes ≥ FIT_FROM."""
    pairs = [(s, t) for s, t in zip(sizes, times, strict=True) if s >= FIT_FROM]
    if len(pairs) < 2:
        return math.nan
    x, y = np.log([p[0] for p in pairs]), np.log([p[1] for p in pairs])
    return float(np.polyfit(x, y, 1)[0])


def measure(shape: tuple[int, int, int], repeat: int, rng: np.random.Generator) -> dict[str, float]:
    game = random_game(rng, *shape, levels=5)
    t_ppbr = best_time(lambda: ppbr(game, 1.0), repeat)
    t_oracle = best_time(lambda: oracle_solution(game), repeat)
    return {
        "goals": shape[0],
        "human_actions": shape[1],
        "robot_actions": shape[2],
        "size": shape[0] * shape[1] * shape[2],
        "ppbr_s": t_ppbr,
        "oracle_s": t_oracle,
        "ratio": t_ppbr / t_oracle,
    }


def series(shapes: list[tuple[int, int, int]], repeat: int, seed: int) -> dict[str, object]:
    rng = np.random.default_rng(seed)
    rows = [measure(shape, repeat, rng) for shape in shapes]
    sizes = [int(r["size"]) for r in rows]
    return {
        "rows": rows,
        "slope_ppbr": slope(sizes, [r["ppbr_s"] for r in rows]),
        "slope_oracle": slope(sizes, [r["oracle_s"] for r in rows]),
    }


def run(args: argparse.Namespace) -> dict[str, object]:
    """Time both on |Θ| = |A^H| = |A^R| = n, and with one dimension growing at a time."""
    repeat = getattr(args, "repeat", None) or 5
    suites = {"cube": series([(n, n, n) for n in CUBE_SIZES], repeat, 0)}
    for axis, name in enumerate(("goals", "human_actions", "robot_actions")):
        shapes = []
        for n in AXIS_SIZES:
            shape = [AXIS_BASE] * 3
            shape[axis] = n
            shapes.append((shape[0], shape[1], shape[2]))
        suites[name] = series(shapes, repeat, axis + 1)
    big = suites["cube"]["rows"][-1]  # type: ignore[index]
    result = {"suites": suites, "ratio_largest_cube": big["ratio"], "repeat": repeat}
    if not getattr(args, "json", False):
        _print(result)
    return result


def _print(result: dict[str, object]) -> None:
    print("core: Algorithm 1 (PPBR) vs oracle values + oracle robot policy, same game")
    for name, suite in result["suites"].items():  # type: ignore[attr-defined]
        print(f"  {name}:")
        print(f"    {'|Θ|':>5}{'|A^H|':>7}{'|A^R|':>7}{'PPBR':>12}{'oracle':>12}{'ratio':>8}")
        for r in suite["rows"]:
            print(
                f"    {r['goals']:>5}{r['human_actions']:>7}{r['robot_actions']:>7}"
                f"{r['ppbr_s'] * 1e6:>10.1f}us{r['oracle_s'] * 1e6:>10.1f}us{r['ratio']:>8.2f}"
            )
        print(
            f"    log-log slope of time vs |Θ||A^H||A^R| (sizes >= {FIT_FROM}): "
            f"PPBR {suite['slope_ppbr']:.2f}, oracle {suite['slope_oracle']:.2f}"
        )
    print(f"  ratio PPBR / oracle at the largest cube: {result['ratio_largest_cube']:.2f}")
