"""The discrete-time closed loop of Fig. 3, tick by tick at Delta t_a.

Feed-forward samples -> PID (Eq. 6-8) -> delay j_beta and zero-order hold -> elastic plant.

:func:`simulate_closed_loop` runs the loop in one compiled kernel that calls the same PID and plant
kernels the ROS nodes call per tick (:func:`cdpr_model.control.controller.pid_torque`,
:func:`cdpr_model.simulation.plant.plant_advance`), so the offline and the lockstep ROS runs agree to
numerical precision.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from cdpr_model.control.controller import PidGains, _pid, initial_controller_state
from cdpr_model.simulation.plant import PlantModel
from cdpr_model.simulation.plant_kernels import _cables, _step, _workspace

__all__ = [
    'ClosedLoopLog', 'LoopInputs', 'LoopState', 'advance_prescribed', 'reference_arrays',
    'simulate_closed_loop', 'simulate_closed_loop_from', 'start_state',
]


@dataclass(frozen=True)
class LoopInputs:
    """Per-tick inputs of the feedback loop (one row per Delta t_a tick)."""

    time: np.ndarray            # (K,), s
    q_ref: np.ndarray           # (K, n), rad
    qd_ref: np.ndarray          # (K, n), rad/s
    qdd_rg: np.ndarray          # (K, n), rad/s^2
    zeta_rg: np.ndarray         # (K, n), N m
    zeta_f: np.ndarray          # (K, n), N m


def reference_arrays(
    inputs: LoopInputs, q_rg: np.ndarray, qd_rg: np.ndarray, tensions: np.ndarray
) -> dict[str, np.ndarray]:
    """The (K, n) arrays of a motion's feed-forward references, by ``FeedforwardReference`` field."""
    return {'q_ref': inputs.q_ref, 'qd_ref': inputs.qd_ref, 'q_rg': q_rg, 'qd_rg': qd_rg,
            'qdd_rg': inputs.qdd_rg, 'zeta_rg': inputs.zeta_rg, 'zeta_f': inputs.zeta_f, 'tensions': tensions}


@dataclass(frozen=True)
class LoopState:
    """Everything the loop carries from one tick to the next: a run resumed from it continues exactly."""

    y: np.ndarray               # plant state [q, q', pose, twist] measured at the tick
    integral: np.ndarray        # (n,) PID integral int e dt, rad s
    history: np.ndarray         # (j_beta, n) commands of the j_beta ticks before, oldest first, N m


def start_state(y0: np.ndarray, zeta0: np.ndarray, inputs: LoopInputs, gains: PidGains, delay_ticks: int,
                measured: np.ndarray | None = None) -> LoopState:
    """The loop at rest before its first tick: ``zeta0`` held, the integrator bumpless (as nodes start).

    ``measured`` is the torque the drives report at the first tick (default ``zeta0``): the controller
    loads its integrator from it, as the controller node does from the first actuator state.
    """
    zeta0 = np.asarray(zeta0, dtype=float)
    start = zeta0 if measured is None else np.asarray(measured, dtype=float)
    integral = initial_controller_state(start, inputs.zeta_rg[0], inputs.zeta_f[0], gains)
    return LoopState(np.asarray(y0, dtype=float).copy(), integral, np.tile(zeta0, (int(delay_ticks), 1)))


@dataclass(frozen=True)
class ClosedLoopLog:
    """What the loop produced, one row per tick (state measured at the start of the tick)."""

    time: np.ndarray            # (K,), s
    states: np.ndarray          # (K, size): plant state at tick k
    torques: np.ndarray         # (K, n): zeta_m computed at tick k, N m
    applied: np.ndarray         # (K, n): zeta_m held by the actuators over [k, k+1], N m
    saturations: int            # clamped winch-ticks

    def poses(self, model: PlantModel) -> np.ndarray:
        """End-effector poses (K, m)."""
        off = 2 * model.n
        return self.states[:, off:off + model.dof]

    def tensions(self, model: PlantModel) -> np.ndarray:
        """Cable tensions (K, n), N (Eq. 13; the plant's own formula, row by row in one compiled call)."""
        out: np.ndarray = _tensions(np.ascontiguousarray(self.states), model.kernel)
        return out


@numba.njit(cache=True)
def _tensions(states, p):  # type: ignore[no-untyped-def]  # numba types it
    n = p.n
    out = np.empty((states.shape[0], n))
    lengths = np.empty(n)
    units = np.empty((n, 3))
    anchors = np.empty((n, 3))
    tau = np.empty(n)
    tau_exit = np.empty(n)
    for k in range(states.shape[0]):
        _cables(states[k], p, lengths, units, anchors, tau, tau_exit)
        out[k] = tau
    return out


