"""Robots with elastic-catenary cables at rest or along a motion: both ends' tensions, lengths, sags.

The force on the platform is along each cable's end tangent, not its chord: a catenary of unstrained
length l0 pulls with f_i(l0), which traces a curve as l0 changes. The tension distribution (Eq. 5) is
solved for the platform-end tensions T with each cable's force linearised on that curve,
f_i ~ f_i + (df_i/dT_i)(T_i' - T_i) (a straight cable's is T d_i exactly), and each catenary's l0 moved
by (T_i' - T_i) / (dT_i/dl0) (:func:`~cdpr_model.mechanics.catenary.catenary_states`): Newton's method
on the equilibrium, whose solution satisfies the distribution's own criterion with the exact
Jacobian. The bounds hold at both ends (the larger end tension under ``tension_max``, the smaller
over ``tension_min``): the platform end's narrow by each cable's largest end-to-end difference.
Straight cables keep the elasto-static lengths of Sec. 3.2.2. Both cable laws hold element by element
(:mod:`cdpr_model.mechanics.catenary`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cdpr_model.mechanics.catenary import (
    catenary_states,
    law_code,
    plane_of,
    sag,
    shape,
    solve_cable,
    tangent_stiffness,
)
from cdpr_model.mechanics.dynamics import gravity_wrench, mass_matrix
from cdpr_model.mechanics.elastic import (
    Modes,
    body_stiffness,
    cable_stiffness,
    cable_tensions,
    elasto_static_elongation,
)
from cdpr_model.mechanics.kinematics import cable_geometry, rotation_matrix
from cdpr_model.mechanics.robot import Robot
from cdpr_model.mechanics.tension_distribution import TensionBatch, TensionDistribution

__all__ = ['SaggingRest', 'SaggingStatics', 'cable_forces', 'cable_shapes', 'catenary_wrench',
           'sagging_cables', 'sagging_modes', 'sagging_rest', 'sagging_statics']

ROUNDS = 60
TENSION_TOL = 1e-12           # the largest tension step (relative to the largest tension) ending Newton
FLOOR = 1e-9                  # ... or under which it stops once a step no longer halves (rounding's floor)


def sagging_cables(robot: Robot) -> np.ndarray:
    """(n,) bool: the cables that are elastic catenaries with a weight."""
    return np.array([c.cable_model == 'elastic_catenary' and c.linear_mass > 0.0 for c in robot.cables])


@dataclass(frozen=True)
class SaggingStatics:
    """K samples of a robot on sagging cables under given external wrenches."""

    tensions: np.ndarray             # (K, n) N, at the platform end
    tensions_exit: np.ndarray        # (K, n) N, at the exit end
    unstrained_lengths: np.ndarray   # (K, n) m
    forces: np.ndarray               # (K, n, 3) N, base frame: what each cable applies on the platform
    feasible: np.ndarray             # (K,) bool: the distribution's
    messages: tuple[str, ...]        # (K,) its reasons, '' where feasible
    rounds: int                      # Newton rounds taken


def _platform_points(robot: Robot, poses: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(K, n, 3) anchor offsets R a_i and platform ends p + R a_i of K poses, m."""
    k_count = len(poses)
    if robot.dof == 6:
        rot = np.array([rotation_matrix(o) for o in poses[:, 3:]])
        anchors = np.einsum('kij,nj->kni', rot, robot.anchor_points)
    else:
        anchors = np.zeros((k_count, robot.n_cables, 3))
    return anchors, poses[:, None, :3] + anchors


