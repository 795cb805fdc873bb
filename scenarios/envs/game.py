"""The block-building assistance game as the environments play it: one episode, turn by turn.

The state is what the world's perception reports after every placement (exact in the
symbolic world), as in the turn loop (`scenarios.loop`): the human's action as the robot
sees it is the one-placement change between two perceived structures. The team reward of a
placement is the change of score(S; θ*) (SPEC §2, `ppbr.blocks.placement_reward`).

The common-knowledge belief b_t that our human models condition on is the belief of the
scenario's robot model, updated on the perceived human actions. Only the human's actions move
it (never the robot's), so it is well defined whoever plays the robot; when the scenario's
robot does play (the Human environment), it is that robot's own belief.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ppbr.blocks import (
    Action,
    Canonical,
    action_for_successor,
    actions,
    canonical,
    placement_reward,
)
from ppbr.policies import Robot, RobotDecision, make_robot
from scenarios.envs.config import EnvConfig
from scenarios.loop import FAULTS, TURNS_PER_BLOCK
from scenarios.worlds import SymbolicWorld, TurnWorld

AGENTS: tuple[str, ...] = ("human", "robot")
ACTOR_ID: dict[str, int] = {"human": 0, "robot": 1}
NOT_ONE_PLACEMENT = -1
"""History entry for a placement whose perceived change was not one placement."""
EMPTY = -1
"""History padding and observation filler for what has not happened."""
WORLD_SEEDS = 2**31
"""Physical world seeds drawn for unseeded resets lie in [0, WORLD_SEEDS)."""
SHADOW_SEED = 0x5AD0
"""The belief tracker's own random source: its belief never depends on a draw (only its
unused choice of action does), and it must not consume the players' draws."""


class _Fault(Exception):
    """Perception could not read the structure."""


CAUGHT: tuple[type[BaseException], ...] = (*FAULTS, _Fault)
"""A world failure the environments turn into a truncated episode (the loop's `fault`)."""


@dataclass(frozen=True)
class Outcome:
    """What one turn did."""

    reward: float
    done: bool  # the structure reached the goal size
    fault: str | None = None  # the world failed: the episode is truncated


@dataclass
class Episode:
    """One episode's bookkeeping."""

    true_goal: str
    state: Canonical = ()
    options: tuple[Action, ...] = ()  # actions(state), kept with the state (asked often)
    turn: str = "human"
    history: list[tuple[int, int]] = field(default_factory=list)
    labels: list[tuple[str, str | None]] = field(default_factory=list)
    """(actor, perceived label or None) per placement; ("robot", None) for an abstention."""
    state_before: Canonical = ()
    human_action: Action | None = None  # the perceived one, the robot's input
    must_abstain: bool = False  # the human's change was not one placement
    belief: dict[str, float] = field(default_factory=dict)
    decision: RobotDecision | None = None  # the scenario robot's response to the human
    turns: int = 0
    done: bool = False
    fault: str | None = None
    returns: float = 0.0


