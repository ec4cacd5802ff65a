"""Bumpless re-engagement of the feedback loop when the reference has moved away from the robot.

Not in the paper, whose loop starts at rest on its reference. A controller that (re)starts mid-motion
finds e = q_ref - q large, and Eq. (6) would answer with a saturated torque step. Instead every input
of the PID law, Eq. (6)-(8), starts on what the winches are doing, the hold h (measured q_0, v_0, each
joint brought to rest at deceleration a under the applied torque zeta_0; I: actuator inertia), and is
blended into the feed-forward one by a quintic p:

    h = q_0 + v_0 t - sgn(v_0) a t^2 / 2  for t < |v_0| / a,  then at rest
    q_ref'   = h + p d,                                  d = q_ref - h
    q'_ref'  = h' + p (q'_ref - h') + p' d
    q''_rg'  = h'' + p (q''_rg - h'') + 2 p' (q'_ref - h') + p'' d
    zeta_rg' = z_0 + p (zeta_rg - z_0),   zeta_f' = p zeta_f,   z_0 = zeta_0 - I h''(0)
    p(u) = 10 u^3 - 15 u^4 + 6 u^5,  u = (k - k_0) / K,  K = ceil(1.875 D / (v dt))

(k_0: the tick engaged at; D: the largest distance between the reference and the hold, at its start or
at rest; 1.875 = max dp/du, so no joint moves faster than v beyond the reference's and the winches' own
speed.) The ramp runs on the ticks of the states, so a controller that skips queued states neither
stretches it nor falls behind. Why this form, and the offline figures behind it: docs/design.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from cdpr_model.control.controller import PidGains, initial_controller_state

__all__ = ['BlendedInputs', 'RejoinRamp', 'engage', 'plan_rejoin', 'rejoin_inputs']

PEAK_RATE = 1.875               # max of p'(u) on [0, 1]


@dataclass
class RejoinRamp:
    """The hold being blended out."""

    q_hold: np.ndarray          # q_0, winch angles at engagement, rad
    zeta_hold: np.ndarray       # zeta_0, torque the winches apply at engagement, N m
    offset: np.ndarray          # q_0 - q_ref(0), rad
    ticks: int                  # K, ramp length, ticks
    start: int                  # k_0, tick of the state engaged at
    qd_hold: np.ndarray         # v_0, winch speeds at engagement, rad/s
    deceleration: float         # a, rate the hold brings them to rest at, rad/s^2 (inf: at once)
    # (time every joint is at rest by, the hold from then on): found by the first hold() after it
    _rest: tuple[float, tuple[np.ndarray, np.ndarray, np.ndarray]] | None = field(
        default=None, repr=False, compare=False)

    def hold(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """h, h', h'' at time t after engagement (module docstring): rad, rad/s, rad/s^2."""
        if self._rest is not None and t >= self._rest[0]:
            return self._rest[1]                # every joint at rest: the same values from then on
        v0 = self.qd_hold
        stop = np.abs(v0) / self.deceleration  # when each joint is at rest: 0 if it is, or if a is inf
        moving = t < stop
        acc = -np.sign(v0) * np.where(moving, self.deceleration, 0.0)   # (no inf * 0 for a joint at rest)
        speed = np.where(moving, v0 + acc * t, 0.0)
        # mean speed times the time moved: q_0 + v_0 t + h'' t^2 / 2 while moving, then where it stopped
        h = (self.q_hold + (v0 + speed) / 2.0 * np.minimum(t, stop), speed, acc)
        if not moving.any():
            self._rest = (float(np.max(stop)), h)
        return h

    def finished(self, tick: int) -> bool:
        """True from the first tick whose PID inputs are the feed-forward ones again."""
        return tick - self.start >= self.ticks


@dataclass(frozen=True)
class BlendedInputs:
    """The inputs of the PID law at one tick of the ramp."""

    q_ref: np.ndarray           # rad
    qd_ref: np.ndarray          # rad/s
    qdd_rg: np.ndarray          # rad/s^2
    zeta_rg: np.ndarray         # N m
    zeta_f: np.ndarray          # N m


