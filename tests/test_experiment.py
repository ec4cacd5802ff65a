"""The paper's numerical study: orderings the paper claims, redundant robots, JSON, CLI."""

import json
import math
import subprocess

import numpy as np
import pytest
from conftest import experiment_json

from cdpr_model.mechanics.robot import load_robot
from cdpr_model.reference.scenario import SimSettings, build_scenario
from cdpr_model.study.experiment import first_natural_frequency, run_experiment

MODELS = ['rigid', 'elasto_static', 'elasto_dynamic', 'elasto_dynamic_iterated']


@pytest.fixture(scope='module', params=['literal', 'near_dry'])
def creator_runs(request):
    sc, runs = run_experiment(load_robot('creator'), MODELS, SimSettings(friction=request.param))
    return request.param, sc, {r.model: r.metrics for r in runs}


def test_creator_reproduces_the_papers_ordering(creator_runs):
    friction, sc, m = creator_runs
    assert first_natural_frequency(sc) == pytest.approx(3.67, rel=0.02)
    assert 10.0 < m['rigid']['error_at_tf_mm'] < 16.0             # paper: 13.14 mm
    assert m['rigid']['error_at_tf_mm'] > m['elasto_static']['error_at_tf_mm']
    assert m['elasto_dynamic']['error_at_tf_mm'] < m['elasto_static']['error_at_tf_mm']
    if friction == 'literal':
        assert m['elasto_dynamic_iterated']['max_error_mm'] <= 0.01 * m['rigid']['max_error_mm']


def test_elasto_static_weight_differs_from_elasto_static_while_accelerating_and_equals_it_at_rest():
    from cdpr_model.reference.models import reference_trajectory
    sc = build_scenario(load_robot('creator'), SimSettings())
    dynamic = reference_trajectory(sc, 'elasto_static').q_ref
    weight = reference_trajectory(sc, 'elasto_static_weight').q_ref
    acc = np.linalg.norm(sc.trajectory.acceleration, axis=1)
    assert np.array_equal(dynamic[acc == 0.0], weight[acc == 0.0]) and np.sum(acc == 0.0) > 1000
    # accelerating upwards the cables carry more than the weight: the dynamic reading stretches more
    assert np.max(np.abs(dynamic - weight)[acc > 0.5 * acc.max()]) > 1e-3          # rad


@pytest.mark.parametrize('friction', ['literal', 'near_dry'])
def test_the_consistent_set_point_beats_elasto_static_by_ten_percent_with_model_equal_to_plant(friction):
    models = ['elasto_static', 'elasto_static_consistent']
    settings = SimSettings(friction=friction, model_friction=friction)
    _, runs = run_experiment(load_robot('creator'), models, settings)
    static, consistent = (r.metrics for r in runs)
    for key in ('max_error_mm', 'p2p_first_mm', 'p2p_dz_first_mm'):
        assert consistent[key] <= 0.9 * static[key], (key, consistent[key], static[key])


def test_the_controllers_friction_model_is_set_from_the_cli(tmp_path):
    printed = experiment_json('--models', 'rigid', '--friction', 'near_dry', '--model-friction', 'near_dry',
                              '--out', str(tmp_path), '--no-plots')
    settings = printed['settings']
    assert settings['friction'] == 'near_dry' and settings['model_friction'] == 'near_dry'


@pytest.mark.parametrize('name, models', [('suspended4', ['rigid', 'elasto_static']),
                                          ('spatial8', ['elasto_static', 'elasto_dynamic'])])
def test_redundant_robots_keep_tensions_above_the_minimum(name, models):
    robot = load_robot(name)
    sc, runs = run_experiment(robot, models)
    for r in runs:
        assert r.metrics['min_tension_rg_n'] >= np.min(robot.tension_min) - 1e-9
        assert (
            r.metrics['min_tension_n'] >= np.min(robot.tension_min) * 0.9
        )  # plant tensions stay near the plan
        assert r.metrics['slack_ticks'] == 0
        assert r.metrics['error_at_tf_mm'] < 20.0
    if name == 'suspended4':
        assert runs[1].metrics['error_at_tf_mm'] < runs[0].metrics['error_at_tf_mm']


def test_experiment_cli_writes_finite_json(tmp_path):
    out = tmp_path / 'exp'
    printed = experiment_json('--robot', 'creator', '--models', 'rigid,elasto_static', '--out', str(out))
    saved = json.loads((out / 'results.json').read_text())
    assert printed == saved
    assert saved['robot'] == 'creator' and math.isfinite(saved['f1_hz'])
    for name in ('rigid', 'elasto_static'):
        for key in ('error_at_tf_mm', 'max_error_mm', 'p2p_first_mm', 'p2p_fifth_mm', 'p2p_dz_first_mm',
                    'decrement', 'min_tension_n', 'max_torque_nm'):
            assert isinstance(saved['models'][name][key], float) and math.isfinite(
                saved['models'][name][key]
            ), key
    assert 'paper' in saved


