"""Reference models of Sec. 3.2: the pre-compensated joint reference q_ref = q_rg - dq_mod (Eq. 10).

* ``rigid``: q_ref = q_rg (Eq. 11).
* ``elasto_static``: dq = dl_es / chi with dl_es the elongation of each isolated cable under tau_rg
  (Eq. 12, Sec. 3.2.2).
* ``elasto_static_weight``: Eq. (12) with the tensions of the static wrench (the weight alone) at each
  desired pose, the other reading of Sec. 3.2.2; equal to ``elasto_static`` at rest.
* ``elasto_static_consistent`` (beyond the paper): the ``elasto_static`` q_ref with the torque
  set-point of Eq. (6) made consistent with it (:func:`~cdpr_model.control.feedforward.consistent_setpoints`).
* ``elasto_dynamic``: Eq. (13)-(14) with the reference model of Fig. 2: the closed loop (actuators,
  PID, elastic cables, end-effector) simulated with the elasto-static reference q_es; the cable-space
  error it leaves, dl_ed = l(x_ed) - l_rg, is subtracted as well: q_ref = q_es - dl_ed / chi.
  (Starting that simulation from q_rg instead was measured worse: see docs/experiment.md.)
* ``elasto_dynamic_ee``: Eq. (13)-(14) with the end-effector alone on elastic cables whose unstrained
  lengths follow l_rg (no actuator, no damping); dl_ed = l(x_ed) - l_rg.
* ``elasto_dynamic_iterated`` (beyond the paper): the closed-loop correction repeated, each round
  subtracting the remaining cable-length error, time-advanced by a lead and zero-phase low-pass
  filtered so that it converges; rounds and residual are reported.

With the elastic models the static deflection at the start is compensated smoothly before the
motion (Sec. 4.2, 6.1): the correction is faded in by a quintic over the first part of the settle
time.

Every model is computed over a window of the motion (:func:`window_reference`): from its first sample
(a whole motion from rest) or, for a goal, from a few samples before the switch with the models' memory
carried in (:class:`Memory`, moved on by :func:`advance_memory`); :mod:`cdpr_model.reference.generator`
does that goal after goal.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from cdpr_model.control.feedforward import (
    ReferenceModel,
    TorqueSetpoints,
    consistent_setpoints,
    static_tensions,
)
from cdpr_model.mechanics.choices import parse_choice
from cdpr_model.mechanics.elastic import elasto_static_elongation
from cdpr_model.mechanics.kinematics import cable_geometry_batch
from cdpr_model.mechanics.trajectory import quintic_profile
from cdpr_model.reference.scenario import Scenario
from cdpr_model.simulation.closed_loop import (
    LoopInputs,
    LoopState,
    advance_prescribed,
    simulate_closed_loop_from,
    start_state,
)

__all__ = [
    'IterationSettings', 'Memory', 'Reference', 'advance_memory', 'held_rows', 'reference_trajectory',
    'window_reference',
]
BLEND_FRACTION = 0.5   # share of the settle time over which the static correction is faded in
ADVANCE_CHUNK = 20000  # samples a memory is moved on by in one compiled run at most (its log: a few MB)


@dataclass(frozen=True)
class IterationSettings:
    """Settings of ``elasto_dynamic_iterated``."""

    max_rounds: int = 8
    lead: float = 0.1           # s: each round's correction is applied this much earlier
    cutoff_hz: float = 3.0      # zero-phase low-pass (2nd-order Butterworth, forward-backward)
    gain: float = 1.0
    tolerance: float = 1e-6     # m: stop when the worst predicted error falls below


@dataclass(frozen=True)
class Memory:
    """A reference model's state at one sample and what moves it on from there.

    ``elasto_dynamic`` and ``elasto_dynamic_iterated`` remember the reference loop driven by q_es;
    ``elasto_dynamic_ee`` the end-effector on its cables; the others nothing (``loop`` and ``ee`` None).
    Past the end of the drive arrays the motion rests at their last row.
    """

    loop: LoopState | None = None
    loop_inputs: LoopInputs | None = None     # per feedback tick from the state's tick on
    ee: np.ndarray | None = None              # end-effector-only state [q, q', pose, twist]
    prescribed: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None   # q_rg, q'_rg, q''_rg per sample


@dataclass(frozen=True)
class Reference:
    """A reference q_ref with what it took to compute it."""

    model: str
    q_ref: np.ndarray           # (N, n), rad, sampled at Delta t_b
    info: dict[str, Any] = field(default_factory=dict)
    setpoints: TorqueSetpoints | None = None    # the torque set-point terms, if not the rigid ones
    memory: Memory = field(default_factory=Memory)   # the model's state at the window's first computed sample


def _blend(t: np.ndarray, origin: float) -> np.ndarray:
    """The static correction's fade-in at times t for a motion whose first sample is at ``origin`` (< 0)."""
    settle = -origin
    if settle <= 0.0:
        return np.ones_like(t)
    return quintic_profile(t - origin, settle * BLEND_FRACTION)[0]


