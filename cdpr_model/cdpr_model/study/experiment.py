"""The paper's numerical study (Sec. 5): each reference model through the closed loop on the elastic plant.

With the metrics of Sec. 5-6. Also a Monte Carlo over plant-parameter errors.
"""

from __future__ import annotations

import math
import multiprocessing
import os
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from cdpr_model.mechanics.elastic import natural_frequencies, unstrained_lengths_for
from cdpr_model.mechanics.kinematics import cable_geometry_batch
from cdpr_model.mechanics.robot import Robot
from cdpr_model.mechanics.sagging import sagging_cables, sagging_modes, sagging_rest
from cdpr_model.reference.models import IterationSettings, Reference, reference_trajectory
from cdpr_model.reference.scenario import Scenario, SimSettings, build_scenario
from cdpr_model.simulation.closed_loop import ClosedLoopLog, simulate_closed_loop
from cdpr_model.simulation.plant import PlantModel, make_plant_model
from cdpr_model.simulation.sensors import Sensors
from cdpr_model.study.error_split import SplitBasis, split_basis, split_error
from cdpr_model.study.metrics import error_at, residual_vibration

__all__ = [
    'PAPER',
    'ModelRun',
    'evaluate_run',
    'first_natural_frequency',
    'monte_carlo',
    'run_model',
    'run_experiment',
]

# The paper's figures for CREATOR (Sec. 5 numerical; Sec. 6.3 experimental), for side-by-side tables.
PAPER: dict[str, Any] = {
    'f1_hz': 3.67,
    'numerical': {'error_at_tf_mm': {'rigid': 13.14, 'elasto_static': 2.18, 'elasto_dynamic': 0.58},
                  'p2p_improvement_vs_rigid': {'first': 0.35, 'fifth': 0.26}},
    'experimental': {'error_at_tf_mm': {'rigid': 12.05, 'elasto_static': 3.45, 'elasto_dynamic': 2.01},
                     'p2p_first_mm': {'rigid': 2.64, 'elasto_static': 2.48, 'elasto_dynamic': 1.32},
                     'p2p_fifth_mm': {'rigid': 0.31, 'elasto_static': 0.82, 'elasto_dynamic': 0.21},
                     'decrement': {'rigid': 8.51, 'elasto_static': 2.94, 'elasto_dynamic': 6.28}},
}


@dataclass(frozen=True)
class ModelRun:
    """One reference model run through the closed loop."""

    model: str
    reference: Reference
    log: ClosedLoopLog
    metrics: dict[str, float]
    series: dict[str, np.ndarray] = field(default_factory=dict)


def first_natural_frequency(sc: Scenario) -> float:
    """f1 at the start pose with the rigid tension distribution (ref. [38] method), Hz."""
    x0 = sc.trajectory.pose[0]
    if sagging_cables(sc.robot).any():          # the catenaries' tangent stiffness at their rest
        rest = sagging_rest(sc.robot, x0, sc.settings.tension_method, sc.plant.law)
        return float(sagging_modes(sc.robot, x0, rest, sc.plant.law).frequencies_hz[0])
    l0 = unstrained_lengths_for(sc.robot, x0, sc.rigid.tensions[0], sc.plant.law)
    return float(natural_frequencies(sc.robot, x0, l0, sc.plant.law).frequencies_hz[0])


def _split_basis(sc: Scenario) -> SplitBasis:
    """The error split's basis along the desired motion at the feedback ticks (once per scenario)."""
    basis: SplitBasis = sc.memo.get('split_basis') or sc.memo.setdefault(
        'split_basis', split_basis(sc.robot, sc.trajectory.pose[:: sc.ratio]))
    return basis


