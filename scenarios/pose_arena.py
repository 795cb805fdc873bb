"""Pose buffers shared by the recorders and their writer process (Linux: a memfd).

A recorder samples the physics' state (`qpos` and the mocap poses, see
`scenarios.recording.Recorder`) straight into a slot of the arena and sends the writer only
the slot's place. Through the pipe, a 177 KB pose batch cost the episode 170-280 us, a copy
into the kernel and one out of it; a batch is now 192 KB (240 samples of 100 numbers). Each
recorder takes two slots and fills one while the writer reads the other.

A slot is a 64-byte header, whose first word is 1 while the writer may still read the slot
(the recorder sets it before it sends the slot, the writer clears it once the batch is
read), then the sample times (float64) and the samples' rows (float64, samples x width).
"""

from __future__ import annotations

import mmap
import os
import threading
from dataclasses import dataclass

import numpy as np

ARENA_BYTES = 8 << 20
"""The arena's size: 21 recorders of the corrigibility scene at once (two 194 KB slots each);
a recorder that finds no room, or both its slots still being read, sends through the pipe."""
HEADER_BYTES = 64
ALIGN = 64
@dataclass(frozen=True)
class SlotRef:
    """Where a batch is: the slot's offset and shape, and the samples it holds."""

    offset: int
    capacity: int
    width: int
    rows: int


def slot_bytes(capacity: int, width: int) -> int:
    """The bytes of a slot of `capacity` samples of `width` numbers each, aligned."""
    size = HEADER_BYTES + capacity * 8 + capacity * width * 8
    return -(-size // ALIGN) * ALIGN


def _views(buffer: memoryview, offset: int, capacity: int, width: int
           ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The slot's busy word, times and rows, as arrays over `buffer`."""
    busy = np.frombuffer(buffer, np.uint64, 1, offset)
    at = offset + HEADER_BYTES
    times = np.frombuffer(buffer, np.float64, capacity, at)
    at += capacity * 8
    rows = np.frombuffer(buffer, np.float64, capacity * width, at).reshape(capacity, width)
    return busy, times, rows


class PoseSlot:
    """One slot, on the recorder's side: arrays to sample into, and its hand-over."""

    def __init__(self, buffer: memoryview, offset: int, capacity: int, width: int) -> None:
        self.offset, self.capacity, self.width = offset, capacity, width
        self._busy, self.times, self.rows = _views(buffer, offset, capacity, width)
        self._busy[0] = 0  # the memory was free: whatever lies there is an old slot's data

    def send(self, rows: int) -> SlotRef:
        """Mark the slot as the writer's until it has read `rows` samples (call, then send
        the returned reference)."""
        self._busy[0] = 1
        return SlotRef(self.offset, self.capacity, self.width, rows)

    @property
    def busy(self) -> bool:
        """Whether the writer may still read the slot's last batch."""
        return bool(self._busy[0])


class Arena:
    """The shared memory and, on the recorders' side, which of it is taken."""

    def __init__(self, fd: int, size: int) -> None:
        self.fd, self.size = fd, size
        self._map = mmap.mmap(fd, size)
        self.buffer = memoryview(self._map)
        self._free: list[tuple[int, int]] = [(0, size)]  # (offset, length), by offset
        self._lock = threading.Lock()

    @classmethod
    def create(cls, size: int = ARENA_BYTES) -> Arena | None:
        """A new arena to share with a child process (None where memfds are missing)."""
        if not hasattr(os, "memfd_create"):
            return None
        try:
            fd = os.memfd_create("ppbr-poses", 0)  # inheritable only through pass_fds
            os.ftruncate(fd, size)
        except OSError:
            return None
        return cls(fd, size)

    def take(self, capacity: int, width: int) -> tuple[PoseSlot, PoseSlot] | None:
        """Two slots for a recorder, or None if the arena has no room for them."""
        need = slot_bytes(capacity, width)
        with self._lock:
            for i, (offset, length) in enumerate(self._free):
                if length >= 2 * need:
                    self._free[i] = (offset + 2 * need, length - 2 * need)
                    break
            else:
                return None
        return (PoseSlot(self.buffer, offset, capacity, width),
                PoseSlot(self.buffer, offset + need, capacity, width))

    def give(self, slots: tuple[PoseSlot, PoseSlot]) -> None:
        """Return a recorder's two slots (once the writer has read them)."""
        offset = slots[0].offset
        length = 2 * slot_bytes(slots[0].capacity, slots[0].width)
        with self._lock:
            self._free.append((offset, length))
            self._free.sort()
            merged: list[tuple[int, int]] = []
            for start, size in self._free:
                if merged and merged[-1][0] + merged[-1][1] == start:
                    merged[-1] = (merged[-1][0], merged[-1][1] + size)
                else:
                    merged.append((start, size))
            self._free = merged


def read_slot(buffer: memoryview, ref: SlotRef) -> tuple[np.ndarray, np.ndarray]:
    """On the writer's side: the batch's rows and times (views)."""
    _, times, rows = _views(buffer, ref.offset, ref.capacity, ref.width)
    return rows[:ref.rows], times[:ref.rows]


def release_slot(buffer: memoryview, ref: SlotRef) -> None:
    """On the writer's side: the batch is read; the recorder may fill the slot again."""
    np.frombuffer(buffer, np.uint64, 1, ref.offset)[0] = 0
