"""The lifecycle's rules in simulated time: a deactivated controller brakes the plant, activating rejoins."""

import numpy as np
import pytest
from test_supervision import DELAY, DT, HOLD, ROBOT, SC, SHORT, SHORT_INPUTS, SHORT_PLANT, N, running

from cdpr_model.control.brake_line import BrakeLine, effort_of
from cdpr_model.control.controller_io import ControllerSettings
from cdpr_model.control.controller_phase import Phase
from cdpr_model.control.controller_supervisor import ControllerSupervisor
from cdpr_model.control.events import Event, Level, Mode
from cdpr_model.control.lifecycle import ControllerActivation
from cdpr_model.control.plant_supervisor import PlantSettings, PlantSupervisor
from cdpr_model.study.outage import Faults, simulate_supervised

TORQUE = [0.1] * N


def _events(reports):
    return [r.event for r in reports]


@pytest.mark.parametrize('mode', list(Mode))
def test_a_brake_command_brakes_from_the_next_tick_until_a_regular_command(mode):
    p = running(mode)                                   # tick 0 stepped on command 0
    for k in range(1, 4):
        p.on_command(k, TORQUE, False, k * DT)
    got = p.on_command(3, [0.0] * N, False, 3 * DT, '', brake=True)
    assert _events(got) == [Event.BRAKES_ASKED] and got[0].level is Level.WARN
    assert p.on_command(3, [0.0] * N, False, 3 * DT, '', brake=True) == []      # said once
    assert p.braking
    step = p.tick(DT)
    assert step is not None and step.torque is None     # the regular command of this tick is not applied
    got = p.on_command(4, TORQUE, False, 4 * DT)
    assert _events(got) == [Event.BRAKES_RELEASED] and not p.braking
    step = p.tick(2 * DT)
    assert step is not None and step.torque is not None


def test_free_run_a_brake_command_holds_past_the_command_timeout_without_a_second_report():
    p = running(Mode.FREE_RUN)
    p.on_command(0, [0.0] * N, False, 0.0, '', brake=True)
    reports = []
    for k in range(1, 2000):                            # 2 s, past command_timeout 0.5 s
        step = p.tick(k * DT)
        assert step is not None and step.torque is None
        reports += step.reports
    assert reports == []                                # braked because asked: no command_timeout on top


def test_lockstep_a_wait_after_a_brake_command_says_why():
    p = running(Mode.LOCKSTEP)
    p.on_command(0, [0.0] * N, False, 0.0, '', brake=True)
    while p.tick(0.0) is not None:
        pass
    check = p.check_wait(5.0)
    assert _events(check.reports) == [Event.WAITING_FOR_COMMAND]
    assert 'asked for the brakes' in check.reports[0].message


@pytest.mark.parametrize('mode', list(Mode))
def test_an_inactive_plant_brakes_and_in_lockstep_time_waits(mode):
    p = running(mode)
    p.on_command(1, TORQUE, False, DT)
    got = p.set_active(False, DT)
    assert _events(got) == [Event.PLANT_INACTIVE] and p.set_active(False, DT) == []
    step = p.tick(DT)
    if mode is Mode.LOCKSTEP:
        assert step is None                             # its command is there: time waits all the same
        assert 'inactive' in p.check_wait(10.0).reports[0].message
    else:
        assert step is not None and step.torque is None
    assert _events(p.set_active(True, 2 * DT)) == [Event.BRAKES_RELEASED]
    step = p.tick(2 * DT)
    assert step is not None and step.torque is not None


def _activation(mode=Mode.FREE_RUN):
    return ControllerActivation(lambda: ControllerSupervisor(ControllerSettings(mode), SC.gains, N, DELAY))