def evaluate_run(
    sc: Scenario, plant: PlantModel, log: ClosedLoopLog, q_ref: np.ndarray | None = None
) -> tuple[dict[str, float], dict[str, np.ndarray]]:
    """Metrics of a closed-loop run against the desired motion (Sec. 5: dp = p - p_rg).

    Args:
        sc: the scenario.
        plant: the plant that was run.
        log: its log.
        q_ref: (K, n) the reference it tracked, per tick: adds the error's split into the actuators'
            tracking and the cables' part (:mod:`cdpr_model.study.error_split`).

    Returns:
        (metrics, time series): metrics in mm, N and N m as their names say; tensions and slack are
        counted along the motion (t >= 0), not during the settle time before it.
    """
    t = log.time
    poses = log.poses(plant)
    desired = sc.trajectory.pose[:: sc.ratio]
    dp = poses[:, :3] - desired[:, :3]
    norm = np.linalg.norm(dp, axis=1)
    t_f = sc.trajectory.motion_end
    after = t >= 0.0
    vib = residual_vibration(t, norm, t_f)
    vib_z = residual_vibration(t, dp[:, 2], t_f)
    tensions = log.tensions(plant)
    metrics = {
        'error_at_tf_mm': 1e3 * error_at(t, norm, t_f),
        'max_error_mm': 1e3 * float(np.max(norm[after])),
        'final_error_mm': 1e3 * float(norm[-1]),
        'p2p_first_mm': 1e3 * vib.first,
        'p2p_fifth_mm': 1e3 * vib.fifth,
        'p2p_dz_first_mm': 1e3 * vib_z.first,
        'p2p_dz_fifth_mm': 1e3 * vib_z.fifth,
        'decrement': vib.decrement,
        'min_tension_n': float(np.min(tensions[after])),
        'min_tension_rg_n': sc.rigid.min_tension,
        'max_torque_nm': float(np.max(np.abs(log.torques))),
        'saturations': float(log.saturations),
        'slack_ticks': float(np.sum(tensions[after] <= 0.0)),
    }
    series = {'time': t, 'dp': dp, 'dp_norm': norm, 'torque': log.torques, 'tensions': tensions}
    if q_ref is not None:
        n = plant.n
        q = log.states[:, :n]
        lengths, _ = cable_geometry_batch(sc.plant_robot, poses)      # the simulated cables' stretch
        q_rg = sc.rigid.q_rg[:: sc.ratio][: len(t)]
        dl = lengths - plant.chi * q
        split = split_error(sc.robot, poses, desired, q, q_ref[: len(t)], q_rg, dl, _split_basis(sc))
        tracking = np.linalg.norm(split.tracking[:, :3], axis=1)
        cable = np.linalg.norm(split.cable[:, :3], axis=1)
        metrics.update({
            'tracking_part_max_mm': 1e3 * float(np.max(tracking[after])),
            'cable_part_max_mm': 1e3 * float(np.max(cable[after])),
            'tracking_part_at_tf_mm': 1e3 * error_at(t, tracking, t_f),
            'cable_part_at_tf_mm': 1e3 * error_at(t, cable, t_f),
            'split_residual_max_mm': 1e3 * float(np.max(np.linalg.norm(split.residual[after, :3], axis=1))),
        })
        series.update(dp_tracking=split.tracking[:, :3], dp_cable=split.cable[:, :3])
    return metrics, series


def run_model(
    sc: Scenario,
    model: str,
    plant: PlantModel | None = None,
    iteration: IterationSettings | None = None,
    reference: Reference | None = None,
) -> ModelRun:
    """Compute a model's q_ref with the nominal model and run it on ``plant`` (default: nominal).

    Args:
        sc: the scenario.
        model: reference model name.
        plant: the plant to run on (Monte Carlo passes a perturbed one).
        iteration: settings of the iterated model.
        reference: a precomputed reference (skips computing it).

    Returns:
        The run with its metrics.
    """
    ref = reference or reference_trajectory(sc, model, iteration)
    plant = plant or sc.true_plant()
    if plant is sc.true_plant():
        y0, zeta0 = sc.true_rest()
    else:
        y0, zeta0 = (sc.y0, sc.zeta0) if plant is sc.plant else sc.rest_of(plant)
    inputs = sc.loop_inputs(ref.q_ref, ref.setpoints)
    sensors = Sensors(sc.settings.sensors, plant.n)        # the PID reads the plant's drives
    log = simulate_closed_loop(plant, sc.gains, inputs, y0, zeta0, sc.delay_ticks, sensors.quantum,
                               sensors.torque(zeta0, 0))
    metrics, series = evaluate_run(sc, plant, log, inputs.q_ref)
    for key, value in ref.info.items():
        if isinstance(value, (int, float)):
            metrics[f'iter_{key}'] = float(value)
    return ModelRun(model, ref, log, metrics, series)


