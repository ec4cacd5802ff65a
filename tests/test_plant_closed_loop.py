"""Plant and closed loop: compiled kernels vs numpy, sign convention, rest, step convergence."""

import functools

import numpy as np
import pytest

from cdpr_model.control.controller import PidState, pid_torque
from cdpr_model.control.events import Event
from cdpr_model.mechanics.kinematics import cable_lengths
from cdpr_model.mechanics.robot import load_robot
from cdpr_model.reference.scenario import SimSettings, build_scenario
from cdpr_model.simulation.closed_loop import simulate_closed_loop
from cdpr_model.simulation.plant import (
    make_plant_model,
    plant_advance,
    plant_derivative_numpy,
    plant_outputs,
    rest_state,
)
from cdpr_model.simulation.plant_kernels import _derivative
from cdpr_model.study.experiment import run_model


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
    n = model.n
    _derivative(y, zeta, model.kernel, out, np.empty(n), np.empty((n, 3)), np.empty((n, 3)), np.empty(n),
                np.empty(n))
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
    from cdpr_model.control.controller import initial_controller_state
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
    coarse = run_model(build_scenario(robot, SimSettings(friction=friction)), 'elasto_static').metrics
    fine = run_model(
        build_scenario(robot, SimSettings(friction=friction, substeps=2 * robot.control.substeps)),
        'elasto_static',
    ).metrics
    for key in ('error_at_tf_mm', 'max_error_mm', 'p2p_first_mm'):
        assert abs(coarse[key] - fine[key]) < 1e-3, key     # mm: 1 um


@pytest.mark.parametrize(('name', 'bound'), [('creator', 1e-8), ('suspended4', 1e-8), ('spatial8', 5e-6)])
def test_the_robot_files_substeps_give_the_poses_of_40(name, bound):
    # control.substeps of a shipped robot: the closed loop's poses within bound (m) of 40 sub-steps
    robot = load_robot(name)
    assert robot.control.substeps < 40

    def poses(substeps):
        sc = build_scenario(robot, SimSettings(substeps=substeps))
        assert sc.plant.substeps == (substeps or robot.control.substeps)
        log = simulate_closed_loop(sc.plant, sc.gains, sc.loop_inputs(sc.rigid.q_rg), sc.y0, sc.zeta0, 1)
        return log.poses(sc.plant)[:, :3]

    assert np.max(np.abs(poses(0) - poses(40))) < bound


