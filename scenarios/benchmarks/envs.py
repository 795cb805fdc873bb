"""Benchmark `envs`: environment steps per second, symbolic and physical.

Symbolic (warm memos): the PettingZoo AEC env with random legal actions, the AEC env and the
Gymnasium Robot-v0 env with our PPBR robot and h2 human, and, as the in-run baseline, the same
PPBR/h2 episodes (same seeds) through the turn loop itself; the env's cost is reported as its
time over the loop's. Physical: the corrigibility episode through the AEC env and through the
physical runner (`scenarios.episode.run_episode`), same seed. A step is one agent's action
(a placement or an abstention). `--repeat N`: the minimum of N timings counts.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from typing import Any

import numpy as np

SYMBOLIC_EPISODES = 200  # T/L, true goal drawn from the prior: ~800 steps per timing
SCENARIO = "corrigibility"


class BenchmarkError(RuntimeError):
    """An episode of the benchmark did not complete, so its time means nothing."""


def _best(fn: Callable[[], int], repeat: int) -> tuple[float, int]:
    """(minimum wall seconds, steps) over `repeat` runs of fn (which returns its steps)."""
    best, steps = float("inf"), 0
    for _ in range(repeat):
        start = time.perf_counter()
        steps = fn()
        best = min(best, time.perf_counter() - start)
    return best, steps


def _aec_episodes(env: Any, episodes: int, ours: bool) -> int:
    from scenarios.envs.agents import HumanAgent, RobotAgent

    steps = 0
    for k in range(episodes):
        env.reset(seed=k)
        rng = np.random.default_rng(k)
        agents: dict[str, Any] = {
            "human": HumanAgent.for_env(env, rng=rng), "robot": RobotAgent.for_env(env, rng=rng)}
        for name in env.agent_iter():
            obs, _, term, trunc, info = env.last()
            if term or trunc:
                if trunc:
                    raise BenchmarkError(f"episode {k} truncated: {info.get('fault')}")
                env.step(None)
                continue
            if ours:
                action = agents[name](obs, info)
            else:
                action = int(rng.choice(np.flatnonzero(obs["action_mask"])))
            env.step(action)
            steps += 1
    return steps


def _gym_episodes(episodes: int) -> int:
    from scenarios.envs.agents import RobotAgent
    from scenarios.envs.gym_envs import RobotEnv

    env = RobotEnv(scenario=SCENARIO, true_goal=None)
    steps = 0
    for k in range(episodes):
        obs, info = env.reset(seed=k)
        robot = RobotAgent.for_env(env, rng=env.np_random)
        done = False
        while not done:
            obs, _, term, trunc, info = env.step(robot(obs, info))
            done = term or trunc
        if trunc:
            raise BenchmarkError(f"episode {k} truncated: {info.get('fault')}")
        steps += len(info["placements"])  # both players' actions, the human's first included
    return steps


def _loop_episodes(episodes: int, truths: list[str]) -> int:
    from scenarios.scenario import load
    from scenarios.symbolic import run_episode

    s = load(SCENARIO)
    steps = 0
    for k in range(episodes):
        result = run_episode(s.goals, truths[k], s.prior_dict(), s.human, s.robot, seed=k,
                             robot_options={"prefer": ("up",)}, **s.model())
        steps += len(result.steps)
    return steps


def run(args: argparse.Namespace) -> dict[str, Any]:
    """Time everything; print a table unless args.json; return the JSON-able result."""
    try:
        from scenarios.envs import blocks_v0
    except ModuleNotFoundError as exc:
        if exc.name not in ("pettingzoo", "gymnasium"):
            raise
        from scenarios.parsing import CliError

        raise CliError(f"the envs benchmark needs {exc.name}: pip install -e '.[envs]'") from exc

    repeat = getattr(args, "repeat", None) or 3
    n = SYMBOLIC_EPISODES
    sym = blocks_v0.env(scenario=SCENARIO, true_goal=None)
    truths = []
    for k in range(n):
        sym.reset(seed=k)
        truths.append(sym.unwrapped.game.episode.true_goal)
    _aec_episodes(sym, n, ours=True)  # warm the memos every timing below shares
    random_s, random_steps = _best(lambda: _aec_episodes(sym, n, ours=False), repeat)
    ours_s, ours_steps = _best(lambda: _aec_episodes(sym, n, ours=True), repeat)
    gym_s, gym_steps = _best(lambda: _gym_episodes(n), repeat)
    loop_s, loop_steps = _best(lambda: _loop_episodes(n, truths), repeat)
    physical = _physical(repeat)
    result = {
        "symbolic": {
            "episodes": n,
            "aec_random": {"steps": random_steps, "steps_per_s": random_steps / random_s},
            "aec_ppbr_h2": {"steps": ours_steps, "steps_per_s": ours_steps / ours_s},
            "gym_robot_ppbr": {"steps": gym_steps, "steps_per_s": gym_steps / gym_s},
            "loop_ppbr_h2": {"steps": loop_steps, "steps_per_s": loop_steps / loop_s},
            "aec_over_loop": (ours_s / ours_steps) / (loop_s / loop_steps),
        },
        "physical": physical,
        "repeat": repeat,
    }
    if not getattr(args, "json", False):
        _print(result)
    return result


def _physical(repeat: int) -> dict[str, Any]:
    from scenarios.envs import blocks_v0
    from scenarios.episode import run_episode
    from scenarios.scenario import load

    env = blocks_v0.env(scenario=SCENARIO, world="physical")
    env_s, env_steps = _best(lambda: _aec_episodes(env, 1, ours=True), repeat)
    env.close()
    scenario = load(SCENARIO)
    walls = []
    for _ in range(repeat):
        res = run_episode(scenario, policy_seed=0)
        if res.status != "ok":
            raise BenchmarkError(f"physical runner episode ended {res.status}: {res.error}")
        walls.append(res.wall_seconds)
    loop_steps = len(res.steps)
    return {
        "aec_ppbr_h2": {"steps": env_steps, "steps_per_s": env_steps / env_s},
        "runner": {"steps": loop_steps, "steps_per_s": loop_steps / min(walls)},
        "aec_over_runner": (env_s / env_steps) / (min(walls) / loop_steps),
    }


def _print(r: dict[str, Any]) -> None:
    s, p = r["symbolic"], r["physical"]
    print(f"envs benchmark (best of {r['repeat']} runs; steps = agent actions)")
    print(f"  symbolic, {s['episodes']} episodes of {SCENARIO} (warm memos):")
    for key, what in (("aec_random", "AEC env, random legal actions"),
                      ("aec_ppbr_h2", "AEC env, PPBR robot + h2 human"),
                      ("gym_robot_ppbr", "Robot-v0, PPBR robot (h2 inside)"),
                      ("loop_ppbr_h2", "turn loop (baseline), PPBR + h2")):
        print(f"    {what:<36} {s[key]['steps_per_s']:10.0f} steps/s")
    print(f"    AEC env time per step over the loop's: {s['aec_over_loop']:.2f}")
    print(f"  physical, one {SCENARIO} episode:")
    print(f"    {'AEC env, PPBR + h2':<36} {p['aec_ppbr_h2']['steps_per_s']:10.2f} steps/s")
    print(f"    {'physical runner (baseline)':<36} {p['runner']['steps_per_s']:10.2f} steps/s")
    print(f"    AEC env time per step over the runner's: {p['aec_over_runner']:.2f}")
