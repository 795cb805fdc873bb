"""Reading a recording's body poses back. Every moving body's rows are on the one
`/world/bodies` entity, each row naming the body's frame (`Transform3D:child_frame`); the
body's own entity declares that frame and holds its geoms."""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import rerun as rr

from scenarios.recording_scene import BODIES, TIMELINE, body_frame

POSES_ENTITY = f"/{BODIES}"
CHILD_FRAME = "Transform3D:child_frame"


def pose_chunks(path: Path) -> list[Any]:
    """The file's chunks of body poses (not static)."""
    return [c for c in rr.chunk.RrdReader(path).stream()
            if c.entity_path == POSES_ENTITY and not c.is_static]


def _rows(chunks: Iterable[Any], component: str) -> Iterable[tuple[str, int, Any]]:
    for chunk in chunks:
        batch = chunk.to_record_batch()
        frames = batch.column(CHILD_FRAME).to_pylist()
        times = batch.column(TIMELINE).cast("int64").to_pylist()
        for frame, nanos, value in zip(frames, times, batch.column(component).to_pylist(),
                                       strict=True):
            yield frame[0], nanos, value


def body_column(chunks: Iterable[Any], body: str, component: str) -> tuple[list[float], list]:
    """(sim_time in seconds, value) of `component` in the rows of `body`, sorted by time."""
    frame = body_frame(body)
    rows = sorted((nanos / 1e9, value) for name, nanos, value in _rows(chunks, component)
                  if name == frame)
    return [t for t, _ in rows], [v for _, v in rows]


def rows_per_body(chunks: Iterable[Any]) -> Counter[str]:
    """How many pose rows each body's frame has."""
    return Counter(name for name, _, _ in _rows(chunks, CHILD_FRAME))
