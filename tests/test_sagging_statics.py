"""A robot at rest with heavy catenary cables (cdpr_model.mechanics.sagging, cdpr-robot-info --law)."""

import json
import subprocess

import numpy as np
import pytest

from cdpr_model.mechanics.catenary import solve_cable
from cdpr_model.mechanics.robot import load_robot
from cdpr_model.simulation.plant import make_plant_model

# three steel ropes over a 15 m triangle, 12 m up, holding 20 kg: the sag is tens of centimetres
ROBOT = """name: heavy3
dof: 3
gravity: [0.0, 0.0, -9.81]
platform: {{mass: 20.0}}
cables:
  - exit_point: [8.66, 0.0, 12.0]
  - exit_point: [-4.33, 7.5, 12.0]
  - exit_point: [-4.33, -7.5, 12.0]
cable_defaults: {{axial_rigidity: 1200000.0, tension_min: 1.0, tension_max: 5000.0, linear_mass: {mass},
                 cable_model: {model}}}
winch: {{drum_radius: 0.1, pitch: 0.0}}
actuator: {{inertia: 0.05, dry_friction: 1.0, viscous_friction: 0.0, torque_max: 500.0}}
control: {{dt_feedback: 0.001, dt_feedforward: 0.001, delay_ticks: 1, substeps: 2,
          gains: {{kp: 1000.0, kd: 50.0, ki: 5000.0}}}}
"""
POSE = ['1.0', '0.5', '2.0']


def _info(tmp_path, mass, model, law='linear'):
    path = tmp_path / f'{model}_{mass}.yaml'
    path.write_text(ROBOT.format(mass=mass, model=model))
    done = subprocess.run(['cdpr-robot-info', str(path), '--pose', *POSE, '--law', law, '--json'],
                          capture_output=True, text=True, timeout=60)
    return path, done


@pytest.mark.parametrize('law', ['linear', 'eq13'])
def test_heavy_cables_hold_the_platform_in_static_equilibrium_at_the_pose(tmp_path, law):
    path, done = _info(tmp_path, 0.3, 'elastic_catenary', law)
    assert done.returncode == 0, done.stderr
    report = json.loads(done.stdout)
    robot = load_robot(str(path))
    t, l0 = np.array(report['tensions']['direct']), np.array(report['unstrained_lengths']['direct'])
    weight = robot.linear_mass * 9.81
    forces = [solve_cable(np.array(POSE, float), robot.exit_points[i], l0[i], robot.axial_rigidity[i],
                          weight[i], law) for i in range(3)]
    total = sum(f[1] for f in forces) + robot.mass * robot.gravity
    assert np.abs(total).max() <= 1e-9                                        # N
    assert [float(np.linalg.norm(f[1])) for f in forces] == pytest.approx(t, rel=1e-12)
    assert [float(np.linalg.norm(f[2])) for f in forces] == pytest.approx(report['tensions_exit']['direct'],
                                                                          rel=1e-12)
    # each rope's weight is carried by its two ends: the exit end pulls more, the rope sags
    assert np.all(np.array(report['tensions_exit']['direct']) > t)
    assert np.all(np.array(report['sag_m']['direct']) > 0.01)
    assert report['cable_model'] == ['elastic_catenary'] * 3
    # set to their chords the sagging ropes are too short and lift the platform by centimetres; with
    # the straight cables' stretch compensated (shorter still), by more; with the catenary's lengths
    # it stays at the pose
    drop = report['static_deflection_m']
    assert 0.01 < drop['rigid'][2] < drop['elasto_static'][2]
    assert np.abs(drop['elasto_static_catenary']).max() <= 1e-9
    # the ropes' sag softens the platform: its first mode is lower than on straight ropes at the pose
    _, straight = _info(tmp_path, 0.0, 'straight', law)
    assert report['natural_frequencies_hz'][0] < json.loads(straight.stdout)['natural_frequencies_hz'][0]


