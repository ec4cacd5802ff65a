"""The safety table's fault matrix in simulated time: the supervisors alone, then the supervised loop."""

import math

import numpy as np
import pytest

from cdpr_model.control.controller_io import ControllerSettings, SafeBehaviour
from cdpr_model.control.controller_supervisor import ControllerSupervisor
from cdpr_model.control.events import Code, Event, Level, Mode
from cdpr_model.control.health import HOLD as HEALTH_HOLD, Health
from cdpr_model.control.plant_supervisor import ForeignCommands, PlantSettings, PlantSupervisor
from cdpr_model.control.validation import REFERENCE_ARRAYS
from cdpr_model.mechanics.robot import load_robot
from cdpr_model.mechanics.trajectory import point_to_point
from cdpr_model.reference.models import reference_trajectory
from cdpr_model.reference.scenario import SimSettings, build_scenario
from cdpr_model.simulation.closed_loop import simulate_closed_loop
from cdpr_model.study.outage import Faults, simulate_supervised

ROBOT = load_robot('creator')
SC = build_scenario(ROBOT, SimSettings())
PLANT = SC.true_plant()
N = PLANT.n
DT = ROBOT.control.dt_feedback
DELAY = ROBOT.control.delay_ticks
INPUTS = SC.loop_inputs(reference_trajectory(SC, 'elasto_static').q_ref)
HOLD = [-0.2] * N
_SPEC = ROBOT.trajectory
SHORT = build_scenario(ROBOT, SimSettings(), point_to_point(_SPEC.start, _SPEC.goal, _SPEC.duration, 1.0,
                                                            ROBOT.control.dt_feedforward, _SPEC.settle))
SHORT_PLANT = SHORT.true_plant()
SHORT_INPUTS = SHORT.loop_inputs(reference_trajectory(SHORT, 'elasto_static').q_ref)


def events(reports):
    return [r.event for r in reports]


def plant(mode, **kw):
    return PlantSupervisor(PlantSettings(mode, N, DELAY, DT, **kw), np.array(HOLD), 0.0)


def running(mode, **kw):
    """A plant that took command 0 and stepped tick 0."""
    p = plant(mode, **kw)
    p.on_command(0, [0.1] * N, False, 0.0)
    p.start(0.0)
    p.tick(0.0)
    return p


def controller(mode, **kw):
    return ControllerSupervisor(ControllerSettings(mode, **kw), SC.gains, N, DELAY)


def ref(q=40.0, zeta=-0.2):
    arrays = {f: [0.0] * N for f in REFERENCE_ARRAYS}
    arrays.update(q_ref=[q] * N, q_rg=[q] * N, zeta_rg=[zeta] * N, tensions=[4.0] * N)
    return arrays


def state(tick, q=40.0, braked=False, applied=HOLD):
    return (tick, {'position': [q] * N, 'velocity': [0.0] * N, 'applied_torque': list(applied)}, braked, None)


def test_every_emitters_codes_are_distinct_status_codes_and_levels_the_status_levels():
    from cdpr_model.control.joint_interface import JointEvent
    from cdpr_model.control.run_summary import RunEvent
    from cdpr_model.reference.goal_desk import GoalEvent
    from cdpr_msgs.msg import Status
    from cdpr_ros.status import NodeEvent
    assert [int(v) for v in Level] == [Status.OK, Status.WARN, Status.ERROR]
    kinds = {Event, JointEvent, RunEvent, GoalEvent, NodeEvent}
    assert set(Code.__subclasses__()) == kinds          # each emitter's codes, and no other
    codes = [c.value for kind in kinds for c in kind]
    assert len(set(codes)) == len(codes) and all(c == c.lower() for c in codes)


# ----------------------------------------------------------------------------------------------- plant

@pytest.mark.parametrize('mode', list(Mode))
@pytest.mark.parametrize('torque', [[0.1, math.nan, 0.1], [0.1, math.inf, 0.1], [0.1, 0.1]])
def test_plant_rejects_a_bad_command_and_never_applies_it(mode, torque):
    p = plant(mode)
    assert events(p.on_command(0, torque, False, 0.0)) == [Event.COMMAND_REJECTED]
    assert not p.has_command
    p.start(0.0)
    step = p.tick(0.0)                          # j_beta = 1: tick 0 holds the start torque anyway
    assert step is not None and np.allclose(step.torque, HOLD)
    step = p.tick(0.001)
    assert step is None if mode is Mode.LOCKSTEP else np.allclose(step.torque, HOLD)


