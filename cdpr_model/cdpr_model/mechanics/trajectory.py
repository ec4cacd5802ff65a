"""Desired end-effector motions: quintic point-to-point (Eq. 18-19), via points, sampled at Delta t_b.

Each motion gives pose / twist / acceleration arrays; a point-to-point segment may end in a pause.

Every pose coordinate (Euler angles included) follows the same quintic profile; for a rigid body the
twist holds the base-frame angular velocity omega = E(o) o' and its derivative E o'' + E' o'.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from cdpr_model.mechanics.kinematics import angular_velocity_map

__all__ = ['SampledTrajectory', 'Segment', 'quintic_profile', 'sample_segments', 'point_to_point']


def quintic_profile(t: np.ndarray, duration: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """alpha(t) of Eq. (19) with its first two derivatives, clamped to [0, 1] outside [0, t_f].

    beta_5 = 6 / t_f^5, beta_4 = -15 / t_f^4, beta_3 = 10 / t_f^3, the others zero.

    Args:
        t: times, s.
        duration: t_f, s (> 0).

    Returns:
        (alpha, alpha', alpha'') at t.
    """
    if duration <= 0.0:
        raise ValueError(f'duration must be > 0, got {duration}')
    s = np.clip(np.asarray(t, dtype=float) / duration, 0.0, 1.0)
    inside = (np.asarray(t) > 0.0) & (np.asarray(t) < duration)
    a = s**3 * (10.0 - 15.0 * s + 6.0 * s**2)
    ad = np.where(inside, 30.0 * s**2 * (1.0 - s) ** 2 / duration, 0.0)
    add = np.where(inside, 60.0 * s * (1.0 - s) * (1.0 - 2.0 * s) / duration**2, 0.0)
    return a, ad, add


@dataclass(frozen=True)
class Segment:
    """One rest-to-rest quintic segment to ``goal`` in ``duration`` s, then ``pause`` s at rest."""

    goal: np.ndarray
    duration: float
    pause: float = 0.0


@dataclass(frozen=True)
class SampledTrajectory:
    """A desired motion sampled uniformly."""

    time: np.ndarray            # (N,), s
    pose: np.ndarray            # (N, m), m and rad
    twist: np.ndarray           # (N, m), m/s and rad/s (omega in the base frame)
    acceleration: np.ndarray    # (N, m), m/s^2 and rad/s^2
    dt: float                   # sampling period, s
    motion_end: float           # time the last segment reaches its goal, s (t_f for one segment)

    def __len__(self) -> int:
        return int(self.time.size)


def _euler_to_twist(pose: np.ndarray, rate: np.ndarray, acc: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    twist = rate.copy()
    accel = acc.copy()
    for k in range(pose.shape[0]):
        o, od, odd = pose[k, 3:], rate[k, 3:], acc[k, 3:]
        e = angular_velocity_map(o)
        c1, s1, c2, s2 = np.cos(o[0]), np.sin(o[0]), np.cos(o[1]), np.sin(o[1])
        # dE/dt for E = [[1, 0, s2], [0, c1, -s1 c2], [0, s1, c1 c2]]
        ed = np.array([
            [0.0, 0.0, c2 * od[1]],
            [0.0, -s1 * od[0], -c1 * c2 * od[0] + s1 * s2 * od[1]],
            [0.0, c1 * od[0], -s1 * c2 * od[0] - c1 * s2 * od[1]],
        ])
        twist[k, 3:] = e @ od
        accel[k, 3:] = e @ odd + ed @ od
    return twist, accel


def sample_segments(
    start: np.ndarray, segments: Sequence[Segment], dt: float, t_before: float = 0.0
) -> SampledTrajectory:
    """Sample a chain of rest-to-rest quintic segments (via points) at period dt.

    Args:
        start: initial pose (m, rad); its size is the DOF (3 or 6).
        segments: the via points in order.
        dt: sampling period, s.
        t_before: time at rest at ``start`` before t = 0, s (sampled from -t_before).

    Returns:
        The sampled trajectory; time 0 is the start of the first segment.

    Raises:
        ValueError: non-finite or mis-sized poses, non-positive durations or dt.
    """
    start = np.asarray(start, dtype=float)
    if start.ndim != 1 or start.size not in (3, 6) or not np.all(np.isfinite(start)):
        raise ValueError(f'start pose must be 3 or 6 finite numbers, got {start.tolist()}')
    if not (dt > 0.0 and np.isfinite(dt)):
        raise ValueError(f'dt must be > 0, got {dt}')
    if not segments:
        raise ValueError('at least one segment is needed')
    total = sum(s.duration + s.pause for s in segments)
    n_before = int(round(t_before / dt))
    n_after = int(round(total / dt))
    time = np.arange(-n_before, n_after + 1) * dt
    m = start.size
    pose = np.tile(start, (time.size, 1))
    rate = np.zeros_like(pose)
    acc = np.zeros_like(pose)
    t0 = 0.0
    prev = start
    motion_end = 0.0
    for i, seg in enumerate(segments):
        goal = np.asarray(seg.goal, dtype=float)
        if goal.shape != (m,) or not np.all(np.isfinite(goal)):
            raise ValueError(
                f'segment {i}: goal must have {m} finite entries, got {np.asarray(seg.goal).tolist()}'
            )
        if not seg.duration > 0.0 or seg.pause < 0.0:
            raise ValueError(f'segment {i}: duration must be > 0 and pause >= 0')
        mask = time >= t0 - 1e-12
        a, ad, add = quintic_profile(time[mask] - t0, seg.duration)
        delta = goal - prev
        pose[mask] = prev + a[:, None] * delta                 # Eq. (18a)/(18b)
        rate[mask] = ad[:, None] * delta
        acc[mask] = add[:, None] * delta
        motion_end = t0 + seg.duration
        t0 += seg.duration + seg.pause
        prev = goal
    if m == 6:
        twist, accel = _euler_to_twist(pose, rate, acc)
    else:
        twist, accel = rate, acc
    return SampledTrajectory(time, pose, twist, accel, dt, motion_end)


def point_to_point(
    start: np.ndarray, goal: np.ndarray, duration: float, pause: float, dt: float, t_before: float = 0.0
) -> SampledTrajectory:
    """The paper's motion (Sec. 4.2): quintic from ``start`` to ``goal`` in t_f, then a pause.

    Args:
        start: p1 (pose), m (and rad).
        goal: p2, m (and rad).
        duration: t_f, s.
        pause: time at p2, s.
        dt: sampling period, s.
        t_before: rest time before t = 0, s.

    Returns:
        The sampled trajectory.
    """
    return sample_segments(start, [Segment(np.asarray(goal, dtype=float), duration, pause)], dt, t_before)