def test_rejoin_blend_starts_on_the_held_winches_and_ends_on_the_reference_within_the_speed():
    from cdpr_model.control.rejoin import plan_rejoin, rejoin_inputs
    dt, speed = 1e-3, 0.5
    q = np.array([1.0, -0.2, 0.3])
    q_ref = np.array([0.8, -0.2, 0.35])
    held = np.array([-0.5, -0.6, -0.4])                                        # N m, the brakes' torque
    zeta_rg, zeta_f = np.array([-0.7, -0.8, -0.6]), np.array([0.05, -0.05, 0.0])
    assert plan_rejoin(q_ref + 1e-4, q_ref, held, speed, dt, 1e-3) is None    # close enough: no ramp
    ramp = plan_rejoin(q, q_ref, held, speed, dt, 1e-3)
    assert ramp.ticks == 750                                                   # 0.2 rad at 0.5 rad/s peak

    def run(accel):
        ramp = plan_rejoin(q, q_ref, held, speed, dt, 1e-3)
        out = []
        for k in range(ramp.ticks + 2):
            t = k * dt  # the reference moves on meanwhile: q_ref + a t^2 / 2
            out.append(
                rejoin_inputs(ramp, k, q_ref + accel * t * t / 2, accel * t, accel, zeta_rg, zeta_f, dt)
            )
        return ramp, out

    still = np.zeros(3)
    ramp, seen = run(still)
    seen_still = seen
    first, last = seen[0], seen[-1]
    # starts on the winches as they are: on q, at rest, under the held torque, no friction term
    assert np.allclose(first.q_ref, q) and np.allclose(first.qd_ref, 0.0) and np.allclose(first.qdd_rg, 0.0)
    assert np.allclose(first.zeta_rg, held) and np.allclose(first.zeta_f, 0.0)
    # ends on the feed-forward inputs, with no step in speed or acceleration
    assert ramp.finished(ramp.ticks) and not ramp.finished(ramp.ticks - 1)
    assert np.allclose(last.q_ref, q_ref) and np.allclose(last.zeta_rg, zeta_rg)
    assert np.allclose(last.zeta_f, zeta_f) and np.max(np.abs(seen[-3].qd_ref)) < 1e-3 * speed
    assert (
        np.max(np.abs(np.diff([s.q_ref for s in seen], axis=0))) <= speed * dt + 1e-12
    )  # never faster than v
    # speeds and accelerations are the derivatives of the blended angles, also on a moving reference
    ramp, seen = run(np.array([0.0, 0.4, -0.2]))
    qs, qds, qdds = (np.array([getattr(s, f) for s in seen]) for f in ('q_ref', 'qd_ref', 'qdd_rg'))
    assert np.allclose(np.diff(qs, axis=0) / dt, (qds[1:] + qds[:-1]) / 2, atol=1e-4)
    assert np.allclose(np.diff(qds, axis=0) / dt, (qdds[1:] + qdds[:-1]) / 2, atol=1e-3)
    # engaging on winches at rest is bumpless, with a ramp and without one: the first command is the held
    # torque
    from cdpr_model.control.controller import PidGains, PidState, pid_torque
    from cdpr_model.control.rejoin import engage
    gains = PidGains(1125.8, 58.12, 7269.6, 1e-3, 10.0, dt)
    for at in (q, q_ref + 1e-4):
        ramp, integral = engage(at, q_ref, held, zeta_rg, zeta_f, gains, speed, 1e-3)
        assert (ramp is None) == (at is not q)
        r = rejoin_inputs(ramp, 0, q_ref, still, still, zeta_rg, zeta_f, dt) if ramp else None
        args = (
            (r.q_ref, r.qd_ref, r.qdd_rg, r.zeta_rg, r.zeta_f)
            if r
            else (q_ref, still, still, zeta_rg, zeta_f)
        )
        first, _ = pid_torque(gains, PidState(integral), at, still, *args)
        assert np.allclose(first, held, atol=1e-3 if r is None else 1e-12), (
            first - held
        )  # a 1e-4 rad error without
    # the ramp runs on the states' ticks: skipped ticks (a controller not scheduled for a while) do not
    # stretch it
    late = plan_rejoin(q, q_ref, held, speed, dt, 1e-3, tick=4000)
    for k in (0, 1, 300, 749, 751):
        b = rejoin_inputs(late, 4000 + k, q_ref, still, still, zeta_rg, zeta_f, dt)
        assert np.allclose(b.q_ref, seen_still[k].q_ref) and np.allclose(b.qd_ref, seen_still[k].qd_ref)
    assert late.finished(4750) and not late.finished(4749)
    with pytest.raises(ValueError, match='starts at tick 4000'):
        rejoin_inputs(late, 3999, q_ref, still, still, zeta_rg, zeta_f, dt)
    with pytest.raises(ValueError, match='positive'):
        plan_rejoin(q, q_ref, held, 0.0, dt, 1e-3)
    with pytest.raises(ValueError, match='finite'):
        plan_rejoin(np.array([np.nan, 0.0, 0.0]), q_ref, held, speed, dt, 1e-3)
    with pytest.raises(ValueError, match='finite'):
        plan_rejoin(q, q_ref, np.array([np.inf, 0.0, 0.0]), speed, dt, 1e-3)


def test_rejoin_on_turning_drums_starts_on_their_motion_and_brings_it_to_rest_at_the_deceleration():
    from cdpr_model.control.controller import PidGains, PidState, pid_torque
    from cdpr_model.control.rejoin import engage, rejoin_inputs
    dt, speed, decel = 1e-3, 2.0, 5.0
    gains = PidGains(1125.8, 58.12, 7269.6, 1e-3, 10.0, dt)
    q, qd = np.array([1.0, -0.2, 0.3]), np.array([-4.0, 0.0, 2.5])          # drums still turning
    q_ref = np.array([1.2, -0.5, 0.6])
    applied = np.array([-0.5, -0.6, -0.4])
    zeta_rg, zeta_f, still = np.array([-0.7, -0.8, -0.6]), np.array([0.05, -0.05, 0.0]), np.zeros(3)
    ramp, integral = engage(q, q_ref, applied, zeta_rg, zeta_f, gains, speed, 1e-3, 100, qd, decel)
    # as long as the larger offset, at the start (0.3 rad) or where the hold comes to rest (joint 0: 1.8 rad)
    assert ramp.ticks == int(np.ceil(1.875 * 1.8 / (speed * dt)))
    seen = [
        rejoin_inputs(ramp, 100 + k, q_ref, still, still, zeta_rg, zeta_f, dt) for k in range(ramp.ticks + 1)
    ]
    first = seen[0]
    assert np.allclose(first.q_ref, q) and np.allclose(first.qd_ref, qd)  # on the drums as they turn
    assert np.allclose(first.qdd_rg, [decel, 0.0, -decel])  # being brought to rest at a
    out, _ = pid_torque(
        gains, PidState(integral), q, qd, first.q_ref, first.qd_ref, first.qdd_rg, first.zeta_rg, first.zeta_f
    )
    assert np.allclose(out, applied, atol=1e-12)  # bumpless on moving drums too
    h, hd, hdd = ramp.hold(1.0)  # 0.8 s: joint 0 (4 rad/s) at rest
    assert np.allclose(h, [1.0 - 1.6, -0.2, 0.3 + 0.625]) and np.allclose(hd, 0.0) and np.allclose(hdd, 0.0)
    qs, qds, qdds = (np.array([getattr(b, f) for b in seen]) for f in ('q_ref', 'qd_ref', 'qdd_rg'))
    assert np.allclose(np.diff(qs, axis=0) / dt, (qds[1:] + qds[:-1]) / 2, atol=1e-3)
    assert np.allclose(seen[-1].q_ref, q_ref) and np.allclose(seen[-1].qd_ref, 0.0)
    with pytest.raises(ValueError, match='positive'):
        engage(q, q_ref, applied, zeta_rg, zeta_f, gains, speed, 1e-3, 0, qd, 0.0)
    with pytest.raises(ValueError, match='finite'):
        engage(q, q_ref, applied, zeta_rg, zeta_f, gains, speed, 1e-3, 0, np.array([np.nan, 0.0, 0.0]), decel)


