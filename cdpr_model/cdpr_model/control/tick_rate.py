"""A loop's speed: ticks per second of wall time between two looks."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass
class TickRate:
    """Ticks per second of wall time between two looks (a loop's speed for its diagnostics)."""

    last: tuple[float, int] | None = None

    def update(self, tick: int, now: float) -> float:
        """The rate since the previous call, 1/s (NaN on the first call or with no time passed)."""
        last, self.last = self.last, (now, int(tick))
        if last is None or now <= last[0]:
            return float('nan')
        return (int(tick) - last[1]) / (now - last[0])
