"""Goals from other software (beyond the paper): the desired motion re-aimed at a goal pose.

A goal replaces the rest of the present motion from a switch sample on: a quintic from the desired state
there (pose, speed and acceleration, so the motion stays continuous in all three) to the goal at rest,
then held. Its duration is given, or the shortest (in steps of 10 %) that keeps every coordinate within
a speed and an acceleration limit (Euler angles in rad/s and rad/s^2 with the same numbers), or within
the peaks of the motion it replaces where these are higher (a motion at speed cannot slow down within
any limit).

A via-point motion (:func:`retarget_via`) goes from the same switch state through poses at given times
(or, untimed, at times from the limits) to rest at the last one: one quintic per segment, with the
speed at each via point the mean slope of its two segments and no acceleration there, so position,
speed and acceleration stay continuous.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from cdpr_model.mechanics.kinematics import angular_velocity_map, euler_from_quaternion
from cdpr_model.mechanics.trajectory import SampledTrajectory, _euler_to_twist

__all__ = [
    'GoalLimits', 'end_sample', 'goal_vector', 'quintic', 'quintic_to_rest', 'retarget', 'retarget_via',
    'stop_goal',
]

_LONGER = 1.1           # duration factor per step of the search
_COARSE = 16            # samples between the first look at a duration's peaks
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


def quintic(
    p0: np.ndarray, v0: np.ndarray, a0: np.ndarray, p1: np.ndarray, v1: np.ndarray, a1: np.ndarray,
    duration: float, s: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The quintic from (p0, v0, a0) at s = 0 to (p1, v1, a1) at s = ``duration``, at times s (K,) in it.

    Returns:
        Position, speed and acceleration, each (K, m).
    """
    big_t = float(duration)
    d = p1 - p0
    c3 = (20.0 * d - (8.0 * v1 + 12.0 * v0) * big_t - (3.0 * a0 - a1) * big_t**2) / (2.0 * big_t**3)
    c4 = (-30.0 * d + (14.0 * v1 + 16.0 * v0) * big_t + (3.0 * a0 - 2.0 * a1) * big_t**2) / (2.0 * big_t**4)
    c5 = (12.0 * d - 6.0 * (v1 + v0) * big_t + (a1 - a0) * big_t**2) / (2.0 * big_t**5)
    x = np.asarray(s, dtype=float)[:, None]
    p = p0 + v0 * x + 0.5 * a0 * x**2 + c3 * x**3 + c4 * x**4 + c5 * x**5
    v = v0 + a0 * x + 3.0 * c3 * x**2 + 4.0 * c4 * x**3 + 5.0 * c5 * x**4
    a = a0 + 6.0 * c3 * x + 12.0 * c4 * x**2 + 20.0 * c5 * x**3
    return p, v, a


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


