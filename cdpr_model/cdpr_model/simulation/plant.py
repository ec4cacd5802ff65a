"""The elastic plant: actuators + elastic cables + end-effector (Sec. 3.1.1 and Sec. 5).

State y = [q (n), q' (n), pose (m), twist (m)]. Equations (pay-out positive q and torques, see
:mod:`cdpr_model.mechanics.actuation`):

* actuators: I q'' = zeta_m + chi tau - zeta_d tanh(q' / eps) - zeta_v q'   (Eq. 7, Eq. 9)
* cables: tau = ES dl / (dl + l0), dl = l(x) - chi q, zero when slack        (Eq. 13)
  (a damped cable, ``damping`` c: tau = max(0, ES dl + c dl') / (dl + l0), Kelvin-Voigt)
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

import numpy as np

from cdpr_model.mechanics.catenary import solve_cable
from cdpr_model.mechanics.choices import parse_choice
from cdpr_model.mechanics.dynamics import gravity_wrench, mass_matrix
from cdpr_model.mechanics.elastic import CableLaw, cable_tensions, static_equilibrium
from cdpr_model.mechanics.kinematics import angular_velocity_map, cable_geometry
from cdpr_model.mechanics.robot import Robot
from cdpr_model.mechanics.sagging import catenary_wrench, sagging_cables
from cdpr_model.simulation.plant_kernels import (
    KernelParams,
    _advance,
    _fill_outputs,
    _outputs,
    _tick,
    _workspace,
)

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
    damping: np.ndarray         # (n,), N s, cable damping (force per unit strain rate)
    weight_per_length: np.ndarray   # (n,), N/m: an elastic catenary's w (linear mass times g); 0: straight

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
                            self.q_min, self.q_max, self.floor_z, self.damping, self.weight_per_length)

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
        ValueError: unknown friction model or cable law, substeps < 0, or an elastic catenary with
            damping or under gravity that is not along -z.
    """
    sagging = sagging_cables(robot)
    g = np.asarray(robot.gravity, float)
    if sagging.any() and (g[0] != 0.0 or g[1] != 0.0 or g[2] >= 0.0):
        raise ValueError(f'robot {robot.name!r}: an elastic catenary hangs along -z; gravity must be '
                         f'[0, 0, -g], got {g.tolist()}')
    if np.any(sagging & (robot.damping != 0.0)):
        damped = np.flatnonzero(sagging & (robot.damping != 0.0)).tolist()
        raise ValueError(f'robot {robot.name!r}: cables {damped} '
                         'are damped elastic catenaries, which the plant does not simulate (damping: 0.0)')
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
        damping=robot.damping.copy(),
        weight_per_length=np.where(sagging, robot.linear_mass * -g[2], 0.0),
    )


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
    tau = plant_outputs(model, y).tensions_exit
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
    tensions: np.ndarray        # N, at the platform end
    elongations: np.ndarray     # m, l - chi q
    unstrained: np.ndarray      # m, chi q
    slack: np.ndarray           # bool
    end_stop: np.ndarray        # bool per winch: the drum is at one of its end stops
    on_floor: bool              # P rests on the floor
    tensions_exit: np.ndarray   # N, at the exit end (the drum's): the platform end's but for a catenary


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
        tensions_exit=values[7, :n],
    )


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
        self._values = np.zeros((8, max(n, m)))
        self._flags = np.zeros((3, max(n, m)), dtype=np.bool_)
        v, f = self._values, self._flags
        # q, q', pose, twist, tau, l - chi q, chi q, slack, end stop: the fields of PlantOutputs
        self._views = (v[0, :n], v[1, :n], v[2, :m], v[3, :m], v[4, :n], v[5, :n], v[6, :n],
                       f[0, :n], f[1, :n])
        self._exit = v[7, :n]
        _fill_outputs(self.y, model.kernel, self._scratch[1], self._scratch[2], v, f)
        self.outputs = PlantOutputs(*self._views, bool(f[2, 0]), self._exit)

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
        self.outputs = PlantOutputs(*self._views, bool(f[2, 0]), self._exit)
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
    if np.any(model.damping):
        v_anchor = t[:3] + (np.cross(t[3:], g.anchors_base) if m == 6 else 0.0)
        rate = -np.sum(g.unit_vectors * v_anchor, axis=1) - model.chi * qd      # d(l - chi q)/dt, m/s
        over = g.lengths if model.law is CableLaw.EQ13 else model.chi * q
        taut = g.lengths > model.chi * q
        tau = np.where(taut, np.maximum(0.0, tau + model.damping * rate / over), 0.0)
    tau_exit = tau
    wrench = g.wrench_matrix @ tau
    if np.any(model.weight_per_length > 0.0):       # catenaries: their end tangents and exit tensions
        tau_exit = tau.copy()
        platform = x[:3] + g.anchors_base
        for i in np.flatnonzero(model.weight_per_length > 0.0):
            sol = solve_cable(platform[i], model.exit_points[i], model.chi * q[i], model.es[i],
                              model.weight_per_length[i], model.law)[0]
            tau_exit[i] = sol.tension_exit
        wrench = catenary_wrench(robot, x, model.chi * q, model.law)
    qdd = (
        zeta + model.chi * tau_exit - model.dry * np.tanh(qd / model.eps) - model.viscous * qd
    ) / model.inertia_act
    mm = mass_matrix(robot, x)
    rhs = wrench + gravity_wrench(robot)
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
