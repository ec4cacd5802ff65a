"""Identification in simulated time: a motion run on a perturbed CREATOR, fitted from its drives.

The full excitation (50 s) is fitted from a ROS bag in docs/identification.md; here a 2 s move, which
already determines every parameter, keeps the test short.
"""

from dataclasses import fields, replace

import numpy as np
import pytest

from cdpr_model.mechanics.robot import load_robot
from cdpr_model.mechanics.trajectory_file import load_trajectory_file
from cdpr_model.reference.scenario import SimSettings, build_scenario
from cdpr_model.study.excitation import design_excitation
from cdpr_model.study.experiment import run_model
from cdpr_model.study.identify import Recording, identify, nominal_values, recording_of_run, with_parameters

# within 2 %, the frictions within 5 % (the bounds); absolute for the viscous friction, nominal 0
BOUNDS = {'axial_rigidity': 0.02, 'inertia': 0.02, 'mass': 0.02, 'dry_friction': 0.05}


MOVE = ('start: [0.299, -0.047, 0.623]\nsettle: 0.5\n'
        'segments:\n  - {goal: [0.299, -0.047, 0.923], duration: 1.0, pause: 0.5}\n')


@pytest.fixture(scope='module')
def move(tmp_path_factory):
    path = tmp_path_factory.mktemp('motion') / 'move.yaml'
    path.write_text(MOVE)
    return load_trajectory_file(path, load_robot('creator').control.dt_feedforward)


def recorded_run(nominal, truth, traj, counts=4096, noise=0.01):
    """``traj`` through the loop on ``truth`` with the drives' measurement, as a Recording."""
    sc = build_scenario(nominal, SimSettings(encoder_counts=counts, torque_noise=noise, noise_seed=1), traj,
                        plant_robot=truth)
    return sc, recording_of_run(sc, run_model(sc, 'elasto_static_consistent'))


def test_a_perturbed_creator_is_identified_from_its_encoders_and_torques(move):
    nominal = load_robot('creator')
    v = nominal_values(nominal)
    truth = with_parameters(nominal, {
        'axial_rigidity': 0.8 * v['axial_rigidity'], 'inertia': 1.15 * v['inertia'],
        'dry_friction': 1.4 * v['dry_friction'], 'viscous_friction': 0.003, 'mass': 1.05 * v['mass'],
        'damping': 5.0})
    sc, recording = recorded_run(nominal, truth, move)
    fit = identify(nominal, recording, sc.gains)
    true = nominal_values(truth)
    for name, bound in BOUNDS.items():
        p = fit.parameters[name]
        assert p.determined and abs(p.value / true[name] - 1.0) < bound, (name, p, true[name])
    for name, p in fit.parameters.items():              # the encoder's bias corrected: the errors are noise
        assert abs(p.value - true[name]) <= 3.0 * p.stderr, (name, p, true[name])
    assert abs(fit.parameters['viscous_friction'].value - 0.003) < 0.05 * 0.003
    assert fit.parameters['damping'].determined and abs(fit.parameters['damping'].value - 5.0) < 1.0  # N s
    assert fit.delay_ticks == truth.control.delay_ticks
    # the identified robot carries the determined values, and the run on it matches the recording
    assert fit.robot.mass == fit.parameters['mass'].value
    assert fit.residual_q < recording.q_noise * 3 and fit.residual_torque < 0.01


def test_a_parameter_the_data_cannot_fix_is_named_and_left_at_its_nominal_value():
    """A motion that never leaves its start pose at rest says nothing of friction, inertia or damping."""
    nominal = load_robot('creator')
    traj = design_excitation(nominal)
    still = traj.sampled(nominal.control.dt_feedforward)
    sc = build_scenario(nominal, SimSettings(), still)
    n = nominal.n_cables
    ticks = 1500                                                  # the settle at rest: no motion yet
    full = sc.loop_inputs(sc.rigid.q_rg)
    inputs = replace(full, **{f.name: getattr(full, f.name)[:ticks] for f in fields(full)})
    q = np.tile(sc.y0[:n], (ticks, 1))
    recording = Recording(inputs, q, np.tile(sc.zeta0, (ticks, 1)), sc.zeta0, sc.trajectory.pose[0],
                          1e-4, 0.01)
    fit = identify(nominal, recording, sc.gains, delays=(1,))
    undetermined = {k for k, p in fit.parameters.items() if not p.determined}
    assert {'dry_friction', 'viscous_friction', 'damping'} <= undetermined, fit.parameters
    kept = nominal_values(fit.robot)
    for k in undetermined:
        assert kept[k] == fit.parameters[k].nominal, k
    assert fit.robot.actuator.dry_friction == nominal.actuator.dry_friction


@pytest.mark.parametrize('bad', ['q_noise', 'torque_noise'])
def test_a_recording_without_a_noise_level_is_refused(bad):
    nominal = load_robot('creator')
    sc = build_scenario(nominal)
    n = nominal.n_cables
    inputs = sc.loop_inputs(sc.rigid.q_rg)
    args = dict(q_noise=1e-4, torque_noise=0.01)
    args[bad] = 0.0
    with pytest.raises(ValueError, match=bad):
        Recording(inputs, np.zeros((len(inputs.time), n)), np.zeros((len(inputs.time), n)), sc.zeta0,
                  sc.trajectory.pose[0], **args)
