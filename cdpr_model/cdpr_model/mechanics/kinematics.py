"""Kinematics: rotations, cable lengths (Eq. 1), wrench matrix (Eq. 3), winches (Eq. 2), forward kinematics.

Euler convention: o = [phi, theta, psi], R = Rx(phi) Ry(theta) Rz(psi) (rotations about the moving
x, then y, then z axes). Twists are t = [v, omega] with omega the angular velocity in the base frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from cdpr_model.mechanics.robot import Robot

__all__ = [
    'CableGeometry',
    'angular_velocity_map',
    'cable_geometry',
    'cable_geometry_batch',
    'cable_lengths',
    'euler_rotation',
    'forward_kinematics',
    'joint_angles',
    'rotation_matrix',
    'rotation_vector_matrix',
    'wrench_matrix',
]


@numba.njit(cache=True)
def euler_rotation(phi: float, theta: float, psi: float) -> np.ndarray:
    """bR_p = Rx(phi) Ry(theta) Rz(psi), compiled: the one rotation of the library and the kernels."""
    c1, c2, c3 = np.cos(phi), np.cos(theta), np.cos(psi)
    s1, s2, s3 = np.sin(phi), np.sin(theta), np.sin(psi)
    r = np.empty((3, 3))
    r[0, 0] = c2 * c3
    r[0, 1] = -c2 * s3
    r[0, 2] = s2
    r[1, 0] = c1 * s3 + s1 * s2 * c3
    r[1, 1] = c1 * c3 - s1 * s2 * s3
    r[1, 2] = -s1 * c2
    r[2, 0] = s1 * s3 - c1 * s2 * c3
    r[2, 1] = s1 * c3 + c1 * s2 * s3
    r[2, 2] = c1 * c2
    return r


def rotation_matrix(o: np.ndarray) -> np.ndarray:
    """bR_p from Euler angles o = [phi, theta, psi], R = Rx(phi) Ry(theta) Rz(psi).

    Args:
        o: Euler angles, rad.

    Returns:
        3x3 rotation matrix from the platform frame to the base frame.
    """
    r: np.ndarray = euler_rotation(float(o[0]), float(o[1]), float(o[2]))
    return r


def orientation_quaternion(o: np.ndarray) -> tuple[float, float, float, float]:
    """The unit quaternion (x, y, z, w) of :func:`rotation_matrix` (``geometry_msgs/Quaternion`` order).

    Args:
        o: Euler angles [phi, theta, psi], rad (R = Rx(phi) Ry(theta) Rz(psi)).

    Returns:
        x, y, z, w with w >= 0.
    """
    half = 0.5 * np.asarray(o, dtype=float)
    c, s = np.cos(half), np.sin(half)
    # q = qx(phi) * qy(theta) * qz(psi), the product of the elementary rotations in the order of R
    w = c[0] * c[1] * c[2] - s[0] * s[1] * s[2]
    x = s[0] * c[1] * c[2] + c[0] * s[1] * s[2]
    y = c[0] * s[1] * c[2] - s[0] * c[1] * s[2]
    z = c[0] * c[1] * s[2] + s[0] * s[1] * c[2]
    sign = -1.0 if w < 0.0 else 1.0
    return float(sign * x), float(sign * y), float(sign * z), float(sign * w)


def euler_from_quaternion(x: float, y: float, z: float, w: float) -> np.ndarray:
    """The XYZ Euler angles [phi, theta, psi] of a quaternion: :func:`orientation_quaternion` inverted.

    Args:
        x: quaternion x (the quaternion is normalised here).
        y: quaternion y.
        z: quaternion z.
        w: quaternion w.

    Returns:
        Euler angles, rad, theta in [-pi/2, pi/2].

    Raises:
        ValueError: not finite, or of zero norm.
    """
    q = np.array([x, y, z, w], dtype=float)
    norm = float(np.linalg.norm(q))
    if not np.all(np.isfinite(q)) or norm == 0.0:
        raise ValueError(f'orientation must be a finite non-zero quaternion, got {q.tolist()}')
    x, y, z, w = q / norm
    r02 = 2 * (x * z + y * w)
    r12, r22 = 2 * (y * z - x * w), 1 - 2 * (x * x + y * y)
    r01, r00 = 2 * (x * y - z * w), 1 - 2 * (y * y + z * z)
    return np.array([np.arctan2(-r12, r22), np.arcsin(np.clip(r02, -1.0, 1.0)), np.arctan2(-r01, r00)])


def angular_velocity_map(o: np.ndarray) -> np.ndarray:
    """E(o) with omega = E(o) do/dt for the XYZ Euler angles of :func:`rotation_matrix`.

    Args:
        o: Euler angles, rad.

    Returns:
        3x3 matrix mapping Euler angle rates (rad/s) to the base-frame angular velocity (rad/s).
    """
    c1, c2 = np.cos(o[0]), np.cos(o[1])
    s1, s2 = np.sin(o[0]), np.sin(o[1])
    return np.array([[1.0, 0.0, s2], [0.0, c1, -s1 * c2], [0.0, s1, c1 * c2]])


def rotation_vector_matrix(rv: np.ndarray) -> np.ndarray:
    """Rotation matrix of a rotation vector (Rodrigues), used for small pose perturbations.

    Args:
        rv: rotation vector, rad.

    Returns:
        3x3 rotation matrix.
    """
    angle = float(np.linalg.norm(rv))
    k = np.array([[0.0, -rv[2], rv[1]], [rv[2], 0.0, -rv[0]], [-rv[1], rv[0], 0.0]])
    if angle < 1e-12:
        first: np.ndarray = np.eye(3) + k
        return first
    k /= angle
    r: np.ndarray = np.eye(3) + np.sin(angle) * k + (1.0 - np.cos(angle)) * (k @ k)
    return r


@dataclass(frozen=True)
class CableGeometry:
    """Cable geometry at one pose."""

    lengths: np.ndarray         # l_i, m, Eq. (1)
    unit_vectors: np.ndarray    # d_i (n, 3), from A_i towards B_i, Eq. (3)
    anchors_base: np.ndarray    # bR_p a_i (n, 3), m
    wrench_matrix: np.ndarray   # W (m, n), Eq. (3)


def _split(robot: Robot, x: np.ndarray, rotation: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    x = np.asarray(x, dtype=float)
    if x.shape != (robot.dof,):
        raise ValueError(f'pose must have {robot.dof} entries for robot {robot.name!r}, got shape {x.shape}')
    if not np.all(np.isfinite(x)):
        raise ValueError(f'pose must be finite, got {x.tolist()}')
    if robot.dof == 3:
        return x, np.zeros((robot.n_cables, 3))
    r = rotation_matrix(x[3:]) if rotation is None else rotation
    return x[:3], robot.anchor_points @ r.T


def cable_geometry(robot: Robot, x: np.ndarray, rotation: np.ndarray | None = None) -> CableGeometry:
    """Cable lengths, unit vectors and wrench matrix at pose x (Eq. 1 and Eq. 3).

    Args:
        robot: the robot.
        x: pose [p, o] (m, rad); only p for a point mass.
        rotation: optional platform rotation overriding the Euler angles in x.

    Returns:
        The cable geometry; ``wrench_matrix`` has 3 rows for a point mass, 6 for a rigid body.

    Raises:
        ValueError: wrong size, non-finite pose, or a zero-length cable.
    """
    p, a_base = _split(robot, x, rotation)
    vec = robot.exit_points - p - a_base            # from A_i to B_i
    lengths = np.sqrt(np.einsum('ij,ij->i', vec, vec))
    if np.any(lengths < 1e-9):
        raise ValueError(f'cable of zero length at pose {np.asarray(x).tolist()}')
    d = vec / lengths[:, None]
    if robot.dof == 3:
        w = d.T.copy()
    else:
        w = np.vstack([d.T, np.cross(a_base, d).T])
    return CableGeometry(lengths, d, a_base, w)


def cable_lengths(robot: Robot, x: np.ndarray) -> np.ndarray:
    """Cable lengths l_i = ||p - b_i + bR_p a_i||, Eq. (1).

    Args:
        robot: the robot.
        x: pose, m (and rad).

    Returns:
        l, m.
    """
    return cable_geometry(robot, x).lengths


def wrench_matrix(robot: Robot, x: np.ndarray) -> np.ndarray:
    """Wrench matrix W(x) of Eq. (3).

    Args:
        robot: the robot.
        x: pose, m (and rad).

    Returns:
        W, shape (m, n).
    """
    return cable_geometry(robot, x).wrench_matrix


def joint_angles(robot: Robot, lengths: np.ndarray) -> np.ndarray:
    """Winch model of Eq. (2), q = l / chi (pay-out positive).

    Args:
        robot: the robot.
        lengths: cable lengths, m.

    Returns:
        q, rad.
    """
    return np.asarray(lengths, dtype=float) / robot.actuator.chi


def forward_kinematics(
    robot: Robot, lengths: np.ndarray, guess: np.ndarray, tol: float = 1e-12
) -> np.ndarray:
    """Numerical forward kinematics: the pose whose cable lengths best match ``lengths``.

    Solves min ||l(x) - lengths||^2 by Gauss-Newton (scipy least squares) from ``guess``; for a
    redundant robot the lengths are generally inconsistent and this is their least-squares pose.

    Args:
        robot: the robot.
        lengths: target cable lengths, m.
        guess: starting pose.
        tol: tolerance on the step and the residual.

    Returns:
        The pose x.

    Raises:
        ValueError: the solver did not converge.
    """
    target = np.asarray(lengths, dtype=float)

    def residual(x: np.ndarray) -> np.ndarray:
        r: np.ndarray = cable_lengths(robot, x) - target
        return r

    def jac(x: np.ndarray) -> np.ndarray:
        g = cable_geometry(robot, x)
        # dl/dx = -W^T for the translational part; the rotational part maps through E(o).
        jt = -g.wrench_matrix.T
        if robot.dof == 6:
            jt = jt.copy()
            jt[:, 3:] = jt[:, 3:] @ angular_velocity_map(x[3:])
        return jt

    from scipy import optimize  # here: most callers never solve the forward kinematics

    sol = optimize.least_squares(
        residual, np.asarray(guess, dtype=float), jac=jac, xtol=tol, ftol=tol, gtol=tol
    )
    if not sol.success:
        raise ValueError(f'forward kinematics did not converge: {sol.message}')
    x: np.ndarray = sol.x
    return x


def cable_geometry_batch(robot: Robot, poses: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Cable lengths and wrench matrices along a trajectory (Eq. 1 and Eq. 3, N poses at once).

    Args:
        robot: the robot.
        poses: (N, m) poses.

    Returns:
        (lengths (N, n) in m, W (N, m, n)).

    Raises:
        ValueError: wrong shape or non-finite poses.
    """
    poses = np.asarray(poses, dtype=float)
    if poses.ndim != 2 or poses.shape[1] != robot.dof:
        raise ValueError(f'poses must be (N, {robot.dof}), got {poses.shape}')
    if not np.all(np.isfinite(poses)):
        bad = int(np.flatnonzero(~np.all(np.isfinite(poses), axis=1))[0])
        raise ValueError(f'pose {bad} is not finite: {poses[bad].tolist()}')
    if robot.dof == 3:
        vec = robot.exit_points[None, :, :] - poses[:, None, :]
        lengths = np.linalg.norm(vec, axis=2)
        return lengths, np.swapaxes(vec / lengths[..., None], 1, 2)
    rot = np.array([rotation_matrix(o) for o in poses[:, 3:]])                   # (N, 3, 3)
    a_base = np.einsum('kij,nj->kni', rot, robot.anchor_points)                  # bR_p a_i
    vec = robot.exit_points[None, :, :] - poses[:, None, :3] - a_base
    lengths = np.linalg.norm(vec, axis=2)
    if np.any(lengths < 1e-9):
        bad = int(np.flatnonzero(np.any(lengths < 1e-9, axis=1))[0])
        raise ValueError(f'cable of zero length at pose {poses[bad].tolist()}')
    d = vec / lengths[..., None]
    return lengths, np.concatenate([np.swapaxes(d, 1, 2), np.swapaxes(np.cross(a_base, d), 1, 2)], axis=1)