def _distribute(robot: Robot, anchors: np.ndarray, slopes: np.ndarray, offsets: np.ndarray, gap: np.ndarray,
                wrench_ex: np.ndarray, method: str, solver: str | None) -> TensionBatch:
    """Eq. (5) with each cable's force f_i = offset_i + T_i slope_i, its bounds narrowed by ``gap``.

    ``slopes`` and ``offsets`` (K, n, 3) N/N and N; ``gap`` (n,) each cable's exit-end tension less its
    platform end's, N: the larger end stays under ``tension_max``, the smaller over ``tension_min``.
    """
    w = np.swapaxes(slopes, 1, 2)
    offset = offsets.sum(axis=1)
    if robot.dof == 6:
        w = np.concatenate([w, np.swapaxes(np.cross(anchors, slopes), 1, 2)], axis=1)
        offset = np.concatenate([offset, np.cross(anchors, offsets).sum(axis=1)], axis=1)
    distribution = TensionDistribution(robot.tension_min + np.maximum(0.0, -gap),
                                       robot.tension_max - np.maximum(0.0, gap), method, solver)
    return distribution.solve_batch(w, wrench_ex + offset)


def sagging_statics(robot: Robot, poses: np.ndarray, wrench_ex: np.ndarray, law: str = 'eq13',
                    method: str = 'auto', solver: str | None = None) -> SaggingStatics:
    """Tensions and unstrained lengths that hold K poses under external wrenches ``wrench_ex`` (Eq. 5).

    Args:
        robot: the robot (gravity along -z where a cable sags).
        poses: (K, m) poses, m (and rad).
        wrench_ex: (K, m) external wrenches on the platform, N (and N m): gravity and inertia.
        law: the cables' law, ``eq13`` or ``linear``.
        method: tension distribution method.
        solver: QP backend for method ``qp``.

    Raises:
        ValueError: gravity not along -z, a sample with no catenary holding it, or no convergence.
    """
    poses = np.asarray(poses, float).reshape(-1, robot.dof)
    wrench_ex = np.asarray(wrench_ex, float).reshape(-1, robot.dof)
    sagging = sagging_cables(robot)
    g = np.asarray(robot.gravity, float)
    if sagging.any() and (g[0] != 0.0 or g[1] != 0.0 or g[2] >= 0.0):
        raise ValueError(f'the catenary hangs along -z: gravity must be [0, 0, -g], got {g.tolist()}')
    anchors, platform = _platform_points(robot, poses)
    chords = robot.exit_points[None] - platform
    lengths = np.linalg.norm(chords, axis=2)
    units = chords / lengths[..., None]
    weight = np.where(sagging, robot.linear_mass * -g[2], 0.0)
    ea, code = robot.axial_rigidity, law_code(law)
    gap = np.zeros(robot.n_cables)
    # the straight cables' distribution; each catenary starts at the chord less the stretch, plus the
    # parabola's extra length under the weight across the chord, w_n^2 l^3 / (24 T^2)
    batch = _distribute(robot, anchors, units, np.zeros_like(units), gap, wrench_ex, method, solver)
    t = batch.tensions
    across = weight * np.hypot(chords[..., 0], chords[..., 1]) / lengths
    extra = across ** 2 * lengths ** 3 / (24.0 * np.maximum(t, 1e-9) ** 2)
    l0 = lengths - elasto_static_elongation(lengths, t, ea, law) + np.where(sagging, extra, 0.0)
    start = np.zeros((*lengths.shape, 2))     # each catenary's (H, V), carried from round to round
    rounds, last, step = 1, np.inf, t
    while np.all(batch.feasible):
        if rounds == ROUNDS:
            raise ValueError(f'the sagging cables\' statics did not converge in {ROUNDS} rounds (last step '
                             f'{np.max(np.abs(step)):.3g} N)')
        rounds += 1
        forces, t_a, t_b, slopes, dtdl, status = catenary_states(platform, robot.exit_points, l0, ea, weight,
                                                                 code, start)
        if np.any(status[:, sagging] != 0):
            k, i = (int(v[0]) for v in np.nonzero(status * sagging))
            raise ValueError(f'sample {k}, cable {i}: no elastic catenary of {l0[k, i]:.6g} m spans the pose')
        t = np.where(sagging, t_a, t)
        forces = np.where(sagging[:, None], forces, t[..., None] * units)
        slopes = np.where(sagging[:, None], slopes, units)
        gap = np.max(np.where(sagging, t_b - t, 0.0), axis=0)
        batch = _distribute(robot, anchors, slopes, forces - slopes * t[..., None], gap, wrench_ex, method,
                            solver)
        step = batch.tensions - t
        l0 = np.where(sagging, l0 + step / np.where(sagging, dtdl, 1.0), l0)
        t = batch.tensions
        size, scale = float(np.max(np.abs(step))), max(1.0, float(np.max(t)))
        # converged; or at the floor of the catenaries' own precision, where a step no longer halves
        if size <= TENSION_TOL * scale or (size <= FLOOR * scale and size > 0.5 * last):
            break
        last = size
    forces, t_a, t_b, _, _, _ = catenary_states(platform, robot.exit_points, l0, ea, weight, code, start)
    straight = ~sagging
    l0[:, straight] = (lengths - elasto_static_elongation(lengths, t, ea, law))[:, straight]
    forces[:, straight] = t[:, straight, None] * units[:, straight]
    return SaggingStatics(np.where(sagging, t_a, t), np.where(sagging, t_b, t), l0, forces, batch.feasible,
                          batch.messages, rounds)


