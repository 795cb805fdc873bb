"""Physical episodes against the symbolic world: same actions, states and beliefs per step."""

from __future__ import annotations

import json
from collections import defaultdict
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import rerun as rr

from scenarios import episode, scenario, symbolic
from scenarios.records import EpisodeResult
from scenarios.scenario import Scenario
from tests.recorded_poses import pose_chunks, rows_per_body


def _symbolic(s: Scenario) -> EpisodeResult:
    return symbolic.run_episode(
        s.goals, s.true_goal, s.prior_dict(), s.human, s.robot, seed=s.seed,
        human_options=dict(s.human_options), robot_options=dict(s.robot_options), **s.model(),
    )


def _sequence(result: EpisodeResult) -> list[tuple]:
    """(actor, perceived action, R1, R3, decision) per step, the robot's input and output."""
    return [(st.actor, st.action, st.r1_posterior, st.r3_posterior, st.decision)
            for st in result.steps]


def _assert_agrees(physical: EpisodeResult, sym: EpisodeResult) -> None:
    assert physical.world == "physical" and sym.world == "symbolic"
    assert len(physical.steps) == len(sym.steps) > 0
    for p, q in zip(physical.steps, sym.steps, strict=True):
        assert (p.actor, p.action, p.intended_action, p.decision) == (
            q.actor, q.action, q.intended_action, q.decision), f"step {q.step}"
        assert p.state_after == q.state_after, f"step {q.step}"
        for mine, theirs in ((p.r1_posterior, q.r1_posterior),
                             (p.r3_posterior, q.r3_posterior), (p.belief, q.belief)):
            assert (mine is None) == (theirs is None)
            if theirs is not None:
                assert mine.keys() == theirs.keys()
                for goal in theirs:
                    assert mine[goal] == pytest.approx(theirs[goal], abs=1e-12)
        assert p.off_model == q.off_model
    assert physical.final_state == sym.final_state
    assert physical.built_goal == sym.built_goal
    assert physical.success == sym.success


@pytest.mark.slow
@pytest.mark.parametrize(("robot", "built"), [("ioc", "L"), ("ppbr", "T")])
def test_corrigibility_in_physics(robot: str, built: str) -> None:
    s = scenario.load("corrigibility").with_overrides(robot=robot)
    result = episode.run_episode(s)
    assert result.status == "ok", result.error
    assert result.robot_placer == "planner"
    assert result.mujoco_warnings == {}
    assert result.built_goal == built
    assert result.success == (built == "T")
    # the paper's path: the robot's first block goes up (PartialUp), the human then signals
    assert [st.action for st in result.steps][:3] == ["place", "up", "side"]
    ioc_ceiling = 2 * 0.2 / (1 + 0.2)  # Lemma 2 at PartialUp
    assert result.steps[3].r1_posterior["T"] == pytest.approx(ioc_ceiling, abs=1e-12)
    assert result.steps[3].r3_posterior["T"] == pytest.approx(1.0, abs=1e-12)
    for step in result.steps:
        if step.placement_error_mm is not None:
            assert step.placement_error_mm < 0.2 * 50.0  # within the perception tolerance


@pytest.mark.slow
@pytest.mark.parametrize("name", ["corrigibility", "literal-human", "four-goals"])
@pytest.mark.parametrize("robot", ["ioc", "ppbr"])
def test_same_loop_same_sequence_in_both_worlds(name: str, robot: str) -> None:
    s = scenario.load(name).with_overrides(robot=robot)
    physical, sym = episode.run_episode(s), _symbolic(s)
    assert physical.status == sym.status == "ok", physical.error
    assert _sequence(physical) == _sequence(sym)
    _assert_agrees(physical, sym)
    assert all(st.placement_error_mm is not None and st.placement_error_mm < 2.0
               for st in physical.steps), [st.placement_error_mm for st in physical.steps]


