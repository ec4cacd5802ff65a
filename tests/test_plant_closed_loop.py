"""Plant and closed loop: compiled kernels vs numpy, sign convention, rest, step convergence."""

import numpy as np
import pytest

from cdpr_model.closed_loop import simulate_closed_loop
from cdpr_model.controller import PidState, pid_torque
from cdpr_model.experiment import run_model
from cdpr_model.kinematics import cable_lengths
from cdpr_model.plant import _derivative, make_plant_model, plant_advance, plant_derivative_numpy, plant_outputs, rest_state
from cdpr_model.robot import load_robot
from cdpr_model.scenario import SimSettings, build_scenario


@pytest.mark.parametrize('name', ['creator', 'suspended4', 'spatial8'])
@pytest.mark.parametrize('friction', ['literal', 'near_dry'])
def test_compiled_derivative_equals_numpy_reference(name, friction):
    robot = load_robot(name)
    model = make_plant_model(robot, friction)
    x = robot.trajectory.start
    y = rest_state(robot, model, cable_lengths(robot, x) / model.chi, x)
    rng = np.random.default_rng(5)
    y = y + rng.normal(0, 1e-3, y.size)
    zeta = rng.normal(0, 0.2, model.n)
    out = np.empty(y.size)
    _derivative(y, zeta, model.n, model.dof, model.exit_points, model.anchor_points, model.es, model.chi,
                model.inertia_act, model.dry, model.viscous, model.eps, model.mass, model.inertia_inv,
                model.inertia, model.gravity, model.law, out)
    assert np.allclose(out, plant_derivative_numpy(robot, model, y, zeta), rtol=1e-9, atol=1e-9)


def test_positive_tension_pays_cable_out():
    robot = load_robot('creator')
    model = make_plant_model(robot)
    x = robot.trajectory.start
    y = rest_state(robot, model, cable_lengths(robot, x) / model.chi, x)
    y1 = plant_advance(model, y, np.zeros(model.n), 1e-3)      # motors released
    assert np.all(y1[model.n:2 * model.n] > 0.0)                # every winch starts paying out
    out = plant_outputs(model, y)
    y2 = plant_advance(model, y, -model.chi * out.tensions, 1e-3)   # holding torque: nothing moves
    assert np.allclose(y2, y, atol=1e-12)


def test_pid_holds_rest_and_counts_saturation():
    robot = load_robot('creator')
    sc = build_scenario(robot)
    k = 0
    r = sc.rigid
    inputs = sc.loop_inputs(r.q_rg)
    from cdpr_model.closed_loop import initial_controller_state
    state = PidState(initial_controller_state(sc.zeta0, inputs.zeta_rg[k], inputs.zeta_f[k], sc.gains))
    n = sc.plant.n
    zeta, sat = pid_torque(sc.gains, state, sc.y0[:n], sc.y0[n:2 * n], inputs.q_ref[k], inputs.qd_ref[k],
                           inputs.qdd_rg[k], inputs.zeta_rg[k], inputs.zeta_f[k])
    assert np.allclose(zeta, sc.zeta0, atol=1e-12) and not sat.any()
    far = inputs.q_ref[k] + 10.0                                    # a huge error saturates
    zeta, sat = pid_torque(sc.gains, state, far, sc.y0[n:2 * n], inputs.q_ref[k], inputs.qd_ref[k],
                           inputs.qdd_rg[k], inputs.zeta_rg[k], inputs.zeta_f[k])
    assert sat.all() and np.allclose(np.abs(zeta), robot.actuator.torque_max) and state.saturations == n


def test_closed_loop_at_rest_stays_at_rest():
    robot = load_robot('creator')
    sc = build_scenario(robot)
    ticks = 500
    inputs = sc.loop_inputs(np.tile(sc.rigid.q_rg[0], (sc.rigid.q_rg.shape[0], 1)))
    short = type(inputs)(*(getattr(inputs, f)[:ticks] for f in ('time', 'q_ref', 'qd_ref', 'qdd_rg')),
                         np.tile(inputs.zeta_rg[0], (ticks, 1)), np.zeros((ticks, sc.plant.n)))
    log = simulate_closed_loop(sc.plant, sc.gains, short, sc.y0, sc.zeta0, 1)
    assert np.max(np.abs(log.states - sc.y0)) < 1e-9


@pytest.mark.parametrize('friction', ['literal', 'near_dry'])
def test_metrics_converge_when_the_step_is_halved(friction):
    robot = load_robot('creator')
    coarse = run_model(build_scenario(robot, SimSettings(friction=friction, substeps=10)), 'elasto_static').metrics
    fine = run_model(build_scenario(robot, SimSettings(friction=friction, substeps=20)), 'elasto_static').metrics
    for key in ('error_at_tf_mm', 'max_error_mm', 'p2p_first_mm'):
        assert abs(coarse[key] - fine[key]) < 1e-3, key     # mm: 1 um


def test_rejoin_ramp_starts_on_the_joints_and_ends_on_the_reference_within_the_speed():
    from cdpr_model.rejoin import plan_rejoin, rejoin_reference
    dt, speed = 1e-3, 0.5
    q = np.array([1.0, -0.2, 0.3])
    q_ref = np.array([0.8, -0.2, 0.35])
    assert plan_rejoin(q_ref + 1e-4, q_ref, speed, dt, 1e-3) is None          # close enough: no ramp
    ramp = plan_rejoin(q, q_ref, speed, dt, 1e-3)
    assert ramp.ticks == 750                                                   # 0.2 rad at 0.5 rad/s peak
    seen, moving = [], np.array([0.0, 0.0, 1e-3])                              # the reference moves on meanwhile
    for k in range(ramp.ticks + 2):
        r, rd = rejoin_reference(ramp, q_ref + k * moving, np.full(3, 1.0), dt)
        seen.append((r, rd))
    assert np.allclose(seen[0][0], q)                                          # starts on the measured joints
    assert np.allclose(seen[-1][0], q_ref + (ramp.ticks + 1) * moving) and ramp.finished
    steps = np.diff([s[0] - np.arange(len(seen))[i] * moving for i, s in enumerate(seen)], axis=0)
    assert np.max(np.abs(steps)) <= speed * dt + 1e-12                         # never faster than the speed
    own = np.array([s[1] - 1.0 for s in seen])                                 # the blend's own velocity
    assert np.allclose(own[0], 0.0) and np.allclose(own[-1], 0.0)             # no velocity step at either end
    blend = np.array([s[0] for s in seen]) - (q_ref + np.arange(len(seen))[:, None] * moving)
    assert np.allclose(np.diff(blend, axis=0) / dt, (own[1:] + own[:-1]) / 2, atol=1e-3)   # consistent with q_ref'
    with pytest.raises(ValueError, match='positive'):
        plan_rejoin(q, q_ref, 0.0, dt, 1e-3)
    with pytest.raises(ValueError, match='finite'):
        plan_rejoin(np.array([np.nan, 0.0, 0.0]), q_ref, speed, dt, 1e-3)
