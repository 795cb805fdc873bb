"""The environments (scenarios.envs), checked by PettingZoo's and Gymnasium's own test suites,
and against the turn loop's sweeps for the same seeds."""

from __future__ import annotations

import subprocess
import sys
import warnings
from typing import Any

import numpy as np
import pytest

pytest.importorskip("pettingzoo")
gymnasium = pytest.importorskip("gymnasium")

from gymnasium.utils.env_checker import check_env  # noqa: E402
from pettingzoo.test import api_test, seed_test  # noqa: E402

from ppbr.blocks import actions, goal, placement_reward, score  # noqa: E402
from scenarios.envs import HUMAN_ID, ROBOT_ID, blocks_v0  # noqa: E402
from scenarios.envs.agents import HumanAgent, RobotAgent  # noqa: E402
from scenarios.envs.config import make_config, max_actions  # noqa: E402
from scenarios.envs.gym_envs import HumanEnv, RobotEnv  # noqa: E402
from scenarios.envs.render import draw_cells, image_shape  # noqa: E402
from scenarios.scenario import ScenarioError  # noqa: E402
from scenarios.sweeps.cells import cells  # noqa: E402
from scenarios.symbolic import prior_for, run_episode  # noqa: E402

# Advice PettingZoo's api_test gives that this game declines on purpose: the agents are named
# `human` and `robot` (not player_0), the empty table is an all-zero occupancy, and the human's
# observation also holds its goal (so the two observation spaces differ).
EXPECTED_ADVICE = ("named in the format", "all zeros", "different observation space sizes")


def _play(env: Any, agents: dict[str, Any]) -> dict[str, Any]:
    """One AEC episode with the given agents; the last info of each agent."""
    last: dict[str, Any] = {}
    for name in env.agent_iter():
        obs, _, term, trunc, info = env.last()
        last[name] = info
        env.step(None if term or trunc else agents[name](obs, info))
    return last


def _api_test(env: Any, cycles: int) -> None:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        api_test(env, num_cycles=cycles)
    unexpected = [str(w.message) for w in caught
                  if not any(a in str(w.message) for a in EXPECTED_ADVICE)]
    assert not unexpected


@pytest.mark.parametrize("scenario", ["corrigibility", "four-goals"])
def test_pettingzoo_api_and_seed_tests(scenario: str) -> None:
    _api_test(blocks_v0.env(scenario=scenario, true_goal=None, render_mode="rgb_array"), 200)
    seed_test(lambda: blocks_v0.env(scenario=scenario, true_goal=None), num_cycles=200)


@pytest.mark.parametrize("env_id", [ROBOT_ID, HUMAN_ID])
def test_gymnasium_check_env(env_id: str) -> None:
    env = gymnasium.make(f"scenarios.envs:{env_id}", scenario="corrigibility", true_goal=None,
                         render_mode="rgb_array")
    check_env(env.unwrapped)
    env = gymnasium.make(env_id, scenario="four-goals", human="noisy")  # registered on import
    check_env(env.unwrapped, skip_render_check=True)


def _sweep_like_env(cell: Any) -> Any:
    return blocks_v0.env(
        scenario="corrigibility", goals=list(cell.goals), prior=prior_for(cell.goals, cell.prior),
        true_goal=cell.true_goal, human=cell.human, robot=cell.robot,
        robot_options={"prefer": list(cell.robot_options["prefer"])})


def test_env_episodes_equal_the_symbolic_sweep() -> None:
    """PPBR and h2 through the AEC env give the sweep's episodes for the same seeds."""
    seed, episodes = 11, 6
    cell_list = cells([("T", "L"), ("T", "L", "I-standing", "O-standing")], [0.2, 0.5],
                      ["h2"], ["ppbr"], episodes, seed=seed, robot_options={"prefer": ("up",)})
    compared = successes = 0
    for cell in cell_list:
        env = _sweep_like_env(cell)
        for k in range(episodes):
            rng = np.random.default_rng((seed, cell.index, k))  # the sweep's, shared
            env.reset()
            last = _play(env, {"human": HumanAgent.for_env(env, rng=rng),
                               "robot": RobotAgent.for_env(env, rng=rng)})
            expected = run_episode(cell.goals, cell.true_goal, prior_for(cell.goals, cell.prior),
                                   cell.human, cell.robot, seed=(seed, cell.index, k),
                                   robot_options=cell.robot_options)
            want = [(s.actor, s.action) for s in expected.steps]
            assert list(last["human"]["placements"]) == want
            assert last["human"]["success"] == expected.success
            successes += expected.success
            compared += 1
    assert compared == (2 + 4) * 2 * episodes  # true goals × priors × episodes
    assert 0 < successes < compared  # both outcomes occur (four goals: PPBR's T/O tie)


