"""A robot at rest with elastic-catenary cables: tensions at both ends, unstrained lengths and sags.

The force on the platform is along each cable's end tangent, not its chord. The tension distribution
(Eq. 5) is solved with the wrench matrix of the end tangents and bounds that hold at both ends (the
larger end tension under ``tension_max``, the smaller over ``tension_min``), each cable's unstrained
length is the one
whose platform-end tension is the distribution's, and the tangents are taken again from those cables
until they no longer change (a fixed point: the sag turns the tangents by little). Cables whose model is
``straight`` keep today's unstrained lengths of the ``linear`` law. Only the ``linear`` law is built for
the catenary: Irvine's elements stretch by Hooke's law on their unstrained length.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from cdpr_model.mechanics.catenary import sag, solve_cable, tangent_stiffness
from cdpr_model.mechanics.dynamics import gravity_wrench, mass_matrix
from cdpr_model.mechanics.elastic import Modes
from cdpr_model.mechanics.kinematics import cable_geometry
from cdpr_model.mechanics.robot import Robot
from cdpr_model.mechanics.tension_distribution import TensionDistribution

__all__ = ['SaggingRest', 'sagging_modes', 'sagging_rest']

ITERATIONS = 100
BRACKET = tuple(min(0.5, 1e-6 * 2.0 ** k) for k in range(21))   # relative steps of the bracket search
TANGENT_TOL = 1e-14           # rad: the tangents' largest change at which the fixed point is taken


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


def _length_for(tension: float, platform: np.ndarray, exit_point: np.ndarray, ea: float, w: float) -> float:
    """The unstrained length whose platform-end tension is ``tension`` (N)."""
    chord = float(np.linalg.norm(exit_point - platform))
    straight = chord * ea / (ea + tension)

    def excess(l0: float) -> float:
        return float(np.linalg.norm(solve_cable(platform, exit_point, l0, ea, w)[1])) - tension

    # excess falls as the cable gets longer: bracket it, from the straight cable's length out to half
    # and to twice it
    lo, hi = straight, straight
    for f in BRACKET:
        if excess(lo) > 0.0:
            break
        lo = straight * (1.0 - f)
    for f in BRACKET:
        if excess(hi) < 0.0:
            break
        hi = straight * (1.0 + 2.0 * f)
    if not excess(lo) > 0.0 > excess(hi):
        raise ValueError(f'no unstrained length between {lo:.6g} and {hi:.6g} m gives a platform-end '
                         f'tension of {tension:.6g} N')
    return float(brentq(excess, lo, hi, xtol=1e-15 * chord, rtol=8.9e-16, maxiter=200))


def sagging_rest(robot: Robot, x: np.ndarray, method: str = 'auto', law: str = 'linear') -> SaggingRest:
    """Tensions, unstrained lengths and sags that hold the platform at rest at ``x`` (Eq. 5).

    Args:
        robot: the robot (``cable_model`` and ``linear_mass`` per cable).
        x: pose, m (and rad).
        method: tension distribution method.
        law: the cables' law; only ``linear`` for a catenary.

    Raises:
        ValueError: ``law`` other than ``linear`` with a catenary cable, gravity not along -z, or no
            fixed point.
    """
    catenary = np.array([c.cable_model == 'elastic_catenary' for c in robot.cables])
    if law != 'linear' and catenary.any():
        raise ValueError(f'the elastic catenary is built for law linear only (Hooke on each element), '
                         f'got {law!r}')
    g = np.asarray(robot.gravity, float)
    if catenary.any() and (g[0] != 0.0 or g[1] != 0.0 or g[2] >= 0.0):
        raise ValueError(f'the catenary hangs along -z: gravity must be [0, 0, -g], got {g.tolist()}')
    geom = cable_geometry(robot, x)
    p = np.asarray(x, float)[:3]
    platform = p + geom.anchors_base
    exits = robot.exit_points
    weight = robot.linear_mass * -g[2]
    ea = robot.axial_rigidity
    tangents = geom.unit_vectors.copy()
    n = robot.n_cables
    gap = np.zeros(n)                  # N, exit-end minus platform-end tension of the last round
    for _ in range(ITERATIONS):
        # the bounds hold at both ends: the larger end tension under tension_max, the smaller over
        # tension_min, so the platform end's bounds narrow by the ends' difference
        distribution = TensionDistribution(robot.tension_min + np.maximum(0.0, -gap),
                                           robot.tension_max - np.maximum(0.0, gap), method)
        w_matrix = geom.wrench_matrix.copy()
        w_matrix[:3] = tangents.T
        if robot.dof == 6:
            w_matrix[3:] = np.cross(geom.anchors_base, tangents).T
        result = distribution.solve(w_matrix, gravity_wrench(robot))
        t = result.tensions
        lengths, forces, exit_t, sags = np.empty(n), np.empty((n, 3)), np.empty(n), np.zeros(n)
        for i in range(n):
            if not catenary[i]:
                lengths[i] = geom.lengths[i] * ea[i] / (ea[i] + t[i])
                forces[i], exit_t[i] = t[i] * tangents[i], t[i]
                continue
            lengths[i] = _length_for(t[i], platform[i], exits[i], ea[i], weight[i])
            sol, forces[i], _ = solve_cable(platform[i], exits[i], lengths[i], ea[i], weight[i])
            exit_t[i], sags[i] = sol.tension_exit, sag(sol, lengths[i], ea[i], weight[i])
        gap = exit_t - t
        new = forces / np.linalg.norm(forces, axis=1, keepdims=True)
        change = float(np.max(np.linalg.norm(new - tangents, axis=1)))
        tangents = np.where(catenary[:, None], new, tangents)
        if change <= TANGENT_TOL or not catenary.any():
            return SaggingRest(t, exit_t, lengths, sags, forces, bool(result.feasible), result.message)
    raise ValueError(f'the catenary tangents at {np.asarray(x).tolist()} did not settle in {ITERATIONS} '
                     f'rounds (last change {change:.3g} rad)')



def sagging_modes(robot: Robot, x: np.ndarray, rest: SaggingRest) -> Modes:
    """Natural frequencies of a point mass on sagging cables: K = -sum of the cables' tangent stiffness.

    The straight cables' terms are the ``linear`` law's, k d d' + (tau / l)(I - d d'), which the
    catenary's become as its weight goes to 0.

    Raises:
        ValueError: a rigid body (dof 6: its rotational terms are not built), or K not positive definite.
    """
    if robot.dof != 3:
        raise ValueError('the modes on sagging cables are built for a point mass (dof 3) only')
    geom = cable_geometry(robot, x)
    p = np.asarray(x, float)[:3]
    weight = robot.linear_mass * -float(robot.gravity[2])
    k = np.zeros((3, 3))
    for i, cable in enumerate(robot.cables):
        if cable.cable_model == 'elastic_catenary':
            k -= tangent_stiffness(p, robot.exit_points[i], rest.unstrained_lengths[i], cable.axial_rigidity,
                                   weight[i])
        else:
            d = geom.unit_vectors[i]
            k += (cable.axial_rigidity / rest.unstrained_lengths[i]) * np.outer(d, d) + \
                (rest.tensions[i] / geom.lengths[i]) * (np.eye(3) - np.outer(d, d))
    k = 0.5 * (k + k.T)
    from scipy import linalg

    w2, shapes = linalg.eigh(k, mass_matrix(robot, x))
    if np.min(w2) <= 0.0:
        raise ValueError(f'stiffness matrix not positive definite at {np.asarray(x).tolist()}')
    return Modes(np.sqrt(w2) / (2 * np.pi), shapes, k)
