"""The elastic plant: actuators + elastic cables + end-effector (Sec. 3.1.1 and Sec. 5).

State y = [q (n), q' (n), pose (m), twist (m)]. Equations (pay-out positive q and torques, see
:mod:`cdpr_model.mechanics.actuation`):

* actuators: I q'' = zeta_m + chi tau - zeta_d tanh(q' / eps) - zeta_v q'   (Eq. 7, Eq. 9)
* cables: tau = ES dl / (dl + l0), dl = l(x) - chi q, zero when slack        (Eq. 13)
* end-effector: M t' + C t = W tau + w_g                                      (Eq. 4)

The torque is held over each control period (zero-order hold) and the state is integrated with
classical RK4 on ``substeps`` equal sub-steps. The kernels are compiled with numba because the
1 kHz simulator node and the offline experiment both need them far faster than numpy's per-call
overhead on 3-vectors allows; :func:`plant_derivative_numpy` is the plain numpy reference they are
tested against.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum
from functools import cached_property
from typing import NamedTuple

import numba
import numpy as np

from cdpr_model.mechanics.choices import parse_choice
from cdpr_model.mechanics.dynamics import gravity_wrench, mass_matrix
from cdpr_model.mechanics.elastic import CableLaw, cable_tensions, static_equilibrium
from cdpr_model.mechanics.kinematics import angular_velocity_map, cable_geometry, euler_rotation
from cdpr_model.mechanics.robot import Robot

__all__ = [
    'BrakeStep',
    'actuate',
    'brake_advance',
    'PlantModel',
    'PlantOutputs',
    'PlantStepper',
    'make_plant_model',
    'plant_advance',
    'plant_derivative_numpy',
    'plant_outputs',
    'prescribed_advance',
    'rest_state',
]


class Friction(StrEnum):
    """Actuator friction laws: ``literal`` is Eq. (9) as printed (tanh(q')), ``near_dry`` tanh(q'/eps)."""

    LITERAL = 'literal'
    NEAR_DRY = 'near_dry'


_FLOAT64 = np.dtype(np.float64)   # native float64: what the kernels read (compared by identity)
NEAR_DRY_VELOCITY = 0.01   # rad/s: tanh(q'/eps) reaches 76 % of zeta_d at 0.5 mm/s of cable


class KernelParams(NamedTuple):
    """The plant's parameters as the compiled kernels take them (one argument instead of nineteen)."""

    n: int
    dof: int
    b: np.ndarray           # exit points, (n, 3), m
    a: np.ndarray           # anchor points, (n, 3), m, platform frame
    es: np.ndarray          # (n,), N
    chi: float              # m/rad
    iact: float             # kg m^2; <= 0: the winches follow a prescribed acceleration
    dry: float              # N m
    visc: float             # N m s/rad
    eps: float              # rad/s
    mass: float             # kg
    iinv: np.ndarray        # (3, 3), 1/(kg m^2)
    ip: np.ndarray          # (3, 3), kg m^2
    g: np.ndarray           # (3,), m/s^2
    law: int                # 0: Eq. (13), 1: Hooke
    substeps: int
    qmin: np.ndarray        # (n,), rad
    qmax: np.ndarray        # (n,), rad
    floor: float            # m


@dataclass(frozen=True)
class PlantModel:
    """Numeric parameters of the plant, packed for the compiled kernels."""

    dof: int
    n: int
    exit_points: np.ndarray     # (n, 3), m
    anchor_points: np.ndarray   # (n, 3), m, platform frame
    es: np.ndarray              # (n,), N
    chi: float                  # m/rad
    inertia_act: float          # kg m^2
    dry: float                  # N m
    viscous: float              # N m s/rad
    eps: float                  # rad/s, tanh velocity scale (1 for the literal Eq. 9)
    mass: float                 # kg
    inertia_inv: np.ndarray     # (3, 3), platform frame, 1/(kg m^2) (zeros for a point mass)
    inertia: np.ndarray         # (3, 3), platform frame, kg m^2
    gravity: np.ndarray         # (3,), m/s^2
    law: CableLaw               # the cable law (the kernels take 0 for Eq. (13), 1 for Hooke)
    substeps: int               # RK4 sub-steps per control period
    q_min: np.ndarray           # (n,), rad: the drums' end stops, length_min / chi
    q_max: np.ndarray           # (n,), rad: length_max / chi (inf: none)
    floor_z: float              # m, the floor under P (-inf: none)

    @property
    def state_size(self) -> int:
        """Length of the state vector."""
        return 2 * self.n + 2 * self.dof

    @cached_property
    def kernel(self) -> KernelParams:
        """The parameters packed for the compiled kernels."""
        return KernelParams(self.n, self.dof, self.exit_points, self.anchor_points, self.es, self.chi,
                            self.inertia_act, self.dry, self.viscous, self.eps, self.mass, self.inertia_inv,
                            self.inertia, self.gravity, int(self.law is CableLaw.LINEAR), self.substeps,
                            self.q_min, self.q_max, self.floor_z)

    @cached_property
    def prescribed_kernel(self) -> KernelParams:
        """:attr:`kernel` with the winches following a prescribed acceleration (no actuator dynamics)."""
        return self.kernel._replace(iact=-1.0, dry=0.0, visc=0.0, eps=1.0)


def make_plant_model(
    robot: Robot,
    friction: str = 'literal',
    law: str = 'eq13',
    substeps: int = 0,
    near_dry_velocity: float = NEAR_DRY_VELOCITY,
) -> PlantModel:
    """Pack a robot into plant parameters.

    Args:
        robot: the robot.
        friction: 'literal' (zeta_d tanh(q'), Eq. 9 as printed) or 'near_dry' (tanh(q'/eps)).
        law: cable law, 'eq13' or 'linear'.
        substeps: RK4 sub-steps per control period (>= 1; 0: the robot file's ``control.substeps``).
        near_dry_velocity: eps in rad/s for 'near_dry'.

    Returns:
        The plant model.

    Raises:
        ValueError: unknown friction model or cable law, or substeps < 0.
    """
    friction_law = parse_choice(Friction, friction, 'friction model')
    cable_law = parse_choice(CableLaw, law, 'cable law')
    if substeps < 0:
        raise ValueError(f'substeps must be >= 1 (or 0: the robot file\'s), got {substeps}')
    substeps = substeps or robot.control.substeps
    inertia = np.array(robot.inertia, dtype=float)
    inv = np.linalg.inv(inertia) if robot.dof == 6 else np.zeros((3, 3))
    a = robot.actuator
    return PlantModel(
        dof=robot.dof,
        n=robot.n_cables,
        exit_points=np.ascontiguousarray(robot.exit_points),
        anchor_points=np.ascontiguousarray(robot.anchor_points),
        es=robot.axial_rigidity.copy(),
        chi=a.chi,
        inertia_act=a.inertia,
        dry=a.dry_friction,
        viscous=a.viscous_friction,
        eps=1.0 if friction_law is Friction.LITERAL else near_dry_velocity,
        mass=robot.mass,
        inertia_inv=inv,
        inertia=inertia,
        gravity=robot.gravity.copy(),
        law=cable_law,
        substeps=int(substeps),
        q_min=np.array([c.length_min for c in robot.cables]) / a.chi,
        q_max=np.array([c.length_max for c in robot.cables]) / a.chi,
        floor_z=float(robot.floor_z),
    )


@numba.njit(cache=True, inline='always')
def _cables(y, p, lengths, units, anchors_b, tau):  # type: ignore[no-untyped-def]  # numba types it
    """Fill cable lengths, unit vectors, rotated anchors and tensions (Eq. 1, 3, 13)."""
    n, dof, b, a, es, chi, law = p.n, p.dof, p.b, p.a, p.es, p.chi, p.law
    off = 2 * n
    if dof == 6:
        r = euler_rotation(y[off + 3], y[off + 4], y[off + 5])
    for i in range(n):
        if dof == 6:
            for k in range(3):
                anchors_b[i, k] = r[k, 0] * a[i, 0] + r[k, 1] * a[i, 1] + r[k, 2] * a[i, 2]
        else:
            for k in range(3):
                anchors_b[i, k] = 0.0
        v0 = b[i, 0] - y[off] - anchors_b[i, 0]
        v1 = b[i, 1] - y[off + 1] - anchors_b[i, 1]
        v2 = b[i, 2] - y[off + 2] - anchors_b[i, 2]
        length = np.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
        lengths[i] = length
        units[i, 0] = v0 / length
        units[i, 1] = v1 / length
        units[i, 2] = v2 / length
        l0 = chi * y[i]
        dl = length - l0
        if dl > 0.0:
            tau[i] = es[i] * dl / (length if law == 0 else l0)
        else:
            tau[i] = 0.0


@numba.njit(cache=True, inline='always')
def _derivative(y, zeta, p, out, lengths, units, anchors_b, tau):  # type: ignore[no-untyped-def]  # numba
    """The plant's right-hand side y' at y under the held torque zeta, into out.

    ``lengths`` (n,), ``units`` (n, 3), ``anchors_b`` (n, 3) and ``tau`` (n,) are scratch arrays it fills
    (allocated once per tick by the caller, not once per evaluation).
    """
    n, dof, chi, iact, dry, visc, eps = p.n, p.dof, p.chi, p.iact, p.dry, p.visc, p.eps
    mass, iinv, ip, g = p.mass, p.iinv, p.ip, p.g
    _cables(y, p, lengths, units, anchors_b, tau)
    for i in range(n):
        qd = y[n + i]
        out[i] = qd
        if iact > 0.0:
            out[n + i] = (zeta[i] + chi * tau[i] - dry * np.tanh(qd / eps) - visc * qd) / iact
        else:
            out[n + i] = zeta[i]               # prescribed winch acceleration (end-effector-only model)
    off = 2 * n
    fx = mass * g[0]
    fy = mass * g[1]
    fz = mass * g[2]
    for i in range(n):
        fx += tau[i] * units[i, 0]
        fy += tau[i] * units[i, 1]
        fz += tau[i] * units[i, 2]
    out[off] = y[off + dof]
    out[off + 1] = y[off + dof + 1]
    out[off + 2] = y[off + dof + 2]
    out[off + dof] = fx / mass
    out[off + dof + 1] = fy / mass
    out[off + dof + 2] = fz / mass
    if dof == 6:
        phi, theta = y[off + 3], y[off + 4]
        wx, wy, wz = y[off + 9], y[off + 10], y[off + 11]
        mx = 0.0
        my = 0.0
        mz = 0.0
        for i in range(n):
            # moment of tau_i d_i about P: (R a_i) x d_i, Eq. (3)
            mx += tau[i] * (anchors_b[i, 1] * units[i, 2] - anchors_b[i, 2] * units[i, 1])
            my += tau[i] * (anchors_b[i, 2] * units[i, 0] - anchors_b[i, 0] * units[i, 2])
            mz += tau[i] * (anchors_b[i, 0] * units[i, 1] - anchors_b[i, 1] * units[i, 0])
        r = euler_rotation(phi, theta, y[off + 5])
        ib = r @ ip @ r.T
        ibinv = r @ iinv @ r.T
        hx = ib[0, 0] * wx + ib[0, 1] * wy + ib[0, 2] * wz
        hy = ib[1, 0] * wx + ib[1, 1] * wy + ib[1, 2] * wz
        hz = ib[2, 0] * wx + ib[2, 1] * wy + ib[2, 2] * wz
        # Euler's equation in the base frame: I_b w' = moment - w x (I_b w)
        ex = mx - (wy * hz - wz * hy)
        ey = my - (wz * hx - wx * hz)
        ez = mz - (wx * hy - wy * hx)
        out[off + 9] = ibinv[0, 0] * ex + ibinv[0, 1] * ey + ibinv[0, 2] * ez
        out[off + 10] = ibinv[1, 0] * ex + ibinv[1, 1] * ey + ibinv[1, 2] * ez
        out[off + 11] = ibinv[2, 0] * ex + ibinv[2, 1] * ey + ibinv[2, 2] * ez
        c1, s1 = np.cos(phi), np.sin(phi)
        c2, s2 = np.cos(theta), np.sin(theta)
        psid = (c1 * wz - s1 * wy) / c2        # inverse of omega = E(o) o'
        out[off + 3] = wx - s2 * psid
        out[off + 4] = c1 * wy + s1 * wz
        out[off + 5] = psid


@numba.njit(cache=True, inline='always')
def _limits(out, p):  # type: ignore[no-untyped-def]  # numba types it
    """Hard stops after a sub-step: a drum at its end stop stays there, P rests on the floor."""
    n, dof, qmin, qmax, floor = p.n, p.dof, p.qmin, p.qmax, p.floor
    for i in range(n):
        if out[i] > qmax[i]:
            out[i] = qmax[i]
            if out[n + i] > 0.0:
                out[n + i] = 0.0
        elif out[i] < qmin[i]:
            out[i] = qmin[i]
            if out[n + i] < 0.0:
                out[n + i] = 0.0
    off = 2 * n
    if out[off + 2] < floor:
        out[off + 2] = floor
        for k in range(3):             # an inelastic landing, held by friction
            out[off + dof + k] = 0.0


@numba.njit(cache=True)
def _workspace(size, n):  # type: ignore[no-untyped-def]  # numba types it
    """Scratch of _step: RK4 stages (5, size), lengths and tensions (2, n), units, anchors (2, n, 3)."""
    return np.empty((5, size)), np.empty((2, n)), np.empty((2, n, 3))


@numba.njit(cache=True, inline='always')
def _step(out, zeta, dt, p, stages, per_cable, vectors):  # type: ignore[no-untyped-def]  # numba types it
    """One control period dt under the held torque zeta, in place on ``out``.

    RK4 sub-steps, each followed by the hard stops; the scratch comes from :func:`_workspace`, so a loop
    allocates nothing per tick.
    """
    substeps = p.substeps
    size = out.size
    h = dt / substeps
    k1, k2, k3, k4, tmp = stages[0], stages[1], stages[2], stages[3], stages[4]
    lengths, tau = per_cable[0], per_cable[1]
    units, anchors_b = vectors[0], vectors[1]
    for _ in range(substeps):
        _derivative(out, zeta, p, k1, lengths, units, anchors_b, tau)
        for j in range(size):
            tmp[j] = out[j] + 0.5 * h * k1[j]
        _derivative(tmp, zeta, p, k2, lengths, units, anchors_b, tau)
        for j in range(size):
            tmp[j] = out[j] + 0.5 * h * k2[j]
        _derivative(tmp, zeta, p, k3, lengths, units, anchors_b, tau)
        for j in range(size):
            tmp[j] = out[j] + h * k3[j]
        _derivative(tmp, zeta, p, k4, lengths, units, anchors_b, tau)
        for j in range(size):
            out[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])
        _limits(out, p)


