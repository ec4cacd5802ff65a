"""Commands in chunks: the controller's ``TorqueCommandChunk`` builder and the commands readers get back."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from builtin_interfaces.msg import Time

from cdpr_model.control.controller_io import Command
from cdpr_msgs.msg import TorqueCommandChunk
from cdpr_ros.convert import float64_array


@dataclass(frozen=True)
class CommandSample:
    """One command of a chunk, with the attribute names of ``TorqueCommand``."""

    tick: int                   # the answered state's tick
    torque: np.ndarray          # N m per winch
    saturated: np.ndarray       # bool per winch
    saturation_count: int       # clamped winch-ticks so far
    safe_stop: bool


class CommandChunks:
    """Collects a controller's commands and builds a ``TorqueCommandChunk`` of up to ``size`` of them.

    Args:
        n: winches.
        size: commands a chunk (>= 1).
        source: the sending node's fully qualified name.
    """

    def __init__(self, n: int, size: int, source: str) -> None:
        if size < 1:
            raise ValueError(f'a chunk holds at least one command, got {size}')
        self.n, self.size, self.source = n, size, source
        self._torque = np.empty((size, n))
        self._saturated = np.empty((size, n), dtype=bool)
        self._ticks: list[int] = []
        self._counts: list[int] = []
        self._safe: list[bool] = []
        self._stamp: Any = Time()

    @property
    def count(self) -> int:
        """Commands held."""
        return len(self._ticks)

    def add(self, cmd: Command, stamp: Any) -> TorqueCommandChunk | None:
        """Hold ``cmd`` (stamped ``stamp``); a full chunk is returned (and the buffer emptied)."""
        j = len(self._ticks)
        if j == 0:
            self._stamp = stamp
        self._torque[j] = cmd.torque
        self._saturated[j] = cmd.saturated
        self._ticks.append(int(cmd.tick))
        self._counts.append(int(cmd.saturation_count))
        self._safe.append(bool(cmd.safe_stop))
        return self.flush() if j + 1 == self.size else None

    def flush(self) -> TorqueCommandChunk | None:
        """The held commands as one message (None if none), and an empty buffer."""
        k = len(self._ticks)
        if k == 0:
            return None
        msg = TorqueCommandChunk(tick=self._ticks, saturation_count=self._counts, safe_stop=self._safe,
                                 source=self.source)
        msg.header.stamp = self._stamp
        msg.torque = float64_array(self._torque[:k])
        msg.saturated = self._saturated[:k].ravel().tolist()
        self.clear()
        return msg

    def clear(self) -> None:
        """Drop the held commands."""
        self._ticks, self._counts, self._safe = [], [], []


def chunk_commands(msg: TorqueCommandChunk, n: int) -> list[CommandSample]:
    """The commands of a ``TorqueCommandChunk`` of a robot of ``n`` winches, in the order sent.

    Raises:
        ValueError: array sizes that are not the same number of commands.
    """
    k = len(msg.tick)
    want = {'torque': k * n, 'saturated': k * n, 'saturation_count': k, 'safe_stop': k}
    sizes = {name: len(getattr(msg, name)) for name in want}
    if sizes != want:
        bad = sorted(name for name in sizes if sizes[name] != want[name])
        raise ValueError(f'torque_command_chunk from {msg.source or "an unnamed source"}: {k} commands '
                         f'(tick), but {bad} hold {[sizes[b] for b in bad]} values '
                         f'(want {[want[b] for b in bad]})')
    torque = np.asarray(msg.torque, dtype=float).reshape(k, n)
    saturated = np.asarray(msg.saturated, dtype=bool).reshape(k, n)
    return [CommandSample(int(msg.tick[j]), torque[j], saturated[j], int(msg.saturation_count[j]),
                          bool(msg.safe_stop[j]))
            for j in range(k)]