def test_gym_envs_reproduce_the_loop_with_a_shared_generator() -> None:
    """Robot-v0 and Human-v0: ours on the other side, the agent on the env's np_random, give
    the loop's episode at the same integer seed (the loop's order: human, then robot)."""
    for seed in range(4):
        expected = run_episode(("T", "L"), "T", {"T": 0.2, "L": 0.8}, "h2", "ppbr", seed=seed,
                               robot_options={"prefer": ("up",)})
        want = [(s.actor, s.action) for s in expected.steps]
        for cls, side in ((RobotEnv, RobotAgent), (HumanEnv, HumanAgent)):
            env = cls(scenario="corrigibility")
            obs, info = env.reset(seed=seed)
            agent = side.for_env(env, rng=env.np_random)
            done = False
            while not done:
                obs, _, term, trunc, info = env.step(agent(obs, info))
                done = term or trunc
            assert list(info["placements"]) == want and info["success"] == expected.success


def test_observations_rewards_and_masks() -> None:
    env = blocks_v0.raw_env(scenario="corrigibility", true_goal="L")
    env.reset(seed=3)
    size, n = 4, max_actions(4)
    total = 0.0
    rng = np.random.default_rng(5)
    while not any(env.terminations.values()):
        agent = env.agent_selection
        obs = env.observe(agent)
        state = env.game.episode.state
        assert obs["observation"].shape == (size,) * 3
        assert sorted(map(tuple, np.argwhere(obs["observation"]))) == sorted(state)
        legal = actions(state)
        mask = obs["action_mask"]
        assert mask.shape == (n + 1,)
        assert mask[: len(legal)].all() and not mask[len(legal) : n].any()
        assert mask[n] == (agent == "robot")  # only the robot may abstain
        assert ("goal" in obs) == (agent == "human") and "goal" not in env.infos["robot"]
        index = int(rng.choice(len(legal)))
        env.step(index)
        after = env.game.episode.state
        assert env.rewards[agent] == placement_reward(state, after, goal("L"))
        total += env.rewards[agent]
    final = env.game.episode.state
    assert total == score(final, goal("L"))  # the return is the final score
    assert env.infos["human"]["success"] == (total == size)
    with pytest.raises(ValueError, match="not legal"):
        env.reset(seed=3)
        env.step(n)  # the human may not abstain


def test_true_goal_drawn_from_the_prior_and_overrides_validated() -> None:
    env = blocks_v0.raw_env(scenario="corrigibility", true_goal=None)
    env.reset(seed=0)
    drawn = []
    for _ in range(400):
        env.reset()
        drawn.append(env.game.episode.true_goal)
    share = drawn.count("T") / len(drawn)
    assert abs(share - 0.2) < 0.06  # 3 standard deviations of 400 draws at p = 0.2
    from dataclasses import replace

    from scenarios.scenario import load

    for name in ("corrigibility", "four-goals", "literal-human"):  # every field passes through
        plain = make_config(name).scenario
        assert replace(plain, source="") == replace(load(name), source="")
    config = make_config("corrigibility", goals=["T", "L", "I-standing"])
    assert config.sample_goal is False and config.scenario.prior == pytest.approx((1 / 3,) * 3)
    with pytest.raises(ScenarioError, match="unknown field 'grip'"):
        make_config("corrigibility", grip="jaws")
    with pytest.raises(ScenarioError, match="field 'gripper': unknown value 0.1"):
        make_config("corrigibility", gripper=0.1)
    assert make_config("corrigibility", gripper="suction").scenario.gripper == "suction"
    with pytest.raises(ScenarioError, match="true_goal"):
        make_config("corrigibility", true_goal="O-standing")
    with pytest.raises(ScenarioError, match="world"):
        make_config("corrigibility", world="lunar")


def test_agents_for_every_model_and_a_masked_action() -> None:
    env = blocks_v0.env(scenario="four-goals", true_goal=None)
    for robot in ("ppbr", "ioc", "oracle", "prior-only"):
        for human in ("h2", "h0", "noisy"):
            env.reset(seed=1)
            truth = env.unwrapped.game.episode.true_goal
            rng = np.random.default_rng(2)
            extra = {"true_goal": truth} if robot == "oracle" else {}
            last = _play(env, {"human": HumanAgent.for_env(env, human, rng=rng),
                               "robot": RobotAgent.for_env(env, robot, rng=rng, **extra)})
            assert len(last["human"]["state"]) == 4
    scripted = HumanAgent.for_env(env, "scripted", script=["place", "side", "up"])
    env.reset(seed=1)
    last = _play(env, {"human": scripted, "robot": RobotAgent.for_env(env, "ioc")})
    assert [a for who, a in last["human"]["placements"] if who == "human"][:2] == ["place",
                                                                                   "side"]
    gym_env = RobotEnv(scenario="corrigibility")
    obs, _ = gym_env.reset(seed=0)
    masked = int(np.flatnonzero(obs["action_mask"] == 0)[0])
    _, reward, term, trunc, info = gym_env.step(masked)
    assert (reward, term, trunc, info["invalid_action"]) == (0.0, False, True, masked)


