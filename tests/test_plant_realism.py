"""A plant that is not the model: another robot file, the drives' encoders and torque noise, cable damping."""

from pathlib import Path

import numpy as np
import pytest
import yaml

from cdpr_model.control.controller import PidState, initial_controller_state, pid_torque
from cdpr_model.mechanics.kinematics import cable_lengths
from cdpr_model.mechanics.robot import RobotFileError, load_robot, robot_from_dict
from cdpr_model.reference.scenario import SimSettings, build_scenario
from cdpr_model.simulation.closed_loop import advance_prescribed, simulate_closed_loop
from cdpr_model.simulation.plant import make_plant_model, plant_advance, plant_derivative_numpy, rest_state
from cdpr_model.simulation.plant_kernels import _derivative
from cdpr_model.simulation.sensors import Sensors, SensorSettings, encoder_quantum, quantise
from cdpr_model.study.experiment import run_model

CREATOR = load_robot('creator')


def robot_file(tmp_path: Path, name: str, change) -> Path:
    """CREATOR's file with ``change(data)`` applied, written to ``tmp_path/name.yaml``."""
    data = yaml.safe_load(Path(CREATOR.source).read_text())
    change(data)
    path = tmp_path / f'{name}.yaml'
    path.write_text(yaml.safe_dump(data))
    return path


def perturbed(data: dict) -> None:
    """The identification issue's CREATOR: E*S -20 %, inertia +15 %, dry friction +40 %, mass +5 %."""
    data['cable_defaults']['axial_rigidity'] *= 0.8
    data['actuator']['inertia'] *= 1.15
    data['actuator']['dry_friction'] *= 1.4
    data['actuator']['viscous_friction'] = 0.003
    data['platform']['mass'] *= 1.05


def short_scenario(plant_robot=None, **settings):
    return build_scenario(CREATOR, SimSettings(**settings), plant_robot=plant_robot)


# --- the drives' measurement -------------------------------------------------------------------------

def test_the_encoder_rounds_each_angle_to_the_nearest_count():
    quantum = encoder_quantum(4096)
    assert quantum == pytest.approx(2 * np.pi / 4096)
    q = np.random.default_rng(1).uniform(-300.0, 300.0, 10_000)
    measured = quantise(q, quantum)
    counts = measured / quantum
    assert np.allclose(counts, np.round(counts), atol=1e-6)            # whole counts
    assert np.max(np.abs(measured - q)) <= 0.5 * quantum * (1 + 1e-9)  # the nearest one
    assert quantise(q, 0.0) is q                                       # 0 counts: exact


def test_torque_noise_is_white_seeded_and_the_same_for_a_tick_published_again():
    applied = np.array([-1.0, -2.0, -3.0])
    noisy = SensorSettings(torque_noise=0.01, seed=7)
    a, b = Sensors(noisy, 3), Sensors(noisy, 3)
    draws = np.array([a.torque(applied, k) - applied for k in range(20_000)])
    assert np.std(draws) == pytest.approx(0.01, rel=0.03)
    assert abs(np.mean(draws)) < 3 * 0.01 / np.sqrt(draws.size)
    assert abs(np.corrcoef(draws[:-1, 0], draws[1:, 0])[0, 1]) < 0.03   # white: no correlation tick to tick
    # tick 0 published three times before time starts, then ticks 1, 2: the same noise as a, tick by tick
    again = [b.torque(applied, 0), b.torque(applied, 0), b.torque(applied, 0), b.torque(applied, 1)]
    assert np.array_equal(again[0], again[2]) and np.array_equal(again[0] - applied, draws[0])
    assert np.array_equal(again[3] - applied, draws[1])
    with pytest.raises(ValueError, match='tick order'):
        b.torque(applied, 0)
    exact = Sensors(SensorSettings(), 3)
    assert exact.torque(applied, 5) is applied


@pytest.mark.parametrize('bad', [{'encoder_counts': -1}, {'torque_noise': -0.1},
                                 {'torque_noise': float('nan')}])
def test_a_bad_measurement_model_is_refused(bad):
    with pytest.raises(ValueError, match=next(iter(bad))):
        SensorSettings(**bad)
    with pytest.raises(ValueError, match=next(iter(bad))):
        SimSettings(**bad)