@dataclass(frozen=True)
class SaggingRest:
    """The rest of a robot at a pose with its cables' own weight."""

    tensions: np.ndarray             # (n,) N, at the platform end
    tensions_exit: np.ndarray        # (n,) N, at the exit end
    unstrained_lengths: np.ndarray   # (n,) m
    sag_m: np.ndarray                # (n,) m, each cable's largest distance from its chord
    forces: np.ndarray               # (n, 3) N, base frame: what each cable applies on the platform
    feasible: bool
    message: str


def sagging_rest(robot: Robot, x: np.ndarray, method: str = 'auto', law: str = 'linear') -> SaggingRest:
    """Tensions, unstrained lengths and sags that hold the platform at rest at ``x`` (Eq. 5).

    Args:
        robot: the robot (``cable_model`` and ``linear_mass`` per cable).
        x: pose, m (and rad).
        method: tension distribution method.
        law: the cables' law, ``eq13`` or ``linear``.

    Raises:
        ValueError: an unknown law, gravity not along -z, or no convergence.
    """
    x = np.asarray(x, float)
    st = sagging_statics(robot, x[None], gravity_wrench(robot)[None], law, method)
    platform = _platform_points(robot, x[None])[1][0]
    weight = robot.linear_mass * -float(robot.gravity[2])
    sags = np.zeros(robot.n_cables)
    for i in np.flatnonzero(sagging_cables(robot)):
        l0 = float(st.unstrained_lengths[0, i])
        ea = robot.cables[i].axial_rigidity
        sol = solve_cable(platform[i], robot.exit_points[i], l0, ea, weight[i], law)[0]
        sags[i] = sag(sol, l0, ea, weight[i], law=law)
    return SaggingRest(st.tensions[0], st.tensions_exit[0], st.unstrained_lengths[0], sags, st.forces[0],
                       bool(st.feasible[0]), st.messages[0])


def cable_forces(robot: Robot, x: np.ndarray, unstrained: np.ndarray, law: str = 'eq13',
                 rotation: np.ndarray | None = None) -> np.ndarray:
    """(n, 3) forces of the cables on the platform at pose x for unstrained lengths ``unstrained`` (m), N.

    Catenary cables pull along their end tangents (:func:`~cdpr_model.mechanics.catenary.solve_cable`),
    straight ones along their chords by the cable law; a slack straight cable pulls nothing.
    """
    geom = cable_geometry(robot, x, rotation)
    platform = np.asarray(x, float)[:3] + geom.anchors_base
    weight = robot.linear_mass * -float(robot.gravity[2])
    tau = cable_tensions(geom.lengths, unstrained, robot.axial_rigidity, law)
    forces: np.ndarray = tau[:, None] * geom.unit_vectors
    for i in np.flatnonzero(sagging_cables(robot)):          # weightless: the straight cable
        forces[i] = solve_cable(platform[i], robot.exit_points[i], float(unstrained[i]),
                                robot.cables[i].axial_rigidity, float(weight[i]), law)[1]
    return forces