def test_symbolic_render() -> None:
    image = draw_cells(goal("L"), 4)
    assert image.shape == image_shape(4) and image.dtype == np.uint8
    assert len(np.unique(image.reshape(-1, 3), axis=0)) > 3  # blocks, edges, grid, background
    env = RobotEnv(scenario="corrigibility", render_mode="rgb_array")
    env.reset(seed=0)
    assert env.render().shape == image_shape(4)


def test_ppbr_imports_neither_pettingzoo_nor_gymnasium() -> None:
    code = ("import sys, pkgutil, importlib, ppbr\n"
            "for m in pkgutil.walk_packages(ppbr.__path__, 'ppbr.'):\n"
            "    importlib.import_module(m.name)\n"
            "print(sorted(k for k in sys.modules if k.split('.')[0] in "
            "('pettingzoo', 'gymnasium')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


@pytest.mark.slow
def test_physical_world_pettingzoo_checks_and_render() -> None:
    """A short physical run: the API test and the seed test on the MuJoCo world."""
    _api_test(blocks_v0.env(scenario="corrigibility", world="physical"), 4)
    seed_test(lambda: blocks_v0.env(scenario="corrigibility", world="physical"), num_cycles=4)
    env = blocks_v0.env(scenario="corrigibility", world="physical", render_mode="rgb_array")
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    last = _play(env, {"human": HumanAgent.for_env(env, rng=rng),
                       "robot": RobotAgent.for_env(env, rng=rng)})
    expected = run_episode(("T", "L"), "T", {"T": 0.2, "L": 0.8}, "h2", "ppbr", seed=0,
                           robot_options={"prefer": ("up",)})
    assert list(last["robot"]["placements"]) == [(s.actor, s.action) for s in expected.steps]
    frame = env.render()
    assert frame.shape == (480, 640, 3) and frame.std() > 5  # the scene, not a blank buffer
    env.close()


def test_q_learning_example_learns_the_corrigible_completion() -> None:
    """The example's learner, briefly trained on T/L, completes T and L as PPBR does."""
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "examples" / "q_learning.py"
    spec = importlib.util.spec_from_file_location("q_learning_example", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up there
    spec.loader.exec_module(module)
    result = module.train("corrigibility", module.Settings(episodes=200, eval_every=50,
                                                           eval_seeds=60))
    assert result["q_learning"]["success_rate"] == result["ppbr"] == 1.0
    assert result["ioc"] < 0.95  # IOC completes L when the goal is T


class _SlippingWorld:
    """A symbolic world whose human's second placement lands as two blocks (not one
    placement), or, with `fault`, whose perception then reports a toppled block."""

    kind = "symbolic"

    def __init__(self, fault: bool) -> None:
        from scenarios.worlds import SymbolicWorld

        self.inner, self.fault, self.human_turns = SymbolicWorld(), fault, 0

    def __getattr__(self, name: str) -> Any:
        return getattr(self.inner, name)

    def execute(self, plan: Any) -> None:
        self.inner.execute(plan)
        if plan.actor == "human":
            self.human_turns += 1
            if self.human_turns == 2 and not self.fault:
                self.inner.state = actions(self.inner.state)[0].successor  # one block more

    def perceive(self) -> Any:
        from scenarios.worlds.base import Perceived

        if self.fault and self.human_turns == 2:
            return Perceived(None, (("h1", "toppled"),))
        return self.inner.perceive()


@pytest.mark.parametrize("fault", [False, True])
def test_a_change_that_is_not_one_placement_and_a_perception_fault(
        fault: bool, monkeypatch: pytest.MonkeyPatch) -> None:
    from scenarios.envs.game import BlockGame

    monkeypatch.setattr(BlockGame, "_make_world", lambda self, seed: _SlippingWorld(fault))
    env = blocks_v0.raw_env(scenario="literal-human", goals=["n5-3", "n5-7"], true_goal="n5-3")
    env.reset(seed=0)
    for _ in range(3):  # human, robot, human (its slip)
        env.step(0)
    robot_obs = env.observe("robot")
    if fault:
        assert all(env.truncations.values()) and "toppled" in env.infos["robot"]["fault"]
        assert not robot_obs["action_mask"].any()
        return
    assert env.agent_selection == "robot" and env.infos["robot"]["must_abstain"]
    assert np.flatnonzero(robot_obs["action_mask"]).tolist() == [env.game.abstain]
    assert robot_obs["history"][2].tolist() == [0, -1]  # the human's, not one placement
    assert RobotAgent.for_env(env)(robot_obs, env.infos["robot"]) == env.game.abstain
    env.step(env.game.abstain)
    assert env.agent_selection == "human" and len(env.game.episode.state) == 4


@pytest.mark.slow
@pytest.mark.parametrize("env_id", [ROBOT_ID, HUMAN_ID])
def test_gymnasium_check_env_physical(env_id: str) -> None:
    env = gymnasium.make(env_id, scenario="corrigibility", world="physical",
                         render_mode="rgb_array")
    check_env(env.unwrapped)
    env.close()