@numba.njit(cache=True)
def _advance(y, zeta, dt, p):  # type: ignore[no-untyped-def]  # numba types it
    """One control period dt under the held torque zeta (:func:`_step` on a copy of y)."""
    stages, per_cable, vectors = _workspace(y.size, p.n)
    out = y.copy()
    _step(out, zeta, dt, p, stages, per_cable, vectors)
    return out


def prescribed_advance(model: PlantModel, y: np.ndarray, qdd: np.ndarray, dt: float) -> np.ndarray:
    """Advance the end-effector alone while the winches follow a prescribed acceleration.

    This is the end-effector-only elasto-dynamic model: the same cables and platform as the plant,
    with the unstrained lengths chi q driven kinematically instead of by the actuator equation.

    Args:
        model: plant parameters (actuator inertia and friction unused).
        y: state [q, q', pose, twist].
        qdd: winch accelerations held over dt, rad/s^2.
        dt: period, s.

    Returns:
        The new state.
    """
    new: np.ndarray = _advance(y, qdd, dt, model.prescribed_kernel)
    return new


def plant_advance(model: PlantModel, y: np.ndarray, zeta: np.ndarray, dt: float) -> np.ndarray:
    """Advance the plant by one control period dt under the held torque zeta (RK4 sub-steps).

    Args:
        model: plant parameters.
        y: state [q, q', pose, twist].
        zeta: motor torques zeta_m, N m (pay-out positive), held over dt.
        dt: control period, s.

    Returns:
        The new state.
    """
    new: np.ndarray = _advance(y, zeta, dt, model.kernel)
    return new


