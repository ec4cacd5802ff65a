"""The recorder's progress report, as figures on ``status`` (never parsed from its text)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

__all__ = ['RecordingProgress', 'bag_complete']

MESSAGES = 'messages '          # figure key prefix: messages in the bag, by topic
THROUGH = 'through '            # figure key prefix: the newest tick up to which the bag holds every tick


@dataclass(frozen=True)
class RecordingProgress:
    """What a recorder's bag holds: messages by topic, and by ticked topic the tick it is complete through."""

    messages: dict[str, int] = field(default_factory=dict)
    through: dict[str, int] = field(default_factory=dict)

    def values(self) -> dict[str, float]:
        """The figures of a ``recording`` status (keys ``messages TOPIC``, ``through TOPIC``)."""
        return {**{MESSAGES + t: float(n) for t, n in sorted(self.messages.items())},
                **{THROUGH + t: float(k) for t, k in sorted(self.through.items())}}

    def text(self) -> str:
        """The same for people."""
        return f'{sum(self.messages.values())} messages on {len(self.messages)} topics'

    @classmethod
    def from_figures(cls, figures: Mapping[str, float]) -> RecordingProgress:
        """Read back from a ``recording`` status's figures."""
        return cls({k[len(MESSAGES):]: int(v) for k, v in figures.items() if k.startswith(MESSAGES)},
                   {k[len(THROUGH):]: int(v) for k, v in figures.items() if k.startswith(THROUGH)})

    def recorded_through(self, namespace: str, name: str) -> int:
        """The newest tick up to which the bag has every tick of ``name`` (or its chunks); -1: none."""
        ns = namespace.rstrip('/')
        return max(self.through.get(f'{ns}/{name}', -1), self.through.get(f'{ns}/{name}_chunk', -1))


def bag_complete(reports: list[RecordingProgress], namespace: str, ticks: int,
                 every_command: bool = True) -> bool:
    """True once a recorder's last two progress reports agree and its bag holds the run.

    After run_complete nothing more is published on the per-tick topics, so counts that stopped growing
    are final. The plant's states must be there for all ``ticks`` (from ``plant_state_chunk`` or,
    recorded per tick, ``plant_state``), in lockstep the commands too (``torque_command_chunk`` or
    ``torque_command``; a free-run controller skips states). The latched trajectory must be there too:
    the bag's analysis starts from it, and a recorder that discovered its publisher late has it only later.
    """
    if len(reports) < 2:
        return False
    ns = namespace.rstrip('/')
    last, before = reports[-1], reports[-2]
    # (a free-run controller answers the stopped plant's repeated state again and again, and the
    # recorder's own reports go to the bag: only the plant's states must have stopped growing)
    states = [f'{ns}/plant_state', f'{ns}/plant_state_chunk']
    if any(last.messages.get(k, 0) != before.messages.get(k, 0) for k in states):
        return False
    if last.messages.get(f'{ns}/desired_trajectory', 0) < 1:
        return False
    return last.recorded_through(ns, 'plant_state') >= ticks - 1 and (
        not every_command or last.recorded_through(ns, 'torque_command') >= ticks - 1)
