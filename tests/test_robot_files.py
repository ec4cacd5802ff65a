"""Robot files: shipped robots load, CREATOR's calibration holds, bad files name the bad key."""

import copy

import numpy as np
import pytest
import yaml

from cdpr_model.mechanics.actuation import actuator_inertia, pid_gains_from_motor, winding_ratio
from cdpr_model.mechanics.elastic import natural_frequencies, unstrained_lengths_for
from cdpr_model.mechanics.robot import RobotFileError, list_robots, load_robot, robot_from_dict
from cdpr_model.mechanics.statics import rest_tensions


def test_shipped_robots_are_listed_and_load():
    names = list_robots()
    assert {'creator', 'suspended4', 'spatial8'} <= set(names)
    for name in names:
        robot = load_robot(name)
        assert robot.n_cables >= robot.dof
        # every shipped robot holds its start pose with feasible tensions
        assert rest_tensions(robot, robot.trajectory.start).feasible, name


def test_creator_first_frequency_is_calibrated_to_3_67_hz():
    robot = load_robot('creator')
    x = robot.trajectory.start
    tau = rest_tensions(robot, x).tensions
    f = natural_frequencies(robot, x, unstrained_lengths_for(robot, x, tau)).frequencies_hz
    assert f[0] == pytest.approx(3.67, rel=1e-3)


def test_creator_gains_follow_eq17_from_table1():
    robot = load_robot('creator')
    raw = yaml.safe_load(open(robot.source))
    kp, kd, ki = pid_gains_from_motor(0.80, 0.48, 12.8, robot.actuator.inertia)
    assert kp == pytest.approx(raw['control']['gains']['kp'], rel=0.01)
    assert kd == pytest.approx(raw['control']['gains']['kd'], rel=0.01)
    assert ki == pytest.approx(raw['control']['gains']['ki'], rel=0.01)
    # Eq. (7) with Table 1 and the winding ratio of the 50 mm drum with 2 mm pitch
    assert actuator_inertia(42.5e-6, 6.5e-6, 8) == pytest.approx(0.0031, rel=0.02)
    # chi is the cable wound per drum radian: the length of one turn of the helix, measured as a
    # polyline of 100,000 segments, over 2 pi
    theta = np.linspace(0.0, 2 * np.pi, 100_001)
    helix = np.stack([0.05 * np.cos(theta), 0.05 * np.sin(theta), 0.002 * theta / (2 * np.pi)], axis=1)
    turn = np.sum(np.linalg.norm(np.diff(helix, axis=0), axis=1))
    assert winding_ratio(0.05, 0.002) == pytest.approx(turn / (2 * np.pi), rel=1e-8)


def _creator_dict():
    return yaml.safe_load(open(load_robot('creator').source))


@pytest.mark.parametrize('mutate, key', [
    (lambda d: d.pop('platform'), 'platform'),
    (lambda d: d['platform'].pop('mass'), 'platform.mass'),
    (lambda d: d['platform'].__setitem__('mass', -1.0), 'platform.mass'),
    (lambda d: d['platform'].__setitem__('mass', float('nan')), 'platform.mass'),
    (lambda d: d['cables'][1].__setitem__('exit_point', [0.0, 1.0]), 'cables[1].exit_point'),
    (lambda d: d['cables'][2].__setitem__('exit_point', [0.0, float('nan'), 1.0]), 'cables[2].exit_point'),
    (lambda d: d.__setitem__('dof', 4), 'dof'),
    (lambda d: d['control'].pop('gains') and d.pop('motor'), 'control.gains'),
    (lambda d: d['cable_defaults'].__setitem__('tension_max', 0.1), 'tension_max'),
    (lambda d: d['control'].__setitem__('delay_ticks', -1), 'control.delay_ticks'),
    (lambda d: d['control'].__setitem__('substeps', 0), 'control.substeps'),
    (lambda d: d['control'].__setitem__('substeps', 2.5), 'control.substeps'),
])
def test_bad_robot_file_names_the_key(mutate, key):
    data = copy.deepcopy(_creator_dict())
    mutate(data)
    with pytest.raises(RobotFileError, match=key.replace('[', r'\[').replace(']', r'\]')):
        robot_from_dict(data)


def test_unknown_robot_name_lists_the_shipped_ones():
    with pytest.raises(RobotFileError, match='creator'):
        load_robot('no_such_robot')


def test_bad_yaml_file(tmp_path):
    path = tmp_path / 'broken.yaml'
    path.write_text('name: [unclosed\n')
    with pytest.raises(RobotFileError, match='not valid YAML'):
        load_robot(path)