def _to_samples(sc: Scenario, tick_values: np.ndarray) -> np.ndarray:
    if sc.ratio == 1:
        return tick_values
    t = sc.trajectory.time
    return np.stack(
        [np.interp(t, sc.tick_time, tick_values[:, i]) for i in range(tick_values.shape[1])], axis=1
    )


def _closed_loop_length_error(
    sc: Scenario, q_ref: np.ndarray, state: LoopState | None, skip: int
) -> tuple[np.ndarray, np.ndarray, LoopInputs, LoopState]:
    """Cable-space error l(x) - l_rg of the loop driven by q_ref from sample ``skip`` (0 before), its norm.

    Also returns the loop's inputs from there and its state at ``skip``.
    """
    full = sc.loop_inputs(q_ref)
    k0 = skip // sc.ratio
    inputs = LoopInputs(*(np.ascontiguousarray(getattr(full, f)[k0:]) for f in
                          ('time', 'q_ref', 'qd_ref', 'qdd_rg', 'zeta_rg', 'zeta_f')))
    if state is None:
        state = start_state(sc.y0, sc.zeta0, inputs, sc.gains, sc.robot.control.delay_ticks)
    log, _ = simulate_closed_loop_from(sc.plant, sc.gains, inputs, state)
    poses = log.poses(sc.plant)
    lengths, _ = cable_geometry_batch(sc.robot, poses)
    dl = np.zeros((len(full.time), sc.plant.n))
    dl[k0:] = lengths - sc.rigid.lengths[:: sc.ratio][k0:]
    err = np.zeros(len(full.time))
    err[k0:] = np.linalg.norm(poses[:, :3] - sc.trajectory.pose[:: sc.ratio][k0:, :3], axis=1)
    return _to_samples(sc, dl), err, inputs, state


def _ee_only_length_error(sc: Scenario, state: np.ndarray | None, skip: int) -> tuple[np.ndarray, Memory]:
    r = sc.rigid
    y = sc.y0 if state is None else state
    drive = (r.q_rg[skip:], r.qd_rg[skip:], r.qdd_rg[skip:])
    states, _ = advance_prescribed(sc.plant, y, *drive, sc.trajectory.dt)
    n, dof = sc.plant.n, sc.plant.dof
    out = np.zeros_like(r.q_rg)
    out[skip:] = cable_geometry_batch(sc.robot, states[:, 2 * n:2 * n + dof])[0] - r.lengths[skip:]
    return out, Memory(ee=states[0].copy(), prescribed=drive)


def reference_trajectory(sc: Scenario, model: str, iteration: IterationSettings | None = None) -> Reference:
    """q_ref of a reference model along the scenario's whole motion, from rest (Eq. 10-14).

    Args:
        sc: the scenario (nominal robot model, desired motion, gains).
        model: a :class:`~cdpr_model.control.feedforward.ReferenceModel` name.
        iteration: settings of ``elasto_dynamic_iterated``.

    Returns:
        The reference.

    Raises:
        ValueError: unknown model name.
    """
    return window_reference(sc, model, float(sc.trajectory.time[0]), None, 0, iteration)