def run_experiment(
    robot: Robot,
    models: Sequence[str],
    settings: SimSettings | None = None,
    trajectory: Any = None,
    progress: Callable[[str], None] | None = None,
) -> tuple[Scenario, list[ModelRun]]:
    """Run every model on the nominal plant.

    Args:
        robot: the robot.
        models: reference model names.
        settings: simulation settings.
        trajectory: desired motion (default: the robot file's).
        progress: called with each model name before it runs.

    Returns:
        (scenario, runs).
    """
    sc = build_scenario(robot, settings, trajectory)
    runs = []
    for name in models:
        if progress:
            progress(name)
        runs.append(run_model(sc, name))
    return sc, runs


_MC: tuple[Scenario, dict[str, Reference]] | None = None     # a Monte Carlo worker's scenario and references


def _mc_init(sc: Scenario, refs: dict[str, Reference]) -> None:
    global _MC
    _MC = (sc, refs)


def _mc_sample(factors: np.ndarray) -> dict[str, dict[str, float]]:
    """One perturbed plant (ES, mass, friction factors) under every reference: {model: metrics}."""
    assert _MC is not None
    sc, refs = _MC
    s = sc.settings
    robot = sc.robot.with_changes(axial_rigidity_scale=factors[0], mass_scale=factors[1],
                                  friction_scale=factors[2])
    plant = make_plant_model(robot, s.friction, s.law, s.substeps, s.near_dry_velocity)
    return {m: run_model(sc, m, plant=plant, reference=ref).metrics for m, ref in refs.items()}


def monte_carlo(sc: Scenario, models: Sequence[str], percent: float, samples: int, seed: int = 0,
                progress: Callable[[int], None] | None = None,
                workers: int = 0) -> dict[str, dict[str, dict[str, float]]]:
    """Robustness to model error: plant ES, mass and friction drawn uniformly in +-percent.

    The references are computed once with the nominal model (the controller does not know the
    error) and each is run on every perturbed plant. The samples are drawn in order from ``seed``
    and run on ``workers`` processes (0: one per CPU); the result does not depend on how many.

    Args:
        sc: the nominal scenario.
        models: reference model names.
        percent: half-width of the uniform perturbation, %.
        samples: number of perturbed plants.
        seed: random seed.
        progress: called with the sample index, as each sample is done.
        workers: processes (forked from this one; 1: in this process).

    Returns:
        {model: {metric: {'median', 'p05', 'p95'}}}.
    """
    rng = np.random.default_rng(seed)
    refs = {m: reference_trajectory(sc, m) for m in models}
    draws = [1.0 + rng.uniform(-percent, percent, 3) / 100.0 for _ in range(samples)]
    values: dict[str, dict[str, list[float]]] = {m: {} for m in models}
    workers = min(samples, workers or os.cpu_count() or 1)

    def take(k: int, metrics: dict[str, dict[str, float]]) -> None:
        if progress:
            progress(k)
        for m in models:
            for key, v in metrics[m].items():
                values[m].setdefault(key, []).append(v)

    if workers <= 1:
        _mc_init(sc, refs)
        for k, f in enumerate(draws):
            take(k, _mc_sample(f))
    else:
        # fork: the workers start with the compiled kernels and the references already in memory
        with ProcessPoolExecutor(workers, multiprocessing.get_context('fork'), _mc_init, (sc, refs)) as pool:
            for k, metrics in enumerate(pool.map(_mc_sample, draws)):
                take(k, metrics)
    out: dict[str, dict[str, dict[str, float]]] = {}
    for m, per in values.items():
        out[m] = {}
        for key, vals in per.items():
            arr = np.array(vals, dtype=float)
            arr = arr[np.isfinite(arr)]
            out[m][key] = (
                {
                    'median': float(np.median(arr)),
                    'p05': float(np.percentile(arr, 5)),
                    'p95': float(np.percentile(arr, 95)),
                }
                if arr.size
                else {'median': math.nan, 'p05': math.nan, 'p95': math.nan}
            )
    return out