def test_lockstep_waits_for_each_command_never_brakes_and_asks_again_while_it_waits():
    p = plant(Mode.LOCKSTEP, command_timeout=0.5, wait_period=0.1, wait_report=1.0)
    p.on_command(0, [0.3] * N, False, 0.0)
    p.start(0.0)
    assert p.tick(0.0).torque.tolist() == HOLD and p.tick(0.0).torque.tolist() == [0.3] * N
    # no command for tick 1: time stands still, whatever the wall clock says
    assert p.tick(0.05) is None
    assert p.check_wait(0.05).republish is False
    assert (
        p.check_wait(0.11).ticks == (1, 2)
        and not p.check_wait(0.15).republish
        and p.check_wait(0.25).republish
    )
    waits = [p.check_wait(t) for t in np.arange(0.3, 30.0, 0.05)]
    reports = [r for w in waits for r in w.reports]
    assert events(reports) == [Event.WAITING_FOR_COMMAND] and 'command of tick 1' in reports[0].message
    assert p.tick(30.0) is None and not p.braking     # still waiting, never braked
    p.on_command(1, [0.4] * N, False, 30.0)
    assert p.tick(30.0).torque.tolist() == [0.4] * N and p.k == 3


def test_free_run_holds_the_newest_older_command_for_a_late_one_and_counts_it():
    p = running(Mode.FREE_RUN)
    assert p.tick(0.001).torque.tolist() == [0.1] * N          # tick 1 applies command 0
    assert p.tick(0.002).torque.tolist() == [0.1] * N and p.late == 1   # command 1 is late: 0 is held
    p.on_command(2, [0.2] * N, False, 0.0025)
    assert p.tick(0.003).torque.tolist() == [0.2] * N and p.late == 1


def test_free_run_of_two_late_commands_arriving_in_one_tick_the_newer_is_held():
    p = running(Mode.FREE_RUN)
    p.tick(0.001)                                               # tick 1 applies command 0
    for t in (0.002, 0.003):                                    # commands 1 and 2 late: 0 held
        assert p.tick(t).torque.tolist() == [0.1] * N
    p.on_command(1, [0.15] * N, False, 0.0031)                  # both arrive within tick 3
    p.on_command(2, [0.2] * N, False, 0.0032)
    assert p.tick(0.004).torque.tolist() == [0.2] * N and p.late == 3   # 3 is late: the newest, 2
    assert p.commands == {}                                     # the older one is never applied


def test_free_run_brakes_after_command_timeout_and_a_command_releases_them():
    p = plant(Mode.FREE_RUN, command_timeout=0.5)
    p.on_command(0, [0.1] * N, False, 0.0)
    p.start(0.0)
    steps = [p.tick(k * DT) for k in range(600)]
    braked = [k for k, s in enumerate(steps) if s.torque is None]
    assert braked and braked[0] == 501 and braked == list(range(501, 600))   # 0.5 s after the last command
    assert events(steps[501].reports) == [Event.COMMAND_TIMEOUT]
    assert events(p.on_command(599, [0.1] * N, False, 0.6)) == [Event.BRAKES_RELEASED]
    assert p.tick(0.6).torque is not None


def test_free_run_drops_a_command_more_than_command_timeout_late_and_it_does_not_release_the_brakes():
    p = plant(Mode.FREE_RUN, command_timeout=0.5)
    p.on_command(0, [0.1] * N, False, 0.0)
    p.start(0.0)
    for k in range(700):
        p.tick(k * DT)
    assert p.braking
    reports = p.on_command(100, [5.0] * N, False, 0.7)        # from before a stall: 0.6 s late
    assert events(reports) == [Event.COMMAND_TOO_OLD] and p.too_old == 1
    assert p.braking and p.tick(0.7).torque is None           # not applied, brakes still on


@pytest.mark.parametrize('mode', list(Mode))
def test_a_safe_stop_is_held_until_regular_commands_return(mode):
    p = running(mode)
    p.tick(0.001)
    reports = p.on_command(1, [-0.3] * N, True, 0.0015)
    if mode is Mode.FREE_RUN:                 # held from the next tick on, whatever its tick
        assert events(reports) == [Event.SAFE_STOP]
        assert [p.tick(t).torque.tolist() for t in (0.002, 0.003)] == [[-0.3] * N] * 2
        assert events(p.on_command(3, [0.2] * N, False, 0.0035)) == [Event.RESUMED]
        assert p.tick(0.004).torque.tolist() == [0.2] * N
    else:                                     # lockstep: the safe torque is the command of its tick
        assert reports == [] and p.tick(0.002).torque.tolist() == [-0.3] * N and p.tick(0.003) is None


