"""Identifying a robot's parameters from its drives: output error of the closed loop, simulated.

The model is the offline closed loop (:func:`cdpr_model.simulation.closed_loop.simulate_closed_loop`):
the recorded references through the robot's own PID into a plant with candidate parameters. The fit
matches the recorded drum angles and commanded torques (what a real robot knows; the platform pose and
the tensions are never read) by least squares, for each feedback delay in a small range. The model's
encoders are exact: a quantised feedback makes the cost a staircase in the parameters that finite
differences cannot follow. The rounding in the robot's loop biases that smooth fit (CREATOR, 4096
counts: axial rigidity +1.4 %, 5 standard errors); one step of indirect inference removes the bias:
the same fit of the loop simulated at the estimate with the encoder measures it.

Standard errors are heteroskedasticity and autocorrelation consistent (Newey-West, Bartlett weights):
the residual of a closed loop is coloured, and the textbook ``(J'J)^-1 s^2`` understates them.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
from scipy.optimize import least_squares

from cdpr_model.control.controller import PidGains
from cdpr_model.mechanics.robot import Robot
from cdpr_model.reference.scenario import Scenario, rest_at
from cdpr_model.simulation.closed_loop import ClosedLoopLog, LoopInputs, simulate_closed_loop
from cdpr_model.simulation.plant import make_plant_model
from cdpr_model.simulation.sensors import Sensors, quantise
from cdpr_model.study.experiment import ModelRun

__all__ = ['FittedParameter', 'Identification', 'Recording', 'identify', 'nominal_values', 'recording_of_run',
           'with_parameters']

# The fitted parameters, in the fit's order, with the scale a unit step of the solver means.
NAMES = ('axial_rigidity', 'damping', 'inertia', 'dry_friction', 'viscous_friction', 'mass')
UNITS = {'axial_rigidity': 'N', 'damping': 'N s', 'inertia': 'kg m^2', 'dry_friction': 'N m',
         'viscous_friction': 'N m s/rad', 'mass': 'kg', 'delay_ticks': 'ticks'}
DELAYS = (0, 1, 2, 3)           # ticks tried for j_beta
DETERMINED = 0.5                # a standard error over this fraction of its scale and value: not determined
JAC_STEP = 1e-4                 # the standard errors' difference step, in units of each parameter's scale
RCOND = 1e-8                    # singular values of the Jacobian under this fraction of the largest: unseen


@dataclass(frozen=True)
class Recording:
    """What the fit reads, one row per feedback tick from the start of the recorded motion at rest."""

    inputs: LoopInputs          # the feed-forward references the controller tracked
    q: np.ndarray               # (K, n) measured drum angles, rad
    torque: np.ndarray          # (K, n) commanded motor torques, N m
    start_torque: np.ndarray    # (n,) the measured applied torque at the first tick, N m
    start_pose: np.ndarray      # the pose the robot rests at before the motion, m (and rad)
    q_noise: float              # rad: the angles' measurement std deviation (an encoder: count / sqrt 12)
    torque_noise: float         # N m: the torques' (the commanded ones are exact: the loop's own jitter)
    quantum: float = 0.0        # rad, one encoder count (0: exact angles); the fit corrects its bias

    def __post_init__(self) -> None:
        ticks, n = self.q.shape
        if self.torque.shape != (ticks, n) or len(self.inputs.time) != ticks:
            raise ValueError(f'a recording needs as many ticks of references, angles and torques: '
                             f'{len(self.inputs.time)}, {self.q.shape}, {self.torque.shape}')
        for name in ('q_noise', 'torque_noise'):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f'{name} must be a positive measurement standard deviation, got {value}')
        if not (math.isfinite(self.quantum) and self.quantum >= 0.0):
            raise ValueError(f'quantum must be one encoder count in rad (0: exact), got {self.quantum}')
        if not (np.all(np.isfinite(self.q)) and np.all(np.isfinite(self.torque))):
            raise ValueError('a recording with NaN or infinite angles or torques cannot be fitted')


@dataclass(frozen=True)
class FittedParameter:
    """One parameter: fitted value, its standard error, the robot file's value, and if the data fix it."""

    value: float
    stderr: float
    nominal: float
    determined: bool