def test_the_offline_loop_reads_the_encoders_as_a_loop_of_the_plant_and_pid_steps_does():
    """The compiled loop with encoder and torque noise = the plant's step, the measurement, the PID."""
    sc = short_scenario(encoder_counts=1024, torque_noise=0.02, noise_seed=3)
    inputs = sc.loop_inputs(sc.rigid.q_rg)
    ticks = 400
    fields = ('time', 'q_ref', 'qd_ref', 'qdd_rg', 'zeta_rg', 'zeta_f')
    inputs = type(inputs)(*(getattr(inputs, f)[:ticks] for f in fields))
    sensors = Sensors(sc.settings.sensors, sc.plant.n)
    measured0 = sensors.torque(sc.zeta0, 0)
    log = simulate_closed_loop(sc.plant, sc.gains, inputs, sc.y0, sc.zeta0, 1, sensors.quantum, measured0)
    n = sc.plant.n
    state = PidState(initial_controller_state(measured0, inputs.zeta_rg[0], inputs.zeta_f[0], sc.gains))
    y, held = sc.y0.copy(), sc.zeta0
    for k in range(ticks):
        assert np.array_equal(log.states[k], y), k
        zeta, _ = pid_torque(sc.gains, state, quantise(y[:n], sensors.quantum), y[n:2 * n], inputs.q_ref[k],
                             inputs.qd_ref[k], inputs.qdd_rg[k], inputs.zeta_rg[k], inputs.zeta_f[k])
        assert np.array_equal(log.torques[k], zeta), k
        y, held = plant_advance(sc.plant, y, held, sc.gains.dt), zeta       # j_beta = 1
    exact = simulate_closed_loop(sc.plant, sc.gains, inputs, sc.y0, sc.zeta0, 1)
    assert not np.array_equal(exact.torques, log.torques)                      # the encoder is felt


def test_the_encoder_and_torque_noise_change_a_run_and_leave_the_default_run_bit_for_bit():
    plain = run_model(short_scenario(), 'rigid')
    again = run_model(short_scenario(encoder_counts=0, torque_noise=0.0), 'rigid')
    assert np.array_equal(plain.log.states, again.log.states)
    coarse = run_model(short_scenario(encoder_counts=4096, torque_noise=0.01), 'rigid')
    assert not np.array_equal(plain.log.states, coarse.log.states)
    # half a count of 4096 on a 50 mm drum is 38 um of cable: the run moves by that order, not more
    assert abs(coarse.metrics['max_error_mm'] - plain.metrics['max_error_mm']) < 0.5


# --- a plant robot that is not the controller's ----------------------------------------------------

def test_a_plant_robot_equal_to_the_robot_gives_the_same_run_bit_for_bit(tmp_path):
    same = load_robot(str(robot_file(tmp_path, 'same', lambda d: None)))
    plain = run_model(short_scenario(), 'elasto_static')
    mirrored = run_model(short_scenario(same), 'elasto_static')
    assert np.array_equal(plain.log.states, mirrored.log.states)
    assert plain.metrics == mirrored.metrics


def test_a_plant_robot_is_simulated_while_the_references_stay_the_nominal_robots(tmp_path):
    truth = load_robot(str(robot_file(tmp_path, 'true', perturbed)))
    sc = short_scenario(truth)
    nominal = short_scenario()
    assert sc.true_plant().mass == pytest.approx(1.05 * CREATOR.mass)
    assert sc.true_plant().es[0] == pytest.approx(0.8 * CREATOR.axial_rigidity[0])
    assert sc.plant.mass == CREATOR.mass and np.array_equal(sc.y0, nominal.y0)    # the model: untouched
    mismatch, plain = run_model(sc, 'elasto_static'), run_model(nominal, 'elasto_static')
    assert np.array_equal(mismatch.reference.q_ref, plain.reference.q_ref)      # the same feed-forward
    # the simulated start: the heavier, softer plant hangs lower at the nominal winch angles
    y0, _ = sc.true_rest()
    assert y0[2 * 3 + 2] < nominal.y0[2 * 3 + 2] - 1e-4
    assert np.array_equal(mismatch.log.states[0], y0)
    assert mismatch.metrics['max_error_mm'] > 10 * plain.metrics['max_error_mm']


