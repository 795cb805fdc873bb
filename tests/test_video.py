"""A short offscreen render to H.264 MP4, read back: size, rate, frame count, overlay."""

from __future__ import annotations

import os
from pathlib import Path

import imageio.v2 as imageio
import mujoco
import numpy as np
import pytest

from scenarios import video

TINY = """
<mujoco>
  <worldbody>
    <light pos="0 0 2"/>
    <geom name="floor" type="plane" size="1 1 0.1" rgba="0.6 0.6 0.6 1"/>
    <camera name="cam" pos="0.8 -0.8 0.6" xyaxes="1 1 0 -0.3 0.3 0.9"/>
    <body name="box" pos="0 0 0.3"><freejoint/>
      <geom type="box" size="0.05 0.05 0.05" rgba="0.9 0.1 0.1 1"/></body>
  </worldbody>
</mujoco>
"""


def test_short_render_is_h264_640x480_30fps(tmp_path: Path) -> None:
    model = mujoco.MjModel.from_xml_string(TINY)
    data = mujoco.MjData(model)
    path = tmp_path / "short.mp4"
    with video.VideoWriter(path, model, camera="cam") as writer:
        writer.overlay = video.Overlay("PPBR", {"T": 0.25, "L": 0.75}, "T", ["robot: up"])
        while data.time < 0.5:
            mujoco.mj_step(model, data)
            writer.maybe_capture(data)
    assert writer.frames == 15  # 0.5 s of simulated time at 30 fps
    reader = imageio.get_reader(path)
    meta = reader.get_meta_data()
    assert meta["codec"] == "h264"
    assert meta["fps"] == pytest.approx(30.0)
    assert tuple(meta["size"]) == (640, 480)
    frames = [np.asarray(f) for f in reader]
    assert len(frames) == 15
    first, last = frames[0], frames[-1]
    assert first.shape == (480, 640, 3)
    # the box falls: the picture changes below the overlay panel
    assert np.abs(first[200:].astype(int) - last[200:].astype(int)).mean() > 1.0
    # the true goal's belief bar is green, 0.25 of the bar's width
    assert _bar_width(first, _green) == pytest.approx(0.25 * video.BAR_WIDTH, abs=3)


def _orange(img: np.ndarray) -> np.ndarray:
    return (img[..., 0] > 180) & (img[..., 1] > 100) & (img[..., 1] < 170) & (img[..., 2] < 100)


def _green(img: np.ndarray) -> np.ndarray:
    return (img[..., 1] > 160) & (img[..., 0] < 130) & (img[..., 2] < 130)


def _bar_width(img: np.ndarray, colour) -> int:
    """The longest run of a bar colour in any row: the bar's filled width in pixels."""
    return int(colour(img.astype(int)).sum(axis=1).max())


def test_overlay_draws_bars_proportional_to_belief() -> None:
    blank = np.full((480, 640, 3), 255, dtype=np.uint8)
    for p in (0.1, 0.5, 0.9):
        framed = video.draw_overlay(blank, video.Overlay("x", {"T": p, "L": 1 - p}))
        rows = _orange(framed.astype(int)).sum(axis=1)
        filled = rows[rows > 0]
        assert filled.max() == pytest.approx(video.BAR_WIDTH * max(p, 1 - p), abs=2)
        assert filled.min() == pytest.approx(video.BAR_WIDTH * min(p, 1 - p), abs=2)


def test_missing_camera_is_a_clear_error() -> None:
    model = mujoco.MjModel.from_xml_string(TINY)
    with pytest.raises(video.VideoError, match="no camera named 'front34'"):
        video.Camera(model, "front34")


def test_scene_cameras_render_the_table(tmp_path: Path) -> None:
    from sim.world import World

    world = World.load()
    for name in ("front34", "top"):
        camera = video.Camera(world.model, name)
        frame = camera.render(world.data)
        camera.close()
        assert frame.shape == (480, 640, 3)
        assert frame.std() > 10  # a scene, not a blank buffer
    with video.VideoWriter(tmp_path / "scene.mp4", world.model) as writer:
        start = world.time
        while world.time < start + 0.2:
            world.step(1)
            writer.maybe_capture(world.data)
    assert writer.frames == 6
    assert (tmp_path / "scene.mp4").stat().st_size > 1000


def test_projection_and_panel_corner_keep_the_build_area_clear() -> None:
    from sim.world import World

    world = World.load()
    model, data = world.model, world.data
    cam = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, "front34")
    ahead = data.cam_xpos[cam] - 1.0 * np.asarray(data.cam_xmat[cam]).reshape(3, 3)[:, 2]
    centre = video.project(model, data, "front34", ahead[None, :], 640, 480)[0]
    assert centre == pytest.approx([320.0, 240.0], abs=1e-6)  # the optical axis
    pixels = np.array([[600.0, 450.0], [620.0, 400.0]])  # something in the bottom right
    assert video.clear_corner(pixels) == "bottom-left"
    assert video.clear_corner(np.empty((0, 2))) == "bottom-right"


