"""Elastic cables: Eq. (13), elongation, stiffness, natural frequencies and elastic equilibrium.

The elasto-static elongation is Sec. 3.2.2's, the natural frequencies use the paper's ref. [38] method.

Cable laws (``law``):

* ``'eq13'``: tau = ES dl / (dl + l0), Eq. (13), with dl = l - l0 the elongation and l0 the
  unstrained length (the paper's l_rg), i.e. the strain is taken on the stretched length.
* ``'linear'``: Hooke's law tau = ES dl / l0.

A cable whose length is below its unstrained length is slack and carries nothing.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from enum import StrEnum

import numpy as np

from cdpr_model.mechanics.choices import parse_choice
from cdpr_model.mechanics.dynamics import gravity_wrench, mass_matrix
from cdpr_model.mechanics.kinematics import cable_geometry, rotation_matrix, rotation_vector_matrix
from cdpr_model.mechanics.robot import Robot

__all__ = [
    'Equilibrium',
    'Modes',
    'cable_stiffness',
    'cable_tensions',
    'elastic_wrench',
    'elasto_static_elongation',
    'natural_frequencies',
    'static_equilibrium',
    'stiffness_matrix',
    'unstrained_lengths_for',
]


class CableLaw(StrEnum):
    """Cable laws: ``eq13`` is the paper's Eq. (13), ``linear`` Hooke's law on the unstrained length."""

    EQ13 = 'eq13'
    LINEAR = 'linear'


def _check_law(law: str) -> None:
    parse_choice(CableLaw, law, 'cable law')


def cable_tensions(
    lengths: np.ndarray, unstrained: np.ndarray, es: np.ndarray, law: str = 'eq13'
) -> np.ndarray:
    """Cable tensions from stretched and unstrained lengths, Eq. (13) or Hooke's law.

    Args:
        lengths: l, stretched (geometric) lengths, m.
        unstrained: l0, unstrained lengths, m.
        es: E*S per cable, N.
        law: 'eq13' or 'linear'.

    Returns:
        tau, N; zero for slack cables (l <= l0).
    """
    _check_law(law)
    dl = np.asarray(lengths, dtype=float) - np.asarray(unstrained, dtype=float)
    denom = lengths if law == 'eq13' else unstrained
    return np.where(dl > 0.0, es * dl / denom, 0.0)


def cable_stiffness(
    lengths: np.ndarray, unstrained: np.ndarray, es: np.ndarray, law: str = 'eq13'
) -> np.ndarray:
    """Axial stiffness d tau / d l of each cable at fixed unstrained length.

    Args:
        lengths: l, m.
        unstrained: l0, m.
        es: E*S, N.
        law: 'eq13' (ES l0 / l^2) or 'linear' (ES / l0).

    Returns:
        k, N/m; zero for slack cables.
    """
    _check_law(law)
    lengths = np.asarray(lengths, dtype=float)
    unstrained = np.asarray(unstrained, dtype=float)
    k = es * unstrained / lengths**2 if law == 'eq13' else es / unstrained
    return np.where(lengths > unstrained, k, 0.0)


def elasto_static_elongation(
    lengths: np.ndarray, tensions: np.ndarray, es: np.ndarray, law: str = 'eq13'
) -> np.ndarray:
    """Elongation of each isolated cable that carries ``tensions`` at stretched length ``lengths``.

    This is the elasto-static model of Sec. 3.2.2: dl_es such that a cable of unstrained length
    l - dl_es, stretched to l, carries tau (Eq. 13 inverted; the linear law gives l tau / (ES + tau)).

    Args:
        lengths: l_rg, desired (stretched) lengths, m.
        tensions: tau_rg, N.
        es: E*S, N.
        law: 'eq13' or 'linear'.

    Returns:
        dl_es, m.
    """
    _check_law(law)
    lengths = np.asarray(lengths, dtype=float)
    tensions = np.asarray(tensions, dtype=float)
    dl: np.ndarray = lengths * tensions / es if law == 'eq13' else lengths * tensions / (es + tensions)
    return dl


def unstrained_lengths_for(
    robot: Robot, x: np.ndarray, tensions: np.ndarray, law: str = 'eq13'
) -> np.ndarray:
    """Unstrained lengths that put the elastic robot in equilibrium at x with the given tensions.

    Args:
        robot: the robot.
        x: pose.
        tensions: tensions balancing the wrench at x, N.
        law: cable law.

    Returns:
        l0 = l(x) - dl_es, m.
    """
    lengths = cable_geometry(robot, x).lengths
    l0: np.ndarray = lengths - elasto_static_elongation(lengths, tensions, robot.axial_rigidity, law)
    return l0


def _perturbed_pose(robot: Robot, x: np.ndarray, dx: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
    if robot.dof == 3:
        return x + dx, None
    r = rotation_vector_matrix(dx[3:]) @ rotation_matrix(x[3:])
    return np.concatenate([x[:3] + dx[:3], x[3:]]), r


def elastic_wrench(
    robot: Robot, x: np.ndarray, unstrained: np.ndarray, law: str = 'eq13', rotation: np.ndarray | None = None
) -> np.ndarray:
    """Wrench W tau of the elastic cables on the platform at pose x (Eq. 4 with Eq. 13).

    Args:
        robot: the robot.
        x: pose.
        unstrained: l0, m.
        law: cable law.
        rotation: optional rotation overriding the Euler angles of x.

    Returns:
        (m,) wrench, N (and N m).
    """
    g = cable_geometry(robot, x, rotation)
    w: np.ndarray = g.wrench_matrix @ cable_tensions(g.lengths, unstrained, robot.axial_rigidity, law)
    return w


def stiffness_matrix(
    robot: Robot, x: np.ndarray, unstrained: np.ndarray, law: str = 'eq13', step: float = 1e-7
) -> np.ndarray:
    """CDPR stiffness matrix K = -d(W tau)/dx at fixed unstrained lengths, geometric term included.

    For a point mass K = sum_i k_i d_i d_i^T + (tau_i / l_i)(I - d_i d_i^T) (computed so); for a rigid
    body K is the central-difference Jacobian with respect to a small twist displacement
    [dp, rotation vector], which contains the same axial and geometric (tension) terms.

    Args:
        robot: the robot.
        x: pose.
        unstrained: l0, m.
        law: cable law.
        step: finite-difference step (m, rad) for the rigid body.

    Returns:
        (m, m) stiffness, N/m (N m/rad in the rotational block).
    """
    x = np.asarray(x, dtype=float)
    g = cable_geometry(robot, x)
    if robot.dof == 3:
        tau = cable_tensions(g.lengths, unstrained, robot.axial_rigidity, law)
        k = cable_stiffness(g.lengths, unstrained, robot.axial_rigidity, law)
        dd = np.einsum('ij,ik->ijk', g.unit_vectors, g.unit_vectors)
        geo = (tau / g.lengths)[:, None, None] * (np.eye(3) - dd)
        point: np.ndarray = np.einsum('i,ijk->jk', k, dd) + geo.sum(axis=0)
        return point
    return body_stiffness(robot, x, lambda xs, r: elastic_wrench(robot, xs, unstrained, law, r), step)


def body_stiffness(robot: Robot, x: np.ndarray, wrench: Callable[[np.ndarray, np.ndarray | None], np.ndarray],
                   step: float = 1e-7) -> np.ndarray:
    """-d wrench / d[dp, rotation vector] of a rigid body at x by central differences, (6, 6).

    ``wrench(pose, rotation)`` is the cables' wrench with the rotation overriding the pose's angles.
    """
    kmat = np.zeros((6, 6))
    for j in range(6):
        dx = np.zeros(6)
        dx[j] = step
        xp, rp = _perturbed_pose(robot, x, dx)
        xm, rm = _perturbed_pose(robot, x, -dx)
        kmat[:, j] = -(wrench(xp, rp) - wrench(xm, rm)) / (2 * step)
    return kmat


@dataclass(frozen=True)
class Modes:
    """Natural frequencies and mode shapes of the elastically suspended platform."""

    frequencies_hz: np.ndarray  # ascending, Hz
    shapes: np.ndarray          # (m, m), column j is the mode of frequencies_hz[j], mass-normalised
    stiffness: np.ndarray       # K used (symmetrised), N/m


def natural_frequencies(robot: Robot, x: np.ndarray, unstrained: np.ndarray, law: str = 'eq13') -> Modes:
    """Natural frequencies of the linearised free vibration K phi = w^2 M phi (ref. [38]).

    Args:
        robot: the robot.
        x: equilibrium pose.
        unstrained: l0 that hold the platform at x, m.
        law: cable law.

    Returns:
        Frequencies (Hz, ascending) and mode shapes.

    Raises:
        ValueError: the stiffness matrix is not positive definite (unstable or slack pose).
    """
    k = stiffness_matrix(robot, x, unstrained, law)
    k = 0.5 * (k + k.T)
    m = mass_matrix(robot, x)
    from scipy import linalg  # here: a node that never needs the modes does not import it

    w2, shapes = linalg.eigh(k, m)
    if np.min(w2) <= 0.0:
        raise ValueError(
            f'stiffness matrix not positive definite at pose {np.asarray(x).tolist()} (min eigenvalue '
            f'{np.min(w2):.3g})'
        )
    return Modes(np.sqrt(w2) / (2 * np.pi), shapes, k)


@dataclass(frozen=True)
class Equilibrium:
    """Static equilibrium of the platform on elastic cables."""

    pose: np.ndarray
    tensions: np.ndarray        # N
    slack: np.ndarray           # bool per cable
    residual: float             # ||W tau + w_g||, N


def static_equilibrium(
    robot: Robot, unstrained: np.ndarray, guess: np.ndarray, law: str = 'eq13', tol: float = 1e-11
) -> Equilibrium:
    """Pose where the elastic cables with unstrained lengths l0 balance gravity.

    Args:
        robot: the robot.
        unstrained: l0, m.
        guess: starting pose (the rigid pose is a good one).
        law: cable law.
        tol: tolerance on the solution.

    Returns:
        The equilibrium.

    Raises:
        ValueError: no equilibrium was found from the guess.
    """
    unstrained = np.asarray(unstrained, dtype=float)
    wg = gravity_wrench(robot)
    from cdpr_model.mechanics.sagging import cable_forces, catenary_wrench, sagging_cables  # builds on this
    if sagging_cables(robot).any():
        cables = catenary_wrench
    else:
        cables = elastic_wrench

    def residual(x: np.ndarray) -> np.ndarray:
        r: np.ndarray = cables(robot, x, unstrained, law) + wg
        return r

    from scipy import optimize

    sol = optimize.root(residual, np.asarray(guess, dtype=float), method='hybr', tol=tol)
    res = float(np.linalg.norm(residual(sol.x)))
    if not sol.success and res > 1e-8:
        # Slack cables make the residual kinked; Levenberg-Marquardt copes better there.
        sol = optimize.root(residual, sol.x, method='lm', tol=tol)
        res = float(np.linalg.norm(residual(sol.x)))
    if not sol.success and res > 1e-8:
        raise ValueError(f'no elastic equilibrium found: {sol.message} (residual {res:.3g} N)')
    g = cable_geometry(robot, sol.x)
    tau = cable_tensions(g.lengths, unstrained, robot.axial_rigidity, law)
    if cables is not elastic_wrench:              # the catenaries' platform-end tensions
        tau = np.linalg.norm(cable_forces(robot, sol.x, unstrained, law), axis=1)
    return Equilibrium(sol.x, tau, tau <= 0.0, res)
