"""The ros2_control joint interface: the stack drives a robot it knows only through joint_states and efforts.

The name matching, stamp checks and orders are tested offline in tests/test_joint_interface.py.
"""

import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest

from cdpr_bringup_scripts.processes import NodeGroup, ros_args
from cdpr_model.mechanics.robot import load_robot

pytestmark = pytest.mark.ros_process  # DDS entities in the test: a forked child (conftest)

HELPERS = Path(__file__).parent / 'helpers'
NS = '/foreign'


def _tracking_error(log, start, goal, settle, duration):
    """Largest distance (m) from the robot file's quintic over the motion and pause, at the best time shift.

    The robot's clock starts at the first command it receives, not at the controller's time origin (the
    first commands can be lost while discovery completes): the shift puts the desired and the measured
    half-way crossings together, then the best within +-50 ms of that.
    """
    t, p = log[:, 0], log[:, 1:]
    half = int(np.argmax(p[:, 2] >= 0.5 * (start[2] + goal[2])))
    best = (math.inf, 0.0)
    for shift in settle + 0.5 * duration - t[half] + np.arange(-0.05, 0.0501, 0.001):
        tau = np.clip((t + shift - settle) / duration, 0.0, 1.0)
        s = 10 * tau**3 - 15 * tau**4 + 6 * tau**5
        err = float(np.max(np.linalg.norm(start + np.outer(s, goal - start) - p, axis=1)[t + shift > settle]))
        best = min(best, (err, float(shift)))
    return best


def test_a_foreign_robot_on_ros2_control_topics_is_driven_through_the_motion(ros_context, tmp_path):
    robot = load_robot('creator')
    traj = robot.trajectory
    out = tmp_path / 'foreign.json'
    common = {'robot': 'creator', 'use_sim_time': False}
    with NodeGroup() as group:
        hardware = group.start_command(
            [sys.executable, str(HELPERS / 'foreign_robot.py'), robot.source, '--out', str(out),
             '--namespace', NS, '--duration', str(traj.settle + traj.duration + 1.5),
             '--state-order', 'winch_3', 'winch_1', 'winch_2',
             '--command-order', 'winch_2', 'winch_3', 'winch_1'],
            'foreign_robot')
        group.start('cdpr_controller', 'pid_controller', ros_args(NS, {
            **common, 'mode': 'free_run', 'interface': 'ros2_control',
            'joint_names': ['winch_2', 'winch_3', 'winch_1']}))
        group.start('cdpr_feedforward', 'feedforward', ros_args(NS, {
            **common, 'reference_model': 'elasto_static', 'model_friction': 'literal'}))
        group.start('cdpr_feedforward', 'trajectory_publisher', ros_args(NS, common))
        hardware.proc.wait(timeout=120)
        assert hardware.proc.returncode == 0, hardware.last_lines()
        assert group.dead() in (None, hardware), group.dead().last_lines()
    result = json.loads(out.read_text())
    end_error = float(np.linalg.norm(np.array(result['pose']) - traj.goal))
    worst, shift = _tracking_error(np.array(result['log']), traj.start, traj.goal, traj.settle, traj.duration)
    print(f'foreign robot: {result["commands"]} commands over {result["ticks"]} ticks, end error '
          f'{end_error * 1e3:.3f} mm, largest tracking error {worst * 1e3:.2f} mm '
          f'(time shift {shift * 1e3:.0f} ms), '
          f'lowest tension {result["min_tension"]:.2f} N')
    assert result['rejected'] == 0 and result['commands'] > 0.3 * len(result['log'])   # most ticks answered
    assert end_error < 3e-3 and worst < 10e-3                          # measured: 0.3-0.7 mm, 2.1-3.5 mm
    assert result['min_tension'] > 0.0                                  # every cable taut all along