@dataclass(frozen=True)
class BrakeStep:
    """One tick with the winch brakes engaged."""

    y: np.ndarray  # state at the end of the tick
    torque: np.ndarray  # N m, the torque the brakes exerted at the start of the tick (pay-out positive)


def brake_advance(model: PlantModel, y: np.ndarray, deceleration: float, dt: float) -> BrakeStep:
    """Advance one tick with the winch brakes engaged: each drum decelerated at most at ``deceleration``.

    Not in the paper (its plant never loses its controller). Brakes stop a drum at a bounded
    deceleration, reaching standstill within the tick when it is slow enough, and then hold it: the
    winch angles are prescribed (:func:`prescribed_advance`), and the torque the brakes exert is
    what the actuator equation (Eq. 7, Eq. 9) needs for that motion,
    zeta_b = I q'' - chi tau + zeta_d tanh(q' / eps) + zeta_v q'. It is reported as the applied
    torque, so that a controller engaging on braked winches starts from the torque holding them.

    Args:
        model: plant parameters.
        y: state at the start of the tick.
        deceleration: largest drum deceleration of the brakes, rad/s^2 (> 0).
        dt: period, s.

    Returns:
        The new state and the brake torque.

    Raises:
        ValueError: a non-positive deceleration or period.
    """
    if not (deceleration > 0.0 and dt > 0.0):
        raise ValueError(f'brake deceleration and dt must be positive, got {deceleration} and {dt}')
    n = model.n
    qd = y[n:2 * n]
    qdd = -np.sign(qd) * np.minimum(np.abs(qd) / dt, deceleration)
    tau = plant_outputs(model, y).tensions
    torque = (
        model.inertia_act * qdd - model.chi * tau + model.dry * np.tanh(qd / model.eps) + model.viscous * qd
    )
    return BrakeStep(prescribed_advance(model, y, qdd, dt), torque)


