"""Kinematics and dynamics checked against numerical derivatives, not shapes."""

import numpy as np
import pytest

from cdpr_model.mechanics.dynamics import coriolis_matrix, mass_matrix
from cdpr_model.mechanics.kinematics import (
    angular_velocity_map,
    cable_geometry,
    cable_lengths,
    forward_kinematics,
    orientation_quaternion,
    rotation_matrix,
    rotation_vector_matrix,
)
from cdpr_model.mechanics.robot import load_robot


def test_rotation_is_orthonormal_and_xyz():
    o = np.array([0.3, -0.2, 0.5])
    r = rotation_matrix(o)
    assert np.allclose(r.T @ r, np.eye(3), atol=1e-14)
    rx = rotation_vector_matrix(np.array([o[0], 0, 0]))
    ry = rotation_vector_matrix(np.array([0, o[1], 0]))
    rz = rotation_vector_matrix(np.array([0, 0, o[2]]))
    assert np.allclose(r, rx @ ry @ rz, atol=1e-14)


def test_the_orientation_quaternion_rotates_as_the_rotation_matrix():
    rng = np.random.default_rng(7)
    for o in [np.zeros(3), np.array([np.pi, 0.0, 0.0]), *rng.uniform(-3.0, 3.0, (200, 3))]:
        x, y, z, w = orientation_quaternion(o)
        assert abs(x * x + y * y + z * z + w * w - 1.0) < 1e-14 and w >= 0.0
        r = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                      [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                      [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
        assert np.allclose(r, rotation_matrix(o), atol=1e-13), o


def test_angular_velocity_map_matches_rotation_derivative():
    o = np.array([0.3, -0.2, 0.5])
    od = np.array([0.7, -0.4, 1.1])
    h = 1e-6
    rdot = (rotation_matrix(o + h * od) - rotation_matrix(o - h * od)) / (2 * h)
    w_skew = rdot @ rotation_matrix(o).T
    omega = np.array([w_skew[2, 1], w_skew[0, 2], w_skew[1, 0]])
    assert np.allclose(omega, angular_velocity_map(o) @ od, atol=1e-8)


@pytest.mark.parametrize(
    'name, pose', [('creator', [0.3, -0.05, 1.0]), ('spatial8', [0.1, -0.1, 1.0, 0.05, -0.1, 0.2])]
)
def test_wrench_matrix_is_minus_length_gradient(name, pose):
    robot = load_robot(name)
    x = np.array(pose)
    g = cable_geometry(robot, x)
    h = 1e-7
    for j in range(robot.dof):
        dx = np.zeros(robot.dof)
        dx[j] = h
        if j < 3:
            dl = (cable_lengths(robot, x + dx) - cable_lengths(robot, x - dx)) / (2 * h)
        else:  # a small rotation about base axis j - 3
            r0 = rotation_matrix(x[3:])
            rp = rotation_vector_matrix(dx[3:]) @ r0
            rm = rotation_vector_matrix(-dx[3:]) @ r0
            dl = (cable_geometry(robot, x, rp).lengths - cable_geometry(robot, x, rm).lengths) / (2 * h)
        assert np.allclose(dl, -g.wrench_matrix[j], atol=1e-7)


def test_forward_kinematics_inverts_eq1():
    robot = load_robot('spatial8')
    x = np.array([0.12, -0.05, 1.05, 0.04, -0.03, 0.08])
    sol = forward_kinematics(robot, cable_lengths(robot, x), np.array([0, 0, 1.0, 0, 0, 0]))
    assert np.allclose(sol, x, atol=1e-9)


def test_mass_and_coriolis_conserve_kinetic_energy_rate():
    """With M t' + C t = w, dT/dt = t^T w for T = 1/2 t^T M t (numerical derivative of T)."""
    robot = load_robot('spatial8')
    rng = np.random.default_rng(3)
    x = np.array([0.0, 0.1, 1.0, 0.2, -0.1, 0.3])
    t = rng.normal(size=6)
    w = rng.normal(size=6)

    def energy_after(h):
        xd = np.concatenate([t[:3], np.linalg.solve(angular_velocity_map(x[3:]), t[3:])])
        td = np.linalg.solve(mass_matrix(robot, x), w - coriolis_matrix(robot, x, t) @ t)
        x2, t2 = x + h * xd, t + h * td
        return 0.5 * t2 @ mass_matrix(robot, x2) @ t2

    h = 1e-6
    dT = (energy_after(h) - energy_after(-h)) / (2 * h)
    assert dT == pytest.approx(t @ w, rel=1e-6)


def test_the_batch_geometry_of_a_rigid_body_equals_the_pose_by_pose_one():
    from cdpr_model.mechanics.kinematics import cable_geometry, cable_geometry_batch
    robot = load_robot('spatial8')
    rng = np.random.default_rng(3)
    poses = np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0]) + rng.normal(0.0, 0.2, (200, 6))
    lengths, w = cable_geometry_batch(robot, poses)
    one = [cable_geometry(robot, x) for x in poses]
    assert np.allclose(lengths, [g.lengths for g in one], rtol=0.0, atol=1e-12)
    assert np.allclose(w, [g.wrench_matrix for g in one], rtol=0.0, atol=1e-12)
