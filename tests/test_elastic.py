"""Elastic cables: frequencies, stiffness, elastic equilibrium."""

import dataclasses

import numpy as np
import pytest

from cdpr_model.mechanics.elastic import (
    cable_stiffness,
    cable_tensions,
    elastic_wrench,
    natural_frequencies,
    static_equilibrium,
    stiffness_matrix,
    unstrained_lengths_for,
)
from cdpr_model.mechanics.robot import Cable, load_robot
from cdpr_model.mechanics.statics import rest_tensions


def test_single_vertical_cable_frequencies():
    base = load_robot('creator')
    cable = Cable(np.array([0.0, 0.0, 3.0]), np.zeros(3), 2000.0, 0.0, 100.0)
    robot = dataclasses.replace(base, cables=(cable,))
    x = np.array([0.0, 0.0, 1.0])
    weight = robot.mass * 9.81
    l0 = unstrained_lengths_for(robot, x, np.array([weight]))
    k = cable_stiffness(np.array([2.0]), l0, np.array([2000.0]))[0]
    f = natural_frequencies(robot, x, l0).frequencies_hz
    # two pendulum modes sqrt(g / l) and the axial mode sqrt(k / m)
    assert f[0] == pytest.approx(np.sqrt(9.81 / 2.0) / (2 * np.pi), rel=1e-9)
    assert f[2] == pytest.approx(np.sqrt(k / robot.mass) / (2 * np.pi), rel=1e-9)


def test_point_mass_stiffness_equals_numerical_jacobian():
    robot = load_robot('creator')
    x = np.array([0.3, -0.05, 1.0])
    l0 = unstrained_lengths_for(robot, x, rest_tensions(robot, x).tensions) - 0.001
    k = stiffness_matrix(robot, x, l0)
    h = 1e-7
    num = np.column_stack(
        [
            -(elastic_wrench(robot, x + h * e, l0) - elastic_wrench(robot, x - h * e, l0)) / (2 * h)
            for e in np.eye(3)
        ]
    )
    assert np.allclose(k, num, rtol=1e-6, atol=1e-6)


@pytest.mark.parametrize('name', ['creator', 'suspended4', 'spatial8'])
@pytest.mark.parametrize('law', ['eq13', 'linear'])
def test_compensated_lengths_put_the_equilibrium_on_the_desired_pose(name, law):
    robot = load_robot(name)
    x = robot.trajectory.goal
    tau = rest_tensions(robot, x).tensions
    guess = x + np.r_[0.01, -0.01, -0.02, np.zeros(robot.dof - 3)]
    eq = static_equilibrium(robot, unstrained_lengths_for(robot, x, tau, law), guess, law)
    assert np.allclose(eq.pose, x, atol=1e-9)
    assert np.allclose(eq.tensions, tau, atol=1e-6)


def test_rigid_lengths_sag_under_gravity():
    robot = load_robot('creator')
    x = robot.trajectory.start
    eq = static_equilibrium(robot, np.linalg.norm(robot.exit_points - x, axis=1), x)
    assert eq.pose[2] < x[2] - 0.005        # several mm of static deflection
    assert not np.any(eq.slack)


def test_slack_cable_carries_nothing():
    assert cable_tensions(np.array([1.0, 1.0]), np.array([1.1, 0.9]), np.array([1e3, 1e3]))[0] == 0.0
    assert cable_tensions(np.array([1.0]), np.array([0.9]), np.array([1e3]), 'linear')[0] == pytest.approx(
        1e3 * 0.1 / 0.9
    )