@pytest.mark.parametrize('mode', list(Mode))
def test_estop_brakes_every_tick_in_either_mode_until_reset(mode):
    p = running(mode)
    assert events(p.estop(0.0005)) == [Event.ESTOP] and p.estop(0.0006) == []
    for k in range(1, 5):
        p.on_command(k, [0.1] * N, False, k * DT)          # the controller keeps answering
        assert p.tick(k * DT).torque is None
    assert events(p.estop_reset(0.005)) == [Event.ESTOP_RESET] and not p.braking
    p.on_command(5, [0.1] * N, False, 0.005)
    assert p.tick(0.005).torque is not None


def test_slack_is_reported_when_it_starts_and_when_it_ends():
    p = plant(Mode.LOCKSTEP)
    assert p.observe(0, [False] * N) == []
    assert events(p.observe(1, [False, True, False])) == [Event.CABLE_SLACK]
    assert p.observe(2, [False, True, False]) == []
    assert events(p.observe(3, [False] * N)) == [Event.CABLES_TAUT]


@pytest.mark.parametrize('mode', list(Mode))
def test_every_applied_torque_is_clamped_at_torque_max_and_saturation_is_reported(mode):
    p = plant(mode, torque_max=5.0)
    p.start(0.0)
    p.on_command(0, [1e9, -2.0, -1e9], False, 0.0)
    p.on_command(1, [1.0, 1.0, 1.0], False, 0.0)
    p.tick(0.0)
    step = p.tick(0.001)
    assert step.torque.tolist() == [5.0, -2.0, -5.0] and step.saturated.tolist() == [True, False, True]
    assert events(step.reports) == [Event.COMMAND_SATURATED] and p.saturated_ticks == 2
    step = p.tick(0.002)
    assert events(step.reports) == [Event.COMMAND_UNSATURATED] and not step.saturated.any()


@pytest.mark.parametrize('foreign, braked', [(ForeignCommands.IGNORE, False), (ForeignCommands.BRAKE, True)])
def test_commands_from_another_source_are_dropped_and_named(foreign, braked):
    p = plant(Mode.FREE_RUN, controller='/cdpr/pid_controller', foreign_commands=foreign)
    p.on_command(0, [0.1] * N, False, 0.0, '/cdpr/pid_controller')
    p.start(0.0)
    p.tick(0.0)
    reports = p.on_command(1, [1e9] * N, False, 0.0005, '/rogue')
    assert Event.MULTIPLE_COMMAND_PUBLISHERS in events(reports) and '/rogue' in reports[0].message
    assert p.on_command(1, [1e9] * N, False, 0.0006, '/rogue') == [] and p.foreign == 2  # named once, counted

    step = p.tick(0.001)
    assert (step.torque is None) == braked and (braked or step.torque.tolist() == [0.1] * N)
    assert events(p.check_publishers(['/cdpr/pid_controller', '/rogue', '/other'])) == [
        Event.MULTIPLE_COMMAND_PUBLISHERS
    ]
    assert p.check_publishers(['/cdpr/pid_controller', '/rogue', '/other']) == []


def test_a_tension_above_tension_max_is_reported_when_it_starts_and_ends():
    p = plant(Mode.LOCKSTEP, tension_max=(100.0,) * N)
    assert p.observe(0, [False] * N, [50.0] * N) == []
    reports = p.observe(1, [False] * N, [50.0, 120.0, 50.0])
    assert events(reports) == [Event.TENSION_LIMIT] and 'cables [1]' in reports[0].message
    assert events(p.observe(2, [False] * N, [50.0] * N)) == [Event.TENSIONS_WITHIN_LIMIT]


# ------------------------------------------------------------------------------------------ controller

