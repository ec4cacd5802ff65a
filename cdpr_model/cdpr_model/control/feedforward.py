"""The feed-forward unit of Sec. 3.1.3 along a whole desired motion (computed off-line, Sec. 3.2).

From the desired pose, twist and acceleration it computes: the tension distribution tau_rg (Eq. 5),
the torque set-point zeta_rg = -chi tau_rg (pay-out positive torques), the rigid joint motion
q_rg = l(x_rg) / chi (Eq. 2) with its derivatives, and the friction compensation zeta_f (Eq. 9).
The reference models in :mod:`cdpr_model.reference.models` then give q_ref.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from enum import StrEnum

import numpy as np

from cdpr_model.mechanics.actuation import friction_torque
from cdpr_model.mechanics.dynamics import external_wrench, gravity_wrench
from cdpr_model.mechanics.elastic import elasto_static_elongation
from cdpr_model.mechanics.kinematics import cable_geometry, cable_geometry_batch, rotation_matrix
from cdpr_model.mechanics.robot import Robot
from cdpr_model.mechanics.sagging import sagging_cables
from cdpr_model.mechanics.tension_distribution import TensionDistribution
from cdpr_model.mechanics.trajectory import SampledTrajectory

__all__ = [
    'STREAMABLE_MODELS',
    'InfeasibleTrajectoryError',
    'RigidFeedforward',
    'SampleReference',
    'rigid_feedforward',
    'sample_feedforward',
]


class InfeasibleTrajectoryError(ValueError):
    """A desired motion cannot be followed with tensions inside [tau_min, tau_max]."""

    def __init__(self, sample: int, time: float, reason: str) -> None:
        super().__init__(f'trajectory infeasible at sample {sample} (t = {time:.4f} s): {reason}')
        self.sample = sample
        self.time = time
        self.reason = reason


@dataclass(frozen=True)
class RigidFeedforward:
    """Rigid feed-forward quantities along a trajectory (N samples of Delta t_b)."""

    trajectory: SampledTrajectory
    lengths: np.ndarray         # l_rg (N, n), m
    q_rg: np.ndarray            # (N, n), rad
    qd_rg: np.ndarray           # (N, n), rad/s
    qdd_rg: np.ndarray          # (N, n), rad/s^2
    tensions: np.ndarray        # tau_rg (N, n), N
    zeta_rg: np.ndarray         # (N, n), N m
    zeta_f: np.ndarray          # (N, n), N m
    method: str                 # tension distribution method used
    tensions_exit: np.ndarray | None = None     # (N, n), N, at the drums' end: elastic catenaries only
    unstrained: np.ndarray | None = None        # (N, n), m, the catenaries' elasto-static lengths

    @property
    def min_tension(self) -> float:
        """Lowest tension along the motion, N."""
        return float(np.min(self.tensions))


def _external_wrench_batch(robot: Robot, traj: SampledTrajectory) -> np.ndarray:
    wg = gravity_wrench(robot)
    if robot.dof == 3:
        return wg[None, :] - robot.mass * traj.acceleration
    out = np.empty_like(traj.acceleration)
    for k in range(len(traj)):
        r = rotation_matrix(traj.pose[k, 3:])
        ib = r @ robot.inertia @ r.T
        w = traj.twist[k, 3:]
        out[k, :3] = wg[:3] - robot.mass * traj.acceleration[k, :3]
        out[k, 3:] = -(ib @ traj.acceleration[k, 3:]) - np.cross(w, ib @ w)
    return out


def _reject_first(traj: SampledTrajectory, bad: np.ndarray, why: Callable[[int, int], str]) -> None:
    """Raise for the first sample k (and cable i) where ``bad[k, i]``, with ``why(k, i)``."""
    if np.any(bad):
        k, i = (int(v[0]) for v in np.nonzero(bad))
        raise InfeasibleTrajectoryError(k, float(traj.time[k]), why(k, i))


def rigid_feedforward(
    robot: Robot,
    traj: SampledTrajectory,
    method: str = 'auto',
    solver: str | None = None,
    friction_velocity_scale: float = 1.0,
) -> RigidFeedforward:
    """Tension distribution and rigid joint references along a desired motion.

    Args:
        robot: the robot.
        traj: desired motion sampled at Delta t_b.
        method: tension distribution method (see :mod:`cdpr_model.mechanics.tension_distribution`).
        solver: QP backend for method 'qp'.
        friction_velocity_scale: eps of Eq. (9)'s tanh(q' / eps) used for zeta_f (1: as printed).

    Returns:
        The rigid feed-forward.

    Raises:
        InfeasibleTrajectoryError: a sample needs tensions outside the bounds (never clipped).
        ValueError: malformed trajectory.
    """
    if traj.pose.shape[1] != robot.dof:
        raise ValueError(f'trajectory has {traj.pose.shape[1]} DOF, robot {robot.name!r} has {robot.dof}')
    for name, arr in (('pose', traj.pose), ('twist', traj.twist), ('acceleration', traj.acceleration)):
        if not np.all(np.isfinite(arr)):
            bad = int(np.flatnonzero(~np.all(np.isfinite(arr), axis=1))[0])
            raise InfeasibleTrajectoryError(bad, float(traj.time[bad]), f'{name} is not finite')
    lengths, w = cable_geometry_batch(robot, traj.pose)
    lmin = np.array([c.length_min for c in robot.cables])
    lmax = np.array([c.length_max for c in robot.cables])
    _reject_first(traj, (lengths < lmin) | (lengths > lmax), lambda k, i: (
        f'cable {i}: length {lengths[k, i]:.4g} m outside [length_min, length_max] = '
        f'[{lmin[i]:.4g}, {lmax[i]:.4g}] m (the drum\'s end stops)'))
    chi = robot.actuator.chi
    # dl/dt = -W^T t (Eq. 3 maps the twist to the cable velocities), q' = l' / chi (Eq. 2)
    qd = -np.einsum('kmn,km->kn', w, traj.twist) / chi
    qdd = np.gradient(qd, traj.dt, axis=0, edge_order=2)
    distribution = TensionDistribution(robot.tension_min, robot.tension_max, method, solver)
    batch = distribution.solve_batch(w, _external_wrench_batch(robot, traj))
    failure = batch.first_failure()
    if failure is not None:
        k, why = failure
        raise InfeasibleTrajectoryError(k, float(traj.time[k]), why)
    a = robot.actuator
    zeta_rg = -chi * batch.tensions
    zeta_f = friction_torque(qd, a.dry_friction, a.viscous_friction, friction_velocity_scale)
    # The feed-forward part of Eq. (6) alone must fit the actuators, or the motion cannot be followed.
    torque = zeta_rg + zeta_f + a.inertia * qdd
    _reject_first(traj, np.abs(torque) > a.torque_max, lambda k, i: (
        f'cable {i}: feed-forward torque {torque[k, i]:.4g} N m exceeds torque_max {a.torque_max:.4g} N m'))
    return RigidFeedforward(
        trajectory=traj,
        lengths=lengths,
        q_rg=lengths / chi,
        qd_rg=qd,
        qdd_rg=qdd,
        tensions=batch.tensions,
        zeta_rg=zeta_rg,
        zeta_f=zeta_f,
        method=batch.method,
    )


def static_tensions(robot: Robot, traj: SampledTrajectory, method: str = 'auto', solver: str | None = None
                    ) -> np.ndarray:
    """Tension distribution of the static wrench (the weight alone, Eq. 5 at rest) at each desired pose.

    The other reading of Sec. 3.2.2's elasto-static model: its tau_rg without the inertial terms.

    Args:
        robot: the robot.
        traj: desired motion sampled at Delta t_b (its poses only are used).
        method: tension distribution method.
        solver: QP backend for method 'qp'.

    Returns:
        (N, n) tensions, N.

    Raises:
        InfeasibleTrajectoryError: a pose needs tensions outside the bounds even at rest.
    """
    _, w = cable_geometry_batch(robot, traj.pose)
    w_ex = np.broadcast_to(gravity_wrench(robot), (len(traj), w.shape[1]))
    batch = TensionDistribution(robot.tension_min, robot.tension_max, method, solver).solve_batch(w, w_ex)
    failure = batch.first_failure()
    if failure is not None:
        k, why = failure
        raise InfeasibleTrajectoryError(k, float(traj.time[k]), f'at rest: {why}')
    return batch.tensions


@dataclass(frozen=True)
class TorqueSetpoints:
    """The feed-forward terms of Eq. (6) and (8) along a motion, when they are not the rigid ones."""

    qdd: np.ndarray             # (N, n), rad/s^2, the acceleration in h(t) (Eq. 8; q''_rg by default)
    zeta_rg: np.ndarray         # (N, n), N m, tension torque set-point
    zeta_f: np.ndarray          # (N, n), N m, friction compensation (Eq. 9)


def consistent_setpoints(
    robot: Robot,
    time: np.ndarray,
    q_ref: np.ndarray,
    zeta_rg: np.ndarray,
    friction_velocity_scale: float = 1.0,
) -> TorqueSetpoints:
    """Beyond the paper: the torque set-point of Eq. (6) made consistent with the reference q_ref.

    Eq. (8) feeds I q''_rg forward and Eq. (9) compensates friction at q'_rg, while the loop tracks
    q_ref: the set-point then drives the winches along q_rg and the PID terms fight the difference. Here
    they follow q_ref, I q''_ref + zeta_f(q'_ref) + zeta_rg, so that e = 0 solves the loop when the model
    holds; and every term is advanced by j_beta + 1/2 feedback ticks, the middle of the interval the
    command computed now is held over (zero-order hold after the delay, Sec. 3.1.2).

    Args:
        robot: the robot (actuator inertia and friction, control periods and delay).
        time: (N,) sample times at Delta t_b, s.
        q_ref: (N, n) reference, rad.
        zeta_rg: (N, n) tension torque set-point -chi tau, N m.
        friction_velocity_scale: eps of the friction model, rad/s.

    Returns:
        The set-points, sampled at ``time`` (held at their last value past the end).
    """
    dt = float(time[1] - time[0])
    qd = np.gradient(q_ref, dt, axis=0, edge_order=2)
    qdd = np.gradient(qd, dt, axis=0, edge_order=2)
    a = robot.actuator
    zeta_f = friction_torque(qd, a.dry_friction, a.viscous_friction, friction_velocity_scale)
    ahead = time + (robot.control.delay_ticks + 0.5) * robot.control.dt_feedback

    def advanced(x: np.ndarray) -> np.ndarray:
        return np.stack([np.interp(ahead, time, x[:, i]) for i in range(x.shape[1])], axis=1)

    return TorqueSetpoints(advanced(qdd), advanced(zeta_rg), advanced(zeta_f))


@dataclass(frozen=True)
class SampleReference:
    """Feed-forward of one streamed desired sample (rigid or elasto-static reference only)."""

    q_ref: np.ndarray           # rad
    q_rg: np.ndarray            # rad
    qd_rg: np.ndarray           # rad/s
    qdd_rg: np.ndarray          # rad/s^2 (finite difference with the previous sample)
    tensions: np.ndarray        # N
    zeta_rg: np.ndarray         # N m
    zeta_f: np.ndarray          # N m


class ReferenceModel(StrEnum):
    """The models that give q_ref (Sec. 3.2; docs/experiment.md for the last two)."""

    RIGID = 'rigid'
    ELASTO_STATIC = 'elasto_static'
    ELASTO_STATIC_WEIGHT = 'elasto_static_weight'
    ELASTO_STATIC_CONSISTENT = 'elasto_static_consistent'
    ELASTO_DYNAMIC = 'elasto_dynamic'
    ELASTO_DYNAMIC_EE = 'elasto_dynamic_ee'
    ELASTO_DYNAMIC_ITERATED = 'elasto_dynamic_iterated'


STREAMABLE_MODELS = (ReferenceModel.RIGID.value, ReferenceModel.ELASTO_STATIC.value)


def sample_feedforward(
    robot: Robot,
    pose: np.ndarray,
    twist: np.ndarray,
    acceleration: np.ndarray,
    model: str,
    previous_qd: np.ndarray | None,
    dt: float,
    friction_velocity_scale: float = 1.0,
) -> SampleReference:
    """Feed-forward for one streamed sample, checked as a whole trajectory is (Eq. 2, 5, 9, 12).

    Only models that need no look-ahead can be streamed: ``rigid`` (Eq. 11) and ``elasto_static``
    (Eq. 12); the elasto-dynamic ones simulate the whole motion and need a whole trajectory.

    Args:
        robot: the robot.
        pose: the desired pose, m (and rad).
        twist: its rate, m/s (and rad/s).
        acceleration: its second derivative, m/s^2 (and rad/s^2).
        model: 'rigid' or 'elasto_static'.
        previous_qd: q'_rg of the previous sample (None for the first: q''_rg = 0).
        dt: sample period, s.
        friction_velocity_scale: eps of Eq. (9).

    Returns:
        The sample's references.

    Raises:
        InfeasibleTrajectoryError: non-finite or mis-sized input, infeasible tensions, torque over the limit.
        ValueError: a model that cannot be streamed.
    """
    if model not in STREAMABLE_MODELS:
        raise ValueError(
            f'reference model {model!r} needs a whole trajectory; streamed samples take {STREAMABLE_MODELS}'
        )
    if sagging_cables(robot).any():
        raise ValueError(f'robot {robot.name!r} has sagging cables: their references need a whole trajectory '
                         '(goal_trajectory is refused; goal_pose, goal_path and follow_path serve them)')
    arrays = {'pose': pose, 'twist': twist, 'acceleration': acceleration}
    for name, value in arrays.items():
        a = np.asarray(value, dtype=float)
        if a.shape != (robot.dof,):
            raise InfeasibleTrajectoryError(0, 0.0, f'{name} must have {robot.dof} entries, got {a.size}')
        if not np.all(np.isfinite(a)):
            raise InfeasibleTrajectoryError(0, 0.0, f'{name} is not finite')
    x, t, td = (np.asarray(v, dtype=float) for v in arrays.values())
    g = cable_geometry(robot, x)
    chi = robot.actuator.chi
    res = TensionDistribution(robot.tension_min, robot.tension_max).solve(
        g.wrench_matrix, external_wrench(robot, x, t, td)
    )
    if not res.feasible:
        raise InfeasibleTrajectoryError(0, 0.0, res.message)
    qd = -(g.wrench_matrix.T @ t) / chi
    qdd = np.zeros_like(qd) if previous_qd is None else (qd - previous_qd) / dt
    act = robot.actuator
    zeta_rg = -chi * res.tensions
    zeta_f = friction_torque(qd, act.dry_friction, act.viscous_friction, friction_velocity_scale)
    torque = zeta_rg + zeta_f + act.inertia * qdd
    if np.any(np.abs(torque) > act.torque_max):
        i = int(np.argmax(np.abs(torque)))
        raise InfeasibleTrajectoryError(
            0,
            0.0,
            f'cable {i}: feed-forward torque {torque[i]:.4g} N m exceeds torque_max {act.torque_max:.4g} N m',
        )
    q_rg = g.lengths / chi
    q_ref = (
        q_rg
        if model == 'rigid'
        else q_rg - elasto_static_elongation(g.lengths, res.tensions, robot.axial_rigidity) / chi
    )
    return SampleReference(q_ref, q_rg, qd, qdd, res.tensions, zeta_rg, zeta_f)
