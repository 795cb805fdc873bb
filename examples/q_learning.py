"""A learned baseline: tabular Q-learning for the robot in `ppbr-sim/Robot-v0` (symbolic).

The robot learns against our pedagogic human (h2) with the true goal drawn from the prior at
every reset, from the environment's observation alone (occupancy and placement history; never
the goal). It is then compared, greedy, with our PPBR and IOC robots on the same held-out
seeds, and its greedy action is compared with PPBR's at the states it visits.

    python examples/q_learning.py                      # T/L and the four-goal set
    python examples/q_learning.py --scenario four-goals --episodes 4000 --json

By default the learner only places blocks: abstaining is free in this game (the h2 human then
builds alone), and `--allow-abstain` shows what a learner does with it.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections import defaultdict
from dataclasses import dataclass
from typing import Any

import numpy as np

from scenarios.envs.agents import RobotAgent
from scenarios.envs.gym_envs import RobotEnv

HELD_OUT_SEED = 1_000_000
"""Evaluation seeds start here; training uses seeds 0, 1, 2, ... (never the same)."""
SETTLED = 0.02
"""'Episodes needed': the first checkpoint from which the greedy success rate stays within
this of its final value."""


@dataclass(frozen=True)
class Settings:
    episodes: int = 1000
    epsilon: float = 0.2  # exploration, decayed linearly to 0 over training
    eval_every: int = 20
    eval_seeds: int = 500
    allow_abstain: bool = False
    seed: int = 0


def _key(obs: dict[str, np.ndarray]) -> bytes:
    return obs["observation"].tobytes() + obs["history"].tobytes()


def _legal(obs: dict[str, np.ndarray], abstain: int, allow_abstain: bool) -> np.ndarray:
    legal = np.flatnonzero(obs["action_mask"])
    if not allow_abstain and len(legal) > 1:
        legal = legal[legal != abstain]
    return legal


class QLearner:
    """Q(s, a) in a table keyed by the observation; greedy ties go to the lowest index.

    The learning rate is 1/n(s, a), a sample average: the true goal and the human's ties are
    drawn afresh every episode, and a constant rate keeps Q wandering between actions of equal
    expected value (which shows as success-rate swings at ties such as four-goals' T/O)."""

    def __init__(self, n_actions: int, abstain: int, settings: Settings) -> None:
        self.q: dict[bytes, np.ndarray] = defaultdict(lambda: np.zeros(n_actions))
        self.visits: dict[bytes, np.ndarray] = defaultdict(lambda: np.zeros(n_actions))
        self.abstain = abstain
        self.s = settings

    def greedy(self, obs: dict[str, np.ndarray]) -> int:
        legal = _legal(obs, self.abstain, self.s.allow_abstain)
        values = self.q[_key(obs)][legal]
        return int(legal[int(np.argmax(values))])

    def act(self, obs: dict[str, np.ndarray], epsilon: float, rng: np.random.Generator) -> int:
        if rng.random() < epsilon:
            return int(rng.choice(_legal(obs, self.abstain, self.s.allow_abstain)))
        return self.greedy(obs)

    def update(self, obs: dict[str, np.ndarray], action: int, reward: float,
               nxt: dict[str, np.ndarray], done: bool) -> None:
        """One undiscounted Q-learning backup (episodes have at most a few robot turns)."""
        target = reward
        if not done:
            target += float(self.q[_key(nxt)][_legal(nxt, self.abstain,
                                                     self.s.allow_abstain)].max())
        key = _key(obs)
        self.visits[key][action] += 1
        row = self.q[key]
        row[action] += (target - row[action]) / self.visits[key][action]


def evaluate_learner(env: RobotEnv, learner: QLearner, seeds: range,
                     compare: bool = False) -> dict[str, Any]:
    """Greedy success rate on `seeds`; with `compare`, how often greedy equals PPBR's choice."""
    wins = 0
    same: dict[int, int] = defaultdict(int)
    decisions: dict[int, int] = defaultdict(int)
    for seed in seeds:
        obs, info = env.reset(seed=seed)
        ppbr = RobotAgent.for_env(env, "ppbr", rng=np.random.default_rng([seed, 1]))
        done, turn = False, 0
        while not done:
            action = learner.greedy(obs)
            if compare:
                same[turn] += action == ppbr(obs, info)
                decisions[turn] += 1
            obs, _, term, trunc, info = env.step(action)
            turn += 1
            done = term or trunc
        wins += bool(info.get("success"))
    out: dict[str, Any] = {"success_rate": wins / len(seeds)}
    if compare:
        out["agrees_with_ppbr"] = sum(same.values()) / sum(decisions.values())
        out["decisions"] = sum(decisions.values())
        out["agrees_by_robot_turn"] = {t: same[t] / decisions[t] for t in sorted(decisions)}
    return out


def evaluate_model(env: RobotEnv, model: str, seeds: range) -> float:
    """Success rate of our robot `model` on `seeds` (drawing from the env's generator)."""
    wins = 0
    for seed in seeds:
        obs, info = env.reset(seed=seed)
        agent = RobotAgent.for_env(env, model, rng=env.np_random)
        done = False
        while not done:
            obs, _, term, trunc, info = env.step(agent(obs, info))
            done = term or trunc
        wins += bool(info.get("success"))
    return wins / len(seeds)


def train(scenario: str, settings: Settings) -> dict[str, Any]:
    env = RobotEnv(scenario=scenario, human="h2", true_goal=None)
    learner = QLearner(env.game.n_actions, env.game.abstain, settings)
    rng = np.random.default_rng(settings.seed)
    held_out = range(HELD_OUT_SEED, HELD_OUT_SEED + settings.eval_seeds)
    curve: list[tuple[int, float]] = []
    for episode in range(settings.episodes):
        epsilon = settings.epsilon * (1 - episode / settings.episodes)
        obs, _ = env.reset(seed=settings.seed * 10_000_000 + episode)
        done = False
        while not done:
            action = learner.act(obs, epsilon, rng)
            nxt, reward, term, trunc, _ = env.step(action)
            done = term or trunc
            learner.update(obs, action, float(reward), nxt, done)
            obs = nxt
        if (episode + 1) % settings.eval_every == 0:
            curve.append((episode + 1, evaluate_learner(env, learner, held_out)["success_rate"]))
    final = evaluate_learner(env, learner, held_out, compare=True)
    needed = next(n for i, (n, _) in enumerate(curve)
                  if all(abs(r - final["success_rate"]) <= SETTLED for _, r in curve[i:]))
    return {
        "scenario": scenario,
        "goals": list(env.config.goals),
        "prior": env.config.scenario.prior_dict(),
        "q_learning": final,
        "ppbr": evaluate_model(env, "ppbr", held_out),
        "ioc": evaluate_model(env, "ioc", held_out),
        "episodes_needed": needed,
        "training_episodes": settings.episodes,
        "states_in_table": len(learner.q),
        "curve": curve,
        "held_out_seeds": [held_out.start, held_out.stop - 1],
        "allow_abstain": settings.allow_abstain,
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scenario", action="append",
                        help="scenario(s) to learn (default: corrigibility and four-goals)")
    parser.add_argument("--episodes", type=int, default=Settings.episodes)
    parser.add_argument("--eval-seeds", type=int, default=Settings.eval_seeds)
    parser.add_argument("--eval-every", type=int, default=Settings.eval_every)
    parser.add_argument("--epsilon", type=float, default=Settings.epsilon,
                        help="initial exploration rate (decays linearly to 0)")
    parser.add_argument("--seed", type=int, default=0, help="training seed")
    parser.add_argument("--allow-abstain", action="store_true",
                        help="let the learner abstain (free in this game)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args(argv)
    if args.episodes < args.eval_every or args.eval_every < 1 or args.eval_seeds < 1:
        parser.error("need --episodes >= --eval-every >= 1 and --eval-seeds >= 1")
    if not 0.0 <= args.epsilon <= 1.0:
        parser.error(f"--epsilon must be in [0, 1], got {args.epsilon}")
    settings = Settings(episodes=args.episodes, eval_every=args.eval_every,
                        eval_seeds=args.eval_seeds, allow_abstain=args.allow_abstain,
                        epsilon=args.epsilon, seed=args.seed)
    results = [train(s, settings) for s in (args.scenario or ["corrigibility", "four-goals"])]
    if args.json:
        print(json.dumps(results, indent=2))
        return 0
    for r in results:
        q = r["q_learning"]
        print(f"{r['scenario']} ({', '.join(r['goals'])}): success on {settings.eval_seeds} "
              f"held-out seeds: Q-learning {q['success_rate']:.3f}, PPBR {r['ppbr']:.3f}, "
              f"IOC {r['ioc']:.3f}; settled after {r['episodes_needed']} of "
              f"{r['training_episodes']} episodes; greedy = PPBR's action at "
              f"{q['agrees_with_ppbr']:.3f} of {q['decisions']} decisions (by robot turn: "
              + ", ".join(f"{t + 1}: {v:.3f}" for t, v in q["agrees_by_robot_turn"].items())
              + ")")
    return 0


if __name__ == "__main__":
    sys.exit(main())