@pytest.mark.parametrize('mode', list(Mode))
def test_controller_rejects_bad_arrays_by_name_and_commands_nothing_from_them(mode):
    c = controller(mode)
    for field in REFERENCE_ARRAYS:
        bad = ref()
        bad[field] = [0.0, math.nan, 0.0]
        out = c.on_reference(0, bad, 0.0)
        assert (
            events(out.reports) == [Event.INPUT_REJECTED]
            and f'{field} must be 3 finite' in out.reports[0].message
        )
    for field in ('position', 'velocity', 'applied_torque'):
        tick, arrays, braked, stamp = state(0)
        arrays[field] = arrays[field][:2]
        out = c.on_states([(tick, arrays, braked, stamp)], 0.0)
        assert events(out.reports) == [Event.INPUT_REJECTED] and out.commands == []
    assert c.on_states([state(0)], 0.0).commands == []          # good state, but no good reference yet: waits
    out = c.on_reference(0, ref(), 0.0)
    assert len(out.commands) == 1 and np.allclose(
        out.commands[0].torque, HOLD
    )  # bumpless from the held torque


def test_a_repeated_state_is_answered_again_without_integrating_twice():
    c = controller(Mode.LOCKSTEP)
    c.on_reference(0, ref(), 0.0)
    c.on_reference(1, ref(q=40.01), 0.0)
    first = c.on_states([state(0)], 0.0).commands
    second = c.on_states([state(1)], 0.001).commands
    integral = c.pid.integral.copy()
    again = c.on_states([state(1)], 0.1).commands
    assert [x.tick for x in again] == [0, 1] and again[-1] is second[0] and again[0] is first[0]
    assert np.array_equal(c.pid.integral, integral)                  # not integrated twice
    c.on_reference(2, ref(q=40.01), 0.1)
    c.on_states([state(2)], 0.1)
    assert np.allclose(c.pid.integral - integral, 0.01 * DT)         # a new tick is (e = 0.01 rad)


@pytest.mark.parametrize('behaviour, torque', [(SafeBehaviour.HOLD, HOLD), (SafeBehaviour.ZERO, [0.0] * N)])
def test_free_run_stale_states_give_the_safe_torque_and_fresh_data_resumes(behaviour, torque):
    c = controller(Mode.FREE_RUN, state_timeout=0.25, safe_behaviour=behaviour)
    c.on_reference(0, ref(), 0.0)
    c.on_states([state(0)], 0.0)
    assert c.check(0.2).commands == []
    out = c.check(0.26)
    assert events(out.reports) == [Event.STATE_STALE] and out.commands[0].safe_stop
    assert np.allclose(out.commands[0].torque, torque)
    assert (
        c.check(0.3).reports == [] and c.check(0.3).commands[0].safe_stop
    )  # said once, commanded every look
    c.on_reference(1, ref(), 0.3)
    out = c.on_states([state(1)], 0.3)
    assert Event.RESUMED in events(out.reports) and not out.commands[-1].safe_stop


def test_free_run_a_state_waiting_for_its_reference_gives_reference_stale():
    c = controller(Mode.FREE_RUN, reference_timeout=0.5, state_timeout=10.0)
    c.on_reference(0, ref(), 0.0)
    c.on_states([state(0)], 0.0)
    c.on_states([state(1)], 0.001)                 # no reference 1
    assert c.check(0.4).reports == []
    out = c.check(0.6)
    assert events(out.reports) == [Event.REFERENCE_STALE] and 'tick 1' in out.reports[0].message


@pytest.mark.parametrize('late', ['braked', 'tracking_error'])
def test_free_run_a_waiting_state_answered_without_the_pid_law_leaves_no_stale_wait(late):
    # Its reference came, and the braked / tracking-error answer (which returns before the PID law)
    # left the wait's start behind with no state waiting: the watchdog then crashed the controller
    # (max() of no waiting tick; seen on a loaded machine in free-run).
    c = controller(Mode.FREE_RUN, reference_timeout=0.5, state_timeout=10.0, max_error=1.0)
    c.on_reference(0, ref(), 0.0)
    c.on_states([state(0)], 0.0)
    c.on_states([state(1, braked=late == 'braked', q=40.0 if late == 'braked' else 45.0)], 0.001)
    out = c.on_reference(1, ref(), 0.002)           # the waiting state 1 is answered now
    assert [cmd.tick for cmd in out.commands] == [1]
    assert c.check(0.6).reports == [] and c.check(0.6).commands == []


