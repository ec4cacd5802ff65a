"""Goals from other software (beyond the paper): the desired motion re-aimed at a goal pose.

A goal replaces the rest of the present motion from a switch sample on: a quintic from the desired state
there (pose, speed and acceleration, so the motion stays continuous in all three) to the goal at rest,
then held. Its duration is given, or the shortest (in steps of 10 %) that keeps every coordinate within
a speed and an acceleration limit (Euler angles in rad/s and rad/s^2 with the same numbers), or within
the peaks of the motion it replaces where these are higher (a motion at speed cannot slow down within
any limit).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cdpr_model.mechanics.kinematics import angular_velocity_map, euler_from_quaternion
from cdpr_model.mechanics.trajectory import SampledTrajectory, _euler_to_twist

__all__ = ['GoalLimits', 'end_sample', 'goal_vector', 'quintic_to_rest', 'retarget']

_LONGER = 1.1           # duration factor per step of the search
MAX_DURATION = 600.0    # s: a goal that needs longer is refused


@dataclass(frozen=True)
class GoalLimits:
    """How fast a goal is approached."""

    max_speed: float = 0.5          # m/s (and rad/s), peak of every coordinate
    max_acceleration: float = 1.0   # m/s^2 (and rad/s^2)
    duration: float = 0.0           # s; > 0: exactly this long, the limits not applied

    def __post_init__(self) -> None:
        if not (self.max_speed > 0.0 and self.max_acceleration > 0.0 and self.duration >= 0.0):
            raise ValueError(f'goal limits must be positive (duration >= 0), got {self}')


def end_sample(traj: SampledTrajectory) -> int:
    """The sample at which a motion reaches its (last) goal: where a goal before it cuts it short."""
    return int(round((traj.motion_end - traj.time[0]) / traj.dt))


def goal_vector(dof: int, position: np.ndarray, quaternion: np.ndarray) -> np.ndarray:
    """A goal as the robot's pose vector: the position (m), for 6 DOF with the XYZ Euler angles (rad).

    A point-mass robot (3 DOF) has no orientation: the quaternion is ignored.

    Raises:
        ValueError: a position that is not 3 finite numbers, or (6 DOF) a quaternion that is no rotation.
    """
    p = np.asarray(position, dtype=float)
    if p.shape != (3,) or not np.all(np.isfinite(p)):
        raise ValueError(f'goal position must be 3 finite numbers, got {p.tolist()}')
    if dof == 3:
        return p
    return np.concatenate([p, euler_from_quaternion(*np.asarray(quaternion, dtype=float))])


def quintic_to_rest(
    p0: np.ndarray, v0: np.ndarray, a0: np.ndarray, p1: np.ndarray, duration: float, t: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The quintic from (p0, v0, a0) at t = 0 to p1 at rest at t = ``duration``; p1 at rest after it.

    Args:
        p0: start position per coordinate, shape (m,).
        v0: start speed, shape (m,).
        a0: start acceleration, shape (m,).
        p1: goal, shape (m,).
        duration: s, > 0.
        t: times, s, shape (K,).

    Returns:
        Position, speed and acceleration at t, each (K, m).
    """
    big_t = float(duration)
    d = p1 - p0
    c3 = (20.0 * d - 12.0 * v0 * big_t - 3.0 * a0 * big_t**2) / (2.0 * big_t**3)
    c4 = (-30.0 * d + 16.0 * v0 * big_t + 3.0 * a0 * big_t**2) / (2.0 * big_t**4)
    c5 = (12.0 * d - 6.0 * v0 * big_t - a0 * big_t**2) / (2.0 * big_t**5)
    s = np.clip(np.asarray(t, dtype=float), 0.0, big_t)[:, None]
    p = p0 + v0 * s + 0.5 * a0 * s**2 + c3 * s**3 + c4 * s**4 + c5 * s**5
    v = v0 + a0 * s + 3.0 * c3 * s**2 + 4.0 * c4 * s**3 + 5.0 * c5 * s**4
    a = a0 + 6.0 * c3 * s + 12.0 * c4 * s**2 + 20.0 * c5 * s**3
    after = np.asarray(t)[:, None] >= big_t
    return np.where(after, p1, p), np.where(after, 0.0, v), np.where(after, 0.0, a)