def window_reference(
    sc: Scenario, model: str, origin: float, memory: Memory | None, skip: int,
    iteration: IterationSettings | None = None,
) -> Reference:
    """q_ref of a reference model over a window of a motion (Eq. 10-14).

    Args:
        sc: the scenario over the window (its trajectory is the window).
        model: a :class:`~cdpr_model.control.feedforward.ReferenceModel` name.
        origin: time of the motion's very first sample, s (the static correction fades in after it).
        memory: the model's state at sample ``skip`` of the window; None: at rest at sample 0 (``skip`` 0).
        skip: samples of the window before the state's (a multiple of Delta t_a / Delta t_b); their
            q_ref lacks the dynamic correction and is not to be used.
        iteration: settings of ``elasto_dynamic_iterated``.

    Returns:
        The reference over the window, with the model's memory at sample ``skip``.

    Raises:
        ValueError: unknown model name, or a state given for the wrong model.
    """
    parse_choice(ReferenceModel, model, 'reference model')
    if memory is None and skip != 0:
        raise ValueError(f'a window from sample {skip} needs the model state there')
    r = sc.rigid
    chi = sc.robot.actuator.chi
    blend = _blend(sc.trajectory.time, origin)[:, None]
    if model == 'rigid':
        return Reference(model, r.q_rg.copy())                                        # Eq. (11)
    if r.unstrained is None:
        dl_es = elasto_static_elongation(r.lengths, r.tensions, sc.robot.axial_rigidity, sc.plant.law)
    else:                                     # sagging cables: their sag and stretch together
        dl_es = r.lengths - r.unstrained
    q_es = r.q_rg - blend * dl_es / chi                                               # Eq. (12)
    if model == 'elasto_static':
        return Reference(model, q_es)
    if model == 'elasto_static_consistent':
        t = sc.trajectory.time
        setpoints = consistent_setpoints(sc.robot, t, q_es, r.zeta_rg, sc.settings.model_friction_scale)
        return Reference(model, q_es, setpoints=setpoints)
    if model == 'elasto_static_weight' and r.unstrained is not None:
        raise ValueError('elasto_static_weight is built for straight cables: the sagging cables\' lengths '
                         'follow the motion\'s whole wrench (use elasto_static)')
    if model == 'elasto_static_weight':
        t_static = static_tensions(sc.robot, sc.trajectory, sc.settings.tension_method)
        dl_w = elasto_static_elongation(r.lengths, t_static, sc.robot.axial_rigidity, sc.plant.law)
        return Reference(model, r.q_rg - blend * dl_w / chi)                          # Eq. (12)
    if model == 'elasto_dynamic_ee':
        dl_ee, mem = _ee_only_length_error(sc, None if memory is None else memory.ee, skip)
        return Reference(model, r.q_rg - blend * dl_ee / chi, memory=mem)             # Eq. (14)
    # Fig. 2 reading: the reference model is the closed loop itself, fed with the elasto-statically
    # compensated reference; what it still leaves in cable space (dynamic elongation, oscillation,
    # actuator lag) is subtracted too.
    carried = None if memory is None else memory.loop
    dl, err, inputs, state = _closed_loop_length_error(sc, q_es, carried, skip)
    mem = Memory(loop=state, loop_inputs=inputs)
    q_ref = q_es - blend * dl / chi                                                   # Eq. (14)
    if model == 'elasto_dynamic':
        return Reference(model, q_ref, memory=mem)
    it = iteration or IterationSettings()
    ref = _iterate(sc, q_ref, blend, it, state, skip, float(np.max(err[sc.tick_time >= 0.0], initial=0.0)))
    return replace(ref, memory=mem)