def cable_shapes(robot: Robot, x: np.ndarray, unstrained: np.ndarray, law: str = 'eq13', segments: int = 16
                 ) -> np.ndarray:
    """(n, segments + 1, 3) points of each cable from its exit point to the platform, m (base frame).

    A sagging cable follows its catenary (:func:`~cdpr_model.mechanics.catenary.shape`, equal steps of
    unstrained length); a straight one, or a slack weightless one, its chord in equal steps.
    """
    geom = cable_geometry(robot, x)
    platform = np.asarray(x, float)[:3] + geom.anchors_base
    steps = np.linspace(0.0, 1.0, segments + 1)[:, None]
    out: np.ndarray = robot.exit_points[:, None, :] + steps[None] * (platform - robot.exit_points)[:, None, :]
    weight = robot.linear_mass * -float(robot.gravity[2])
    for i in np.flatnonzero(sagging_cables(robot)):
        ea, l0 = robot.cables[i].axial_rigidity, float(unstrained[i])
        sol = solve_cable(platform[i], robot.exit_points[i], l0, ea, weight[i], law)[0]
        e_h = plane_of(platform[i], robot.exit_points[i])[0]
        pts = shape(sol, l0, ea, weight[i], segments + 1, law)[::-1]              # exit end first
        out[i] = platform[i] + pts[:, :1] * e_h + pts[:, 1:] * np.array([0.0, 0.0, 1.0])
    return out


def catenary_wrench(robot: Robot, x: np.ndarray, unstrained: np.ndarray, law: str = 'eq13',
                    rotation: np.ndarray | None = None) -> np.ndarray:
    """The cables' wrench on the platform (:func:`cable_forces`), N (and N m about P)."""
    forces = cable_forces(robot, x, unstrained, law, rotation)
    f: np.ndarray = forces.sum(axis=0)
    if robot.dof == 3:
        return f
    anchors = cable_geometry(robot, x, rotation).anchors_base
    wrench: np.ndarray = np.concatenate([f, np.cross(anchors, forces).sum(axis=0)])
    return wrench


def sagging_modes(robot: Robot, x: np.ndarray, rest: SaggingRest, law: str = 'eq13', step: float = 1e-7
                  ) -> Modes:
    """Natural frequencies on sagging cables: K = -d(cables' wrench)/dx at the rest's unstrained lengths.

    A point mass sums the cables' tangent stiffness (the straight cables' terms are the law's,
    k d d' + (tau / l)(I - d d'), which the catenary's become as its weight goes to 0); a rigid body
    takes the central-difference Jacobian of :func:`catenary_wrench` for a small twist displacement
    [dp, rotation vector], as :func:`~cdpr_model.mechanics.elastic.stiffness_matrix` does.

    Raises:
        ValueError: K not positive definite.
    """
    from scipy import linalg

    x = np.asarray(x, float)
    l0 = rest.unstrained_lengths
    if robot.dof == 6:
        k = body_stiffness(robot, x, lambda xs, r: catenary_wrench(robot, xs, l0, law, r), step)
    else:
        geom = cable_geometry(robot, x)
        weight = robot.linear_mass * -float(robot.gravity[2])
        axial = cable_stiffness(geom.lengths, l0, robot.axial_rigidity, law)
        k = np.zeros((3, 3))
        for i, sagging in enumerate(sagging_cables(robot)):
            if sagging:
                k -= tangent_stiffness(x, robot.exit_points[i], l0[i], robot.cables[i].axial_rigidity,
                                       weight[i], law)
            else:
                d = geom.unit_vectors[i]
                dd = np.outer(d, d)
                k += axial[i] * dd + (rest.tensions[i] / geom.lengths[i]) * (np.eye(3) - dd)
    k = 0.5 * (k + k.T)
    w2, shapes = linalg.eigh(k, mass_matrix(robot, x))
    if np.min(w2) <= 0.0:
        raise ValueError(f'stiffness matrix not positive definite at {np.asarray(x).tolist()}')
    return Modes(np.sqrt(w2) / (2 * np.pi), shapes, k)
