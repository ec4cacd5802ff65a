"""The identification's excitation motion: feasible, under 60 s, each part doing what it is there for."""

from itertools import pairwise

import numpy as np
import pytest

from cdpr_bringup_scripts.identify_cli import main
from cdpr_model.control.feedforward import rigid_feedforward
from cdpr_model.mechanics.robot import load_robot
from cdpr_model.mechanics.trajectory_file import load_trajectory_file
from cdpr_model.study.excitation import design_excitation, first_mode_hz


@pytest.mark.parametrize('name', ['creator', 'suspended4', 'spatial8'])
def test_the_excitation_is_feasible_under_a_minute_and_each_part_comes_back_to_the_start(name):
    robot = load_robot(name)
    motion = design_excitation(robot)
    assert motion.duration + motion.settle <= 60.0
    assert [p.name for p in motion.parts] == ['speed sweeps', 'holds', 'ringing moves']
    for part in motion.parts:
        assert np.array_equal(part.segments[-1].goal, motion.start), part.name
    traj = motion.sampled(robot.control.dt_feedforward)
    rigid = rigid_feedforward(robot, traj, 'auto')            # raises if a tension leaves its bounds
    assert rigid.min_tension >= float(np.min(robot.tension_min)) - 1e-9
    torque = rigid.zeta_rg + robot.actuator.inertia * rigid.qdd_rg + rigid.zeta_f
    assert np.max(np.abs(torque)) <= 0.8 * robot.actuator.torque_max
    # the sweeps turn every drum both ways at three distinct peak speeds
    t = traj.time
    sweeps = (t >= 0.0) & (t < motion.parts[0].duration)
    qd = rigid.qd_rg[sweeps]
    bounds = np.cumsum([0.0] + [s.duration + s.pause for s in motion.parts[0].segments])
    ts = t[sweeps]
    peaks = [np.max(np.abs(qd[(ts >= a) & (ts < b)]), axis=0) for a, b in pairwise(bounds)]
    assert np.all(np.max(qd, axis=0) > 0.0) and np.all(np.min(qd, axis=0) < 0.0)
    there = np.array(peaks[::2])                               # (3 speeds, n winches)
    assert np.all(there[1] > 1.5 * there[0]) and np.all(there[2] > 1.5 * there[1])
    # the ringing moves are shorter than the first mode's period (most of them: a tension bound may
    # slow one), and each is followed by time to ring down
    period = 1.0 / first_mode_hz(robot)
    moves = motion.parts[2].segments
    assert sum(s.duration < period for s in moves) >= 4 and all(s.pause >= 5 * period for s in moves)


def test_the_excitation_file_is_a_trajectory_file_with_a_reason_per_part(tmp_path):
    out = tmp_path / 'excitation.yaml'
    assert main(['excitation', 'creator', '--out', str(out)]) == 0
    text = out.read_text()
    assert text.count('\n  # ') == 3 and 'friction' in text and 'mass' in text and 'axial rigidity' in text
    robot = load_robot('creator')
    read = load_trajectory_file(out, robot.control.dt_feedforward)
    made = design_excitation(robot).sampled(robot.control.dt_feedforward)
    assert read.pose.shape == made.pose.shape
    assert np.max(np.abs(read.pose - made.pose)) < 1e-5          # 6 significant digits in the file
    assert main(['excitation', 'creator', '--out', str(out)]) == 2                      # never overwritten
    assert main(['excitation', 'creator', '--out', str(out), '--force']) == 0


def test_a_robot_that_cannot_be_excited_is_a_usage_error(tmp_path, capsys):
    assert main(['excitation', 'no_such_robot', '--out', str(tmp_path / 'x.yaml')]) == 2
    assert 'unknown robot' in capsys.readouterr().err
    assert not (tmp_path / 'x.yaml').exists()