def _switch_state(traj: SampledTrajectory, switch: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pose, coordinate speed and acceleration where a goal takes over (at rest past the motion's end).

    Raises:
        ValueError: a negative switch.
    """
    if switch < 0:
        raise ValueError(f'switch must be >= 0, got {switch}')
    m, last = traj.pose.shape[1], len(traj) - 1
    k = min(switch, last)
    v0, a0 = _coordinate_rates(traj, k) if switch <= last else (np.zeros(m), np.zeros(m))
    return traj.pose[k], v0, a0


def stop_goal(traj: SampledTrajectory, switch: int, max_acceleration: float) -> np.ndarray:
    """Where ``traj`` comes to rest from sample ``switch`` within ``max_acceleration``: p + 3 v |v| / (4 a).

    :func:`retarget` goes to rest on a quintic (zero speed and acceleration at the end). From speed v, the
    quintic over T = 1.5 |v| / a peaks at deceleration a and covers v T / 2 = 3 v |v| / (4 a) without
    reversing (a constant deceleration a would take v |v| / (2 a), with a jerk at both ends). Each pose
    coordinate is stopped so; the retarget to this pose from ``switch`` is the smooth stop.

    Raises:
        ValueError: a deceleration that is not positive, or a negative switch.
    """
    if not max_acceleration > 0.0:
        raise ValueError(f'max_acceleration must be positive, got {max_acceleration}')
    p0, v0, _ = _switch_state(traj, switch)
    stop: np.ndarray = p0 + 0.75 * v0 * np.abs(v0) / max_acceleration
    return stop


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
    p0, v0, a0 = _switch_state(traj, switch)
    last = len(traj) - 1
    k = min(switch, last)
    dt = traj.dt
    duration = limits.duration
    if duration <= 0.0:
        rest = slice(k, None) if switch <= last else slice(0, 0)
        speed_cap = max(limits.max_speed, float(np.max(np.abs(traj.twist[rest]), initial=0.0)))
        accel_cap = max(limits.max_acceleration, float(np.max(np.abs(traj.acceleration[rest]), initial=0.0)))
        duration = 4 * dt          # from short to long: with a start speed, longer is not always slower

        def within(t: np.ndarray) -> bool:
            _, v, a = quintic_to_rest(p0, v0, a0, goal, duration, t)
            return bool(np.max(np.abs(v)) <= speed_cap * (1 + 1e-9)
                        and np.max(np.abs(a)) <= accel_cap * (1 + 1e-9))

        while True:
            t = np.arange(int(np.ceil(duration / dt)) + 1) * dt
            # every 16th sample first: a duration over the limits there is over them at every sample
            if within(t[::_COARSE]) and within(t):
                break
            duration *= _LONGER
            if duration > MAX_DURATION:
                raise ValueError(
                    f'the motion to {goal.tolist()} needs over {MAX_DURATION:g} s within {limits}')
    elif duration > MAX_DURATION:
        raise ValueError(f'goal duration {duration:g} s is over {MAX_DURATION:g} s')
    t = np.arange(int(np.ceil(duration / dt)) + 1) * dt
    pose, rate, acc = quintic_to_rest(p0, v0, a0, goal, duration, t)
    return _splice(traj, switch, t, duration, pose, rate, acc)


def _splice(
    traj: SampledTrajectory, switch: int, t: np.ndarray, duration: float, pose: np.ndarray,
    rate: np.ndarray, acc: np.ndarray,
) -> SampledTrajectory:
    """``traj`` up to ``switch``, then the new part sampled at ``t`` (pose-coordinate rates)."""
    m, last, dt = traj.pose.shape[1], len(traj) - 1, traj.dt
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


def _rest_to_rest_duration(d: np.ndarray, limits: GoalLimits, dt: float) -> float:
    """The shortest rest-to-rest quintic over distances d within the limits (peaks 1.875 d/T, 5.774 d/T^2)."""
    worst = float(np.max(np.abs(d), initial=0.0))
    return max(4 * dt, 1.875 * worst / limits.max_speed, math.sqrt(5.7735 * worst / limits.max_acceleration))


def retarget_via(
    traj: SampledTrajectory, switch: int, times: np.ndarray, poses: np.ndarray, limits: GoalLimits
) -> SampledTrajectory:
    """The motion ``traj`` up to sample ``switch``, then through ``poses`` at ``times`` to rest at the last.

    Args:
        traj: the present desired motion; past its end it rests at its last sample.
        switch: first sample that changes.
        times: s from the switch at which each pose is reached, increasing from > 0; all zero: untimed,
            each segment as long as a rest-to-rest quintic within ``limits`` needs, all of them longer
            in 10 % steps until the motion keeps the limits (or the switch state's higher ones).
        poses: (N, m) poses, m (and XYZ Euler angles, rad).
        limits: speed and acceleration limits (untimed only).

    Returns:
        The new motion, on traj's time axis; ``motion_end`` is when the last pose is reached.

    Raises:
        ValueError: no pose, poses of the wrong size or not finite, times not increasing from > 0, or a
            motion longer than ``MAX_DURATION``.
    """
    m = traj.pose.shape[1]
    poses = np.asarray(poses, dtype=float)
    times = np.asarray(times, dtype=float)
    if poses.ndim != 2 or poses.shape[1] != m or len(poses) == 0 or not np.all(np.isfinite(poses)):
        raise ValueError(f'via points must be one or more poses of {m} finite numbers, got {poses.tolist()}')
    if times.shape != (len(poses),) or not np.all(np.isfinite(times)):
        raise ValueError(f'via points need one finite time each, got {times.tolist()}')
    p0, v0, a0 = _switch_state(traj, switch)
    dt = traj.dt
    points = np.vstack([p0, poses])
    untimed = bool(np.all(times == 0.0))
    if untimed:
        times = np.cumsum([_rest_to_rest_duration(points[i + 1] - points[i], limits, dt)
                           for i in range(len(poses))])
    elif times[0] <= 0.0 or np.any(np.diff(times) <= 0.0):
        raise ValueError(f'via point times must increase from > 0 s, got {times.tolist()} s')
    # untimed: slower in 10 % steps until within the limits (or the start's own speed and acceleration)
    speed_cap = max(limits.max_speed, float(np.max(np.abs(v0))))
    accel_cap = max(limits.max_acceleration, float(np.max(np.abs(a0))))
    while True:
        if times[-1] > MAX_DURATION:
            raise ValueError(f'the via-point motion lasts {times[-1]:g} s, over {MAX_DURATION:g} s')
        t, pose, rate, acc = _through(points, times, v0, a0, dt)
        if not untimed or (np.max(np.abs(rate)) <= speed_cap * (1 + 1e-9)
                           and np.max(np.abs(acc)) <= accel_cap * (1 + 1e-9)):
            break
        times = times * _LONGER
    return _splice(traj, switch, t, times[-1], pose, rate, acc)


def _through(
    points: np.ndarray, times: np.ndarray, v0: np.ndarray, a0: np.ndarray, dt: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Samples every dt of the quintics from points[0] (speed v0, acceleration a0) through points[1:]."""
    m, n = points.shape[1], len(points) - 1
    knots = np.concatenate([[0.0], times])
    speeds = [v0] + [(points[i + 1] - points[i - 1]) / (knots[i + 1] - knots[i - 1]) for i in range(1, n)]
    speeds.append(np.zeros(m))
    accels = [a0] + [np.zeros(m)] * n
    t = np.arange(int(np.ceil(times[-1] / dt)) + 1) * dt
    seg = np.clip(np.searchsorted(knots, t, side='right') - 1, 0, n - 1)
    pose, rate, acc = np.empty((t.size, m)), np.empty((t.size, m)), np.empty((t.size, m))
    for i in range(n):
        sel = seg == i
        s = np.clip(t[sel] - knots[i], 0.0, knots[i + 1] - knots[i])
        pose[sel], rate[sel], acc[sel] = quintic(points[i], speeds[i], accels[i], points[i + 1],
                                                 speeds[i + 1], accels[i + 1], knots[i + 1] - knots[i], s)
    after = t >= times[-1]
    pose[after], rate[after], acc[after] = points[-1], 0.0, 0.0
    return t, pose, rate, acc
