"""Offscreen (EGL) rendering and H.264 MP4 video of an episode, with the robot's belief.

``MUJOCO_GL`` must be set before mujoco is first imported; this module sets ``egl`` as a
default if nothing chose a backend yet. Frames are 640×480 at 30 fps of simulated time; each
frame carries a panel with the robot's belief over the goals and the last actions.
"""

from __future__ import annotations

import math
import os
import queue
import threading
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from types import TracebackType
from typing import Any

import numpy as np

WIDTH, HEIGHT, FPS = 640, 480, 30
PANEL_WIDTH, BAR_WIDTH = 300, 160
PANEL_HEIGHT_MAX = 160
VIDEO_MULTISAMPLES = 0
"""Multisample anti-aliasing of the video's renderer. Off: on Mesa's llvmpipe (the CPU
renderer these machines use) resolving a 4-sample buffer made a 640×480 frame cost about 6x
a plain one (89 ms against 13 ms, measured); edges are a little more jagged."""
LLVMPIPE_THREADS = "LP_NUM_THREADS"
"""Mesa's llvmpipe (the CPU renderer) rasterizes on this many threads of its own, one per CPU
by default; "0" rasterizes on the thread that renders. Read when the first GL context of a
process is made."""


def render_environment(cores_each: float) -> dict[str, str]:
    """What a process that films an episode should add to its environment, given the cores it
    has to itself (several processes sharing the machine): with one core or less, llvmpipe
    rasterizes on the rendering thread, since its own threads could only take turns with the
    other processes' work. `run corrigibility --video` (two workers on two cores), 12
    alternations on a noisy machine: without them the run was faster in 9, by 2.2 s in the
    median (runs of 23-60 s), with the same frames bit for bit. One episode with both cores
    to itself is faster with them: 13.0-14.7 s against 15.3-15.5 s a filmed episode."""
    return {LLVMPIPE_THREADS: "0"} if cores_each <= 1 else {}


class VideoError(RuntimeError):
    """The video could not be rendered or written."""


@dataclass(frozen=True)
class Overlay:
    """What the frame says besides the scene."""

    title: str = ""
    belief: Mapping[str, float] = field(default_factory=dict)
    true_goal: str | None = None
    actions: Sequence[str] = ()
    status: str = ""


class Camera:
    """An offscreen renderer for one named camera (or the free camera)."""

    def __init__(
        self,
        model: Any,
        camera: str | None = "front34",
        width: int = WIDTH,
        height: int = HEIGHT,
        shadows: bool = False,
        multisamples: int | None = None,
    ) -> None:
        """`multisamples`: the offscreen buffer's MSAA samples (None: the model's setting)."""
        import mujoco

        self._mujoco = mujoco
        if camera is not None and mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera) < 0:
            raise VideoError(f"the model has no camera named {camera!r}")
        if width > model.vis.global_.offwidth or height > model.vis.global_.offheight:
            raise VideoError(
                f"{width}x{height} exceeds the model's offscreen buffer "
                f"{model.vis.global_.offwidth}x{model.vis.global_.offheight}"
            )
        quality = model.vis.quality
        saved = quality.offsamples
        if multisamples is not None:  # read once, when the GL context is made
            quality.offsamples = multisamples
        try:
            self._renderer = mujoco.Renderer(model, height=height, width=width)
        except Exception as exc:
            raise VideoError(
                f"offscreen rendering failed (MUJOCO_GL={os.environ.get('MUJOCO_GL')}; set "
                f"MUJOCO_GL=egl before mujoco is first imported): {exc}"
            ) from exc
        finally:
            quality.offsamples = saved
        self._camera = camera if camera is not None else -1
        self._shadows = shadows

    def render(self, data: Any) -> np.ndarray:
        """An RGB uint8 frame (height, width, 3) of the current state."""
        self._renderer.update_scene(data, camera=self._camera)
        flags = self._renderer.scene.flags
        flags[self._mujoco.mjtRndFlag.mjRND_SHADOW] = self._shadows
        flags[self._mujoco.mjtRndFlag.mjRND_REFLECTION] = False
        return self._renderer.render()

    def close(self) -> None:
        """Release the GL context."""
        self._renderer.close()


@lru_cache(maxsize=8)
def _font(size: int) -> Any:
    from PIL import ImageFont

    for name in ("DejaVuSans.ttf", "DejaVuSansMono.ttf"):
        try:
            return ImageFont.truetype(name, size)
        except OSError:
            continue
    return ImageFont.load_default(size=size)