def test_brakes_stop_each_drum_at_the_deceleration_and_report_the_torque_that_holds_it():
    from cdpr_model.simulation.plant import brake_advance, plant_advance, plant_outputs
    robot = load_robot('creator')
    sc = build_scenario(robot, SimSettings())
    plant, dt = sc.true_plant(), robot.control.dt_feedback
    y = sc.y0.copy()
    for _ in range(300):                                    # set the drums turning
        y = plant_advance(plant, y, sc.zeta0 + np.array([0.3, -0.2, 0.1]), dt)
    n = plant.n
    speed0 = np.abs(y[n:2 * n])
    assert np.all(speed0 > 0.05)
    ticks = 0
    while np.max(np.abs(y[n:2 * n])) > 1e-9:
        prev = np.abs(y[n:2 * n])
        step = brake_advance(plant, y, 20.0, dt)
        y = step.y
        assert np.all(prev - np.abs(y[n:2 * n]) <= 20.0 * dt + 1e-12)        # never harder than the brakes
        ticks += 1
    assert ticks == int(np.ceil(np.max(speed0) / (20.0 * dt) - 1e-9))      # and no slower
    held = brake_advance(plant, y, 20.0, dt)
    assert np.array_equal(held.y[:n], y[:n])                                # then held
    # at rest the brakes carry the cables: zeta_b = -chi tau
    assert np.allclose(held.torque, -plant.chi * plant_outputs(plant, y).tensions)
    # and that torque, applied by the motors instead, holds the drums too (Eq. 7 at rest)
    free = plant_advance(plant, y, held.torque, dt)
    assert np.max(np.abs(free[n:2 * n])) < 1e-3 * np.max(speed0)
    with pytest.raises(ValueError, match='positive'):
        brake_advance(plant, y, 0.0, dt)


def _short_pause(robot):
    """The robot file's motion with 1 s at the goal instead of 3 (the runs go on 2 s past a rejoin)."""
    from cdpr_model.mechanics.trajectory import point_to_point
    spec = robot.trajectory
    dt = robot.control.dt_feedforward
    return point_to_point(spec.start, spec.goal, spec.duration, 1.0, dt, spec.settle)


@functools.cache
def _outage_scenario():
    """CREATOR's short motion, its elasto-static inputs and plant: built once for every outage run (0.5 s)."""
    from cdpr_model.reference.models import reference_trajectory
    robot = load_robot('creator')
    sc = build_scenario(robot, SimSettings(), _short_pause(robot))
    return robot, sc, sc.loop_inputs(reference_trajectory(sc, 'elasto_static').q_ref), sc.true_plant()


def _outage(lost, back):
    """The restart scenario of tests/test_robustness.py without middleware (cdpr_model.study.outage)."""
    from cdpr_model.control.controller_io import ControllerSettings
    from cdpr_model.control.events import Mode
    from cdpr_model.control.plant_supervisor import PlantSettings
    from cdpr_model.study.outage import Faults, simulate_supervised
    robot, sc, inputs, plant = _outage_scenario()
    dt, delay = robot.control.dt_feedback, robot.control.delay_ticks
    return simulate_supervised(
        sc,
        plant,
        inputs,
        sc.y0,
        sc.zeta0,
        PlantSettings(Mode.FREE_RUN, plant.n, delay, dt),
        ControllerSettings(Mode.FREE_RUN),
        Faults(lost_at=lost * dt, back_at=back * dt),
    )