def test_deactivating_asks_the_brakes_for_the_newest_state_and_activating_starts_afresh():
    life = _activation()
    assert life.deactivate().commands == []            # never active: nothing to send
    first = life.activate()
    assert first.pid is None                            # the first activation: a process's first engagement
    from cdpr_model.control.controller import PidState
    first.pid = PidState(np.zeros(N))
    first.newest_state = 41                             # as after the states of ticks 0 .. 41
    out = life.deactivate()
    assert [(c.tick, c.brake, c.safe_stop) for c in out.commands] == [(41, True, False)]
    assert np.all(out.commands[0].torque == 0.0)
    assert _events(out.reports) == [Event.CONTROLLER_INACTIVE] and not life.active
    assert life.deactivate().commands == []            # once
    first.pid.saturations = 7                           # clamped winch-ticks so far
    second = life.activate()
    assert second is not first and second.phase is Phase.IDLE and second.newest_state == -1
    assert second.saturations == 7                      # engaged before: the count goes on, 'rejoined' said
    assert effort_of(out.commands[0]) is None           # ros2_control: no zero effort before the brakes hold
    regular = out.commands[0]._replace(brake=False, torque=np.full(N, -0.2))
    assert np.array_equal(effort_of(regular), regular.torque)
    line = BrakeLine(N)                                 # the brake line while inactive
    assert _events(line.update(second, active=False)) == [Event.BRAKE_LINE_ENGAGED] and line.engaged
    assert _events(line.update(second, active=True)) == [Event.BRAKE_LINE_RELEASED] and not line.engaged


@pytest.mark.parametrize('mode', list(Mode))
def test_a_controller_deactivated_mid_motion_brakes_the_plant_and_activated_rejoins_to_the_goal(mode):
    off, on = 2.5, 3.5                                  # s: mid motion (drums at speed), for 1 s
    log = simulate_supervised(SHORT, SHORT_PLANT, SHORT_INPUTS, SHORT.y0, SHORT.zeta0,
                              PlantSettings(mode, N, DELAY, DT), ControllerSettings(mode),
                              Faults(inactive=(off, on)))
    braked = np.flatnonzero(log.braked)
    assert braked.size and braked[0] == round(off / DT) + 1    # from the tick after the brake command
    assert len(log.events(Event.CONTROLLER_INACTIVE)) == 1 and len(log.events(Event.BRAKES_ASKED)) == 1
    released = log.events(Event.BRAKES_RELEASED)
    assert len(released) == 1 and braked[-1] == released[0].tick - 1      # to the first regular command
    if mode is Mode.FREE_RUN:
        assert log.time[braked[-1]] == pytest.approx(on, abs=2 * DT)   # held until activated
        assert abs(log.states[braked[-1], N:2 * N]).max() < 1e-12      # at rest on the brakes
        assert log.events(Event.REJOINING)
    else:                                               # time waited: one tick stepped braked
        assert braked.size == 1 and log.events(Event.WAITING_FOR_COMMAND)
    assert log.events(Event.REJOINED)
    assert log.slack_ticks.size == 0 and log.tensions.min() > 0.5
    final = log.states[-1][2 * N:2 * N + 3]
    assert np.max(np.abs(final - ROBOT.trajectory.goal)) < 1e-3


def test_the_inactive_fault_is_refused_over_ros2_control():
    from cdpr_model.control.joint_interface import JointOrder
    order = JointOrder.of(ROBOT.joint_names, ROBOT.joint_names)
    with pytest.raises(ValueError, match='cdpr interface'):
        simulate_supervised(SHORT, SHORT_PLANT, SHORT_INPUTS, SHORT.y0, SHORT.zeta0,
                            PlantSettings(Mode.FREE_RUN, N, DELAY, DT), ControllerSettings(Mode.FREE_RUN),
                            Faults(inactive=(1.0, 2.0)), joint_orders=(order, order))


def test_the_plant_supervisor_starts_active():
    p = PlantSupervisor(PlantSettings(Mode.LOCKSTEP, N, DELAY, DT), np.array(HOLD), 0.0)
    assert not p.inactive and p.set_active(True, 0.0) == []