def actuate(model: PlantModel, y: np.ndarray, torque: np.ndarray | None, brake_deceleration: float,
            dt: float) -> tuple[np.ndarray, np.ndarray]:
    """One tick of the plant under a held motor torque, or with the winch brakes engaged for None.

    Args:
        model: plant parameters.
        y: state at the start of the tick.
        torque: motor torques held over the tick, N m; None: the brakes (:func:`brake_advance`).
        brake_deceleration: the brakes' largest drum deceleration, rad/s^2.
        dt: period, s.

    Returns:
        (new state, torque applied over the tick: the brakes' when braked), N m.
    """
    if torque is None:
        step = brake_advance(model, y, brake_deceleration, dt)
        return step.y, step.torque
    return plant_advance(model, y, torque, dt), torque


class PlantOutputs(NamedTuple):
    """Measured and ground-truth quantities of a plant state (a tuple: the simulator builds one a tick)."""

    q: np.ndarray               # rad
    qd: np.ndarray              # rad/s
    pose: np.ndarray            # m (and rad)
    twist: np.ndarray           # m/s (and rad/s)
    tensions: np.ndarray        # N
    elongations: np.ndarray     # m, l - chi q
    unstrained: np.ndarray      # m, chi q
    slack: np.ndarray           # bool
    end_stop: np.ndarray        # bool per winch: the drum is at one of its end stops
    on_floor: bool              # P rests on the floor


