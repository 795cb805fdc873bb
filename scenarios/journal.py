"""Crash-safe outputs: JSON written atomically, and a per-step journal of an episode.

`write_json` never leaves a half-written file: it writes a temporary file in the same folder,
fsyncs it and renames it over the target (a rename within one file system is atomic), so a
reader sees the old file, the new file, or none, whatever kills the writer.

`JournalObserver` keeps an episode's partial record as it goes: one JSON line per event
(`started`, one `step` per turn, `fault`, `ended`), each flushed and fsynced, so a run killed
with SIGKILL still leaves what it did. A journal without an `ended` line is from a process
that died mid-episode. It also keeps the `EpisodeResult` of `EpisodeEnded`, which the loop
emits even when it is interrupted (before it re-raises), so the caller can still write the
episode's JSON with status "interrupted".
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import secrets
import tempfile
import time
from collections.abc import Mapping
from pathlib import Path
from typing import IO, Any

from scenarios.events import EpisodeEnded, EpisodeStarted, Event, FaultRaised, PlacementDone
from scenarios.records import EpisodeResult

JOURNAL_SUFFIX = ".steps.jsonl"
"""DIR/<robot>.steps.jsonl: the journal beside DIR/<robot>.json."""


def jsonable(value: Any) -> Any:
    """Strict JSON values: dataclasses as dicts, tuples as lists, non-finite floats as strings
    ("inf", "-inf", "nan"), so that no file ever holds a bare NaN or Infinity."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return jsonable(dataclasses.asdict(value))
    if isinstance(value, Mapping):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [jsonable(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    if hasattr(value, "item") and callable(value.item):  # numpy scalars
        return jsonable(value.item())
    return value


def dumps(value: Any, indent: int | None = 2) -> str:
    """`value` as strict JSON text (see `jsonable`)."""
    return json.dumps(jsonable(value), indent=indent, allow_nan=False)


def write_text_atomic(path: Path, text: str) -> None:
    """Replace `path` with `text` atomically: temp file in the same folder, fsync, rename."""
    path = Path(path)
    tmp = path.parent / f".{path.name}.{os.getpid()}.{secrets.token_hex(4)}.tmp"
    # os.open with 0o666, not mkstemp (0o600): the file gets the umask's usual permissions.
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as stream:
            stream.write(text)
            stream.flush()
            os.fsync(stream.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    _fsync_folder(path.parent)


def write_json(path: Path, value: Any) -> None:
    """Write `value` to `path` as strict JSON, atomically."""
    write_text_atomic(path, dumps(value) + "\n")


def _fsync_folder(folder: Path) -> None:
    """Make the rename itself durable (best effort: not every platform opens folders)."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def check_writable(folder: Path) -> None:
    """Raise OSError unless a file can be created (and removed) in `folder`, before any work."""
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=".ppbr-write-check.", suffix=".tmp")
    os.close(fd)
    os.unlink(tmp)


def read_journal(path: Path) -> list[dict[str, Any]]:
    """The journal's lines as dicts; a last line cut short by a crash is skipped."""
    lines: list[dict[str, Any]] = []
    for text in Path(path).read_text(encoding="utf-8").splitlines():
        try:
            lines.append(json.loads(text))
        except json.JSONDecodeError:
            break  # only the last line can be torn: everything before it was flushed whole
    return lines


class JournalObserver:
    """Appends one flushed JSON line per event to `path`; keeps the episode's result."""

    tick_hz = None  # no physics ticks wanted

    def __init__(self, path: Path, **header: Any) -> None:
        self.path = Path(path)
        self.header = header
        self.result: EpisodeResult | None = None
        self._stream: IO[str] | None = self.path.open("w", encoding="utf-8")

    def _line(self, event: str, **fields: Any) -> None:
        if self._stream is None:
            return
        self._stream.write(dumps({"event": event, **fields}, indent=None) + "\n")
        self._stream.flush()
        os.fsync(self._stream.fileno())

    def notify(self, event: Event) -> None:
        if isinstance(event, EpisodeStarted):
            setup = event.setup
            self._line(
                "started", scenario=setup.name, robot=setup.robot, human=setup.human,
                goals=setup.goals, true_goal=setup.true_goal, prior=setup.prior,
                world=event.world, seed=event.seed, anchor=event.anchor, pid=os.getpid(),
                time=time.time(), **self.header,
            )  # fmt: skip
        elif isinstance(event, PlacementDone):
            self._line("step", **jsonable(event.record))
        elif isinstance(event, FaultRaised):
            self._line("fault", **jsonable(event))
        elif isinstance(event, EpisodeEnded):
            self.result = event.result
            result = event.result
            self._line(
                "ended", status=result.status, built_goal=result.built_goal,
                success=result.success, error=result.error, steps=len(result.steps),
            )  # fmt: skip

    def close(self) -> None:
        if self._stream is not None:
            self._stream.close()
            self._stream = None
