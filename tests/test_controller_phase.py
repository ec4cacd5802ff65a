"""The controller's state machine, row by row of its table: each transition driven by real inputs."""

from collections.abc import Callable

import numpy as np
import pytest

from cdpr_model.control.controller_io import ControllerSettings
from cdpr_model.control.controller_phase import TRANSITIONS, Phase, PhaseMachine, Stimulus
from cdpr_model.control.controller_supervisor import ControllerSupervisor
from cdpr_model.control.events import Event, Mode
from cdpr_model.control.validation import REFERENCE_ARRAYS
from cdpr_model.mechanics.robot import load_robot
from cdpr_model.reference.scenario import SimSettings, build_scenario

ROBOT = load_robot('creator')
SC = build_scenario(ROBOT, SimSettings())
N = len(ROBOT.cables)
DT = ROBOT.control.dt_feedback
ON, AWAY, BLOCKED = 40.0, 41.0, 37.0       # rad: the drums on the reference, 1 rad from it, 3 rad from it


class Bench:
    """A free-run controller fed one state at a time, in simulated time; it keeps every transition."""

    def __init__(self) -> None:
        self.seen: list[tuple[Phase, Stimulus, Phase]] = []
        settings = ControllerSettings(Mode.FREE_RUN, state_timeout=0.25, max_error=2.0)
        self.c = ControllerSupervisor(settings, SC.gains, N, ROBOT.control.delay_ticks,
                                      observer=lambda *t: self.seen.append(t))
        self.tick, self.now, self.q_ref = -1, 0.0, ON
        self.events: list[Event] = []

    def state(self, q: float = ON, braked: bool = False, gap: bool = False) -> None:
        self.tick += 700 if gap else 1                   # 0.7 s: longer than state_timeout
        self.now += 0.7 if gap else DT
        arrays = {f: [0.0] * N for f in REFERENCE_ARRAYS}
        arrays.update(q_ref=[self.q_ref] * N, zeta_rg=[-0.2] * N, tensions=[4.0] * N)
        self.c.on_reference(self.tick, arrays, self.now)
        position = {'position': [q] * N, 'velocity': [0.0] * N, 'applied_torque': [-0.2] * N}
        self.take(self.c.on_states([(self.tick, position, braked, None)], self.now))

    def watchdog(self) -> None:
        self.now += 0.3
        self.take(self.c.check(self.now))

    def take(self, out) -> None:
        assert all(np.all(np.isfinite(cmd.torque)) for cmd in out.commands)
        self.events += [r.event for r in out.reports]

    def until_ramp_done(self, q: float) -> None:
        ramp = self.c.ramp
        assert ramp is not None
        while self.c.ramp is ramp:
            self.state(q)


def tracking(b: Bench) -> None:
    b.state(ON)


def rejoining(b: Bench) -> None:
    b.q_ref = AWAY
    b.state(ON)


def braked(b: Bench) -> None:
    tracking(b)
    b.state(ON, braked=True)


def safe_watchdog(b: Bench) -> None:
    tracking(b)
    b.watchdog()


def safe_error(b: Bench) -> None:
    tracking(b)
    b.state(BLOCKED)


def safe_error_ramping(b: Bench) -> None:
    rejoining(b)
    b.state(BLOCKED)


def idle(b: Bench) -> None:
    pass


def away(b: Bench, gap: bool = False) -> None:
    b.q_ref = AWAY
    b.state(ON, gap=gap)