@pytest.mark.parametrize('lost', [2450, 2600, 2800, 3000])
def test_a_controller_lost_mid_motion_braked_and_restarted_rejoins_with_every_cable_taut(lost):
    # The plant holds the last command for command_timeout, brakes, and a new controller engages 1 or
    # 1.5 s after the loss. The earlier rejoin (q_ref blended alone, bumpless through the integrator)
    # slackened a cable in 5 of these 8 (cdpr_model.control.rejoin).
    robot = load_robot('creator')
    n = robot.n_cables
    for outage in (1.0, 1.5):
        back = lost + int(round(outage / robot.control.dt_feedback))
        log = _outage(lost, back)
        assert (
            log.braked[lost + 510 : back].all()
            and not log.braked[: lost + 490].any()
            and not log.braked[back + 3 :].any()
        )
        ramp = log.events(Event.REJOINING)
        assert (
            len(ramp) == 1 and ramp[0].figures()['ramp_s'] > 1.0
        )  # a real rejoin
        assert log.slack_ticks.size == 0, (outage, log.slack_ticks[:5])
        assert log.tensions[lost:].min() > 1.0                    # N, with margin
        final = log.states[-1][2 * n:2 * n + 3]
        assert np.max(np.abs(final - robot.trajectory.goal)) < 1e-3   # m: and it gets to the goal


@pytest.mark.parametrize('lost', [2450, 2600, 2800, 3000, 3300])
def test_a_controller_back_while_the_drums_still_turn_rejoins_with_every_cable_taut(lost):
    # Back 0.2-0.4 s after the loss (the plant still holds the last command) or 0.6-0.8 s (its brakes
    # are still stopping the drums): the rejoin starts on the drums' motion. Starting it at rest
    # slackened a cable in 11 of these 25 cases (cdpr_model.control.rejoin).
    robot = load_robot('creator')
    n = robot.n_cables
    for outage in (0.2, 0.4, 0.6, 0.7, 0.8):
        back = lost + int(round(outage / robot.control.dt_feedback))
        log = _outage(lost, back)
        assert np.max(np.abs(log.states[back][n:2 * n])) > 0.5       # rad/s: the drums do still turn
        assert log.slack_ticks.size == 0, (outage, log.slack_ticks[:5])
        assert log.tensions[lost:].min() > 0.5, outage               # N
        final = log.states[-1][2 * n:2 * n + 3]
        assert np.max(np.abs(final - robot.trajectory.goal)) < 1e-3  # m


@pytest.mark.parametrize('name', ['creator', 'spatial8'])
def test_the_stepper_is_actuate_and_plant_outputs_bit_for_bit_brakes_included(name):
    from cdpr_model.simulation.plant import PlantStepper, actuate
    robot = load_robot(name)
    sc = build_scenario(robot, SimSettings())
    plant, dt = sc.true_plant(), robot.control.dt_feedback
    rng = np.random.default_rng(7)
    stepper = PlantStepper(plant, sc.y0)
    y = sc.y0.copy()
    for k in range(400):
        # motion, then the brakes for 40 ticks, then motors again
        torque = None if 200 <= k < 240 else sc.zeta0 + rng.normal(0.0, 0.2, plant.n)
        y, applied = actuate(plant, y, torque, 20.0, dt)
        got = stepper.actuate(torque, 20.0, dt)
        assert np.array_equal(stepper.y, y) and np.array_equal(got, applied)
        want = plant_outputs(plant, y)
        for field, value in zip(want._fields, want, strict=True):
            assert np.array_equal(getattr(stepper.outputs, field), value), (k, field)
    assert not np.array_equal(stepper.y, sc.y0)                              # it moved
    assert stepper.outputs.on_floor is False


def test_the_stepper_rejects_a_torque_or_state_it_cannot_step():
    from cdpr_model.simulation.plant import PlantStepper
    robot = load_robot('creator')
    sc = build_scenario(robot, SimSettings())
    plant, dt = sc.true_plant(), robot.control.dt_feedback
    stepper = PlantStepper(plant, sc.y0)
    before = stepper.y.copy()
    for bad in (np.zeros(plant.n + 1), np.zeros(plant.n, dtype=np.float32), np.zeros((plant.n, 1))):
        with pytest.raises(ValueError, match='torque must be 3 float64 values'):
            stepper.actuate(bad, 20.0, dt)
    with pytest.raises(ValueError, match='dt must be positive'):
        stepper.actuate(sc.zeta0, 20.0, 0.0)
    assert np.array_equal(stepper.y, before)                                 # nothing stepped
    with pytest.raises(ValueError, match='finite numbers'):
        PlantStepper(plant, np.full(plant.state_size, np.nan))
    with pytest.raises(ValueError, match='finite numbers'):
        PlantStepper(plant, sc.y0[:-1])
