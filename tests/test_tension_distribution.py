"""Tension distribution (Eq. 5): equilibrium, symmetry, QP vs closed form, infeasibility reported."""

import numpy as np
import pytest

from cdpr_model.mechanics.dynamics import gravity_wrench
from cdpr_model.mechanics.kinematics import cable_geometry
from cdpr_model.mechanics.robot import load_robot
from cdpr_model.mechanics.statics import rest_tensions
from cdpr_model.mechanics.tension_distribution import TensionDistribution


@pytest.mark.parametrize('name', ['creator', 'suspended4', 'spatial8'])
@pytest.mark.parametrize('method', ['auto', 'qp'])
def test_tensions_balance_the_wrench(name, method):
    robot = load_robot(name)
    if method == 'qp' and robot.n_cables == robot.dof:
        method = 'direct'
    x = robot.trajectory.start
    g = cable_geometry(robot, x)
    res = rest_tensions(robot, x, method)
    assert res.feasible
    assert np.linalg.norm(g.wrench_matrix @ res.tensions + gravity_wrench(robot)) < 1e-9
    assert np.all(res.tensions >= robot.tension_min - 1e-9)


def test_symmetric_robot_gives_equal_tensions():
    robot = load_robot('suspended4')
    res = rest_tensions(robot, np.array([0.0, 0.0, 1.2]))
    assert np.allclose(res.tensions, res.tensions[0], rtol=1e-12)


def _random_poses(n, seed=7):
    rng = np.random.default_rng(seed)
    return [
        np.r_[rng.uniform(-0.3, 0.3, 2), rng.uniform(0.7, 1.3), rng.uniform(-0.1, 0.1, 3)] for _ in range(n)
    ]


def test_qp_and_closed_form_agree_on_random_feasible_poses_of_8_cable_robot():
    robot = load_robot('spatial8')
    compared = 0
    for x in _random_poses(60):
        cf = rest_tensions(robot, x, 'closed_form')
        qp = rest_tensions(robot, x, 'qp')
        if not cf.feasible:
            continue
        assert qp.feasible
        tm = 0.5 * (robot.tension_min + robot.tension_max)
        interior = np.all(cf.tensions > robot.tension_min + 1e-6) and np.all(
            cf.tensions < robot.tension_max - 1e-6
        )
        if interior:   # same objective, no active bound: the same optimum
            assert np.allclose(cf.tensions, qp.tensions, atol=1e-6)
        else:          # the QP is optimal; the closed form is feasible but may be above its cost
            assert np.sum((qp.tensions - tm) ** 2) <= np.sum((cf.tensions - tm) ** 2) + 1e-6
        compared += 1
    assert compared >= 30


def test_both_methods_flag_an_infeasible_pose_and_do_not_clip():
    robot = load_robot('spatial8')
    x = np.array([0.0, 0.0, 1.0, 0.0, 0.0, 1.0])      # turned 1 rad about z: cables cannot hold it
    for method in ('closed_form', 'qp'):
        res = rest_tensions(robot, x, method)
        assert not res.feasible
        assert res.message
    direct = rest_tensions(load_robot('creator'), np.array([3.0, 0.0, 1.0]))
    assert not direct.feasible
    assert 'cable 1' in direct.message and direct.tensions[1] < 0   # the negative tension is kept


def test_singular_wrench_matrix_is_reported():
    w = np.array([[1.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 1.0, 1.0]])
    res = TensionDistribution(np.zeros(3), np.full(3, 10.0), 'direct').solve(w, np.array([0.0, 0.0, -1.0]))
    assert not res.feasible and 'singular' in res.message


def test_batch_equals_single_pose():
    robot = load_robot('spatial8')
    poses = _random_poses(20, seed=11)
    geoms = [cable_geometry(robot, x) for x in poses]
    w = np.array([g.wrench_matrix for g in geoms])
    wex = np.tile(gravity_wrench(robot), (len(poses), 1))
    batch = TensionDistribution(robot.tension_min, robot.tension_max, 'closed_form').solve_batch(w, wex)
    for k, x in enumerate(poses):
        single = rest_tensions(robot, x, 'closed_form')
        assert batch.feasible[k] == single.feasible
        if single.feasible:
            assert np.allclose(batch.tensions[k], single.tensions, atol=1e-9)


def test_bad_inputs_raise_clear_errors():
    with pytest.raises(ValueError, match='unknown tension distribution method'):
        TensionDistribution(np.zeros(3), np.ones(3), 'magic')
    with pytest.raises(ValueError, match='finite'):
        TensionDistribution(np.zeros(3), np.ones(3)).solve(np.eye(3), np.array([0.0, np.nan, 0.0]))
    with pytest.raises(ValueError, match='inconsistent sizes'):
        TensionDistribution(np.zeros(3), np.ones(3)).solve(np.eye(3), np.zeros(2))
