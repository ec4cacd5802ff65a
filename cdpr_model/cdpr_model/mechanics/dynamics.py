"""End-effector dynamics, Eq. (4): M(x) t' + C(x, t) t = W tau + w_g + w_e.

Point mass (dof 3): M = m I3, C = 0. Rigid body (dof 6), Newton-Euler about the centre of mass P
(the paper assumes it coincides with the geometric centre), twist t = [v, omega] with omega in the
base frame: M = diag(m I3, R Ip R^T), C t = [0, omega x (R Ip R^T) omega].
"""

from __future__ import annotations

import numpy as np

from cdpr_model.mechanics.kinematics import rotation_matrix
from cdpr_model.mechanics.robot import Robot

__all__ = ['coriolis_matrix', 'external_wrench', 'gravity_wrench', 'mass_matrix']


def _skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def mass_matrix(robot: Robot, x: np.ndarray) -> np.ndarray:
    """M(x) of Eq. (4).

    Args:
        robot: the robot.
        x: pose (m, rad).

    Returns:
        (m, m) mass matrix, kg and kg m^2.
    """
    if robot.dof == 3:
        return robot.mass * np.eye(3)
    r = rotation_matrix(np.asarray(x, dtype=float)[3:])
    m = np.zeros((6, 6))
    m[:3, :3] = robot.mass * np.eye(3)
    m[3:, 3:] = r @ robot.inertia @ r.T
    return m


def coriolis_matrix(robot: Robot, x: np.ndarray, t: np.ndarray) -> np.ndarray:
    """C(x, t) of Eq. (4), such that C t = [0, omega x I_b omega].

    Args:
        robot: the robot.
        x: pose (m, rad).
        t: twist [v, omega] (m/s, rad/s).

    Returns:
        (m, m) matrix.
    """
    if robot.dof == 3:
        return np.zeros((3, 3))
    r = rotation_matrix(np.asarray(x, dtype=float)[3:])
    c = np.zeros((6, 6))
    c[3:, 3:] = _skew(np.asarray(t, dtype=float)[3:]) @ (r @ robot.inertia @ r.T)
    return c


def gravity_wrench(robot: Robot) -> np.ndarray:
    """w_g of Eq. (4): the weight applied at P (no moment, P is the centre of mass).

    Args:
        robot: the robot.

    Returns:
        (m,) wrench, N (and N m).
    """
    f = robot.mass * robot.gravity
    return f if robot.dof == 3 else np.concatenate([f, np.zeros(3)])


def external_wrench(
    robot: Robot,
    x: np.ndarray,
    t: np.ndarray,
    td: np.ndarray,
    w_e: np.ndarray | None = None,
) -> np.ndarray:
    """External wrench w_ex = w_g + w_e - M t' - C t of Eq. (5), balanced by W tau + w_ex = 0.

    Args:
        robot: the robot.
        x: pose.
        t: twist.
        td: twist derivative (acceleration).
        w_e: other applied wrench (default zero).

    Returns:
        (m,) wrench.
    """
    t = np.asarray(t, dtype=float)
    w: np.ndarray = (
        gravity_wrench(robot)
        - mass_matrix(robot, x) @ np.asarray(td, dtype=float)
        - coriolis_matrix(robot, x, t) @ t
    )
    if w_e is not None:
        w = w + np.asarray(w_e, dtype=float)
    return w