def plant_outputs(model: PlantModel, y: np.ndarray) -> PlantOutputs:
    """Split a state and compute the cable quantities (Eq. 1, Eq. 13).

    Args:
        model: plant parameters.
        y: state.

    Returns:
        The outputs.
    """
    n, m = model.n, model.dof
    # one compiled call: a dozen numpy operations on 3-8 values cost more than the plant's step
    values, flags = _outputs(y, model.kernel)
    return PlantOutputs(
        q=values[0, :n],
        qd=values[1, :n],
        pose=values[2, :m],
        twist=values[3, :m],
        tensions=values[4, :n],
        elongations=values[5, :n],
        unstrained=values[6, :n],
        slack=flags[0, :n],
        end_stop=flags[1, :n],
        on_floor=bool(flags[2, 0]),
    )


@numba.njit(cache=True, inline='always')
def _fill_outputs(y, p, per_cable, vectors, values, flags):  # type: ignore[no-untyped-def]  # numba types it
    """The values of :func:`plant_outputs` (Eq. 1, Eq. 13) into ``values`` (7, w) and ``flags`` (3, w).

    Rows q, q', pose, twist, tau, l - chi q, chi q (their first n or dof entries), and flags slack and
    end stop (per cable), on the floor ([2, 0]); the other entries are left as they are.
    """
    n, dof = p.n, p.dof
    lengths, tau = per_cable[0], per_cable[1]
    _cables(y, p, lengths, vectors[0], vectors[1], tau)
    for i in range(n):
        l0 = p.chi * y[i]
        values[0, i] = y[i]
        values[1, i] = y[n + i]
        values[4, i] = tau[i]
        values[5, i] = lengths[i] - l0
        values[6, i] = l0
        flags[0, i] = tau[i] <= 0.0
        flags[1, i] = y[i] >= p.qmax[i] or y[i] <= p.qmin[i]
    for j in range(dof):
        values[2, j] = y[2 * n + j]
        values[3, j] = y[2 * n + dof + j]
    flags[2, 0] = y[2 * n + 2] <= p.floor


