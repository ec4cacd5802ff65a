"""A node's /diagnostics health from its reports, in simulated time (cdpr_model.control.health).

A whole supervised e-stop run through it: tests/test_supervision.py.
"""

import math

import numpy as np
import pytest

from cdpr_model.control.events import Event, Level, Mode, Report
from cdpr_model.control.health import CONDITIONS, HOLD, Health
from cdpr_model.control.plant_supervisor import PlantSettings, PlantSupervisor
from cdpr_model.mechanics.robot import load_robot
from cdpr_ros.status import NodeEvent

ROBOT = load_robot('creator')
N = ROBOT.n_cables
DT = ROBOT.control.dt_feedback


def test_a_condition_lasts_until_its_end_event_and_a_one_off_fault_for_hold_seconds():
    h = Health()
    h.note(Report(NodeEvent.READY, Level.OK, 'up'), 0.0)
    assert h.status(0.0) == (Level.OK, 'ok')
    h.note(Report(Event.COMMAND_TIMEOUT, Level.WARN, 'no command for 0.5 s', 10), 1.0)
    assert h.status(100.0)[0] is Level.WARN                       # however long: the brakes still hold
    h.note(Report(Event.INPUT_REJECTED, Level.ERROR, 'state tick 3: position must be 3 finite numbers'), 2.0)
    level, message = h.status(2.0)
    assert level is Level.ERROR and message.startswith('input_rejected: state tick 3')
    assert message.endswith('(+1 more)')
    assert h.status(2.0 + HOLD - 1e-9)[0] is Level.ERROR and h.status(2.0 + HOLD)[0] is Level.WARN
    h.note(Report(Event.BRAKES_RELEASED, Level.OK, 'commands again'), 3.0)
    assert h.status(2.0 + HOLD) == (Level.OK, 'ok')
    assert h.counts == {'ready': 1, 'command_timeout': 1, 'input_rejected': 1, 'brakes_released': 1}


def test_every_condition_ends_on_an_event_that_is_not_a_fault_and_never_on_itself():
    for start, ends in CONDITIONS.items():
        assert ends and start not in ends, start
    h = Health()
    h.note(Report(Event.STATE_STALE, Level.WARN, 'no state for 0.25 s'), 0.0)
    h.note(Report(Event.RESUMED, Level.OK, 'fresh data'), 0.1)
    h.note(Report(Event.REJOINING, Level.WARN, 'joining over 1.2 s'), 0.1)
    assert h.status(10.0)[0] is Level.WARN           # an outage lasts until the controller has rejoined
    h.note(Report(Event.REJOINED, Level.OK, 'on the reference'), 1.3)
    assert h.status(10.0) == (Level.OK, 'ok')


def test_the_plant_supervisors_values_report_its_speed_and_lowest_tension():
    p = PlantSupervisor(PlantSettings(Mode.FREE_RUN, N, ROBOT.control.delay_ticks, DT), np.zeros(N), 0.0)
    p.on_command(0, [0.1] * N, False, 0.0)
    p.start(0.0)
    assert math.isnan(p.diagnostic_values(0.0)['tick rate (1/s)'])          # nothing to compare with yet
    for k in range(500):
        p.tick(k * DT)
        p.observe(p.k, [False] * N, [5.0 + k, 3.0 + k, 4.0])
    values = p.diagnostic_values(0.5)
    assert values['tick rate (1/s)'] == pytest.approx(1000.0, rel=1e-9) and values['mode'] == 'free_run'
    assert values['minimum tension (N)'] == 3.0 and values['slack ticks'] == 0
    assert p.diagnostic_values(0.6)['minimum tension (N)'] == math.inf     # a new period starts

