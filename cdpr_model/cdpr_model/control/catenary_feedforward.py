"""The feed-forward of a robot with elastic-catenary cables: end tangents, both ends' tensions, lengths.

Along a desired motion, each sample's tension distribution (Eq. 5) and each catenary's unstrained length
hold the desired pose under the motion's wrench (gravity and inertia) with the cables' own weight
(:func:`~cdpr_model.mechanics.sagging.sagging_statics`, all samples at once). The drums carry the exit
ends, so zeta_rg = -chi tau_exit (Eq. 6 with the drum's tension). The cables are quasi-static: their own
inertia and transverse modes are neglected.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from cdpr_model.control.feedforward import (
    InfeasibleTrajectoryError,
    RigidFeedforward,
    _external_wrench_batch,
    _reject_first,
)
from cdpr_model.mechanics.robot import Robot
from cdpr_model.mechanics.sagging import sagging_cables, sagging_statics

__all__ = ['catenary_feedforward']


def catenary_feedforward(robot: Robot, rigid: RigidFeedforward, law: str, method: str = 'auto',
                         solver: str | None = None) -> RigidFeedforward:
    """``rigid`` with the catenaries' tensions, exit tensions, unstrained lengths and torque set-points.

    ``q_rg`` stays the chords' (a rigid cable does not sag); ``unstrained`` is what the elasto-static
    reference pays out to hold each desired pose (sag and stretch compensated together). A robot without
    sagging cables gets ``rigid`` back.

    Args:
        robot: the robot (gravity along -z).
        rigid: the straight cables' feed-forward along the motion (:func:`rigid_feedforward`).
        law: the cables' law, element by element (``eq13`` or ``linear``).
        method: tension distribution method.
        solver: QP backend for method ``qp``.

    Raises:
        InfeasibleTrajectoryError: tensions out of bounds at either end, no catenary holding a sample,
            or a torque over the limit.
    """
    if not sagging_cables(robot).any():
        return rigid
    traj = rigid.trajectory
    try:
        st = sagging_statics(robot, traj.pose, _external_wrench_batch(robot, traj), law, method, solver)
    except ValueError as exc:
        raise InfeasibleTrajectoryError(0, float(traj.time[0]), str(exc)) from exc
    bad = np.flatnonzero(~st.feasible)
    if bad.size:
        k = int(bad[0])
        raise InfeasibleTrajectoryError(k, float(traj.time[k]), f'{st.messages[k]} (bounds at both ends of '
                                        'the catenaries)')
    zeta_rg = -robot.actuator.chi * st.tensions_exit
    act = robot.actuator
    torque = zeta_rg + rigid.zeta_f + act.inertia * rigid.qdd_rg
    _reject_first(traj, np.abs(torque) > act.torque_max, lambda k, i: (
        f'cable {i}: feed-forward torque {torque[k, i]:.4g} N m exceeds torque_max {act.torque_max:.4g} N m'))
    return replace(rigid, tensions=st.tensions, zeta_rg=zeta_rg, tensions_exit=st.tensions_exit,
                   unstrained=st.unstrained_lengths)
