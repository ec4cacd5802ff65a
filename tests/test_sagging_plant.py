"""Sagging cables through the plant, the feed-forward and the closed loop (elastic catenary, issue 35)."""

from importlib.resources import files

import numpy as np
import pytest

from cdpr_model.mechanics.dynamics import gravity_wrench
from cdpr_model.mechanics.robot import load_robot
from cdpr_model.mechanics.sagging import sagging_rest
from cdpr_model.reference.scenario import SimSettings, build_scenario
from cdpr_model.simulation.plant import (
    make_plant_model,
    plant_advance,
    plant_derivative_numpy,
    plant_outputs,
    rest_state,
)
from cdpr_model.simulation.plant_kernels import _derivative
from cdpr_model.study.experiment import first_natural_frequency, run_model

LAWS = ['eq13', 'linear']


def _creator_with(tmp_path, cable_model, linear_mass):
    """CREATOR's file with its cables' model and linear mass set (YAML 1.1: a float needs its dot)."""
    text = (files('cdpr_model') / 'robots' / 'creator.yaml').read_text()
    keys = f'cable_defaults:\n  cable_model: {cable_model}\n  linear_mass: {linear_mass}\n'
    text = text.replace('cable_defaults:\n', keys, 1)
    path = tmp_path / f'creator_{cable_model}_{linear_mass}.yaml'
    path.write_text(text)
    return load_robot(str(path))


def _large_at_rest(law):
    """large_suspended's plant model, start pose and the catenary statics' rest there."""
    robot = load_robot('large_suspended')
    x = robot.trajectory.start
    return robot, make_plant_model(robot, law=law), x, sagging_rest(robot, x, law=law)


@pytest.mark.parametrize('law', LAWS)
def test_the_compiled_catenary_derivative_equals_the_numpy_reference(law):
    robot, model, x, rest = _large_at_rest(law)
    y = rest_state(robot, model, rest.unstrained_lengths / model.chi, x)
    rng = np.random.default_rng(3)
    y = y + rng.normal(0, 1e-3, y.size)
    zeta = rng.normal(0, 5.0, model.n)
    n, out = model.n, np.empty(y.size)
    _derivative(y, zeta, model.kernel, out, np.empty(n), np.empty((n, 3)), np.empty((n, 3)), np.empty(n),
                np.empty(n))
    assert np.allclose(out, plant_derivative_numpy(robot, model, y, zeta), rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize('law', LAWS)
def test_the_plant_holds_the_catenary_rest_where_the_statics_put_it(law):
    # the statics' unstrained lengths and exit tensions: the platform stays at the pose, the drums still
    robot, model, x, rest = _large_at_rest(law)
    y = np.concatenate([rest.unstrained_lengths / model.chi, np.zeros(model.n), x, np.zeros(3)])
    out = plant_outputs(model, y)
    assert out.tensions == pytest.approx(rest.tensions, rel=1e-9)
    assert out.tensions_exit == pytest.approx(rest.tensions_exit, rel=1e-9)
    assert np.all(out.tensions_exit > out.tensions)                  # the rope's weight hangs on the drum
    hold = -model.chi * out.tensions_exit
    for _ in range(200):                                              # 0.2 s
        y = plant_advance(model, y, hold, robot.control.dt_feedback)
    assert np.abs(y[2 * model.n:2 * model.n + 3] - x).max() <= 1e-9   # m
    assert np.abs(y[model.n:2 * model.n]).max() <= 1e-9               # rad/s
    # and the rest state the runs start from (chords as the unstrained lengths) is an equilibrium too
    chords = rest_state(robot, model, np.linalg.norm(robot.exit_points - x, axis=1) / model.chi, x)
    hold = -model.chi * plant_outputs(model, chords).tensions_exit
    still = plant_derivative_numpy(robot, model, chords, hold)
    assert np.abs(still[2 * model.n:]).max() <= 1e-7 and gravity_wrench(robot)[2] < 0.0


@pytest.mark.parametrize('law', LAWS)
def test_weightless_catenaries_are_the_straight_cables_in_f1_tensions_and_a_closed_loop_run(tmp_path, law):
    settings = SimSettings(law=law)
    straight = build_scenario(load_robot('creator'), settings)
    runs = {}
    for mass in ('0.0', '1.0e-12'):
        sc = build_scenario(_creator_with(tmp_path, 'elastic_catenary', mass), settings)
        runs[mass] = (sc, run_model(sc, 'elasto_static'))
    base = run_model(straight, 'elasto_static')
    # weight 0: the straight cables' arithmetic, bit for bit
    sc0, run0 = runs['0.0']
    assert np.array_equal(run0.log.states, base.log.states)
    assert np.array_equal(run0.log.torques, base.log.torques)
    assert first_natural_frequency(sc0) == first_natural_frequency(straight)
    # weight 1e-12 kg/m: the catenary's, equal to 1e-9 (relative)
    sc1, run1 = runs['1.0e-12']
    assert first_natural_frequency(sc1) == pytest.approx(first_natural_frequency(straight), rel=1e-9)
    assert sc1.rigid.tensions == pytest.approx(straight.rigid.tensions, rel=1e-9)
    assert sc1.rigid.unstrained is not None
    q_es = run1.reference.q_ref * sc1.robot.actuator.chi
    assert q_es == pytest.approx(base.reference.q_ref * straight.robot.actuator.chi, rel=1e-9)
    assert run1.log.states == pytest.approx(base.log.states, rel=1e-9, abs=1e-12)
    assert run1.log.torques == pytest.approx(base.log.torques, rel=1e-9, abs=1e-9)


def test_the_catenary_reference_cuts_the_error_at_tf_tenfold_on_the_large_robot(tmp_path):
    text = (files('cdpr_model') / 'robots' / 'large_suspended.yaml').read_text()
    path = tmp_path / 'large_straight.yaml'
    path.write_text(text.replace('cable_model: elastic_catenary', 'cable_model: straight'))
    catenary = build_scenario(load_robot('large_suspended'))
    straight = build_scenario(load_robot(str(path)), plant_robot=load_robot('large_suspended'))
    errors = {}
    for name, sc in (('catenary', catenary), ('straight', straight)):
        for model in ('rigid', 'elasto_static'):
            errors[name, model] = run_model(sc, model).metrics['error_at_tf_mm']
    assert errors['catenary', 'elasto_static'] * 10.0 <= errors['straight', 'elasto_static']
    # the straight feed-forward's stretch compensation does not help against the sag: it is the rigid's
    assert errors['straight', 'elasto_static'] > 0.9 * errors['straight', 'rigid'] > 10.0      # mm
