"""Run-time gains and max_error: Eq. (15)'s stability rule, and a bumpless change taken at a tick."""

import math

import numpy as np
import pytest
from test_supervision import DT, SC, N, controller, ref, state

from cdpr_model.control.controller import PidState, pid_torque
from cdpr_model.control.events import Event, Mode
from cdpr_model.control.tuning import GainSet, instability, retuned

ROBOT_GAINS = GainSet.of(SC.gains)          # CREATOR's Table 2: Eq. (17) at 19.37 rad/s


def _roots_stable(g):
    return bool(np.all(np.roots([1.0, g.kd, g.kp, g.ki]).real < 0.0))


def test_the_rule_is_routh_hurwitz_of_eq_15_and_eq_17_always_meets_it():
    for y in (1.0, 19.37, 60.0, 400.0):
        assert instability(GainSet(3 * y**2, 3 * y, y**3)) is None          # Eq. (17)
    assert instability(ROBOT_GAINS) is None
    rng = np.random.default_rng(5)
    for kp, kd, ki in rng.uniform(-50.0, 200.0, (2000, 3)):
        g = GainSet(kp, kd, ki)
        assert (instability(g) is None) == _roots_stable(g), g         # exactly the roots' verdict
    assert 'Kd' in instability(GainSet(1125.8, -58.12, 7269.6))
    assert 'Kd Kp' in instability(GainSet(100.0, 10.0, 1000.0))        # Kd Kp = Ki: on the bound
    assert 'finite' in instability(GainSet(math.nan, 58.12, 7269.6))


def test_a_change_keeps_this_ticks_torque_and_acts_from_the_next_on():
    g, e, e_dot = SC.gains, np.array([0.02, -0.01, 0.005]), np.array([0.1, 0.0, -0.2])
    q = np.full(N, 40.0)
    z = np.zeros(N)
    args = (q - e, -e_dot, q, z, z, np.full(N, -0.2), z)      # q, qd, q_ref, qd_ref, qdd_rg, zeta_rg, zeta_f
    before = PidState(np.array([1e-4, -2e-4, 3e-4]))
    new = GainSet(2 * g.kp, 1.5 * g.kd, 0.5 * g.ki)
    kept, _ = pid_torque(g, PidState(before.integral.copy()), *args)
    g2, integral = retuned(g, new, before.integral, e, e_dot)
    after = PidState(integral.copy())
    same, _ = pid_torque(g2, after, *args)
    assert np.allclose(same, kept, rtol=0.0, atol=1e-12)                # bumpless
    assert (g2.kp, g2.kd, g2.ki, g2.inertia, g2.dt) == (new.kp, new.kd, new.ki, g.inertia, g.dt)
    old_next, _ = pid_torque(g, PidState(before.integral + e * DT), *args)
    new_next, _ = pid_torque(g2, after, *args)
    assert np.max(np.abs(new_next - old_next)) > 1e-4                  # N m: the new gains act
    with pytest.raises(ValueError, match='Kd'):
        retuned(g, GainSet(g.kp, -1.0, g.ki), before.integral, e, e_dot)


def test_the_supervisor_takes_new_gains_at_the_next_pid_tick_and_says_so_once():
    twin, c = controller(Mode.LOCKSTEP), controller(Mode.LOCKSTEP)
    for sup in (twin, c):
        sup.on_reference(0, ref(), 0.0)
        sup.on_states([state(0)], 0.0)
    new = GainSet(1500.0, 70.0, 9000.0)
    c.changes.ask(GainSet(1200.0, 60.0, 8000.0))
    c.changes.ask(new)                                                 # the newest asked for wins
    outs = []
    for k, q in ((1, 40.003), (2, 40.006)):
        for sup in (twin, c):
            sup.on_reference(k, ref(q=40.01), 0.001 * k)
        outs.append((twin.on_states([state(k, q=q)], 0.001 * k), c.on_states([state(k, q=q)], 0.001 * k)))
    (t1, c1), (t2, c2) = outs
    changed = [r for r in c1.reports if r.event is Event.GAINS_CHANGED]
    assert len(changed) == 1 and changed[0].tick == 1 and changed[0].figures() == {
        'kp_per_s2': 1500.0, 'kd_per_s': 70.0, 'ki_per_s3': 9000.0}
    assert not [r for r in c2.reports if r.event is Event.GAINS_CHANGED]
    assert np.allclose(c1.commands[0].torque, t1.commands[0].torque, atol=1e-12)    # tick 1: bumpless
    assert not np.allclose(c2.commands[0].torque, t2.commands[0].torque, atol=1e-6)  # tick 2: new gains
    assert (c.gains.kp, c.gains.kd, c.gains.ki) == (1500.0, 70.0, 9000.0)
    with pytest.raises(ValueError, match='Kd Kp'):
        c.changes.ask(GainSet(10.0, 10.0, 1000.0))
    assert c.on_states([state(3, q=40.009)], 0.004).reports == [] and c.gains.kp == 1500.0   # refused: none


def test_a_new_max_error_is_taken_at_the_next_state_even_while_the_error_holds_tracking_off():
    c = controller(Mode.LOCKSTEP, max_error=0.1)
    c.on_reference(0, ref(), 0.0)
    c.on_states([state(0)], 0.0)
    c.on_reference(1, ref(), 0.001)
    out = c.on_states([state(1, q=40.5)], 0.001)                       # 0.5 rad off
    assert [r.event for r in out.reports] == [Event.TRACKING_ERROR] and out.commands[0].safe_stop
    c.changes.ask(max_error=1.0)
    c.on_reference(2, ref(), 0.002)
    out = c.on_states([state(2, q=40.5)], 0.002)
    assert [r.event for r in out.reports][:1] == [Event.SETTING_CHANGED]
    assert out.reports[0].figures() == {'max_error_rad': 1.0} and not out.commands[0].safe_stop
    with pytest.raises(ValueError, match='max_error'):
        c.changes.ask(max_error=-1.0)