def plan_rejoin(q: np.ndarray, q_ref: np.ndarray, zeta: np.ndarray, speed: float, dt: float,
                tolerance: float, tick: int = 0, qd: np.ndarray | None = None,
                deceleration: float = math.inf) -> RejoinRamp | None:
    """A ramp from the held winches to the reference, or None if they already agree.

    Args:
        q: measured winch angles at engagement, rad.
        q_ref: reference angles of the same tick, rad.
        zeta: torque the winches apply at engagement (the actuator state's ``applied_torque``), N m.
        speed: v, the largest joint speed the offset is removed with, rad/s (> 0).
        dt: Delta t_a, s.
        tolerance: an offset at most this large (every joint) is not ramped, rad.
        tick: k_0, the tick of the state engaged at.
        qd: v_0, measured winch speeds at engagement, rad/s (None: at rest).
        deceleration: a, the rate the hold brings moving winches to rest at, rad/s^2 (> 0; inf: at once).

    Returns:
        The ramp, or None (the angles already agree, whatever the speeds).

    Raises:
        ValueError: non-positive speed, dt or deceleration, or non-finite input.
    """
    if not (speed > 0.0 and dt > 0.0 and deceleration > 0.0):
        raise ValueError(
            f'rejoin speed, deceleration and dt must be positive, got {speed}, {deceleration} and {dt}'
        )
    q = np.asarray(q, dtype=float)
    zeta = np.asarray(zeta, dtype=float)
    q_ref = np.asarray(q_ref, dtype=float)
    offset = q - q_ref
    v0 = np.zeros_like(q) if qd is None else np.asarray(qd, dtype=float)
    if not (np.all(np.isfinite(offset)) and np.all(np.isfinite(zeta)) and np.all(np.isfinite(v0))):
        raise ValueError('rejoin: joints, speeds, reference and torque must be finite')
    worst = float(np.max(np.abs(offset)))
    if worst <= tolerance:
        return None
    at_rest = q + v0 * np.abs(v0) / (2.0 * deceleration)           # where the hold stops
    distance = max(worst, float(np.max(np.abs(at_rest - q_ref))))
    return RejoinRamp(
        q.copy(),
        zeta.copy(),
        offset,
        max(1, math.ceil(PEAK_RATE * distance / (speed * dt))),
        int(tick),
        v0.copy(),
        deceleration,
    )


def engage(q: np.ndarray, q_ref: np.ndarray, applied: np.ndarray, zeta_rg: np.ndarray, zeta_f: np.ndarray,
           gains: PidGains, speed: float, tolerance: float, tick: int = 0, qd: np.ndarray | None = None,
           deceleration: float = math.inf) -> tuple[RejoinRamp | None, np.ndarray]:
    """What a controller starts from when it (re)engages: a rejoin ramp if needed, and its integrator.

    With a ramp the blended set-point starts at the applied torque and the friction term at zero, so
    the integrator starts empty; without one it is loaded so that the first output is the applied
    torque (:func:`cdpr_model.control.controller.initial_controller_state`). Either way the start is bumpless.

    Args:
        q: measured winch angles, rad.
        q_ref: reference angles of the same tick, rad.
        applied: torque the winches apply (the actuator state's ``applied_torque``), N m.
        zeta_rg: tension torque set-point of the tick, N m.
        zeta_f: friction compensation of the tick, N m.
        gains: PID gains (``dt`` is Delta t_a).
        speed: rejoin speed v, rad/s.
        tolerance: rejoin tolerance, rad.
        tick: the tick of the state engaged at.
        qd: measured winch speeds, rad/s (None: at rest).
        deceleration: rejoin deceleration a, rad/s^2.

    Returns:
        (ramp or None, initial int e dt in rad s).
    """
    ramp = plan_rejoin(q, q_ref, applied, speed, gains.dt, tolerance, tick, qd, deceleration)
    if ramp is not None:
        # The law adds I q''_rg' itself, and the applied torque already moves the drums with h''(0):
        # hold zeta_0 - I h''(0), so that the first output is still the applied torque.
        ramp.zeta_hold = ramp.zeta_hold - gains.inertia * ramp.hold(0.0)[2]
        return ramp, np.zeros(len(ramp.offset))
    return None, initial_controller_state(np.asarray(applied, dtype=float), zeta_rg, zeta_f, gains)


def rejoin_inputs(ramp: RejoinRamp, tick: int, q_ref: np.ndarray, qd_ref: np.ndarray, qdd_rg: np.ndarray,
                  zeta_rg: np.ndarray, zeta_f: np.ndarray, dt: float) -> BlendedInputs:
    """The PID law's inputs at one tick of the ramp (module docstring).

    Args:
        ramp: the ramp.
        tick: k, the tick of the state the inputs are for (not before the ramp's start).
        q_ref: feed-forward reference angles of this tick, rad.
        qd_ref: feed-forward reference velocities, rad/s.
        qdd_rg: rigid reference accelerations, rad/s^2.
        zeta_rg: tension torque set-point, N m.
        zeta_f: friction compensation, N m.
        dt: Delta t_a, s.

    Returns:
        The blended inputs (the feed-forward ones once the ramp is over).

    Raises:
        ValueError: a tick before the ramp's start.
    """
    if tick < ramp.start:
        raise ValueError(f'rejoin ramp starts at tick {ramp.start}, asked for tick {tick}')
    u = min(1.0, (tick - ramp.start) / ramp.ticks)
    if u == 1.0:
        return BlendedInputs(q_ref, qd_ref, qdd_rg, zeta_rg, zeta_f)
    span = ramp.ticks * dt
    p = u ** 3 * (10.0 - 15.0 * u + 6.0 * u * u)
    pd = 30.0 * u * u * (1.0 - u) ** 2 / span
    pdd = 60.0 * u * (1.0 - u) * (1.0 - 2.0 * u) / span ** 2
    h, hd, hdd = ramp.hold((tick - ramp.start) * dt)
    d = q_ref - h
    return BlendedInputs(
        q_ref=h + p * d,
        qd_ref=hd + p * (qd_ref - hd) + pd * d,
        qdd_rg=hdd + p * (qdd_rg - hdd) + 2.0 * pd * (qd_ref - hd) + pdd * d,
        zeta_rg=ramp.zeta_hold + p * (zeta_rg - ramp.zeta_hold),
        zeta_f=p * zeta_f,
    )
