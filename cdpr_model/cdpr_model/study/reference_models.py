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
"""

from __future__ import annotations

from dataclasses import dataclass, field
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
from cdpr_model.simulation.closed_loop import simulate_closed_loop
from cdpr_model.simulation.plant import prescribed_advance
from cdpr_model.study.scenario import Scenario

__all__ = ['IterationSettings', 'Reference', 'reference_trajectory']
BLEND_FRACTION = 0.5   # share of the settle time over which the static correction is faded in


@dataclass(frozen=True)
class IterationSettings:
    """Settings of ``elasto_dynamic_iterated``."""

    max_rounds: int = 8
    lead: float = 0.1           # s: each round's correction is applied this much earlier
    cutoff_hz: float = 3.0      # zero-phase low-pass (2nd-order Butterworth, forward-backward)
    gain: float = 1.0
    tolerance: float = 1e-6     # m: stop when the worst predicted error falls below


@dataclass(frozen=True)
class Reference:
    """A reference q_ref with what it took to compute it."""

    model: str
    q_ref: np.ndarray           # (N, n), rad, sampled at Delta t_b
    info: dict[str, Any] = field(default_factory=dict)
    setpoints: TorqueSetpoints | None = None    # the torque set-point terms, if not the rigid ones


def _blend(sc: Scenario) -> np.ndarray:
    t = sc.trajectory.time
    settle = -t[0]
    if settle <= 0.0:
        return np.ones_like(t)
    return quintic_profile(t - t[0], settle * BLEND_FRACTION)[0]


def _to_samples(sc: Scenario, tick_values: np.ndarray) -> np.ndarray:
    if sc.ratio == 1:
        return tick_values
    t = sc.trajectory.time
    return np.stack(
        [np.interp(t, sc.tick_time, tick_values[:, i]) for i in range(tick_values.shape[1])], axis=1
    )


def _closed_loop_length_error(sc: Scenario, q_ref: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    log = simulate_closed_loop(
        sc.plant, sc.gains, sc.loop_inputs(q_ref), sc.y0, sc.zeta0, sc.robot.control.delay_ticks
    )
    poses = log.poses(sc.plant)
    lengths, _ = cable_geometry_batch(sc.robot, poses)
    rigid_lengths = sc.rigid.lengths[:: sc.ratio]
    err = poses[:, :3] - sc.trajectory.pose[:: sc.ratio, :3]
    return _to_samples(sc, lengths - rigid_lengths), np.linalg.norm(err, axis=1)


def _ee_only_length_error(sc: Scenario) -> np.ndarray:
    r = sc.rigid
    n = sc.plant.n
    y = sc.y0.copy()
    dt = sc.trajectory.dt
    out = np.empty_like(r.q_rg)
    for k in range(r.q_rg.shape[0]):
        y[:n] = r.q_rg[k]
        y[n:2 * n] = r.qd_rg[k]
        out[k] = cable_geometry_batch(sc.robot, y[None, 2 * n:2 * n + sc.plant.dof])[0][0] - r.lengths[k]
        if k + 1 < r.q_rg.shape[0]:
            y = prescribed_advance(sc.plant, y, r.qdd_rg[k], dt)
    return out


def reference_trajectory(sc: Scenario, model: str, iteration: IterationSettings | None = None) -> Reference:
    """q_ref of a reference model along the scenario's motion (Eq. 10-14).

    Args:
        sc: the scenario (nominal robot model, desired motion, gains).
        model: a :class:`~cdpr_model.control.feedforward.ReferenceModel` name.
        iteration: settings of ``elasto_dynamic_iterated``.

    Returns:
        The reference.

    Raises:
        ValueError: unknown model name.
    """
    parse_choice(ReferenceModel, model, 'reference model')
    r = sc.rigid
    chi = sc.robot.actuator.chi
    blend = _blend(sc)[:, None]
    if model == 'rigid':
        return Reference(model, r.q_rg.copy())                                        # Eq. (11)
    dl_es = elasto_static_elongation(r.lengths, r.tensions, sc.robot.axial_rigidity, sc.plant.law)
    q_es = r.q_rg - blend * dl_es / chi                                               # Eq. (12)
    if model == 'elasto_static':
        return Reference(model, q_es)
    if model == 'elasto_static_consistent':
        t = sc.trajectory.time
        setpoints = consistent_setpoints(sc.robot, t, q_es, r.zeta_rg, sc.settings.model_friction_scale)
        return Reference(model, q_es, setpoints=setpoints)
    if model == 'elasto_static_weight':
        t_static = static_tensions(sc.robot, sc.trajectory, sc.settings.tension_method)
        dl_w = elasto_static_elongation(r.lengths, t_static, sc.robot.axial_rigidity, sc.plant.law)
        return Reference(model, r.q_rg - blend * dl_w / chi)                          # Eq. (12)
    if model == 'elasto_dynamic_ee':
        return Reference(model, r.q_rg - blend * _ee_only_length_error(sc) / chi)     # Eq. (14)
    # Fig. 2 reading: the reference model is the closed loop itself, fed with the elasto-statically
    # compensated reference; what it still leaves in cable space (dynamic elongation, oscillation,
    # actuator lag) is subtracted too.
    dl, err = _closed_loop_length_error(sc, q_es)
    q_ref = q_es - blend * dl / chi                                                   # Eq. (14)
    if model == 'elasto_dynamic':
        return Reference(model, q_ref)
    it = iteration or IterationSettings()
    return _iterate(sc, q_ref, blend, it, float(np.max(err[sc.tick_time >= 0.0])))


def _iterate(
    sc: Scenario, q_ref: np.ndarray, blend: np.ndarray, it: IterationSettings, first_residual: float
) -> Reference:
    chi = sc.robot.actuator.chi
    t = sc.trajectory.time
    fs = 1.0 / sc.trajectory.dt
    from scipy import signal  # here: 0.8 s to import, for this model alone

    b, a = signal.butter(2, it.cutoff_hz, fs=fs)
    history = [first_residual]
    best_q, best_res = q_ref, np.inf
    for _ in range(it.max_rounds):
        dl, err = _closed_loop_length_error(sc, q_ref)
        res = float(np.max(err[sc.tick_time >= 0.0]))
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