def test_lockstep_has_no_wall_clock_rule():
    c = controller(Mode.LOCKSTEP, state_timeout=0.25, reference_timeout=0.5)
    c.on_reference(0, ref(), 0.0)
    c.on_states([state(0)], 0.0)
    c.on_states([state(1)], 0.001)
    assert c.check(1e6).commands == [] and c.check(1e6).reports == []


def test_a_state_gap_engages_afresh_from_the_winches_as_they_are():
    c = controller(Mode.FREE_RUN, state_timeout=0.25)
    for k in (0, 1):
        c.on_reference(k, ref(), 0.0)
        c.on_states([state(k)], k * DT)
    c.on_reference(700, ref(q=41.0), 0.7)
    out = c.on_states([state(700, q=40.0, applied=[-0.5] * N)], 0.7)   # 0.7 s later, 1 rad from the reference
    assert events(out.reports) == [Event.STATE_GAP, Event.REJOINING]
    assert np.allclose(out.commands[0].torque, [-0.5] * N)               # bumpless: the applied torque


def test_a_second_state_publisher_is_reported():
    c = controller(Mode.FREE_RUN)
    assert c.check_publishers(['/cdpr/elastic_plant']) == []
    reports = c.check_publishers(['/cdpr/elastic_plant', '/fake'])
    assert events(reports) == [Event.MULTIPLE_STATE_PUBLISHERS] and '/fake' in reports[0].message
    assert c.check_publishers(['/fake', '/cdpr/elastic_plant']) == []


def test_only_the_newest_queued_states_are_answered():
    c = controller(Mode.FREE_RUN)
    for k in range(10):
        c.on_reference(k, ref(), 0.0)
    out = c.on_states([state(k) for k in range(10)], 0.0)
    assert events(out.reports)[0] is Event.STATES_SKIPPED and [x.tick for x in out.commands] == [8, 9]


def test_skipped_states_are_reported_at_once_then_summed_once_per_report_period():
    c = controller(Mode.FREE_RUN)                   # report_period 1 s = 1000 ticks
    for k in range(3200):
        c.on_reference(k, ref(), 0.0)
    reports = []
    for k in range(0, 2400, 4):                     # four queued states at a time: two of them skipped
        reports += [r for r in c.on_states([state(k + i) for i in range(4)], 0.0).reports
                    if r.event is Event.STATES_SKIPPED]
    for k in range(2400, 3100):                     # then none skipped; the remainder still comes out
        reports += [r for r in c.on_states([state(k)], 0.0).reports if r.event is Event.STATES_SKIPPED]
    assert [r.tick for r in reports] == [3, 1003, 2003, 3003]
    counts = [int(r.figures()['states']) for r in reports]
    assert counts[0] == 2 and sum(counts) == 2 * 600      # every skipped state counted once
    assert (reports[1].figures()['first_tick'], reports[1].figures()['last_tick']) == (4, 1001)
    assert reports[0].message.startswith('2 queued actuator states (ticks 0..1) skipped')   # for people


def test_a_tracking_error_gives_the_safe_torque_until_the_error_is_back_under():
    c = controller(Mode.LOCKSTEP, max_error=2.0)
    c.on_reference(0, ref(), 0.0)
    c.on_states([state(0)], 0.0)
    c.on_reference(1, ref(), 0.0)
    out = c.on_states([state(1, q=37.0)], 0.001)  # blocked 3 rad away
    assert (
        events(out.reports) == [Event.TRACKING_ERROR]
        and out.commands[0].safe_stop
        and out.commands[0].tick == 1
    )
    assert np.allclose(out.commands[0].torque, HOLD)
    c.on_reference(2, ref(), 0.0)
    out = c.on_states([state(2)], 0.002)
    assert events(out.reports) == [Event.RESUMED] and not out.commands[0].safe_stop


def test_braked_drums_get_the_brakes_torque_and_the_first_free_tick_engages_afresh():
    c = controller(Mode.FREE_RUN)
    c.on_reference(0, ref(), 0.0)
    c.on_states([state(0)], 0.0)
    for k in (1, 2):
        c.on_reference(k, ref(q=41.0), 0.0)
        out = c.on_states([state(k, braked=True, applied=[-0.7] * N)], k * DT)
        assert np.allclose(out.commands[0].torque, [-0.7] * N) and not out.commands[0].safe_stop
    c.on_reference(3, ref(q=41.0), 0.0)
    out = c.on_states([state(3, applied=[-0.7] * N)], 3 * DT)
    assert events(out.reports) == [Event.REJOINING] and np.allclose(out.commands[0].torque, [-0.7] * N)