def _solid_video(path: Path, colours: list[tuple[int, int, int]]) -> None:
    import imageio_ffmpeg

    writer = imageio_ffmpeg.write_frames(str(path), (video.WIDTH, video.HEIGHT), fps=video.FPS,
                                         codec="libx264", quality=7, macro_block_size=16)
    writer.send(None)
    for colour in colours:
        writer.send(np.full((video.HEIGHT, video.WIDTH, 3), colour, dtype=np.uint8).tobytes())
    writer.close()


def test_side_by_side_is_in_step_and_holds_the_shorter(tmp_path: Path) -> None:
    from scenarios import side_by_side

    red, green, blue = (200, 30, 30), (30, 200, 30), (30, 30, 200)
    _solid_video(tmp_path / "a.mp4", [red] * 10 + [green] * 10)  # 20 frames
    _solid_video(tmp_path / "b.mp4", [blue] * 8)  # 8 frames: held for the other 12
    videos = [("IOC (R1)", tmp_path / "a.mp4"), ("PPBR (R3)", tmp_path / "b.mp4")]
    out = side_by_side.compose(videos, tmp_path / "both.mp4")
    reader = imageio.get_reader(out)
    label = side_by_side.LABEL_HEIGHT
    assert tuple(reader.get_meta_data()["size"]) == (2 * video.WIDTH, video.HEIGHT + label)
    frames = [np.asarray(f).astype(int) for f in reader]
    assert len(frames) == 20
    below = label + 10  # under the label strip

    def colour(frame: np.ndarray, half: int) -> np.ndarray:
        return frame[below:, half * video.WIDTH : (half + 1) * video.WIDTH].mean(axis=(0, 1))

    assert colour(frames[3], 0) == pytest.approx(red, abs=12)
    assert colour(frames[15], 0) == pytest.approx(green, abs=12)  # in step with its input
    assert colour(frames[3], 1) == pytest.approx(blue, abs=12)
    assert colour(frames[19], 1) == pytest.approx(blue, abs=12)  # the last frame, held
    strip = frames[5][:label, 200:440]  # the label: white text on a dark strip
    assert strip.max() > 200 and strip.mean() < 100
    assert not list(tmp_path.glob("*.partial.mp4"))


def test_side_by_side_refuses_one_video(tmp_path: Path) -> None:
    from scenarios import side_by_side

    with pytest.raises(side_by_side.SideBySideError, match="at least two"):
        side_by_side.compose([("x", tmp_path / "a.mp4")], tmp_path / "out.mp4")


def test_a_still_scene_is_rendered_once_and_reused(tmp_path: Path) -> None:
    from sim.world import World

    world = World.load()
    with video.VideoWriter(tmp_path / "still.mp4", world.model) as writer:
        writer.maybe_capture(world.data)
        for _ in range(5):  # time passes, nothing moves: the frames are reused
            world.data.time += 1.0 / video.FPS
            writer.maybe_capture(world.data)
        world.data.time += 1.0 / video.FPS
        world.data.xpos[1] += 0.01  # something moved: rendered again
        writer.maybe_capture(world.data)
        world.data.time += 3.0 / video.FPS  # three frames due at once
        writer.maybe_capture(world.data)
    assert (writer.frames, writer.rendered) == (10, 2)
    assert sum(1 for _ in imageio.get_reader(tmp_path / "still.mp4")) == 10


def test_the_still_tolerances_bound_every_point_s_motion() -> None:
    """Poses within the tolerances of the last render move no point of a moving body more
    than STILL_TOL_M: half of it from the position, half from the rotation."""
    from sim.world import World

    model = World.load().model
    reach = video.body_reach(model)
    assert 0.2 < reach < 0.6  # an arm link, not the table's legs (static) or the floor
    pos_tol, quat_tol = video.still_tolerances(model)
    assert np.sqrt(3.0) * pos_tol == pytest.approx(video.STILL_TOL_M / 2)
    rng = np.random.default_rng(0)
    point = np.array([reach, 0.0, 0.0])
    checked = 0
    for _ in range(2000):
        q0 = rng.normal(size=4)
        q0 /= np.linalg.norm(q0)
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        angle = rng.uniform(0.0, 12.0 * quat_tol)
        delta = np.concatenate([[np.cos(angle / 2)], np.sin(angle / 2) * axis])
        q1 = np.empty(4)
        mujoco.mju_mulQuat(q1, q0, delta)
        if np.abs(q1 - q0).max() > quat_tol:
            continue  # outside the tolerance: rendered again
        checked += 1
        before, after = np.empty(3), np.empty(3)
        mujoco.mju_rotVecQuat(before, point, q0)
        mujoco.mju_rotVecQuat(after, point, q1)
        assert np.linalg.norm(after - before) <= video.STILL_TOL_M / 2
    assert checked > 100