def test_a_plant_robot_of_another_machine_is_refused_with_the_difference(tmp_path):
    def renamed(d):
        d['cables'][0]['joint'] = 'drum_a'
    def slower(d):
        d['control']['dt_feedback'] = 0.002
        d['control']['dt_feedforward'] = 0.002
    with pytest.raises(ValueError, match='joint names'):
        short_scenario(load_robot(str(robot_file(tmp_path, 'renamed', renamed))))
    with pytest.raises(ValueError, match='dt_feedback'):
        short_scenario(load_robot(str(robot_file(tmp_path, 'slower', slower))))


# --- cable damping ---------------------------------------------------------------------------------

def with_damping(robot, value):
    data = yaml.safe_load(Path(robot.source).read_text())
    data.setdefault('cable_defaults', {})['damping'] = value
    return robot_from_dict(data, robot.source)


@pytest.mark.parametrize('name', ['creator', 'spatial8'])
@pytest.mark.parametrize('law', ['eq13', 'linear'])
def test_the_damped_cables_compiled_derivative_equals_the_numpy_reference(name, law):
    robot = with_damping(load_robot(name), 40.0)
    model = make_plant_model(robot, law=law)
    x = robot.trajectory.start
    y = rest_state(robot, model, cable_lengths(robot, x) / model.chi, x)
    rng = np.random.default_rng(11)
    y = y + rng.normal(0, 1e-3, y.size)
    y[model.n:2 * model.n] = rng.normal(0, 0.5, model.n)              # the drums turn
    y[2 * model.n + model.dof:] = rng.normal(0, 0.05, model.dof)      # and the platform moves
    zeta = rng.normal(0, 0.2, model.n)
    out, n = np.empty(y.size), model.n
    _derivative(y, zeta, model.kernel, out, np.empty(n), np.empty((n, 3)), np.empty((n, 3)), np.empty(n),
                np.empty(n))
    assert np.allclose(out, plant_derivative_numpy(robot, model, y, zeta), rtol=1e-9, atol=1e-9)
    undamped = np.empty(y.size)
    plain = make_plant_model(load_robot(name), law=law)
    _derivative(y, zeta, plain.kernel, undamped, np.empty(n), np.empty((n, 3)), np.empty((n, 3)), np.empty(n),
                np.empty(n))
    assert not np.allclose(out, undamped)


def test_damping_reads_from_the_defaults_or_per_cable_and_must_not_be_negative():
    data = yaml.safe_load(Path(CREATOR.source).read_text())
    assert np.array_equal(CREATOR.damping, np.zeros(3))
    data['cable_defaults']['damping'] = 2.0
    data['cables'][1]['damping'] = 5.0
    assert robot_from_dict(data).damping.tolist() == [2.0, 5.0, 2.0]
    data['cables'][1]['damping'] = -1.0
    with pytest.raises(RobotFileError, match=r'cables\[1\].damping'):
        robot_from_dict(data)


def test_cable_damping_makes_the_platform_ring_down_faster():
    """Drums held, the platform let go 5 mm below its rest: the vertical swing decays with damping."""
    def swing(damping):
        robot = with_damping(CREATOR, damping)
        model = make_plant_model(robot)
        x = robot.trajectory.start
        q = cable_lengths(robot, x) / model.chi
        y = rest_state(robot, model, q, x)
        rest_z = y[2 * model.n + 2]
        y[2 * model.n + 2] -= 5e-3
        still = np.zeros((3000, model.n))                       # 3 s with the drums held at q
        states, _ = advance_prescribed(model, y, np.tile(q, (3000, 1)), still, still, 1e-3)
        z = states[:, 2 * model.n + 2] - rest_z
        return np.max(np.abs(z[:300])), np.max(np.abs(z[-300:]))
    first0, last0 = swing(0.0)
    first1, last1 = swing(20.0)
    assert first0 == pytest.approx(5e-3, rel=0.05) and first1 == pytest.approx(5e-3, rel=0.05)
    assert last0 > 0.9 * first0                                 # the elastic cables alone do not damp
    assert last1 < 0.05 * first1                                # 20 N s of damping rings the swing down