CORNERS: tuple[str, ...] = ("bottom-right", "bottom-left", "top-right", "top-left")


def project(model: Any, data: Any, camera: str, points: np.ndarray, width: int, height: int
            ) -> np.ndarray:
    """Pixel (column, row) of world points in a named camera's image (pinhole, fovy)."""
    import mujoco

    cam = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera)
    if cam < 0:
        raise VideoError(f"the model has no camera named {camera!r}")
    rot = np.asarray(data.cam_xmat[cam]).reshape(3, 3)
    local = (np.asarray(points, dtype=float) - data.cam_xpos[cam]) @ rot  # camera frame
    focal = (height / 2.0) / np.tan(np.radians(model.cam_fovy[cam]) / 2.0)
    depth = np.maximum(-local[:, 2], 1e-9)  # the camera looks along its -z
    return np.stack(
        [width / 2.0 + focal * local[:, 0] / depth, height / 2.0 - focal * local[:, 1] / depth],
        axis=1,
    )


def _panel_box(
    corner: str, size: tuple[int, int], height: int, width: int = PANEL_WIDTH
) -> tuple[int, int, int, int]:
    left = 8 if corner.endswith("left") else size[0] - width - 8
    top = 8 if corner.startswith("top") else size[1] - height - 8
    return left, top, left + width, top + height


def clear_corner(pixels: np.ndarray, size: tuple[int, int] = (WIDTH, HEIGHT)) -> str:
    """The panel corner that hides the fewest of these pixels (first in CORNERS on ties)."""

    def hidden(corner: str) -> int:
        x0, y0, x1, y1 = _panel_box(corner, size, PANEL_HEIGHT_MAX)
        inside = (pixels[:, 0] >= x0) & (pixels[:, 0] <= x1)
        return int((inside & (pixels[:, 1] >= y0) & (pixels[:, 1] <= y1)).sum())

    return min(CORNERS, key=hidden)


def draw_overlay(frame: np.ndarray, overlay: Overlay, corner: str = "bottom-right") -> np.ndarray:
    """The frame with a translucent panel in a corner: title, belief bars, last actions."""
    (left, top), rgb, alpha = _panel(overlay, corner, (frame.shape[1], frame.shape[0]))
    out = frame.copy()
    h, w = alpha.shape[:2]
    region = out[top : top + h, left : left + w].astype(np.uint16)
    blended = (region * (255 - alpha) + rgb + 127) // 255  # rgb is premultiplied by alpha
    out[top : top + h, left : left + w] = blended.astype(np.uint8)
    return out


def _panel(overlay: Overlay, corner: str, size: tuple[int, int]
           ) -> tuple[tuple[int, int], np.ndarray, np.ndarray]:
    """The info panel drawn once per overlay: its top-left pixel, premultiplied RGB, alpha."""
    key = (overlay.title, tuple(overlay.belief.items()), overlay.true_goal,
           tuple(overlay.actions), overlay.status)
    return _drawn_panel(key, corner, size)


@lru_cache(maxsize=16)
def _drawn_panel(key: tuple[Any, ...], corner: str, size: tuple[int, int]
                 ) -> tuple[tuple[int, int], np.ndarray, np.ndarray]:
    from PIL import Image, ImageDraw

    title, belief_items, true_goal, actions, status = key
    overlay = Overlay(title, dict(belief_items), true_goal, actions, status)

    panel = Image.new("RGBA", size, (0, 0, 0, 0))
    draw = ImageDraw.Draw(panel)
    big, small = _font(17), _font(13)
    goals = list(overlay.belief)
    lines = list(overlay.actions)[-4:]
    labels = {g: f"b({g})" for g in goals}
    label_w = max([0.0, *(draw.textlength(t, font=small) for t in labels.values())])
    texts = [draw.textlength(overlay.title, font=big)]
    texts += [draw.textlength(t, font=small) for t in [*lines, overlay.status]]
    width = int(max([PANEL_WIDTH, label_w + BAR_WIDTH + 100, *(t + 16 for t in texts)]))
    height = 30 + 22 * len(goals) + 17 * len(lines) + (17 if overlay.status else 0)
    left, top, right, bottom = _panel_box(corner, size, height, width)
    draw.rectangle([left, top, right, bottom], fill=(20, 20, 20, 170))
    draw.text((left + 8, top + 4), overlay.title, font=big, fill=(255, 255, 255, 255))
    y = top + 28
    x0 = left + 14 + int(label_w)
    for goal in goals:
        p = float(overlay.belief[goal])
        mark = " (true)" if goal == overlay.true_goal else ""
        draw.text((left + 8, y), labels[goal], font=small, fill=(230, 230, 230, 255))
        draw.rectangle([x0, y + 2, x0 + BAR_WIDTH, y + 16], outline=(200, 200, 200, 255))
        colour = (90, 200, 90, 255) if goal == overlay.true_goal else (220, 140, 60, 255)
        draw.rectangle([x0, y + 2, x0 + int(BAR_WIDTH * p), y + 16], fill=colour)
        draw.text((x0 + BAR_WIDTH + 6, y), f"{p:.2f}{mark}", font=small, fill=(230, 230, 230, 255))
        y += 22
    for line in lines:
        draw.text((left + 8, y), line, font=small, fill=(210, 210, 255, 255))
        y += 17
    if overlay.status:
        draw.text((left + 8, y), overlay.status, font=small, fill=(255, 220, 120, 255))
    # Everything drawn lies inside the panel box (clipped to the frame): keep that region only.
    x0c, y0c = max(0, left), max(0, top)
    x1c, y1c = min(size[0], right + 1), min(size[1], bottom + 1)
    rgba = np.asarray(panel, dtype=np.uint16)[y0c:y1c, x0c:x1c]
    alpha = rgba[..., 3:4]
    return (x0c, y0c), rgba[..., :3] * alpha, alpha


