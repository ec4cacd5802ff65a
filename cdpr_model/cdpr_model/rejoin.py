"""Bumpless re-engagement of the feedback loop when the reference has moved away from the robot.

Not in the paper, whose loop starts at rest on its reference. A controller that (re)starts in the
middle of a motion (a restarted process, data back after a watchdog stop with the brakes on) finds
the joint error e = q_ref - q large: Eq. (6) would answer with a saturated torque step and yank the
platform. Instead the reference the PID law sees starts on the measured joints and joins the
feed-forward reference along a quintic blend (no velocity or acceleration step at either end: a
velocity step rings the elastic cables, measured to slacken CREATOR's), no joint faster than a set
speed v on top of the reference's own:

    q_ref'(k) = q_ref(k) + (1 - p(k / K)) (q_0 - q_ref(0)),   p(u) = 10 u^3 - 15 u^4 + 6 u^5,
    K = ceil(1.875 max|q_0 - q_ref(0)| / (v dt))      (1.875 = max p')
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ['RejoinRamp', 'plan_rejoin', 'rejoin_reference']

PEAK_RATE = 1.875               # max of p'(u) on [0, 1]


@dataclass
class RejoinRamp:
    """The offset being phased out (mutable: :func:`rejoin_reference` advances it)."""

    offset: np.ndarray          # q - q_ref at engagement, rad
    ticks: int                  # K, ramp length, ticks
    done: int = 0               # ticks elapsed

    @property
    def finished(self) -> bool:
        """True once the reference seen by the PID law is the feed-forward one again."""
        return self.done > self.ticks


def plan_rejoin(q: np.ndarray, q_ref: np.ndarray, speed: float, dt: float, tolerance: float) -> RejoinRamp | None:
    """A ramp from the measured joints to the reference, or None if they already agree.

    Args:
        q: measured winch angles at engagement, rad.
        q_ref: reference angles of the same tick, rad.
        speed: v, the largest joint speed the offset is removed with, rad/s (> 0).
        dt: Delta t_a, s.
        tolerance: an offset at most this large (every joint) is not ramped, rad.

    Returns:
        The ramp, or None.

    Raises:
        ValueError: non-positive speed or dt, or non-finite input.
    """
    if not (speed > 0.0 and dt > 0.0):
        raise ValueError(f'rejoin speed and dt must be positive, got {speed} and {dt}')
    offset = np.asarray(q, dtype=float) - np.asarray(q_ref, dtype=float)
    if not np.all(np.isfinite(offset)):
        raise ValueError('rejoin: joints and reference must be finite')
    worst = float(np.max(np.abs(offset)))
    if worst <= tolerance:
        return None
    return RejoinRamp(offset, max(1, math.ceil(PEAK_RATE * worst / (speed * dt))))


def rejoin_reference(ramp: RejoinRamp, q_ref: np.ndarray, qd_ref: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """The reference the PID law tracks at the ramp's next tick; advances the ramp.

    Args:
        ramp: the ramp (``done`` is incremented).
        q_ref: feed-forward reference angles of this tick, rad.
        qd_ref: feed-forward reference velocities of this tick, rad/s.
        dt: Delta t_a, s.

    Returns:
        (q_ref', qd_ref'), rad and rad/s.
    """
    u = min(1.0, ramp.done / ramp.ticks)
    ramp.done += 1
    if u == 1.0:
        return q_ref, qd_ref
    blend = u ** 3 * (10.0 - 15.0 * u + 6.0 * u * u)
    rate = 30.0 * u * u * (1.0 - u) ** 2 / (ramp.ticks * dt)
    return q_ref + (1.0 - blend) * ramp.offset, qd_ref - rate * ramp.offset