def advance_memory(sc: Scenario, memory: Memory, samples: int) -> Memory:
    """The model's memory ``samples`` later (a multiple of Delta t_a / Delta t_b): its simulation run on.

    Beyond the end of its drive arrays the motion rests at their last row, as a motion held at its end does.

    Args:
        sc: a scenario of the robot (its plant, gains and sample period are used).
        memory: the state and its drive.
        samples: how far to move, >= 0.

    Returns:
        The memory at the new sample, with the drive from there on.
    """
    if samples < 0 or samples % sc.ratio:
        raise ValueError(f'memory moves forward by whole feedback ticks, got {samples} samples')
    if samples == 0:
        return memory
    step = max(sc.ratio, ADVANCE_CHUNK // sc.ratio * sc.ratio)
    while samples > step:                      # in pieces: a run's log is kept while it runs
        memory = _advance(sc, memory, step)
        samples -= step
    return _advance(sc, memory, samples)


def _advance(sc: Scenario, memory: Memory, samples: int) -> Memory:
    if memory.loop is not None and memory.loop_inputs is not None:
        ticks = samples // sc.ratio
        run = _held(memory.loop_inputs, ticks)
        _, state = simulate_closed_loop_from(sc.plant, sc.gains, run, memory.loop)
        return Memory(loop=state, loop_inputs=_held(memory.loop_inputs, None, ticks))
    if memory.ee is not None and memory.prescribed is not None:
        q, qd, qdd = (held_rows(a, 0, samples) for a in memory.prescribed)
        _, y = advance_prescribed(sc.plant, memory.ee, q, qd, qdd, sc.trajectory.dt)
        q, qd, qdd = (held_rows(a, samples, max(len(a), samples + 1)) for a in memory.prescribed)
        return Memory(ee=y, prescribed=(q, qd, qdd))
    return memory


def held_rows(a: np.ndarray, start: int, stop: int) -> np.ndarray:
    """Rows start..stop - 1 of a, the last row held beyond its end (a fresh contiguous array)."""
    idx = np.minimum(np.arange(start, stop), len(a) - 1)
    out: np.ndarray = np.ascontiguousarray(a[idx])
    return out


def _held(inputs: LoopInputs, stop: int | None, start: int = 0) -> LoopInputs:
    """Ticks start..stop - 1 of ``inputs`` (to the end, at least one row, when stop is None), held past it."""
    end = max(len(inputs.time), start + 1) if stop is None else stop
    dt = float(inputs.time[1] - inputs.time[0]) if len(inputs.time) > 1 else 0.0
    last = len(inputs.time) - 1
    ticks = np.arange(start, end)
    time = inputs.time[np.minimum(ticks, last)] + np.maximum(ticks - last, 0) * dt
    fields = ('q_ref', 'qd_ref', 'qdd_rg', 'zeta_rg', 'zeta_f')
    rest = (held_rows(getattr(inputs, f), start, end) for f in fields)
    return LoopInputs(time, *rest)


def _iterate(
    sc: Scenario, q_ref: np.ndarray, blend: np.ndarray, it: IterationSettings, state: LoopState, skip: int,
    first_residual: float,
) -> Reference:
    chi = sc.robot.actuator.chi
    t = sc.trajectory.time
    fs = 1.0 / sc.trajectory.dt
    from scipy import signal  # here: 0.8 s to import, for this model alone

    b, a = signal.butter(2, it.cutoff_hz, fs=fs)
    history = [first_residual]
    best_q, best_res = q_ref, np.inf
    for _ in range(it.max_rounds):
        dl, err, _, _ = _closed_loop_length_error(sc, q_ref, state, skip)
        res = float(np.max(err[sc.tick_time >= 0.0], initial=0.0))
        history.append(res)
        if res < best_res:
            best_q, best_res = q_ref, res
        if res < it.tolerance or (len(history) > 3 and res > 0.99 * min(history[:-1])):
            break
        smooth = signal.filtfilt(b, a, dl, axis=0)
        ahead = np.stack([np.interp(t + it.lead, t, smooth[:, i]) for i in range(smooth.shape[1])], axis=1)
        q_ref = q_ref - it.gain * blend * ahead / chi
    return Reference(
        'elasto_dynamic_iterated', best_q,
        {'rounds': len(history) - 1, 'residual_m': best_res, 'residual_history_m': history,
         'lead_s': it.lead, 'cutoff_hz': it.cutoff_hz},
    )