@dataclass(frozen=True)
class Identification:
    """The result of :func:`identify`."""

    parameters: dict[str, FittedParameter]
    delay_ticks: int
    residual_q: float           # rad, RMS of the angle residual (the model fit's, before the bias correction)
    residual_torque: float      # N m, RMS of the torque residual
    cost: float                 # the least-squares cost, 0.5 sum of the weighted residuals squared
    seconds: float              # wall time of the fit
    robot: Robot                # the input robot with the determined values


def recording_of_run(sc: Scenario, run: ModelRun) -> Recording:
    """What the drives reported in an offline run of ``sc`` (:func:`~.experiment.run_model`), as a Recording.

    The angles through the scenario's encoders, the commands as computed, the start torque as measured;
    the weights are a count / sqrt 12 and the torque noise (floors 1e-6 rad and 1e-3 N m for exact ones).
    """
    sensors = Sensors(sc.settings.sensors, sc.robot.n_cables)
    n = sc.robot.n_cables
    return Recording(sc.loop_inputs(run.reference.q_ref, run.reference.setpoints),
                     quantise(run.log.states[:, :n], sensors.quantum), run.log.torques,
                     sensors.torque(sc.true_rest()[1], 0), sc.trajectory.pose[0],
                     max(sensors.quantum / math.sqrt(12.0), 1e-6), max(sc.settings.torque_noise, 1e-3),
                     sensors.quantum)


def with_parameters(robot: Robot, values: dict[str, float]) -> Robot:
    """``robot`` with some of :data:`NAMES` (every cable's for the cable ones) and ``delay_ticks`` changed."""
    cables = robot.cables
    if 'axial_rigidity' in values:
        cables = tuple(replace(c, axial_rigidity=float(values['axial_rigidity'])) for c in cables)
    if 'damping' in values:
        cables = tuple(replace(c, damping=float(values['damping'])) for c in cables)
    actuator = replace(robot.actuator, **{k: float(values[k]) for k in ('inertia', 'dry_friction',
                                                                        'viscous_friction') if k in values})
    out = replace(robot, cables=cables, actuator=actuator)
    if 'mass' in values:                    # the mass alone: the platform's inertia stays the file's
        out = replace(out, mass=float(values['mass']))
    if 'delay_ticks' in values:
        out = replace(out, control=replace(robot.control, delay_ticks=int(values['delay_ticks'])))
    return out


def nominal_values(robot: Robot) -> dict[str, float]:
    """The robot file's values of :data:`NAMES` (for the cable ones: the cables' value, or their mean)."""
    def common(values: np.ndarray) -> float:
        return float(values[0]) if np.all(values == values[0]) else float(np.mean(values))
    a = robot.actuator
    return {'axial_rigidity': common(robot.axial_rigidity), 'damping': common(robot.damping),
            'inertia': a.inertia, 'dry_friction': a.dry_friction, 'viscous_friction': a.viscous_friction,
            'mass': robot.mass}


def _scales(nominal: dict[str, float]) -> np.ndarray:
    """The solver's unit per parameter: its nominal value, or a typical size for one that may be zero."""
    typical = {'damping': 1.0, 'viscous_friction': 1e-3, 'dry_friction': 1e-2}
    return np.array([nominal[k] if nominal[k] > 0.0 else typical[k] for k in NAMES])


