"""Which feedback ticks a per-tick or chunk message carries, and how far a stream of them is complete."""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

# The 1 kHz message types of the stack and the chunk type carrying the same samples, 100 ticks a message
# (PlantStateChunk: the plant's states and ground truth; TorqueCommandChunk: the controller's commands).
CHUNKED_BY = {
    'cdpr_msgs/msg/PlantState': 'cdpr_msgs/msg/PlantStateChunk',
    'cdpr_msgs/msg/ActuatorState': 'cdpr_msgs/msg/PlantStateChunk',
    'cdpr_msgs/msg/TorqueCommand': 'cdpr_msgs/msg/TorqueCommandChunk',
}
# Types whose ticks :func:`message_ticks` reads.
TICKED = frozenset({*CHUNKED_BY, *CHUNKED_BY.values()})


def message_ticks(type_name: str, msg: Any) -> Iterable[int]:
    """The feedback ticks ``msg`` (of ``type_name``, 'pkg/msg/Name') holds samples of.

    Raises:
        KeyError: a type not in :data:`TICKED`.
    """
    if type_name not in TICKED:
        raise KeyError(f'{type_name} carries no feedback ticks; known: {", ".join(sorted(TICKED))}')
    if type_name == 'cdpr_msgs/msg/PlantStateChunk':
        return range(int(msg.tick), int(msg.tick) + len(msg.braked))     # one `braked` per sample
    if type_name == 'cdpr_msgs/msg/TorqueCommandChunk':
        return [int(t) for t in msg.tick]
    return (int(msg.tick),)


class TickCoverage:
    """The ticks received so far: ``through`` is the newest tick k with every tick 0..k received.

    Ticks may come in any order and more than once. Ticks after a gap wait in a set of at most
    ``max_waiting``; beyond it the older half are forgotten, so ``through`` may stay short of the truth,
    never beyond it (a stream with a permanent gap, e.g. a free-run controller's skipped states, costs
    bounded memory).
    """

    def __init__(self, max_waiting: int = 10_000) -> None:
        self.through = -1
        self.max_waiting = max_waiting
        self._waiting: set[int] = set()

    def add(self, ticks: Iterable[int]) -> None:
        """Count ``ticks`` as received."""
        for t in ticks:
            if t == self.through + 1:
                self.through = t
                while self.through + 1 in self._waiting:
                    self.through += 1
                    self._waiting.discard(self.through)
            elif t > self.through + 1:
                self._waiting.add(t)
                if len(self._waiting) > self.max_waiting:
                    self._waiting = set(sorted(self._waiting)[len(self._waiting) // 2:])