def test_experiment_cli_rejects_unknown_model_and_robot():
    proc = subprocess.run(
        ['cdpr-experiment', '--models', 'rigid,magic', '--no-plots'], capture_output=True, text=True
    )
    assert proc.returncode == 2 and 'magic' in proc.stderr and 'elasto_static' in proc.stderr
    proc = subprocess.run(
        ['cdpr-experiment', '--robot', 'nope', '--no-plots'], capture_output=True, text=True
    )
    assert proc.returncode == 2 and 'unknown robot' in proc.stderr


def test_robot_info_cli_json_and_bad_pose():
    proc = subprocess.run(['cdpr-robot-info', 'spatial8', '--pose', '0.1', '0', '1', '0', '0', '0', '--json'],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    report = json.loads(proc.stdout)
    assert set(report) >= {
        'lengths',
        'wrench_matrix',
        'tensions',
        'feasible',
        'natural_frequencies_hz',
        'static_deflection_m',
    }
    assert set(report['tensions']) == {'closed_form', 'qp'} and all(report['feasible'].values())
    assert report['natural_frequencies_hz'] == sorted(report['natural_frequencies_hz'])
    assert set(report['static_deflection_m']) == {'rigid', 'elasto_static'}
    assert np.allclose(report['static_deflection_m']['elasto_static'], 0.0, atol=1e-9)
    proc = subprocess.run(
        ['cdpr-robot-info', 'creator', '--pose', '3', '0', '1'], capture_output=True, text=True
    )
    assert (
        proc.returncode == 2
        and 'outside the static workspace' in proc.stderr
        and 'Traceback' not in proc.stderr
    )
    proc = subprocess.run(['cdpr-robot-info', 'creator', '--pose', '0', '0'], capture_output=True, text=True)
    assert proc.returncode == 2 and 'needs 3 numbers' in proc.stderr


def test_monte_carlo_reports_median_and_90_percent_range():
    from cdpr_model.reference.scenario import build_scenario
    from cdpr_model.study.experiment import monte_carlo
    sc = build_scenario(load_robot('creator'))
    out = monte_carlo(sc, ['rigid', 'elasto_static'], percent=10.0, samples=3, seed=1, workers=2)
    assert monte_carlo(sc, ['rigid', 'elasto_static'], percent=10.0, samples=3, seed=1, workers=1) == out
    for model in ('rigid', 'elasto_static'):
        e = out[model]['error_at_tf_mm']
        assert e['p05'] <= e['median'] <= e['p95'] and all(math.isfinite(v) for v in e.values())
    # the controller's model is nominal, the plants differ: the spread is real
    assert out['rigid']['error_at_tf_mm']['p95'] > out['rigid']['error_at_tf_mm']['p05']
    assert out['elasto_static']['error_at_tf_mm']['median'] < out['rigid']['error_at_tf_mm']['median']


def test_experiment_cli_writes_the_figures_and_takes_a_trajectory_file(tmp_path):
    motion = tmp_path / 'motion.yaml'
    motion.write_text('start: [0.299, -0.047, 0.623]\nsettle: 0.5\nsegments:\n'
                      '  - {goal: [0.299, -0.047, 0.923], duration: 1.0, pause: 0.2}\n'
                      '  - {goal: [0.399, -0.047, 1.023], duration: 1.0, pause: 1.0}\n')
    out = tmp_path / 'exp'
    proc = subprocess.run(
        ['cdpr-experiment', '--models', 'rigid', '--trajectory', str(motion), '--out', str(out)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    for name in ('tracking_error.png', 'torques.png', 'peak_to_peak.png', 'error_split.png'):
        assert (out / name).stat().st_size > 10_000
    assert 'rigid' in proc.stdout and 'paper' in proc.stdout


def _creator_without_motion(tmp_path):
    from importlib import resources

    import yaml
    data = yaml.safe_load((resources.files('cdpr_model') / 'robots' / 'creator.yaml').read_text())
    del data['trajectory']
    path = tmp_path / 'creator_no_motion.yaml'
    path.write_text(yaml.safe_dump(data))
    return path


def test_a_robot_file_without_a_motion_describes_the_robot_and_the_experiment_asks_for_one(tmp_path):
    path = _creator_without_motion(tmp_path)
    pose = ['--pose', '0.3', '0', '0.9', '--json']
    with_motion = subprocess.run(
        ['cdpr-robot-info', 'creator', *pose], capture_output=True, text=True, timeout=120
    )
    without = subprocess.run(
        ['cdpr-robot-info', str(path), *pose], capture_output=True, text=True, timeout=120
    )
    assert without.returncode == 0, without.stderr
    assert json.loads(without.stdout) == json.loads(with_motion.stdout)
    proc = subprocess.run(
        ['cdpr-experiment', '--robot', str(path), '--models', 'rigid', '--no-plots', '--out', str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert (
        proc.returncode == 2 and 'has no trajectory section' in proc.stderr and '--trajectory' in proc.stderr
    )
    motion = tmp_path / 'short.yaml'
    motion.write_text(
        'start: [0.299, -0.047, 0.623]\nsettle: 0.2\nsegments:\n  - '
        '{goal: [0.299, -0.047, 0.7], duration: 0.5}\n'
    )
    proc = subprocess.run(
        [
            'cdpr-experiment',
            '--robot',
            str(path),
            '--models',
            'rigid',
            '--no-plots',
            '--out',
            str(tmp_path),
            '--trajectory',
            str(motion),
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr


@pytest.mark.parametrize('samples, period, expected', [
    (1, None, 'trajectory has 1 samples: at least 3 are needed'),
    (2, None, 'trajectory has 2 samples: at least 3 are needed'),
    (50, 0.002, "sample_period 0.002 s must equal the robot's control.dt_feedforward, 0.001 s"),
])
def test_short_or_mis_sampled_trajectories_get_a_message_naming_the_rule(samples, period, expected):
    from cdpr_model.mechanics.trajectory import SampledTrajectory, point_to_point
    robot = load_robot('creator')
    dt = period or robot.control.dt_feedforward
    full = point_to_point(robot.trajectory.start, robot.trajectory.goal, 0.05, 0.0, dt, 0.0)
    traj = SampledTrajectory(
        full.time[:samples],
        full.pose[:samples],
        full.twist[:samples],
        full.acceleration[:samples],
        full.dt,
        full.motion_end,
    )
    with pytest.raises(ValueError, match=expected.replace('(', r'\(').replace(')', r'\)')):
        build_scenario(robot, SimSettings(), traj)


def test_the_two_parts_of_the_error_add_up_to_it_within_the_linearisation_bound():
    from cdpr_model.mechanics.kinematics import cable_geometry_batch
    from cdpr_model.study.error_split import split_error
    robot = load_robot('creator')
    chi = robot.actuator.chi
    # A known case: the platform 5.4 mm off x_d, every cable stretched exactly as the reference expected:
    # all of the error is the actuators', and the linear split misses only the second-order remainder.
    desired = np.array([[0.299, -0.047, 1.0]])
    dx = np.array([[3e-3, -2e-3, 4e-3]])
    l_d, _ = cable_geometry_batch(robot, desired)
    l_x, _ = cable_geometry_batch(robot, desired + dx)
    dl_ref = np.full((1, 3), 2e-3)                                     # m, anticipated elongations
    q_rg, q_ref = l_d / chi, (l_d - dl_ref) / chi
    q = (l_x - dl_ref) / chi
    split = split_error(robot, desired + dx, desired, q, q_ref, q_rg, l_x - chi * q)
    assert np.allclose(split.cable, 0.0, rtol=0.0, atol=1e-15)
    miss = np.linalg.norm(split.tracking - dx)
    assert 0.0 < miss <= split.bound[0] < 1e-2 * np.linalg.norm(dx)    # m: second order, and bounded
    # A run: the rigid reference leaves 12 mm, nearly all of it the cables'; the bound holds every tick
    sc, runs = run_experiment(robot, ['rigid'], SimSettings())
    run = runs[0]
    n = robot.n_cables
    poses = run.log.poses(sc.plant)
    q = run.log.states[:, :n]
    lengths, _ = cable_geometry_batch(robot, poses)
    q_rg = sc.rigid.q_rg[:: sc.ratio]
    split = split_error(robot, poses, sc.trajectory.pose[:: sc.ratio], q, q_rg, q_rg, lengths - chi * q)
    assert np.all(np.linalg.norm(split.residual, axis=1) <= split.bound)
    m = run.metrics
    assert m['split_residual_max_mm'] < 0.01 * m['max_error_mm']
    assert m['cable_part_max_mm'] > 0.95 * m['max_error_mm']
    assert m['tracking_part_max_mm'] < 0.01 * m['max_error_mm']