def _coordinate_rates(traj: SampledTrajectory, k: int) -> tuple[np.ndarray, np.ndarray]:
    """Pose-coordinate speed and acceleration at sample k (Euler-angle rates from omega for 6 DOF)."""
    rate, acc = traj.twist[k].copy(), traj.acceleration[k].copy()
    if traj.pose.shape[1] == 6:
        o = traj.pose[k, 3:]
        e = angular_velocity_map(o)
        od = np.linalg.solve(e, traj.twist[k, 3:])
        c1, s1, c2, s2 = np.cos(o[0]), np.sin(o[0]), np.cos(o[1]), np.sin(o[1])
        ed = np.array([
            [0.0, 0.0, c2 * od[1]],
            [0.0, -s1 * od[0], -c1 * c2 * od[0] + s1 * s2 * od[1]],
            [0.0, c1 * od[0], -s1 * c2 * od[0] - c1 * s2 * od[1]],
        ])
        rate[3:], acc[3:] = od, np.linalg.solve(e, traj.acceleration[k, 3:] - ed @ od)
    return rate, acc


def retarget(traj: SampledTrajectory, switch: int, goal: np.ndarray, limits: GoalLimits) -> SampledTrajectory:
    """The motion ``traj`` up to sample ``switch``, then to ``goal`` (a rest there from then on).

    Args:
        traj: the present desired motion; past its end it rests at its last sample.
        switch: first sample that changes (samples before it stay as they are).
        goal: pose, m (and XYZ Euler angles, rad), the size of traj's poses.
        limits: duration, or speed and acceleration limits.

    Returns:
        The new motion, on traj's time axis; ``motion_end`` is when the goal is reached.

    Raises:
        ValueError: a goal of the wrong size or not finite, or a negative switch.
    """
    m = traj.pose.shape[1]
    goal = np.asarray(goal, dtype=float)
    if goal.shape != (m,) or not np.all(np.isfinite(goal)):
        raise ValueError(f'goal must be {m} finite numbers, got {goal.tolist()}')
    if switch < 0:
        raise ValueError(f'switch must be >= 0, got {switch}')
    last = len(traj) - 1
    k = min(switch, last)
    p0 = traj.pose[k]
    v0, a0 = _coordinate_rates(traj, k) if switch <= last else (np.zeros(m), np.zeros(m))
    dt = traj.dt
    duration = limits.duration
    if duration <= 0.0:
        rest = slice(k, None) if switch <= last else slice(0, 0)
        speed_cap = max(limits.max_speed, float(np.max(np.abs(traj.twist[rest]), initial=0.0)))
        accel_cap = max(limits.max_acceleration, float(np.max(np.abs(traj.acceleration[rest]), initial=0.0)))
        duration = 4 * dt          # from short to long: with a start speed, longer is not always slower
        while True:
            t = np.arange(int(np.ceil(duration / dt)) + 1) * dt
            _, v, a = quintic_to_rest(p0, v0, a0, goal, duration, t)
            if np.max(np.abs(v)) <= speed_cap * (1 + 1e-9) and np.max(np.abs(a)) <= accel_cap * (1 + 1e-9):
                break
            duration *= _LONGER
            if duration > MAX_DURATION:
                raise ValueError(
                    f'the motion to {goal.tolist()} needs over {MAX_DURATION:g} s within {limits}')
    elif duration > MAX_DURATION:
        raise ValueError(f'goal duration {duration:g} s is over {MAX_DURATION:g} s')
    t = np.arange(int(np.ceil(duration / dt)) + 1) * dt
    pose, rate, acc = quintic_to_rest(p0, v0, a0, goal, duration, t)
    if m == 6:
        twist, accel = _euler_to_twist(pose, rate, acc)
    else:
        twist, accel = rate, acc
    held = max(0, switch - last - 1)         # past the end: rest at the last sample up to the switch

    def before(a: np.ndarray, rest: np.ndarray) -> np.ndarray:
        return np.concatenate([a[:switch], np.tile(rest, (held, 1))])

    n = min(switch, last + 1) + held + t.size
    kept = min(switch, last + 1)
    time = np.concatenate([traj.time[:kept], traj.time[0] + np.arange(kept, n) * dt])
    return SampledTrajectory(
        time,
        np.concatenate([before(traj.pose, traj.pose[last]), pose]),
        np.concatenate([before(traj.twist, np.zeros(m)), twist]),
        np.concatenate([before(traj.acceleration, np.zeros(m)), accel]),
        dt,
        float(time[0] + (n - t.size) * dt + duration),
    )
