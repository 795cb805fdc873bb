"""A sweep's folder: DIR/episodes.jsonl (one line per finished episode) and DIR/sweep.json
(the grid it holds).

Each line is written whole and flushed as its episode finishes, so a sweep killed at any point
(SIGINT, SIGKILL) leaves every finished episode on disk. A kill during a write can leave one
torn last line: readers ignore it, and `Store.open` cuts it off before appending, so the file
stays one JSON object per line. Lines are flushed, not fsynced: they survive the process, not
a power cut.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from pathlib import Path
from typing import IO, Any

from scenarios.parsing import CliError
from scenarios.sweeps.job import key_id

EPISODES = "episodes.jsonl"
MANIFEST = "sweep.json"
OUTPUTS = ("sweep.csv", "sweep.png", "summary.json")  # built from EPISODES, rebuilt at will
EPISODE_FILES = "episodes"  # --record / --video files


def read_lines(path: Path) -> list[dict[str, Any]]:
    """Every whole line of a JSONL file. An unterminated last line (a write cut short by a
    kill) is ignored; a terminated line that is not JSON is an error naming its number."""
    if not path.exists():
        return []
    data = path.read_bytes()
    whole = data[: data.rfind(b"\n") + 1]
    records = []
    for number, chunk in enumerate(whole.split(b"\n")[:-1], start=1):
        if not chunk.strip():
            continue
        try:
            records.append(json.loads(chunk))
        except ValueError:
            raise CliError(f"{path}: line {number} is not JSON; the file was edited or "
                           "corrupted") from None
    return records


class Store:
    """DIR's episode lines: `done` ids on open, `append` one flushed line at a time."""

    def __init__(self, out: Path) -> None:
        self.out = out
        self.path = out / EPISODES
        self._handle: IO[str] | None = None

    def records(self) -> list[dict[str, Any]]:
        return read_lines(self.path)

    def done(self) -> set[str]:
        """The ids of the episodes that have a line."""
        return {key_id(r["key"]) for r in self.records()}

    def open(self) -> None:
        """Open for appending, first cutting off a torn last line."""
        if self.path.exists():
            keep = self.path.read_bytes().rfind(b"\n") + 1
            if keep != self.path.stat().st_size:
                with self.path.open("r+b") as handle:
                    handle.truncate(keep)
        self._handle = self.path.open("a", encoding="utf-8")

    def append(self, record: dict[str, Any]) -> None:
        assert self._handle is not None, "Store.open first"
        self._handle.write(json.dumps(record, sort_keys=True, allow_nan=False) + "\n")
        self._handle.flush()

    def close(self) -> None:
        if self._handle is not None:
            self._handle.close()
            self._handle = None

    def read_manifest(self) -> dict[str, Any] | None:
        path = self.out / MANIFEST
        if not path.exists():
            return None
        try:
            return json.loads(path.read_text())
        except ValueError:
            raise CliError(f"{path} is not JSON; --force to start the sweep over") from None

    def write_manifest(self, manifest: dict[str, Any]) -> None:
        """Written whole or not at all (temp file, then rename)."""
        path = self.out / MANIFEST
        tmp = path.with_name(MANIFEST + ".tmp")
        tmp.write_text(json.dumps(manifest, indent=2, sort_keys=True) + "\n")
        os.replace(tmp, path)

    def clear(self) -> None:
        """--force: remove what a sweep writes here (nothing else in the folder)."""
        for name in (EPISODES, MANIFEST, *OUTPUTS):
            (self.out / name).unlink(missing_ok=True)
        shutil.rmtree(self.out / EPISODE_FILES, ignore_errors=True)


def check_out(out: Path) -> None:
    """Before any work: DIR must be (or become) a folder we can write (CliError otherwise)."""
    if out.exists() and not out.is_dir():
        raise CliError(f"--out {str(out)!r} is a file, not a folder")
    created = not out.exists()
    try:
        out.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=out, prefix=".ppbr-write-probe-"):
            pass
    except OSError as exc:
        if created and out.is_dir():
            shutil.rmtree(out, ignore_errors=True)  # leave nothing behind
        raise CliError(f"--out {str(out)!r} is not a writable folder: {exc.strerror}") from None