def _hac_covariance(jac: np.ndarray, res: np.ndarray, ticks: int, lags: int) -> np.ndarray:
    """Newey-West covariance of least-squares parameters with residual rows grouped by tick.

    ``jac`` and ``res`` have ``ticks * c`` rows (c channels a tick, tick-major); the scores are summed
    per tick and their autocovariances weighted by Bartlett's kernel up to ``lags``. A parameter on a
    direction the data do not see (a singular value under 1e-8 of the largest) has an infinite variance.
    """
    p = jac.shape[1]
    scores = (jac * res[:, None]).reshape(ticks, -1, p).sum(axis=1)        # (ticks, p)
    meat = scores.T @ scores
    for lag in range(1, min(lags, ticks - 1) + 1):
        g = scores[lag:].T @ scores[:-lag]
        meat += (1.0 - lag / (lags + 1.0)) * (g + g.T)
    _, sv, vt = np.linalg.svd(jac, full_matrices=False)
    seen = sv > RCOND * sv[0] if sv[0] > 0.0 else np.zeros_like(sv, dtype=bool)
    bread = (vt[seen].T / sv[seen] ** 2) @ vt[seen]
    cov: np.ndarray = bread @ meat @ bread
    blind = np.any(np.abs(vt[~seen]) > 1e-6, axis=0)                       # parameters on an unseen direction
    cov[blind, :] = np.inf
    cov[:, blind] = np.inf
    return cov


def _loop(candidate: Robot, data: Recording, gains: PidGains, law: str, friction: str, delay: int,
          quantum: float, substeps: int = 0) -> ClosedLoopLog:
    """The offline loop on ``candidate`` over the recorded references, from rest at the start pose.

    ``substeps`` RK4 sub-steps a tick (0: the robot file's).
    """
    plant = make_plant_model(candidate, friction, law, substeps)
    y0, zeta0 = rest_at(candidate, plant, data.start_pose)
    return simulate_closed_loop(plant, gains, data.inputs, y0, zeta0, delay, quantum, data.start_torque)


def _jacobian(residual: Callable[..., np.ndarray], x: np.ndarray, r0: np.ndarray,
              upper: np.ndarray, delay: int) -> np.ndarray:
    """Forward differences of ``residual`` at ``x`` (backward at an upper bound).

    The solver's own Jacobian is scaled down on an active bound (its trust region's scaling), which would
    make a parameter fitted at a bound look unseen: a damping of zero fitted as zero is a finding.
    """
    columns = []
    for i in range(x.size):
        step = JAC_STEP * max(1.0, abs(x[i])) * (-1.0 if x[i] + JAC_STEP >= upper[i] else 1.0)
        xs = x.copy()
        xs[i] += step
        columns.append((residual(xs, delay) - r0) / step)
    return np.stack(columns, axis=1)