@numba.njit(cache=True)
def _outputs(y, p):  # type: ignore[no-untyped-def]  # numba types it
    """The values of :func:`plant_outputs`, in fresh arrays (:func:`_fill_outputs`)."""
    width = max(p.n, p.dof)
    values = np.zeros((7, width))
    flags = np.zeros((3, width), dtype=np.bool_)
    _fill_outputs(y, p, np.empty((2, p.n)), np.empty((2, p.n, 3)), values, flags)
    return values, flags


@numba.njit(cache=True)
def _tick(y, zeta, dt, fields, stages, per_cable, vectors, values, flags):  # type: ignore[no-untyped-def]  # numba
    """One control period in place on y (:func:`_step`), then its outputs (:func:`_fill_outputs`).

    ``fields``: those of :class:`KernelParams` as a plain tuple, which numba's dispatch types in 1.1 us
    against 2.5 for the named one (a tick of the simulator node calls this once).
    """
    p = KernelParams(*fields)
    _step(y, zeta, dt, p, stages, per_cable, vectors)
    _fill_outputs(y, p, per_cable, vectors, values, flags)


class PlantStepper:
    """The plant one tick at a time, in buffers it owns: the simulator node's loop.

    The same step as :func:`actuate` and the same quantities as :func:`plant_outputs`, bit for bit, from
    one compiled call a tick that allocates nothing (``benchmarks/bench_closed_loop.py`` times it against
    the two calls).

    :attr:`outputs` describes :attr:`y`. Its arrays, and :attr:`y`, are the stepper's buffers, overwritten
    by the next :meth:`actuate`: copy what must outlive the tick.

    Args:
        model: plant parameters.
        y: the initial state [q, q', pose, twist] (copied).

    Raises:
        ValueError: a state of the wrong size or not finite.
    """

    def __init__(self, model: PlantModel, y: np.ndarray) -> None:
        self.model = model
        self.y = np.array(y, dtype=float)
        if self.y.shape != (model.state_size,) or not np.all(np.isfinite(self.y)):
            raise ValueError(f'a plant state is {model.state_size} finite numbers, got {self.y.tolist()}')
        n, m = model.n, model.dof
        self._torque_shape = (n,)
        self._fields = tuple(model.kernel)
        self._scratch = _workspace(self.y.size, n)
        self._values = np.zeros((7, max(n, m)))
        self._flags = np.zeros((3, max(n, m)), dtype=np.bool_)
        v, f = self._values, self._flags
        # q, q', pose, twist, tau, l - chi q, chi q, slack, end stop: the fields of PlantOutputs
        self._views = (v[0, :n], v[1, :n], v[2, :m], v[3, :m], v[4, :n], v[5, :n], v[6, :n],
                       f[0, :n], f[1, :n])
        _fill_outputs(self.y, model.kernel, self._scratch[1], self._scratch[2], v, f)
        self.outputs = PlantOutputs(*self._views, bool(f[2, 0]))

    def actuate(self, torque: np.ndarray | None, brake_deceleration: float, dt: float) -> np.ndarray:
        """One tick under a held motor torque, or with the winch brakes engaged for None (:func:`actuate`).

        Args:
            torque: motor torques held over the tick, n float64 values, N m; None: the brakes.
            brake_deceleration: the brakes' largest drum deceleration, rad/s^2.
            dt: period, s.

        Returns:
            The torque applied over the tick (the brakes' when braked), N m.

        Raises:
            ValueError: a torque of the wrong size or type, a non-positive brake deceleration or period.
        """
        if not dt > 0.0:
            raise ValueError(f'dt must be positive, got {dt}')
        v, f = self._values, self._flags
        if torque is None:
            step = brake_advance(self.model, self.y, brake_deceleration, dt)
            self.y[:] = step.y
            _fill_outputs(self.y, self.model.kernel, self._scratch[1], self._scratch[2], v, f)
            applied = step.torque
        else:
            # compiled code reads n float64 values whatever it is given: check before, not after
            if torque.shape != self._torque_shape or torque.dtype is not _FLOAT64:
                raise ValueError(f'torque must be {self.model.n} float64 values, got {torque!r}')
            stages, per_cable, vectors = self._scratch
            _tick(self.y, torque, dt, self._fields, stages, per_cable, vectors, v, f)
            applied = torque
        self.outputs = PlantOutputs(*self._views, bool(f[2, 0]))
        return applied