P, S, E = Phase, Stimulus, Event
Step = Callable[[Bench], None]
# each row of TRANSITIONS: how to reach its phase, the input that is its stimulus, and what is said then
DRIVERS: dict[tuple[Phase, Stimulus], tuple[Step, Step, list[Event]]] = {
    (P.TRACKING, S.WATCHDOG): (tracking, Bench.watchdog, [E.STATE_STALE]),
    (P.REJOINING, S.WATCHDOG): (rejoining, Bench.watchdog, [E.STATE_STALE]),
    (P.SAFE, S.WATCHDOG): (safe_error, Bench.watchdog, [E.STATE_STALE]),
    (P.BRAKED, S.WATCHDOG): (braked, Bench.watchdog, [E.STATE_STALE]),
    (P.IDLE, S.BRAKED): (idle, lambda b: b.state(ON, braked=True), []),
    (P.TRACKING, S.BRAKED): (tracking, lambda b: b.state(ON, braked=True), []),
    (P.REJOINING, S.BRAKED): (rejoining, lambda b: b.state(ON, braked=True), []),
    (P.SAFE, S.BRAKED): (safe_watchdog, lambda b: b.state(ON, braked=True), []),
    (P.BRAKED, S.BRAKED): (braked, lambda b: b.state(ON, braked=True), []),
    (P.IDLE, S.ENGAGE_ON): (idle, lambda b: b.state(ON), []),          # the first engagement: silent
    (P.IDLE, S.ENGAGE_AWAY): (idle, away, [E.REJOINING]),
    (P.TRACKING, S.ENGAGE_ON): (tracking, lambda b: b.state(ON, gap=True), [E.STATE_GAP, E.REJOINED]),
    (P.TRACKING, S.ENGAGE_AWAY): (tracking, lambda b: away(b, gap=True), [E.STATE_GAP, E.REJOINING]),
    (P.REJOINING, S.ENGAGE_ON): (rejoining, lambda b: b.state(AWAY, gap=True), [E.STATE_GAP, E.REJOINED]),
    (P.REJOINING, S.ENGAGE_AWAY): (rejoining, lambda b: b.state(ON, gap=True), [E.STATE_GAP, E.REJOINING]),
    (P.SAFE, S.ENGAGE_ON): (safe_watchdog, lambda b: b.state(ON), [E.REJOINED, E.RESUMED]),
    (P.SAFE, S.ENGAGE_AWAY): (safe_watchdog, away, [E.REJOINING, E.RESUMED]),
    (P.BRAKED, S.ENGAGE_ON): (braked, lambda b: b.state(ON), [E.REJOINED]),
    (P.BRAKED, S.ENGAGE_AWAY): (braked, away, [E.REJOINING]),
    (P.REJOINING, S.RAMP_DONE): (rejoining, lambda b: b.until_ramp_done(ON), [E.REJOINED]),
    (P.SAFE, S.RAMP_DONE): (safe_error_ramping, lambda b: b.until_ramp_done(BLOCKED), [E.REJOINED]),
    (P.TRACKING, S.ERROR_OVER): (tracking, lambda b: b.state(BLOCKED), [E.TRACKING_ERROR]),
    (P.REJOINING, S.ERROR_OVER): (rejoining, lambda b: b.state(BLOCKED), [E.TRACKING_ERROR]),
    (P.SAFE, S.ERROR_OVER): (safe_error, lambda b: b.state(BLOCKED), []),   # said once
    (P.SAFE, S.ERROR_UNDER): (safe_error, lambda b: b.state(ON), [E.RESUMED]),
    (P.SAFE, S.ERROR_UNDER_RAMPING): (safe_error_ramping, lambda b: b.state(ON), [E.RESUMED]),
}


def test_every_transition_of_the_table_has_a_driver_and_no_driver_is_outside_it():
    assert set(DRIVERS) == set(TRANSITIONS)


@pytest.mark.parametrize('row', list(TRANSITIONS), ids=lambda r: f'{r[0]}-{r[1]}')
def test_each_transition_is_taken_by_its_input_and_says_what_the_table_means(row):
    reach, stimulus, said = DRIVERS[row]
    b = Bench()
    reach(b)
    assert b.c.phase is row[0]
    b.seen.clear()
    b.events.clear()
    stimulus(b)
    to = TRANSITIONS[row]
    assert (row[0], row[1], to) in b.seen
    assert b.c.phase is to and b.events == said
    assert b.c.diagnostic_values(b.now)['phase'] == to.value


def test_the_brake_line_and_diagnostics_follow_the_phase():
    b = Bench()
    safe_watchdog(b)
    values = b.c.diagnostic_values(b.now)
    assert (values['phase'], values['outage'], values['tracking']) == ('safe', 'state_stale', False)
    b.state(ON, braked=True)                          # the outage lasts through BRAKED ...
    assert b.c.outage is Event.STATE_STALE
    b.events.clear()
    b.state(ON)                                       # ... until the PID law runs again
    assert b.events == [E.REJOINED, E.RESUMED] and b.c.outage is None and b.c.phase is P.TRACKING


def test_a_transition_outside_the_table_is_refused():
    m = PhaseMachine()
    with pytest.raises(RuntimeError, match='no transition from idle on watchdog'):
        m.go(Stimulus.WATCHDOG)
    assert m.phase is Phase.IDLE


def test_a_random_walk_of_faults_never_asks_for_a_transition_outside_the_table():
    # 4,000 inputs drawn at random (seeded): the machine refuses (raises) any transition not a row
    rng = np.random.default_rng(7)
    b = Bench()
    inputs = [lambda: b.state(ON), lambda: b.state(AWAY), lambda: b.state(BLOCKED),
              lambda: b.state(ON, braked=True), lambda: b.state(ON, gap=True), b.watchdog,
              lambda: setattr(b, 'q_ref', AWAY if b.q_ref == ON else ON)]
    for k in rng.integers(0, len(inputs), 4000):
        inputs[k]()                                   # a transition outside the table raises here
        assert b.c.diagnostic_values(b.now)['phase'] == b.c.phase.value
    taken = {(a, s) for a, s, _ in b.seen}
    assert len(taken) >= 20, sorted(taken)           # the walk exercises the table (22 of 26 rows)
