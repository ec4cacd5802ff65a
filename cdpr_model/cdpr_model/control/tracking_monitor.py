"""The controller's tracking, sampled for monitors (``controller_state``): one window at a time."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ['TrackingMonitor', 'TrackingSample']


@dataclass(frozen=True)
class TrackingSample:
    """The newest tick the PID law ran on, and the worst error of the window that ended with it."""

    tick: int
    q_ref: np.ndarray           # rad, the reference the PID law tracked (a rejoin's blend while rejoining)
    q: np.ndarray               # rad, measured
    max_abs_error: float        # rad, the largest |q_ref - q| of any joint over the window


class TrackingMonitor:
    """Takes each tick's reference and measurement; gives a sample every ``every`` ticks observed."""

    def __init__(self, every: int) -> None:
        if every < 1:
            raise ValueError(f'every must be at least 1 tick, got {every}')
        self.every = every
        self._seen = 0
        self._worst = 0.0
        self._latest: tuple[int, np.ndarray, np.ndarray] | None = None

    def observe(self, tick: int, q_ref: np.ndarray, q: np.ndarray, error: float) -> None:
        """One tick: its reference and measurement (kept, not copied) and max |q_ref - q| (rad)."""
        self._seen += 1
        self._worst = max(self._worst, error)
        self._latest = (tick, q_ref, q)

    def take(self) -> TrackingSample | None:
        """The window's sample once ``every`` ticks were observed since the last one, else None."""
        if self._seen < self.every or self._latest is None:
            return None
        tick, q_ref, q = self._latest
        sample = TrackingSample(tick, q_ref, q, self._worst)
        self._seen, self._worst = 0, 0.0
        return sample