def identify(robot: Robot, recording: Recording, gains: PidGains, law: str = 'eq13',
             friction: str = 'literal', delays: tuple[int, ...] = DELAYS, substeps: int = -1
             ) -> Identification:
    """Fit :data:`NAMES` and the delay so that the simulated loop reproduces the recording.

    Args:
        robot: the nominal robot (the controller's, and the fit's start).
        recording: the measured motion.
        gains: the controller's PID gains (its robot file's).
        law: cable law of the model.
        friction: friction law of the model.
        delays: feedback delays tried, ticks.
        substeps: RK4 sub-steps a tick of the fitted model (0: the robot file's; -1: one for the
            ``literal`` friction, the robot file's for ``near_dry``, whose steep tanh makes the drum
            stiff: one 1 ms RK4 step is unstable on CREATOR). Fewer are cheaper; the bias they bring is
            removed with the encoder's (the twin runs the robot file's).

    Returns:
        The fit; a parameter whose standard error exceeds half its scale and half its value is not
        determined and keeps its nominal value in the robot.
    """
    t0 = time.perf_counter()
    if substeps < 0:
        substeps = 1 if friction == 'literal' else 0
    n = robot.n_cables
    nominal = nominal_values(robot)
    scale = _scales(nominal)
    x0 = np.array([nominal[k] for k in NAMES]) / scale
    lower = np.array([0.05, 0.0, 0.05, 0.0, 0.0, 0.05]) * np.where(np.array(x0) > 0, x0, 1.0)
    upper = np.array([20.0, 1e4, 20.0, 1e3, 1e3, 20.0]) * np.where(np.array(x0) > 0, x0, 1.0)
    weights = np.array([1.0 / recording.q_noise] * n + [1.0 / recording.torque_noise] * n)

    def residual(x: np.ndarray, delay: int, data: Recording = recording) -> np.ndarray:
        log = _loop(with_parameters(robot, dict(zip(NAMES, x * scale, strict=True))), data, gains, law,
                    friction, delay, 0.0, substeps)
        out = np.concatenate([log.states[:, :n] - data.q, log.torques - data.torque], axis=1)
        weighted: np.ndarray = (out * weights).ravel()
        return weighted

    # the delay is an integer: fit at the robot file's, then refit at a neighbour whose cost at that fit
    # is lower, until none is
    delay = robot.control.delay_ticks if robot.control.delay_ticks in delays else delays[0]
    fit = least_squares(residual, x0, bounds=(lower, upper), diff_step=1e-4, args=(delay,), max_nfev=60)
    tried = {delay}
    while True:
        others = [d for d in (delay - 1, delay + 1) if d in delays and d not in tried]
        costs = {d: 0.5 * float(np.sum(residual(fit.x, d) ** 2)) for d in others}
        tried.update(others)
        better = [d for d, c in costs.items() if c < fit.cost]
        if not better:
            break
        delay = min(better, key=costs.__getitem__)
        fit = least_squares(residual, fit.x, bounds=(lower, upper), diff_step=1e-4, args=(delay,),
                            max_nfev=60)
    x = fit.x
    jac = _jacobian(residual, fit.x, fit.fun, upper, delay)
    if recording.quantum > 0.0 or 0 < substeps < robot.control.substeps:
        # Indirect inference, one step: the smooth model fitted to the quantised loop is biased (the
        # counts' rounding feeds back through the PID), and so is one of fewer sub-steps. The same fit
        # of a recording simulated at the estimate, with the encoder and the robot file's sub-steps,
        # measures that bias; it is subtracted (within the bounds). The twin's fit is one Gauss-Newton
        # step from the estimate with the fit's Jacobian (the bias is small). The standard errors stay
        # the fit's (the correction shifts the estimate; to first order it does not scale it).
        found = with_parameters(robot, {**dict(zip(NAMES, x * scale, strict=True)), 'delay_ticks': delay})
        log = _loop(found, recording, gains, law, friction, delay, recording.quantum)
        twin = replace(recording, q=quantise(log.states[:, :n], recording.quantum), torque=log.torques)
        step = np.linalg.lstsq(jac, -residual(x, delay, twin), rcond=None)[0]     # twin's fit - x
        x = np.clip(x - step, lower, upper)
    ticks = recording.q.shape[0]
    lags = int(math.ceil(4.0 * (ticks / 100.0) ** (2.0 / 9.0)))          # Newey-West's rule of thumb
    lags = max(lags, int(round(0.5 / max(gains.dt, 1e-9))))                 # at least half a second of ticks
    cov = _hac_covariance(jac, fit.fun, ticks, lags)
    values = x * scale
    stderr = np.sqrt(np.maximum(np.diag(cov), 0.0)) * scale
    parameters = {}
    for k, v, s, sc in zip(NAMES, values, stderr, scale, strict=True):
        seen = bool(s <= DETERMINED * max(sc, abs(v)))
        parameters[k] = FittedParameter(float(v), float(s), nominal[k], seen)
    chosen = {k: p.value for k, p in parameters.items() if p.determined}
    r = fit.fun.reshape(ticks, 2 * n) / weights
    return Identification(
        parameters, delay, float(np.sqrt(np.mean(r[:, :n] ** 2))), float(np.sqrt(np.mean(r[:, n:] ** 2))),
        float(fit.cost), time.perf_counter() - t0, with_parameters(robot, {**chosen, 'delay_ticks': delay}))