def test_the_tension_bound_holds_at_the_end_that_carries_more(tmp_path):
    """The heavy ropes' exit ends carry 108-146 N where the platform ends carry 79-117 N."""
    path = tmp_path / 'tight.yaml'
    path.write_text(ROBOT.format(mass=0.3, model='elastic_catenary').replace('tension_max: 5000.0',
                                                                             'tension_max: 140.0'))
    done = subprocess.run(['cdpr-robot-info', str(path), '--pose', *POSE, '--law', 'linear', '--json'],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 2 and 'outside the static workspace' in done.stderr
    relaxed = path.read_text().replace('tension_max: 140.0', 'tension_max: 150.0')
    path.write_text(relaxed)
    done = subprocess.run(['cdpr-robot-info', str(path), '--pose', *POSE, '--law', 'linear', '--json'],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert max(json.loads(done.stdout)['tensions_exit']['direct']) <= 150.0


@pytest.mark.parametrize('law', ['linear', 'eq13'])
def test_weightless_catenary_cables_are_the_straight_ones(tmp_path, law):
    _, straight = _info(tmp_path, 0.0, 'straight', law)
    _, light = _info(tmp_path, '1.0e-12', 'elastic_catenary', law)          # YAML 1.1 needs the dot
    a, b = json.loads(straight.stdout), json.loads(light.stdout)
    for key in ('tensions', 'tensions_exit', 'unstrained_lengths'):
        assert b[key]['direct'] == pytest.approx(a[key]['direct'], rel=1e-9), key
    assert b['sag_m']['direct'] == pytest.approx([0.0] * 3, abs=1e-9)
    assert b['natural_frequencies_hz'] == pytest.approx(a['natural_frequencies_hz'], rel=1e-9)
    for key in ('rigid', 'elasto_static'):
        got, want = b['static_deflection_m'][key], a['static_deflection_m'][key]
        assert got == pytest.approx(want, rel=1e-6, abs=1e-12)


def test_a_damped_catenary_or_one_under_sideways_gravity_is_refused_by_the_plant(tmp_path):
    path = tmp_path / 'damped.yaml'
    heavy = ROBOT.format(mass=0.3, model='elastic_catenary')
    path.write_text(heavy.replace('linear_mass: 0.3,', 'linear_mass: 0.3, damping: 5.0,'))
    with pytest.raises(ValueError, match='damped elastic catenaries'):
        make_plant_model(load_robot(str(path)))
    path.write_text(heavy.replace('[0.0, 0.0, -9.81]', '[0.0, 1.0, -9.81]'))
    with pytest.raises(ValueError, match='hangs along -z'):
        make_plant_model(load_robot(str(path)))


def _spatial8(tmp_path, mass):
    from importlib.resources import files
    text = (files('cdpr_model') / 'robots' / 'spatial8.yaml').read_text()
    keys = f'cable_defaults:\n  cable_model: elastic_catenary\n  linear_mass: {mass}\n'
    path = tmp_path / f'spatial8_{mass}.yaml'
    path.write_text(text.replace('cable_defaults:\n', keys, 1))
    return path


def test_a_rigid_body_on_sagging_cables_balances_forces_and_moments_and_has_its_modes(tmp_path):
    # spatial8 with 0.5 kg/m cables (2 m cube; 8 cables pulling on a 5 kg body at its anchors)
    pose = ['0.1', '-0.05', '1.0', '0.05', '-0.03', '0.02']
    heavy = _spatial8(tmp_path, '0.5')
    done = subprocess.run(['cdpr-robot-info', str(heavy), '--pose', *pose, '--json'], capture_output=True,
                          text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    report = json.loads(done.stdout)
    assert np.abs(report['static_deflection_m']['elasto_static_catenary']).max() <= 1e-9     # m, rad
    assert np.abs(report['static_deflection_m']['rigid']).max() > 1e-4
    assert np.array(report['sag_m']['closed_form']).max() > 1e-3
    assert len(report['natural_frequencies_hz']) == 6 and min(report['natural_frequencies_hz']) > 0.0
    # weightless, the same body's six modes are the straight cables'
    weightless = str(_spatial8(tmp_path, '1.0e-12'))
    light = subprocess.run(['cdpr-robot-info', weightless, '--pose', *pose, '--json'], capture_output=True,
                           text=True, timeout=60)
    straight = subprocess.run(['cdpr-robot-info', 'spatial8', '--pose', *pose, '--json'], capture_output=True,
                              text=True, timeout=60)
    a, b = json.loads(straight.stdout), json.loads(light.stdout)
    assert b['natural_frequencies_hz'] == pytest.approx(a['natural_frequencies_hz'], rel=1e-6)
    assert b['tensions']['closed_form'] == pytest.approx(a['tensions']['closed_form'], rel=1e-9)