STILL_TOL_M = 3e-4
"""A body whose every point moved less than this since the last render leaves the picture
unchanged: the last render is reused. The front camera sees the table at 3.0-3.4 mm a pixel
(2.0-2.2 m away, 40 degree field of view over 480 rows), so this is a tenth of a pixel. The
corrigibility PPBR episode renders 896 of its 1,253 frames with it, against 958 with the
earlier flat 1e-5 (m, and a quaternion component), which bounded no point's motion."""


def body_reach(model: Any) -> float:
    """The farthest a geom of a body that can move (`moving_bodies`) reaches from its body's
    origin (m): rotating such a body by a small angle a moves none of its points more than
    this times a."""
    from scenarios.recording_scene import moving_bodies

    moving = np.isin(np.asarray(model.geom_bodyid), moving_bodies(model))
    if not moving.any():
        return 0.0
    reach = np.linalg.norm(np.asarray(model.geom_pos), axis=1) + np.asarray(model.geom_rbound)
    return float(reach[moving].max())


def still_tolerances(model: Any, tol_m: float = STILL_TOL_M) -> tuple[float, float]:
    """Per-component tolerances (p on body positions, c on unit quaternions) under which no
    point of the model moves more than `tol_m`, each term taking half of it. A position
    change of at most p a component moves a body by at most sqrt(3) p. Two unit quaternions
    that differ by at most c a component are at most 2c apart, and that distance is
    2 sin(a/4) for the rotation a between them, so a <= 4c (small angles); a point at
    distance r from the origin then moves at most 4 r c."""
    reach = body_reach(model)
    return tol_m / (2.0 * math.sqrt(3.0)), tol_m / (8.0 * max(reach, tol_m))

ENCODER_PRESET = "veryfast"
"""x264's speed preset: half the encoder CPU of the default ("medium") at the same quality
setting, measured on 300 episode frames (2.4 against 4.6 ms a frame); ffmpeg shares the two
cores with the renderer."""
ENCODER_THREADS = 1
"""x264's threads. One: the renderer already keeps both cores busy, and x264's own default
(frame threads for 1.5x the cores) only added contention. In the corrigibility PPBR video,
alternating runs in one sitting: ffmpeg's CPU 5.7 s -> 4.9-5.3 s, the episode's wall time
16.8-17.4 s -> 14.6-15.8 s, the same 1.11 MB file; one thread encodes ~250 frames a second
here, far above what the renderer makes."""
ENCODE_QUEUE = 32
"""Frames waiting for the encoder thread before the renderer blocks."""


