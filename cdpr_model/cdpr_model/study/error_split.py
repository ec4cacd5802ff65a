"""Where an end-effector error comes from: the actuators' tracking or the cables' unforeseen stretch.

Not in the paper. The drums pay out chi q of unstrained cable, so a cable's length is
l(x) = chi q + dl (dl: its elongation), and a reference q_ref anticipates dl_ref = chi (q_rg - q_ref)
(Eq. 10) on the way to l(x_d) = chi q_rg (Eq. 2). Hence, exactly, in cable space

    l(x) - l(x_d) = chi (q - q_ref)  +  (dl - dl_ref)
                    actuators' tracking   cables' part

and through the pseudo-inverse of the pose Jacobian J = dl/dx at x_d each part becomes a platform
displacement. The two parts add up to x - x_d but for the second-order remainder of l around x_d:
total - tracking - cable = -J+ r with r = l(x) - l(x_d) - J (x - x_d); for a point-mass robot
|r_i| <= |x - x_d|^2 / (2 l_i) (the Hessian of a distance has norm 1 / l), which :func:`split_error`
reports as ``bound``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cdpr_model.mechanics.kinematics import cable_geometry_batch
from cdpr_model.mechanics.robot import Robot

__all__ = ['ErrorSplit', 'SplitBasis', 'split_basis', 'split_error']

STEP = 1e-6                     # m (rad): central-difference step of the pose Jacobian


@dataclass(frozen=True)
class ErrorSplit:
    """The end-effector error and its two parts, one row per tick (pose coordinates, m and rad)."""

    total: np.ndarray           # (K, dof), x - x_d
    tracking: np.ndarray        # (K, dof), J+ chi (q - q_ref)
    cable: np.ndarray           # (K, dof), J+ (dl - dl_ref)
    bound: np.ndarray           # (K,), m: bound on |position part of total - tracking - cable| (3-DOF)

    @property
    def residual(self) -> np.ndarray:
        """(K, dof), what the linear split leaves: -J+ r."""
        out: np.ndarray = self.total - self.tracking - self.cable
        return out


def _pose_jacobian(robot: Robot, poses: np.ndarray) -> np.ndarray:
    """dl/dx at each pose, (K, n, dof), by central differences of the exact lengths."""
    k, dof = poses.shape
    jac = np.empty((k, robot.n_cables, dof))
    for j in range(dof):
        step = np.zeros(dof)
        step[j] = STEP
        plus, _ = cable_geometry_batch(robot, poses + step)
        minus, _ = cable_geometry_batch(robot, poses - step)
        jac[:, :, j] = (plus - minus) / (2.0 * STEP)
    return jac


@dataclass(frozen=True)
class SplitBasis:
    """What the split needs of the desired motion alone (the same for every run along it)."""

    pinv: np.ndarray            # (K, dof, n), J+ at x_d
    gain: np.ndarray            # (K,), the 2-norm of J+'s position rows
    lengths: np.ndarray         # (K, n), l(x_d), m


def split_basis(robot: Robot, desired: np.ndarray) -> SplitBasis:
    """The pose Jacobian's pseudo-inverse along the desired poses (K, dof), and its norm."""
    pinv = np.linalg.pinv(_pose_jacobian(robot, desired))
    lengths, _ = cable_geometry_batch(robot, desired)
    return SplitBasis(pinv, np.linalg.norm(pinv[:, :3, :], ord=2, axis=(1, 2)), lengths)


def split_error(
    robot: Robot,
    poses: np.ndarray,
    desired: np.ndarray,
    q: np.ndarray,
    q_ref: np.ndarray,
    q_rg: np.ndarray,
    elongations: np.ndarray,
    basis: SplitBasis | None = None,
) -> ErrorSplit:
    """Split x - x_d into the actuators' tracking part and the cables' part (module docstring).

    Args:
        robot: the model's robot (kinematics, chi).
        poses: (K, dof) platform poses x.
        desired: (K, dof) desired poses x_d.
        q: (K, n) winch angles, rad.
        q_ref: (K, n) the reference the loop tracked, rad.
        q_rg: (K, n) rigid joint angles of x_d, rad (Eq. 2).
        elongations: (K, n) cable elongations l(x) - chi q, m (the plant's own).
        basis: :func:`split_basis` of ``desired``, if already computed.

    Returns:
        The split.
    """
    chi = robot.actuator.chi
    basis = basis if basis is not None else split_basis(robot, desired)
    pinv = basis.pinv
    tracking = np.einsum('kdn,kn->kd', pinv, chi * (q - q_ref))
    cable = np.einsum('kdn,kn->kd', pinv, elongations - chi * (q_rg - q_ref))
    total = poses - desired
    moved = np.linalg.norm(total[:, :3], axis=1)
    remainder = moved[:, None] ** 2 / (2.0 * basis.lengths)           # |r_i| bound, point mass
    bound = basis.gain * np.linalg.norm(remainder, axis=1)
    if robot.dof != 3:
        bound = np.full(len(total), np.nan)            # rotations: no closed-form bound stated
    return ErrorSplit(total, tracking, cable, bound)