def test_a_sub_pixel_move_reuses_the_render_and_a_larger_one_does_not(tmp_path: Path) -> None:
    from sim.world import World

    world = World.load()
    pos_tol, _ = video.still_tolerances(world.model)
    link = world.model.body("link5").id
    with video.VideoWriter(tmp_path / "tiny.mp4", world.model) as writer:
        writer.maybe_capture(world.data)
        world.data.time += 1.0 / video.FPS
        world.data.xpos[link] += 0.9 * pos_tol  # a fraction of a pixel: reused
        writer.maybe_capture(world.data)
        world.data.time += 1.0 / video.FPS
        world.data.xpos[link] += 0.2 * pos_tol  # beyond the tolerance since the render
        writer.maybe_capture(world.data)
    assert (writer.frames, writer.rendered) == (3, 2)


RENDER_THREADS_PROBE = """
import os, sys
os.environ["MUJOCO_GL"] = "egl"
os.environ.update(dict(arg.split("=", 1) for arg in sys.argv[1:]))
import mujoco
from scenarios.video import Camera
model = mujoco.MjModel.from_xml_string(sys.stdin.read())
Camera(model, "cam", 64, 48).render(mujoco.MjData(model))
names = [open(f"/proc/self/task/{t}/comm").read() for t in os.listdir("/proc/self/task")]
print(sum(name.startswith("llvmpipe") for name in names))
"""


def _llvmpipe_threads(environment: dict[str, str]) -> int:
    import subprocess
    import sys

    env = {k: v for k, v in os.environ.items() if k != video.LLVMPIPE_THREADS}
    done = subprocess.run(
        [sys.executable, "-c", RENDER_THREADS_PROBE, *(f"{k}={v}" for k, v in environment.items())],
        input=TINY, capture_output=True, text=True, env=env, check=True, timeout=120)
    return int(done.stdout.split()[-1])


@pytest.mark.skipif(not Path("/proc/self/task").is_dir(), reason="counts threads in /proc")
def test_a_process_with_a_core_or_less_renders_on_its_own_thread() -> None:
    assert video.render_environment(2.0) == {}
    sharing = video.render_environment(1.0)
    assert sharing == video.render_environment(0.5) != {}
    # the renderer's own rasterizing threads, with the machine to itself and without
    assert _llvmpipe_threads({}) >= 1
    assert _llvmpipe_threads(sharing) == 0


def test_a_worker_sets_the_render_environment_unless_the_user_did(
        monkeypatch: pytest.MonkeyPatch) -> None:
    from scenarios.commands import run

    seen: list[str | None] = []
    monkeypatch.setattr(run, "play", lambda job: seen.append(os.environ.get("RENDER_PROBE")))
    monkeypatch.setattr(run, "_die_with_parent", lambda parent: None)
    monkeypatch.setattr(run.signal, "signal", lambda signum, handler: None)
    monkeypatch.delenv("RENDER_PROBE", raising=False)
    run._worker_main(None, os.getpid(), {"RENDER_PROBE": "0"})  # type: ignore[arg-type]
    monkeypatch.setenv("RENDER_PROBE", "3")
    run._worker_main(None, os.getpid(), {"RENDER_PROBE": "0"})  # type: ignore[arg-type]
    assert seen == ["0", "3"]


def test_workers_that_share_the_cores_get_the_render_environment(
        monkeypatch: pytest.MonkeyPatch) -> None:
    from scenarios.commands import run

    started: list[tuple[object, ...]] = []

    class FakeProcess:  # starts nothing: records what a worker would be given
        def __init__(self, target: object, args: tuple[object, ...], name: str) -> None:
            self.args, self.sentinel, self.pid = args, None, None

        def start(self) -> None:
            started.append(self.args)

        def is_alive(self) -> bool:
            return False

        def join(self, timeout: float | None = None) -> None:
            pass

    class Context:
        Process = FakeProcess

    class Job:
        class scenario:  # stands in for a Scenario
            robot = "ppbr"

    monkeypatch.setattr(run.multiprocessing, "get_context", lambda method: Context())
    monkeypatch.setattr(run.multiprocessing.connection, "wait", lambda *a, **k: [])
    monkeypatch.setattr(run.os, "cpu_count", lambda: 2)
    run._play_in_workers([Job(), Job()], 2)  # type: ignore[list-item]
    run._play_in_workers([Job(), Job()], 1)  # type: ignore[list-item]
    assert [args[2] for args in started] == [video.render_environment(1.0)] * 2 + [{}] * 2
