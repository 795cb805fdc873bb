"""Several robots' episode videos in one MP4, side by side and in step, each labelled above.

Frame i of the result holds frame i of every input; an input that ends first holds its last
frame until the longest ends. ffmpeg does the work in one pass (`tpad` clones the last frame,
`overlay` adds the label, `hstack` joins), so no frame goes through Python.
"""

from __future__ import annotations

import os
import subprocess
import tempfile
from collections.abc import Sequence
from pathlib import Path

LABEL_HEIGHT = 32
"""The label strip above each video (pixels; the frame height stays a multiple of 16)."""
LABEL_FONT_SIZE = 22
ENCODER_ARGS = ("-c:v", "libx264", "-preset", "veryfast", "-crf", "20", "-pix_fmt", "yuv420p")
"""A quick preset: the inputs are already compressed once, and this runs after every episode."""


class SideBySideError(RuntimeError):
    """The side-by-side video could not be written."""


def _probe(path: Path) -> tuple[tuple[int, int], float, float]:
    """(width, height), frames per second and duration (s) of a video, from its header."""
    import imageio_ffmpeg

    frames = imageio_ffmpeg.read_frames(str(path))
    try:
        meta = next(frames)
    finally:
        frames.close()
    width, height = (int(v) for v in meta["size"])
    return (width, height), float(meta["fps"]), float(meta["duration"])


def _label_png(text: str, width: int, path: Path) -> None:
    from PIL import Image, ImageDraw

    from scenarios.video import _font

    image = Image.new("RGBA", (width, LABEL_HEIGHT), (15, 15, 15, 255))
    draw = ImageDraw.Draw(image)
    font = _font(LABEL_FONT_SIZE)
    left = (width - draw.textlength(text, font=font)) / 2
    draw.text((left, (LABEL_HEIGHT - LABEL_FONT_SIZE) / 2 - 2), text, font=font,
              fill=(255, 255, 255, 255))
    image.save(path)


def compose(videos: Sequence[tuple[str, str | Path]], out: str | Path) -> Path:
    """Write `out`: the (label, path) videos left to right, in step; returns `out`.

    The videos must share a frame size and rate (the runner's all do). The file appears only
    once it is complete.
    """
    import imageio_ffmpeg

    if len(videos) < 2:
        raise SideBySideError(f"side by side needs at least two videos, got {len(videos)}")
    out = Path(out)
    probes = []
    for label, path in videos:
        if not Path(path).is_file():
            raise SideBySideError(f"no video for {label}: {path}")
        probes.append(_probe(Path(path)))
    sizes, rates = {p[0] for p in probes}, {round(p[1], 3) for p in probes}
    if len(sizes) != 1 or len(rates) != 1:
        raise SideBySideError(f"the videos differ in size or rate: {sorted(sizes)}, "
                              f"{sorted(rates)} fps")
    (width, _), fps = probes[0][0], probes[0][1]
    longest = max(p[2] for p in probes)
    n = len(videos)
    with tempfile.TemporaryDirectory(prefix="ppbr-side-") as tmp:
        args = [imageio_ffmpeg.get_ffmpeg_exe(), "-y", "-v", "error"]
        for _, path in videos:
            args += ["-i", str(path)]
        for i, (label, _) in enumerate(videos):
            png = Path(tmp) / f"label{i}.png"
            _label_png(label, width, png)
            args += ["-i", str(png)]
        graph = []
        for i, probe in enumerate(probes):
            hold = longest - probe[2] + 1.0 / fps
            graph.append(f"[{i}:v]tpad=stop_mode=clone:stop_duration={hold:.4f},"
                         f"pad=iw:ih+{LABEL_HEIGHT}:0:{LABEL_HEIGHT}[p{i}]")
            graph.append(f"[p{i}][{n + i}:v]overlay=0:0[l{i}]")
        graph.append("".join(f"[l{i}]" for i in range(n)) + f"hstack=inputs={n}[out]")
        partial = out.with_name(out.name + ".partial.mp4")
        frames = round(longest * fps)  # the longest input's frame count
        args += ["-filter_complex", ";".join(graph), "-map", "[out]", "-frames:v", str(frames),
                 "-r", f"{fps:g}", *ENCODER_ARGS, str(partial)]
        done = subprocess.run(args, capture_output=True, text=True, check=False)
        if done.returncode != 0:
            partial.unlink(missing_ok=True)
            raise SideBySideError(
                f"ffmpeg failed ({done.returncode}): {done.stderr.strip()[-500:]}")
        os.replace(partial, out)
    return out
