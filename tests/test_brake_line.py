"""ros2_control without a plant node: the controller's e-stop, its brake line, efforts it never hears."""

import numpy as np
from test_supervision import DT, N, controller, events, ref, running

from cdpr_model.control.brake_line import ENGAGE, RELEASE, BrakeLine
from cdpr_model.control.events import Event, Mode


def _no_effort(tick, q=40.0):
    return (tick, {'position': [q] * N, 'velocity': [0.0] * N, 'applied_torque': None}, False, None)


def test_without_efforts_the_first_engagement_starts_from_zeta_rg_and_a_rejoin_from_the_last_command():
    c = controller(Mode.FREE_RUN)
    c.on_reference(0, ref(zeta=-0.3), 0.0)
    out = c.on_states([_no_effort(0)], 0.0)
    assert np.allclose(out.commands[0].torque, [-0.3] * N)             # bumpless from the model's torque
    c.estop()
    c.on_reference(1, ref(q=41.0, zeta=-0.3), 0.0)
    held = c.on_states([_no_effort(1)], DT).commands[0].torque          # braked: the last command held
    assert np.allclose(held, [-0.3] * N)
    c.estop_reset()
    c.on_reference(2, ref(q=41.0, zeta=-0.5), 0.0)
    out = c.on_states([_no_effort(2)], 2 * DT)
    assert events(out.reports) == [Event.REJOINING]                     # 1 rad away: a ramp, from ...
    assert np.allclose(out.commands[0].torque, held)                    # ... the torque last commanded


def test_the_line_engages_on_estop_and_on_a_safe_stop_torque_cannot_cover_and_releases_after_them():
    c, line = controller(Mode.FREE_RUN, state_timeout=0.25), BrakeLine(N)
    assert line.values == [RELEASE] * N and line.update(c) == []
    c.on_reference(0, ref(), 0.0)
    c.on_states([_no_effort(0)], 0.0)
    assert line.update(c) == []
    # the operator's e-stop: engaged until estop_reset, whatever the data does
    assert events(c.estop()) == [Event.ESTOP] and c.estop() == []
    [r] = line.update(c)
    assert r.event is Event.BRAKE_LINE_ENGAGED and 'e-stop' in r.message and line.values == [ENGAGE] * N
    c.on_reference(1, ref(), 0.0)
    c.on_states([_no_effort(1)], DT)
    assert line.update(c) == [] and line.engaged
    assert events(c.estop_reset()) == [Event.ESTOP_RESET]
    [r] = line.update(c)
    assert r.event is Event.BRAKE_LINE_RELEASED and line.values == [RELEASE] * N
    # no state for state_timeout: the watchdog's safe stop engages the line; fresh data releases it
    c.on_reference(2, ref(), 0.0)
    c.on_states([_no_effort(2)], 2 * DT)
    assert events(c.check(0.5).reports) == [Event.STATE_STALE]
    [r] = line.update(c)
    assert r.event is Event.BRAKE_LINE_ENGAGED and 'state_stale' in r.message
    # engaged already, the e-stop is pressed: said, the line unchanged; released only after the reset
    c.estop()
    [r] = line.update(c)
    assert r.event is Event.BRAKE_LINE_ENGAGED and r.message.startswith('e-stop') and line.engaged
    c.on_reference(3, ref(), 0.0)
    c.on_states([_no_effort(3)], 0.5)
    assert line.update(c) == [] and line.engaged
    c.estop_reset()
    c.on_reference(4, ref(), 0.0)
    assert Event.RESUMED in events(c.on_states([_no_effort(4)], 0.5 + DT).reports)
    [r] = line.update(c)
    assert r.event is Event.BRAKE_LINE_RELEASED and 'e-stop over' in r.message


def test_the_plant_as_hardware_brakes_on_the_line_and_refuses_a_bad_request():
    p = running(Mode.FREE_RUN)
    assert p.tick(0.001).torque is not None
    assert events(p.on_brake_line([0.0, 1.0, 0.0])) == [Event.BRAKE_LINE_ENGAGED]
    assert p.on_brake_line([1.0] * N) == []                             # no change: nothing said
    p.on_command(None, [0.1] * N, False, 0.002, None)
    assert p.tick(0.002).torque is None                                  # braked, commands or not
    for bad in ([1.0, 1.0], [float('nan')] * N):
        [r] = p.on_brake_line(bad)
        assert r.event is Event.COMMAND_REJECTED and 'brake request must be 3 finite numbers' in r.message
    assert p.tick(0.003).torque is None                                  # a bad request changes nothing
    assert events(p.on_brake_line([0.0] * N)) == [Event.BRAKE_LINE_RELEASED]
    p.on_command(None, [0.1] * N, False, 0.004, None)
    assert p.tick(0.004).torque is not None
