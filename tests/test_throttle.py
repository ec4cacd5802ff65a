"""Repeated faults are throttled once, upstream of status and log, in simulated time."""

import math

from cdpr_model.control.events import Event, Level, Report
from cdpr_model.control.joint_interface import JointEvent, JointStateReader
from cdpr_model.control.throttle import ReportThrottle, kind_of
from cdpr_model.reference.goal_desk import GoalEvent

ROBOT = ('winch_1', 'winch_2', 'winch_3')


def stands_for(report):
    """How many reports a Report or a Status that went out stands for (its ``reports`` figure, else 1)."""
    if isinstance(report, Report):
        return int(report.figures().get('reports', 1))
    return int(dict(zip(report.keys, report.values, strict=True)).get('reports', 1))


def _count(report):
    return stands_for(report)


def test_a_fault_goes_out_at_once_then_at_most_once_a_period_with_the_count_it_stands_for():
    t = ReportThrottle(1.0)
    bad = Report(Event.INPUT_REJECTED, Level.ERROR, 'bad', 0)
    assert t.offer(bad, 10.0) == [bad]                                 # the first at once, as it is
    assert t.offer(bad, 10.2) == [] and t.offer(bad, 10.5) == [] and t.flush(10.9) == []
    [out] = t.flush(11.0)
    assert out.message == 'bad [2 such reports in 1.0 s]' and out.level is Level.ERROR
    assert out.figures() == {'reports': 2.0, 'over_s': 1.0}          # the same, for programs
    numbers = Report(Event.INPUT_REJECTED, Level.ERROR, "tick 12: winch_2 got [1.5e+06, -3, nan]", 12)
    assert kind_of(numbers) == (Event.INPUT_REJECTED, 'tick #: winch_# got [#, #, nan]')
    assert t.flush(12.5) == [] and t.offer(bad, 12.5) == [bad]          # quiet since: at once again


def test_the_newest_of_a_kind_goes_out_at_the_highest_level_kinds_apart_and_ok_never_held():
    t = ReportThrottle(1.0)
    t.offer(Report(Event.INPUT_REJECTED, Level.WARN, 'tick 1: q_ref is nan', 1), 0.0)
    t.offer(Report(Event.INPUT_REJECTED, Level.ERROR, 'tick 2: q_ref is nan', 2), 0.1)   # same kind: the
    t.offer(Report(Event.INPUT_REJECTED, Level.WARN, 'tick 3: q_ref is nan', 3), 0.2)    # numbers aside
    for other in (Report(JointEvent.JOINT_MISSING, Level.ERROR, 'tick 4: q_ref is nan', 4),   # another event
                  Report(Event.INPUT_REJECTED, Level.ERROR, 'tick 4: qd_ref is nan', 4),  # another field
                  Report(Event.INPUT_REJECTED, Level.ERROR, 'tick 4: q_ref is inf', 4)):  # another value
        assert t.offer(other, 0.3) == [other]                            # each its own kind and period
    ok = Report(Event.REJOINED, Level.OK, 'ok', 5)
    assert [t.offer(ok, 0.4), t.offer(ok, 0.5)] == [[ok], [ok]]
    # a fault arriving after the period carries what was held
    [out] = t.offer(Report(Event.INPUT_REJECTED, Level.WARN, 'tick 6: q_ref is nan', 6), 1.0)
    assert out.message == 'tick 6: q_ref is nan [3 such reports in 1.0 s]'
    assert (out.level, out.tick) == (Level.ERROR, 6)
    assert t.suppressed == 0


def test_the_answer_to_each_request_goes_out_at_once():
    t = ReportThrottle(1.0, answers={GoalEvent.GOAL_REJECTED})
    for k in range(5):
        bad = Report(GoalEvent.GOAL_REJECTED, Level.WARN, f'goal {k}: unreachable', 0)
        assert t.offer(bad, 0.01 * k) == [bad]
    plain = ReportThrottle(1.0)                       # not an answer there: a repeated fault is held
    assert plain.offer(bad, 0.0) == [bad] and plain.offer(bad, 0.01) == []


def test_ten_thousand_bad_joint_states_make_at_most_one_report_a_second_and_none_is_uncounted():
    # what the controller node does with each joint_states: the reader's rejection, then the throttle
    reader, throttle = JointStateReader(ROBOT, 0.001, 0.1), ReportThrottle()
    out = []
    for k in range(10_000):                                            # 10 s at 1 kHz, NaN positions
        now = 100.0 + 0.001 * k
        for r in reader.read(ROBOT, [math.nan] * 3, [], [], now, now):
            out += throttle.offer(r, now)
        if k % 250 == 0:
            out += throttle.flush(now)                                 # the node's 0.25 s flush timer
    out += throttle.flush(100.0 + 10.0 + 1.0)
    assert reader.rejected == 10_000
    assert 10 <= len(out) <= 12 and {r.event for r in out} == {Event.INPUT_REJECTED}
    assert sum(map(_count, out)) == 10_000 and throttle.suppressed == 0
    assert 'position of' in out[-1].message and 'is not finite' in out[-1].message