class BlockGame:
    """One world and one episode at a time, for the AEC and single-agent environments."""

    def __init__(self, config: EnvConfig) -> None:
        self.config = config
        self.n_actions = config.max_actions + 1  # the last index is the robot's abstention
        self.abstain = config.max_actions
        self.world: TurnWorld | None = None
        self.episode = Episode(true_goal=config.scenario.true_goal)
        self.robot_model: Robot | None = None
        self.robot_rng: Any = np.random.default_rng(SHADOW_SEED)
        """Where the scenario robot draws its (tie-break) choices: a private source when it
        only tracks the belief, the environment's own when it plays (the Human env)."""
        self._ended = True
        self._camera: Any = None
        self._camera_model: Any = None

    # ------------------------------------------------------------ episode

    def reset(self, rng: np.random.Generator, world_seed: int | None) -> None:
        """A new episode: the true goal (drawn from the prior if configured) and the world,
        whose seed (supply jitter, a random anchor) is `world_seed` or drawn from `rng`."""
        cfg = self.config
        truth = cfg.scenario.true_goal
        if cfg.sample_goal:
            truth = cfg.goals[int(rng.choice(len(cfg.goals), p=np.array(cfg.scenario.prior)))]
        self.close_world()
        if world_seed is None and cfg.world == "physical":  # an unseeded reset: a fresh scene
            world_seed = int(rng.integers(WORLD_SEEDS))
        self.world = self._make_world(world_seed)
        self.world.begin((), None, None)
        self._ended = False
        self.robot_model = self.make_robot(cfg.scenario.robot, truth)
        self.episode = Episode(true_goal=truth, options=actions(()),
                               belief=dict(self.robot_model.belief))
        self.robot_rng = np.random.default_rng(SHADOW_SEED)

    def make_robot(self, name: str, true_goal: str) -> Robot:
        """One of our robot models with the scenario's parameters and robot options."""
        s = self.config.scenario
        options = {**s.model(), **dict(s.robot_options)}
        if name == "oracle":
            options.setdefault("true_goal", true_goal)
        if isinstance(options.get("prefer"), list):
            options["prefer"] = tuple(options["prefer"])
        return make_robot(name, s.goals, s.prior_dict(), **options)

    def _make_world(self, seed: int | None) -> TurnWorld:
        if self.config.world == "symbolic":
            return SymbolicWorld()
        from scenarios.episode import physical_world

        scenario = self.config.scenario
        if seed is not None:
            scenario = scenario.with_overrides(seed=seed)
        world: TurnWorld = physical_world(scenario)
        return world

    def end_world(self) -> None:
        """Tell the world the episode is over (once); it stays, for rendering, until reset."""
        if self.world is not None and not self._ended:
            self._ended = True
            self.world.end()

    def close_world(self) -> None:
        self.end_world()
        self.world = None

    # ------------------------------------------------------------ queries

    def legal(self, agent: str) -> tuple[Action, ...]:
        """The quotient actions `agent` may take now, in `actions(state)` order."""
        ep = self.episode
        if ep.done or ep.fault or agent != ep.turn:
            return ()
        if agent == "robot" and ep.must_abstain:
            return ()
        return ep.options

    def mask(self, agent: str) -> np.ndarray:
        """1 for each index `agent` may play now (the robot may always abstain on its turn)."""
        mask = np.zeros(self.n_actions, dtype=np.int8)
        mask[: len(self.legal(agent))] = 1
        ep = self.episode
        if agent == "robot" and ep.turn == "robot" and not (ep.done or ep.fault):
            mask[self.abstain] = 1
        return mask

    def occupancy(self) -> np.ndarray:
        """The canonical form's cells in a size³ box (a canonical form of n cells fits in n³:
        min x = min y = 0, z from the table, each extent at most n − 1)."""
        n = self.config.size
        grid = np.zeros((n, n, n), dtype=np.int8)
        for x, y, z in self.episode.state:
            grid[x, y, z] = 1
        return grid

    def history_array(self) -> np.ndarray:
        """(actor id, action index at its state) per placement, padded with -1."""
        rows = np.full((self.config.size, 2), EMPTY, dtype=np.int16)
        for i, row in enumerate(self.episode.history[: self.config.size]):
            rows[i] = row
        return rows

    def observation(self, agent: str) -> dict[str, np.ndarray]:
        obs = {
            "observation": self.occupancy(),
            "history": self.history_array(),
            "action_mask": self.mask(agent),
        }
        if agent == "human":
            goal = np.zeros(len(self.config.goals), dtype=np.int8)
            goal[self.config.goals.index(self.episode.true_goal)] = 1
            obs["goal"] = goal
        return obs

    def info(self, agent: str) -> dict[str, Any]:
        """What an adapter of our models needs; the robot's never names the true goal."""
        ep = self.episode
        info: dict[str, Any] = {
            "state": ep.state,
            "labels": tuple(a.label for a in self.legal(agent)),
            "placements": tuple(ep.labels),
        }
        if agent == "robot":
            info["state_before"] = ep.state_before
            info["human_action"] = ep.human_action.label if ep.human_action else None
            info["must_abstain"] = ep.must_abstain
        else:
            info["goal"] = ep.true_goal
            info["belief"] = dict(ep.belief)
        if ep.done:
            info["success"] = ep.state == self.config.forms[self.config.goals.index(
                ep.true_goal)]
        if ep.fault:
            info["fault"] = ep.fault
        return info

    # ------------------------------------------------------------ turns

    def play(self, agent: str, index: int) -> Outcome:
        """`agent` plays action `index` (ValueError if it is not legal now)."""
        ep = self.episode
        if ep.done or ep.fault:
            raise ValueError("the episode is over: reset the environment")
        if agent != ep.turn:
            raise ValueError(f"it is the {ep.turn}'s turn, not the {agent}'s")
        index = int(index)
        if not 0 <= index < self.n_actions or not self.mask(agent)[index]:
            legal = [i for i, m in enumerate(self.mask(agent)) if m]
            raise ValueError(f"action {index} is not legal for the {agent} now; legal: {legal}")
        ep.turns += 1
        if index == self.abstain:
            ep.labels.append(("robot", None))
            ep.turn = "human"
            return self._after(0.0)
        action = self.legal(agent)[index]
        before, before_options = ep.state, ep.options
        try:
            assert self.world is not None
            plan = self.world.plan(agent, action, before)
            self.world.execute(plan)
            seen = self.world.perceive()
            if not seen.ok:
                raise _Fault("perception faults: "
                             + ", ".join(f"{b}: {f}" for b, f in sorted(seen.faults)))
        except CAUGHT as exc:
            ep.fault = f"{type(exc).__name__}: {exc}"
            self.end_world()
            return Outcome(0.0, False, ep.fault)
        assert seen.state is not None
        after = canonical(seen.state)
        perceived = action_for_successor(before, after)
        goal = self.config.forms[self.config.goals.index(ep.true_goal)]
        reward = float(placement_reward(before, after, goal))
        ep.state, ep.options = after, actions(after)
        index_seen = NOT_ONE_PLACEMENT
        if perceived is not None:
            index_seen = [a.successor for a in before_options].index(perceived.successor)
        ep.history.append((ACTOR_ID[agent], index_seen))
        ep.labels.append((agent, perceived.label if perceived else None))
        ep.done = len(after) >= self.config.size
        if agent == "human":
            ep.turn = "robot"
            ep.state_before, ep.human_action = before, perceived
            ep.must_abstain = perceived is None
            ep.decision = None
            if perceived is not None and not ep.done and self.robot_model is not None:
                ep.decision = self.robot_model.respond(before, perceived, self.robot_rng)
                ep.belief = dict(ep.decision.belief)
        else:
            ep.turn = "human"
        return self._after(reward)

    def _after(self, reward: float) -> Outcome:
        ep = self.episode
        ep.returns += reward
        if not ep.done and ep.turns >= 2 * TURNS_PER_BLOCK * self.config.size:
            ep.fault = (f"NoProgress: {ep.turns} turns and the structure has {len(ep.state)} "
                        f"of {self.config.size} blocks")
        if ep.done or ep.fault:
            self.end_world()
        return Outcome(reward, ep.done, ep.fault)

    def render_rgb(self) -> np.ndarray:
        """The physical scene through the video camera, or a drawing of the cells."""
        from scenarios.envs.render import draw_cells

        physics = getattr(self.world, "physics", None)
        if self.config.world == "physical" and physics is not None:
            from scenarios.video import Camera

            if self._camera is None or self._camera_model is not physics.model:
                if self._camera is not None:
                    self._camera.close()
                self._camera, self._camera_model = Camera(physics.model), physics.model
            return self._camera.render(physics.data)
        return draw_cells(self.episode.state, self.config.size)

    def close(self) -> None:
        if self._camera is not None:
            self._camera.close()
            self._camera = self._camera_model = None
        self.close_world()