@numba.njit(cache=True, nogil=True)
def _loop(y0, q_ref, qd_ref, qdd_rg, zeta_rg, zeta_f, integral, history,  # type: ignore[no-untyped-def]
          kp, kd, ki, iact_ctl, tmax, dt, p, quantum):
    """The whole run in one compiled call (numba types it): PID, delay and zero-order hold, plant.

    ``integral`` is updated in place; ``history`` holds the j_beta commands before the first tick. The
    PID reads the encoders' angles: rounded to a count of ``quantum`` rad (0.0: exact), as
    :func:`cdpr_model.simulation.sensors.quantise` computes them.
    The returned state is the plant's after the last tick's interval (the next tick's measurement).
    """
    n = p.n
    delay = history.shape[0]
    ticks = q_ref.shape[0]
    states = np.empty((ticks, y0.size))
    torques = np.empty((ticks, n))
    applied = np.empty((ticks, n))
    sat = np.zeros(n, dtype=np.bool_)
    zeta = np.empty(n)
    measured = np.empty(n)
    y = y0.copy()
    stages, per_cable, vectors = _workspace(y.size, n)
    count = 0
    for k in range(ticks):
        states[k] = y
        for i in range(n):
            measured[i] = quantum * np.floor(y[i] / quantum + 0.5) if quantum > 0.0 else y[i]
        count += _pid(measured, y[n:2 * n], q_ref[k], qd_ref[k], qdd_rg[k], zeta_rg[k], zeta_f[k], integral,
                      kp, kd, ki, iact_ctl, tmax, dt, zeta, sat)
        torques[k] = zeta
        src = k - delay                       # controller.applied_command_tick
        hold = history[src + delay] if src < 0 else torques[src]
        applied[k] = hold
        _step(y, hold, dt, p, stages, per_cable, vectors)
    return states, torques, applied, count, y


def simulate_closed_loop(
    plant: PlantModel,
    gains: PidGains,
    inputs: LoopInputs,
    y0: np.ndarray,
    zeta0: np.ndarray,
    delay_ticks: int,
    quantum: float = 0.0,
    measured: np.ndarray | None = None,
) -> ClosedLoopLog:
    """Run the feedback loop against the plant over every tick of ``inputs``.

    At tick k the state y_k is measured, the PID computes zeta_k, and the actuators hold the command
    of tick k - j_beta (``zeta0`` before the first one arrives) until tick k + 1.

    Args:
        plant: plant model.
        gains: PID gains.
        inputs: per-tick references.
        y0: plant state at the first tick.
        zeta0: torque held before the first delayed command, N m.
        delay_ticks: j_beta.
        quantum: one encoder count, rad (0.0: exact angles;
            :func:`~cdpr_model.simulation.sensors.encoder_quantum`).
        measured: the torque the drives report at the first tick, N m (default ``zeta0``).

    Returns:
        The log of the run.
    """
    state = start_state(y0, zeta0, inputs, gains, delay_ticks, measured)
    log, _ = simulate_closed_loop_from(plant, gains, inputs, state, quantum)
    return log


def simulate_closed_loop_from(
    plant: PlantModel, gains: PidGains, inputs: LoopInputs, state: LoopState, quantum: float = 0.0
) -> tuple[ClosedLoopLog, LoopState]:
    """Run the feedback loop over every tick of ``inputs`` from a carried ``state``.

    Args:
        plant: plant model.
        gains: PID gains.
        inputs: per-tick references, the first at the state's tick.
        state: the loop at the first tick (:func:`start_state`, or the end of an earlier run).
        quantum: one encoder count, rad (0.0: exact angles).

    Returns:
        The log, and the loop's state at the tick after the last (a run from it continues this one).
    """
    integral = state.integral.copy()
    states, torques, applied, count, y = _loop(
        state.y, inputs.q_ref, inputs.qd_ref, inputs.qdd_rg, inputs.zeta_rg, inputs.zeta_f, integral,
        state.history, gains.kp, gains.kd, gains.ki, gains.inertia, gains.torque_max, gains.dt, plant.kernel,
        float(quantum),
    )
    delay = state.history.shape[0]
    history = np.concatenate([state.history, torques])[len(torques):] if delay else state.history
    log = ClosedLoopLog(inputs.time.copy(), states, torques, applied, int(count))
    return log, LoopState(y, integral, np.ascontiguousarray(history))


@numba.njit(cache=True, nogil=True)
def _prescribed_run(y0, q, qd, qdd, dt, p):  # type: ignore[no-untyped-def]  # numba types it
    """The end-effector alone under winches that follow (q, q', q'') sample by sample (one compiled call)."""
    n = p.n
    steps = q.shape[0]
    states = np.empty((steps, y0.size))
    y = y0.copy()
    stages, per_cable, vectors = _workspace(y.size, n)
    for k in range(steps):
        y[:n] = q[k]
        y[n:2 * n] = qd[k]
        states[k] = y
        _step(y, qdd[k], dt, p, stages, per_cable, vectors)
    return states, y


def advance_prescribed(
    plant: PlantModel, y: np.ndarray, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, dt: float
) -> tuple[np.ndarray, np.ndarray]:
    """The end-effector-only model (:func:`~cdpr_model.simulation.plant.prescribed_advance`) over K samples.

    At sample k the winches are set to (q_k, q'_k) and held at q''_k over dt.

    Args:
        plant: plant parameters.
        y: state at the first sample (its winch part is overwritten).
        q: (K, n) winch angles, rad.
        qd: (K, n) speeds, rad/s.
        qdd: (K, n) accelerations, rad/s^2.
        dt: sample period, s.

    Returns:
        (K, size) states at the samples, and the state after the last sample's interval.
    """
    y0 = np.asarray(y, dtype=float)
    states, after = _prescribed_run(y0, q, qd, qdd, float(dt), plant.prescribed_kernel)
    return states, after