def test_a_release_on_the_reference_reports_rejoined_at_once_without_a_ramp():
    # e.g. an e-stop pressed after the motion ended: every disengagement ends in one 'rejoined'
    c = controller(Mode.FREE_RUN)
    c.on_reference(0, ref(), 0.0)
    assert events(c.on_states([state(0)], 0.0).reports) == []            # the first engagement: silent
    c.on_reference(1, ref(), 0.0)
    c.on_states([state(1, braked=True)], DT)
    c.on_reference(2, ref(), 0.0)
    out = c.on_states([state(2)], 2 * DT)
    assert events(out.reports) == [Event.REJOINED] and c.ramp is None


# ------------------------------------------------------------------------------- the supervised loop

def run(mode, faults=None, **kw):
    return simulate_supervised(SC, PLANT, INPUTS, SC.y0, SC.zeta0, PlantSettings(mode, N, DELAY, DT),
                               ControllerSettings(mode), faults or Faults(), **kw)


@pytest.mark.parametrize('mode', list(Mode))
def test_without_faults_the_supervisors_pass_every_command_through_unchanged(mode):
    offline = simulate_closed_loop(PLANT, SC.gains, INPUTS, SC.y0, SC.zeta0, DELAY)
    log = run(mode)
    assert log.reports == []
    assert np.array_equal(log.states, offline.states)
    assert np.array_equal(np.array([log.commands[k] for k in range(len(log.states))]), offline.torques)


def test_lockstep_is_deterministic_through_lost_messages_and_a_stalled_controller():
    clean = run(Mode.LOCKSTEP)
    faults = Faults(
        lost_commands=frozenset({0, 1500, 1501, 4000}), lost_states=frozenset({2000, 6000}), stall=(3.0, 2.0)
    )
    log = run(Mode.LOCKSTEP, faults)
    assert np.array_equal(log.states, clean.states)               # the same run, only later
    assert log.time[-1] > clean.time[-1] + 2.0
    waits = log.events(Event.WAITING_FOR_COMMAND)
    assert len(waits) == 1  # the 2 s stall is reported; each lost message healed within wait_report
    assert not log.events(Event.COMMAND_TIMEOUT) and not log.braked.any()


def test_free_run_lost_commands_are_late_ticks_and_tracking_stays_close():
    lost = frozenset(range(1000, 8000, 50))
    log = run(Mode.FREE_RUN, Faults(lost_commands=lost))
    clean = run(Mode.FREE_RUN)
    off = 2 * N
    assert log.slack_ticks.size == 0 and not log.braked.any()
    assert np.max(np.abs(log.states[:, off:off + 3] - clean.states[:, off:off + 3])) < 1e-4    # m


# The brakes engage at a moment the scheduler picks (a process test cannot choose it): wherever in the
# 3 s motion (2 s to 5 s) they engage, 0.5 s to 2.5 s into it, they stop every drum within v / a and no
# cable slackens. (A dead controller's brakes engage command_timeout = 0.5 s after it went.)
@pytest.mark.parametrize(('fault', 'at'), [('estop', 2.5), ('estop', 3.5), ('estop', 4.5),
                                           ('dead_controller', 2.4), ('dead_controller', 3.2),
                                           ('dead_controller', 4.0)])
def test_braking_anywhere_in_the_motion_stops_every_drum_within_v_over_a_holds_it_and_slackens_nothing(
    fault, at
):
    a = 20.0                                                          # rad/s^2, brake_deceleration
    if fault == 'estop':
        faults, first_expected = Faults(estop=(at, math.inf)), round(at / DT)
    else:
        faults, first_expected = Faults(lost_at=at), round((at + 0.5) / DT) + 1   # command_timeout 0.5 s
    ticks = first_expected + 700
    log = run(Mode.FREE_RUN, faults, ticks=ticks, brake_deceleration=a)
    braked = np.flatnonzero(log.braked)
    first = braked[0]
    # (to a tick: the simulated wall time is a sum of ticks)
    assert abs(first - first_expected) <= 1 and braked.size == ticks - first     # for good
    speeds = np.abs(log.states[:, N:2 * N])
    v = speeds[first].max()
    assert v > 0.5                                                    # rad/s: it was moving
    stopped = first + math.ceil(v / a / DT)
    assert np.all(speeds[stopped:] < 1e-12) and speeds[stopped - 2].max() > 1e-3
    assert np.all(np.diff(speeds[first:stopped + 1].max(axis=1)) <= a * DT + 1e-9)       # never faster than a
    q = log.states[stopped:, :N]
    assert np.max(np.abs(q - q[0])) < 1e-12                           # held
    assert log.slack_ticks.size == 0 and log.tensions.min() > 0.5
    event = Event.ESTOP if fault == 'estop' else Event.COMMAND_TIMEOUT
    assert len(log.events(event)) == 1


