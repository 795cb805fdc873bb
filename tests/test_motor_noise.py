"""sim.motor_noise: the human's release errors; zero noise places bit for bit as before."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim.errors import HandError
from sim.hand import Hand
from sim.motor_noise import MotorNoise
from sim.perception import LatticeFrame
from sim.world import World


@pytest.fixture(scope="module")
def world() -> World:
    return World.load()


def test_noise_values_are_checked() -> None:
    assert MotorNoise().is_zero
    assert not MotorNoise(position_mm=1.0).is_zero
    for bad in ({"position_mm": -1.0}, {"yaw_deg": math.nan}, {"sloppy_p": 1.5}):
        with pytest.raises(ValueError):
            MotorNoise(**bad)  # type: ignore[arg-type]


def test_draws_have_the_asked_spread() -> None:
    noise = MotorNoise(position_mm=4.0, yaw_deg=2.0, sloppy_p=0.25)
    rng = np.random.default_rng(3)
    draws = [noise.draw(rng) for _ in range(4000)]
    offsets = np.array([d.offset for d in draws])
    assert np.std(offsets[:, 0]) * 1e3 == pytest.approx(4.0, rel=0.05)
    assert np.std(offsets[:, 1]) * 1e3 == pytest.approx(4.0, rel=0.05)
    assert np.all(offsets[:, 2] == 0.0)
    assert np.degrees(np.std([d.yaw for d in draws])) == pytest.approx(2.0, rel=0.05)
    assert np.mean([d.sloppy for d in draws]) == pytest.approx(0.25, abs=0.03)
    assert all(d.drop == pytest.approx(0.01) for d in draws if d.sloppy)


def test_a_noisy_hand_needs_a_generator(world: World) -> None:
    with pytest.raises(HandError):
        Hand(world, noise=MotorNoise(position_mm=1.0))


def _place_three(world: World, hand: Hand) -> list[np.ndarray]:
    world.reset(11)
    frame = LatticeFrame.on_table(0.5, 0.02, 0.4)
    for cell in ((0, 0, 0), (1, 0, 0), (1, 0, 1)):
        hand.place_cell(frame, cell)
    return [world.block_pose(b)[0] for b in world.block_ids("human")[:3]]


@pytest.mark.slow
def test_zero_noise_places_bit_for_bit_as_before(world: World) -> None:
    plain = _place_three(world, Hand(world))
    zero = _place_three(world, Hand(world, noise=MotorNoise(), rng=np.random.default_rng(5)))
    assert all(np.array_equal(a, b) for a, b in zip(plain, zero, strict=True))


@pytest.mark.slow
def test_noisy_placements_land_where_aimed_and_never_fail(world: World) -> None:
    noise = MotorNoise(position_mm=4.0, yaw_deg=3.0)
    hand = Hand(world, noise=noise, rng=np.random.default_rng(7))
    world.reset(12)
    frame = LatticeFrame.on_table(0.5, -0.03, -0.2)
    target, _ = frame.cell_to_world((0, 0, 0))
    placement = hand.place_cell(frame, (0, 0, 0))
    assert placement.aimed_pos is not None
    aim_miss = float(np.linalg.norm(placement.aimed_pos - target))
    assert aim_miss > 1e-3  # the noise really moved the release
    assert np.linalg.norm(placement.pos - placement.aimed_pos) < 2e-3
    assert placement.position_error == pytest.approx(aim_miss, abs=2e-3)