@pytest.mark.slow
def test_a_human_block_perceived_as_another_action_is_answered_as_perceived(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    # The pedagogic human means `side` at PartialUp; its hand puts the block on top instead.
    from ppbr.blocks import action_by_label
    from scenarios.worlds.physical import PhysicalWorld

    real_plan = PhysicalWorld.plan

    def plan(self, actor, action, state):
        if actor == "human" and action.label == "side":
            slipped = real_plan(self, actor, action_by_label(state, "up"), state)
            return replace(slipped, action=action)
        return real_plan(self, actor, action, state)

    monkeypatch.setattr(PhysicalWorld, "plan", plan)
    s = scenario.load("corrigibility").with_overrides(robot="ppbr")
    result = episode.run_episode(s)
    signal, reply = result.steps[2], result.steps[3]
    assert (signal.intended_action, signal.action, signal.decision) == ("side", "up", "place")
    assert reply.r3_posterior == pytest.approx({"T": 0.0, "L": 1.0})
    assert result.built_goal == "L" and not result.success
    assert not result.perceived_matches_intended


@pytest.mark.slow
def test_off_model_human_action_makes_the_robot_abstain() -> None:
    s = replace(
        scenario.load("corrigibility").with_overrides(robot="ioc", human="scripted", seed=2),
        human_options={"script": ["place", "side@corner", "side@inline-h1"]},
        robot_options={},  # a drawn first block: seed 2 puts it beside the anchor
    )
    result = episode.run_episode(s)
    assert result.status == "ok", result.error
    abstained = [st for st in result.steps if st.decision == "abstain"]
    assert len(abstained) == 1 and abstained[0].off_model
    assert "off-model" in abstained[0].reason
    _assert_agrees(result, _symbolic(s))


def _failing_place_block(exc: Exception):
    def place_block(self, world, block_id, target_pos, target_yaw):
        raise exc

    return place_block


def _off_lattice_place_block(self, world, block_id, target_pos, target_yaw):
    """Puts the robot's block 1.5 cm off its cell: perception must report it."""
    world.set_block_pose(block_id, np.asarray(target_pos) + [0.015, 0.0, 0.0])
    world.settle(1.0)


def _chunks(path: Path) -> dict[str, int]:
    rows: dict[str, int] = defaultdict(int)
    for chunk in rr.chunk.RrdReader(path).stream():
        if not chunk.is_static:
            rows[chunk.entity_path] += chunk.num_rows
    return rows


def test_planner_failure_leaves_readable_records(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from planner.errors import GraspLost
    from planner.pick_place import PickPlace

    monkeypatch.setattr(PickPlace, "place_block", _failing_place_block(GraspLost("slip")))
    s = scenario.load("corrigibility").with_overrides(robot="ppbr")
    result = episode.run_episode(s, rrd_path=tmp_path / "ppbr.rrd")
    assert result.status == "fault" and not result.success
    assert result.error == {"where": "step 1 (robot)", "type": "GraspLost", "message": "slip"}
    last = result.steps[-1]
    assert (last.actor, last.action, last.intended_action, last.decision) == (
        "robot", None, "up", "fault")
    assert "GraspLost" in last.reason
    json.dumps(result.to_json(), allow_nan=False)  # strict JSON (inf written as "inf")
    rows = _chunks(tmp_path / "ppbr.rrd")
    # the beliefs: the prior, the one decision, held at the end
    assert rows["/log"] >= 3 and rows["/belief/r3/T"] == 3
    poses = rows_per_body(pose_chunks(tmp_path / "ppbr.rrd"))
    assert poses["cube_h0"] > 50  # the placement was recorded (60 Hz, moving)


def test_perception_fault_is_reported_by_block(monkeypatch: pytest.MonkeyPatch) -> None:
    from planner.pick_place import PickPlace

    monkeypatch.setattr(PickPlace, "place_block", _off_lattice_place_block)
    s = scenario.load("corrigibility").with_overrides(robot="ioc")
    result = episode.run_episode(s)
    assert result.status == "fault"
    assert result.error is not None and result.error["type"] == "PerceptionFault"
    assert result.faults == ({"step": 1, "block": "cube_r0", "fault": "off-lattice"},)


def test_physical_sweep_counts_faults_apart_and_compares_twins() -> None:
    from scenarios.sweeps import physical as ps
    from scenarios.sweeps.cells import cells

    cell_list = cells([("T", "L")], [0.2], ["h2"], ["ioc"], 3, seed=0, true_goals=["T"])

    def outcome(k: int, status: str, built: str | None, twin: str) -> ps.EpisodeOutcome:
        fault = None if status == "ok" else "GraspLost"
        return ps.EpisodeOutcome(0, k, status, built, built == "T", twin, twin == "T", fault,
                                 None if fault is None else f"{fault} at step 1 (robot): x",
                                 True, 1.0, 30.0)

    rows = ps.rows(cell_list, [outcome(0, "ok", "L", "L"), outcome(1, "ok", "T", "L"),
                                outcome(2, "fault", None, "T")])
    assert rows == [{
        "goals": ["T", "L"], "true_goal": "T", "prior": 0.2, "human": "h2", "robot": "ioc",
        "episodes": 3, "completed": 2, "faults": 1, "success_rate": 0.5,
        "symbolic_success_rate": pytest.approx(1 / 3), "agree": 1, "disagree": 1,
    }]
    seeds = {ps.world_seed((0, 1, k)) for k in range(50)}
    assert len(seeds) == 50 and all(0 <= x < 2**32 for x in seeds)


@pytest.mark.slow
def test_run_command_writes_rrd_and_json(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    from scenarios.cli import main

    code = main(["run", "corrigibility", "--robot", "ioc", "--out", str(tmp_path)])
    assert code == 0
    record = json.loads((tmp_path / "ioc.json").read_text())
    assert {"steps", "built_goal", "success"} <= record.keys()
    assert record["built_goal"] == "L" and record["success"] is False
    assert [s["actor"] for s in record["steps"]] == ["human", "robot", "human", "robot"]
    assert (tmp_path / "ioc.rrd").stat().st_size > 100_000
    out = capsys.readouterr()
    assert "up@end-z2" in out.out and "L (failure)" in out.out
    assert "4/4 blocks" in out.err  # the progress bar


@pytest.mark.slow
def test_run_plays_both_robots_in_parallel_workers(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    from scenarios.cli import main

    argv = ["run", "corrigibility", "--no-record", "--workers", "2", "--out", str(tmp_path)]
    assert main(argv) == 0
    built = {r: json.loads((tmp_path / f"{r}.json").read_text())["built_goal"] for r in ("ioc",
             "ppbr")}
    assert built == {"ioc": "L", "ppbr": "T"}
    assert not list(tmp_path.glob("*.rrd"))
    out = capsys.readouterr().out
    assert "L (failure)" in out and "T (success)" in out


def test_run_command_names_bad_values(capsys: pytest.CaptureFixture) -> None:
    from scenarios.cli import main

    assert main(["run", "no-such-scenario"]) == 2
    assert "no-such-scenario" in capsys.readouterr().err
    assert main(["run", "corrigibility", "--robot", "r2d2"]) == 2
    assert "r2d2" in capsys.readouterr().err
    assert main(["run", "corrigibility", "--prior", "1.5"]) == 2
    assert "1.5" in capsys.readouterr().err
    assert main(["run", "corrigibility", "--workers", "0"]) == 2
    assert "--workers" in capsys.readouterr().err


@pytest.mark.slow
def test_physical_sweep_through_the_cli(capsys: pytest.CaptureFixture) -> None:
    from scenarios.cli import main

    argv = ["sweep", "--physical", "--priors", "0.2", "--humans", "h2", "--robots", "ppbr",
            "--true-goals", "T", "--episodes", "1", "--json"]
    assert main(argv) == 0
    result = json.loads(capsys.readouterr().out)
    (row,) = result["rows"]
    assert (row["robot"], row["true_goal"], row["episodes"]) == ("ppbr", "T", 1)
    assert (row["completed"], row["faults"], row["success_rate"]) == (1, 0, 1.0)
    assert result["agreement"] == {"compared": 1, "agree": 1}
    assert main([*argv[:-1], "--state", "up"]) == 2  # physics starts from the empty table


@pytest.mark.slow
def test_a_physical_sweep_whose_every_episode_faults_says_so(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    # The square O-flat's last block has neighbours along both horizontal axes: the jaws
    # cannot place it, whichever robot and anchor (the flat-suction scenario needs the cup).
    from scenarios.cli import main

    argv = ["sweep", "--physical", "--goals", "O-flat,T-flat,L-flat", "--true-goals", "O-flat",
            "--priors", "0.2", "--robots", "ioc,ppbr", "--workers", "1", "--json",
            "--out", str(tmp_path / "sweep")]
    assert main(argv) == 1
    captured = capsys.readouterr()
    result = json.loads(captured.out)
    assert result["faults"] == {"UnreachableTarget": 2}
    assert result["agreement"] == {"compared": 0, "agree": 0}
    assert [row["faults"] for row in result["rows"]] == [1, 1]
    assert "every one of the 2 physical episodes faulted" in captured.err


@pytest.mark.slow
def test_off_lattice_human_block_makes_the_robot_abstain(monkeypatch: pytest.MonkeyPatch) -> None:
    from sim.hand import Hand

    real_place = Hand.place
    calls = []

    def place(self: Hand, block_id: str, target_pos: np.ndarray, target_yaw: float):
        calls.append(block_id)
        if len(calls) == 1:
            return real_place(self, block_id, target_pos, target_yaw)
        self.world.set_block_pose(block_id, np.asarray(target_pos) + [0.0, 0.015, 0.0])
        self.world.settle(1.0)
        return None

    monkeypatch.setattr(Hand, "place", place)
    s = scenario.load("corrigibility").with_overrides(robot="ppbr")
    result = episode.run_episode(s)
    assert result.status == "fault"
    assert [(st.actor, st.decision) for st in result.steps] == [
        ("human", "place"), ("robot", "place"), ("human", "fault"), ("robot", "abstain"),
    ]
    assert "off-lattice" in result.steps[-1].reason
    assert result.faults == ({"step": 2, "block": "cube_h1", "fault": "off-lattice"},)