# A stall or a restart lands where the scheduler puts it: across the motion (2 s to 5 s), short of
# command_timeout (the winches hold the last torque) and past it (braked). At rejoin_speed 2 rad/s a
# stall of 0.27 s at 2.0 or 2.25 s slackened a cable after the catch-up (4 of 90 stalls and restarts
# from 2.0 s to 5.0 s, 2026-12-20); at the default 1 rad/s none did.
@pytest.mark.parametrize('at', [2.0, 2.25, 2.6, 3.5])
@pytest.mark.parametrize('outage', [0.27, 0.7, 1.5])
def test_a_stalled_or_restarted_controller_rejoins_without_slack_and_reaches_the_goal(at, outage):
    # restarts from 2.45 s on, 0.2 to 1.5 s later: tests/test_plant_closed_loop.py
    restart = [Faults(lost_at=at, back_at=at + outage)] if at < 2.45 else []
    for faults in [Faults(stall=(at, outage)), *restart]:
        # the motion with 1 s at the goal (not 3): the run goes on 2 s past the rejoin
        log = simulate_supervised(SHORT, SHORT_PLANT, SHORT_INPUTS, SHORT.y0, SHORT.zeta0,
                                  PlantSettings(Mode.FREE_RUN, N, DELAY, DT),
                                  ControllerSettings(Mode.FREE_RUN), faults)
        assert log.braked.any() == (outage > 0.5)                  # command_timeout
        assert bool(log.events(Event.BRAKES_RELEASED)) == (outage > 0.5)
        assert log.events(Event.REJOINING) and log.events(Event.REJOINED)
        if faults.stall is not None:
            assert log.events(Event.STATE_GAP)                      # it noticed it was held up
        assert log.slack_ticks.size == 0 and log.tensions.min() > 0.5, (faults, log.tensions.min())
        final = log.states[-1][2 * N:2 * N + 3]
        assert np.max(np.abs(final - ROBOT.trajectory.goal)) < 1e-3, faults


@pytest.mark.parametrize('mode', list(Mode))
def test_estop_mid_motion_holds_the_platform_and_the_reset_rejoins(mode):
    log = run(mode, Faults(estop=(3.0, 4.5)))
    braked = np.flatnonzero(log.braked)
    assert braked.size and log.events(Event.ESTOP) and log.events(Event.ESTOP_RESET)
    speeds = np.abs(log.states[:, N:2 * N]).max(axis=1)
    stopped = braked[0] + math.ceil(speeds[braked[0]] / 20.0 / DT)  # brake_deceleration
    assert speeds[braked[0]] > 1.0 and np.all(
        speeds[stopped : braked[-1] + 1] < 1e-12
    )  # at rest at once, held
    assert log.events(Event.REJOINING) and log.events(Event.REJOINED) and log.slack_ticks.size == 0
    final = log.states[-1][2 * N:2 * N + 3]
    assert np.max(np.abs(final - ROBOT.trajectory.goal)) < 1e-3
    # the nodes' /diagnostics (cdpr_model.control.health): the plant's shows the e-stop while it holds,
    # and every condition has ended by the end of the run
    health = {'plant': Health(), 'controller': Health()}
    levels = {}
    for source, report in log.reports:                # each at the simulated time of its tick
        now = float(log.time[min(report.tick, len(log.time) - 1)])
        health[source].note(report, now)
        levels[(source, report.event)] = health[source].status(now)[0]
    assert levels[('plant', Event.ESTOP)] is Level.WARN and levels[('plant', Event.ESTOP_RESET)] is Level.OK
    end = float(log.time[-1]) + HEALTH_HOLD
    assert {s: h.status(end) for s, h in health.items()} == {s: (Level.OK, 'ok') for s in health}


def _limited_robot(floor_z=-math.inf, length_max=math.inf):
    from dataclasses import replace
    cables = tuple(replace(c, length_max=length_max) for c in ROBOT.cables)
    return replace(ROBOT, cables=cables, floor_z=floor_z)