def plant_derivative_numpy(robot: Robot, model: PlantModel, y: np.ndarray, zeta: np.ndarray) -> np.ndarray:
    """Plain numpy right-hand side of the plant, built from the library's Eq. (1)-(13) functions.

    Slow; the reference the compiled kernel is tested against.

    Args:
        robot: the robot.
        model: plant parameters (friction, law).
        y: state.
        zeta: motor torques, N m.

    Returns:
        dy/dt.
    """
    n, m = model.n, model.dof
    q, qd, x, t = y[:n], y[n:2 * n], y[2 * n:2 * n + m], y[2 * n + m:]
    g = cable_geometry(robot, x)
    tau = cable_tensions(g.lengths, model.chi * q, model.es, model.law)
    qdd = (
        zeta + model.chi * tau - model.dry * np.tanh(qd / model.eps) - model.viscous * qd
    ) / model.inertia_act
    mm = mass_matrix(robot, x)
    rhs = g.wrench_matrix @ tau + gravity_wrench(robot)
    if m == 6:
        ib = mm[3:, 3:]
        rhs[3:] -= np.cross(t[3:], ib @ t[3:])
        xd = np.concatenate([t[:3], np.linalg.solve(angular_velocity_map(x[3:]), t[3:])])
    else:
        xd = t
    return np.concatenate([qd, qdd, xd, np.linalg.solve(mm, rhs)])


def rest_state(robot: Robot, model: PlantModel, q: np.ndarray, guess: np.ndarray) -> np.ndarray:
    """Plant state at rest in static elastic equilibrium for winch angles q.

    Args:
        robot: the robot.
        model: plant parameters.
        q: winch angles, rad (unstrained lengths chi q).
        guess: pose guess (the rigid pose).

    Returns:
        The state [q, 0, pose_eq, 0].
    """
    eq = static_equilibrium(robot, model.chi * np.asarray(q, dtype=float), guess, model.law)
    return np.concatenate([q, np.zeros(model.n), eq.pose, np.zeros(model.dof)])