class VideoWriter:
    """Renders a frame whenever simulated time passes the next 1/fps tick; writes H.264.

    A frame is rendered only if some body moved more than `still_tolerances` allow since the
    last render; otherwise the last render is reused with the current overlay. Frames go to
    ffmpeg from a separate thread, so rendering overlaps the pipe writes.
    """

    def __init__(
        self,
        path: str | Path,
        model: Any,
        camera: str | None = "front34",
        fps: int = FPS,
        width: int = WIDTH,
        height: int = HEIGHT,
        shadows: bool = False,
        keep_clear: np.ndarray | None = None,
    ) -> None:
        """`keep_clear`: world points (n, 3) the info panel must not hide, if it can help it."""
        import imageio_ffmpeg

        if width % 16 or height % 16:
            raise VideoError(f"H.264 wants sizes divisible by 16, got {width}x{height}")
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._camera = Camera(model, camera, width, height, shadows, VIDEO_MULTISAMPLES)
        self._model, self._camera_name, self._size = model, camera, (width, height)
        self._keep_clear = keep_clear
        self.corner = "bottom-right"
        self._fps = fps
        self._next_time: float | None = None
        self._encoder = imageio_ffmpeg.write_frames(
            str(self.path), (width, height), fps=fps, codec="libx264", quality=7,
            pix_fmt_out="yuv420p", macro_block_size=16,
            output_params=["-preset", ENCODER_PRESET, "-threads", str(ENCODER_THREADS)])
        self._encoder.send(None)  # starts ffmpeg
        self._queue: queue.Queue[bytes | None] = queue.Queue(maxsize=ENCODE_QUEUE)
        self._encode_error: BaseException | None = None
        self._thread = threading.Thread(target=self._encode, name="video-encoder", daemon=True)
        self._thread.start()
        self.frames = 0
        """Frames written (rendered, reused and held)."""
        self.rendered = 0
        """Frames rendered by the camera."""
        self.last_frame: np.ndarray | None = None
        self.overlay = Overlay()
        self._framed: tuple[np.ndarray, Overlay, str, bytes] | None = None
        self._poses: tuple[np.ndarray, np.ndarray] | None = None
        self._still_tol = still_tolerances(model)
        self._closed = False

    def _encode(self) -> None:
        try:
            while (item := self._queue.get()) is not None:
                self._encoder.send(item)
        except BaseException as exc:  # reported by the next write or by close
            self._encode_error = exc
            while self._queue.get() is not None:  # drain, so that writers never block
                pass

    def _still(self, data: Any) -> bool:
        """Whether no body moved since the last render (then the picture is the same)."""
        if self._poses is None or self.last_frame is None:
            return False
        pos, quat = self._poses
        pos_tol, quat_tol = self._still_tol
        return bool(np.abs(data.xpos - pos).max() <= pos_tol
                    and np.abs(data.xquat - quat).max() <= quat_tol)

    def maybe_capture(self, data: Any) -> bool:
        """Write the frames due by simulated time (rendering only if something moved)."""
        if self._next_time is not None and data.time + 1e-9 < self._next_time:
            return False
        if self._next_time is None:
            if self._keep_clear is not None and self._camera_name:
                pixels = project(self._model, data, self._camera_name, self._keep_clear,
                                 *self._size)
                self.corner = clear_corner(pixels, self._size)
            self._next_time = float(data.time)
        due = 1 + int((data.time + 1e-9 - self._next_time) * self._fps)
        self._next_time += due / self._fps
        if self._still(data):
            assert self.last_frame is not None
            self.write(self.last_frame, repeat=due)
        else:
            frame = self._camera.render(data)
            self._poses = (data.xpos.copy(), data.xquat.copy())
            self.rendered += 1
            self.write(frame, repeat=due)
        return True

    def write(self, frame: np.ndarray, repeat: int = 1) -> None:
        """Write one frame (with the current overlay) ``repeat`` times."""
        if self._encode_error is not None:
            raise VideoError(f"the video encoder failed: {self._encode_error}")
        cached = self._framed
        if (cached is not None and cached[0] is frame and cached[1] is self.overlay
                and cached[2] == self.corner):
            framed = cached[3]  # the same picture and panel: no need to draw them again
        else:
            framed = draw_overlay(frame, self.overlay, self.corner).tobytes()
            self._framed = (frame, self.overlay, self.corner, framed)
        self.last_frame = frame
        for _ in range(repeat):
            self._queue.put(framed)
            self.frames += 1

    def hold(self, seconds: float) -> None:
        """Repeat the last frame (with the current overlay) for a pause in the video."""
        if self.last_frame is not None:
            self.write(self.last_frame, repeat=max(1, round(seconds * self._fps)))

    def close(self) -> None:
        """Finish the MP4 and release the renderer (idempotent)."""
        if self._closed:
            return
        self._closed = True
        try:
            self._queue.put(None)
            self._thread.join()
            self._encoder.close()
            if self._encode_error is not None:
                raise VideoError(f"the video encoder failed: {self._encode_error}")
        finally:
            self._camera.close()

    def __enter__(self) -> VideoWriter:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()