def _drive(robot, torque, ticks, source='/rogue', controller=''):
    """The plant alone under one command per tick from ``source``: (states, steps, reports)."""
    from cdpr_model.simulation.plant import actuate, make_plant_model, plant_outputs
    model = make_plant_model(robot)
    settings = PlantSettings(Mode.FREE_RUN, N, DELAY, DT, torque_max=robot.actuator.torque_max,
                             tension_max=tuple(robot.tension_max), controller=controller)
    p = PlantSupervisor(settings, SC.zeta0, 0.0)
    y, reports, states, steps = SC.y0.copy(), [], [], []
    reports += p.on_command(0, SC.zeta0.tolist(), False, 0.0, source)
    p.start(0.0)
    for k in range(ticks):
        reports += p.on_command(k, list(torque), False, k * DT, source)
        step = p.tick(k * DT)
        reports += step.reports
        y, _ = actuate(model, y, step.torque, 20.0, DT)
        out = plant_outputs(model, y)
        reports += p.observe(k + 1, out.slack, out.tensions, out.end_stop, out.on_floor)
        states.append(y)
        steps.append(step)
    return np.array(states), steps, reports


def test_a_rogue_1e9_n_m_command_is_clamped_and_the_platform_comes_to_rest_on_the_floor():
    robot = _limited_robot(floor_z=0.5)
    states, steps, reports = _drive(robot, [1e9] * N, 2000)          # arbitration off: every source applies
    assert max(np.max(np.abs(s.torque)) for s in steps) <= robot.actuator.torque_max
    assert all(s.saturated.all() for s in steps[2:])               # (ticks 0 and 1 hold the start torque)
    z = states[:, 2 * N + 2]
    assert (
        z.min() >= 0.5 and z[-1] == 0.5 and np.all(states[-200:, 2 * N + 3 : 2 * N + 6] == 0.0)
    )  # at rest on it
    assert Event.FLOOR_CONTACT in events(reports) and Event.COMMAND_SATURATED in events(reports)


def test_a_drum_at_its_end_stop_holds_there():
    l0 = float(np.max(SC.plant.chi * SC.y0[:N]))
    robot = _limited_robot(length_max=l0 + 0.05)  # 5 cm of cable left on the longest drum
    states, _, reports = _drive(robot, [5.0] * N, 1500)
    q_max = (l0 + 0.05) / robot.actuator.chi
    q = states[:, :N]
    assert q.max() <= q_max and np.isclose(q[-1].max(), q_max)
    i = int(np.argmax(q[-1]))
    assert np.all(q[-300:, i] == q_max) and np.all(states[-300:, N + i] == 0.0)
    assert Event.DRUM_END_STOP in events(reports)


def test_commands_of_a_rogue_source_are_never_applied_with_arbitration_on():
    _, steps, reports = _drive(ROBOT, [1e9] * N, 50, source='/rogue', controller='/cdpr/pid_controller')
    assert all(np.allclose(s.torque, SC.zeta0) or s.torque is None for s in steps)
    assert events(reports).count(Event.MULTIPLE_COMMAND_PUBLISHERS) == 1


def test_a_motion_past_a_drum_end_stop_is_rejected_naming_the_cable_and_the_bound():
    from dataclasses import replace

    from cdpr_model.control.feedforward import InfeasibleTrajectoryError
    shortest = float(SC.rigid.lengths.min())                             # the motion winds a cable in to this
    robot = replace(ROBOT, cables=tuple(replace(c, length_min=shortest + 0.01) for c in ROBOT.cables))
    with pytest.raises(InfeasibleTrajectoryError, match=r'length .* outside \[length_min, length_max\]'):
        build_scenario(robot, SimSettings())


def test_the_safe_hold_torque_is_clamped_at_torque_max_like_every_command():
    c = controller(Mode.FREE_RUN)
    c.on_reference(0, ref(zeta=-1e6), 0.0)                  # within MAX_MAGNITUDE, far beyond torque_max
    c.on_states([state(0)], 0.0)
    out = c.check(10.0)                                     # no state for 10 s: the watchdog's safe stop
    safe = [x for x in out.commands if x.safe_stop]
    assert safe and np.all(np.abs(safe[0].torque) <= SC.gains.torque_max) and np.all(safe[0].saturated)
