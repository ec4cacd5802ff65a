"""The feed-forward's goals without ROS: offered, superseded, switched to, deferred, reached, by stamp."""

import threading

import numpy as np
import pytest

from cdpr_model.control.events import Level
from cdpr_model.control.goal_timing import SwitchPlanner, SwitchSettings
from cdpr_model.mechanics.goals import GoalLimits, retarget
from cdpr_model.mechanics.robot import load_robot
from cdpr_model.reference.generator import ReferenceGenerator
from cdpr_model.reference.goal_desk import GoalDesk, GoalEvent, GoalName
from cdpr_model.reference.scenario import SimSettings, default_trajectory

CREATOR = load_robot('creator')
LIMITS = GoalLimits(0.5, 1.0, 0.0)
UP = np.array([0.299, -0.047, 1.0])


@pytest.fixture(scope='module')
def started():
    gen = ReferenceGenerator(CREATOR, SimSettings(), 'rigid')
    return gen, gen.start(default_trajectory(CREATOR))


def _name(sec):
    return GoalName('goal', sec, 5)


def _held(release):
    """A goal rule that waits for ``release`` in the worker thread: the test decides when it is ready."""
    def parse():
        def make(traj, switch):
            assert release.wait(10.0)
            return retarget(traj, switch, UP, LIMITS)
        return make
    return parse


def _poll_until_switched(desk, gen, motion, until):
    for _ in range(1000):
        new, reports = desk.poll(gen, motion, until, 0.0)
        if new is not None or reports:
            return new, reports
        threading.Event().wait(0.01)
    raise AssertionError('the goal never came back')


def test_a_goal_without_a_motion_or_with_a_bad_message_is_rejected_naming_it_and_nothing_waits(started):
    gen, motion = started
    desk = GoalDesk()
    [r] = desk.offer(_name(1), _held(threading.Event()), None, None, 0, 0.0)
    assert (r.event, r.level) == (GoalEvent.GOAL_REJECTED, Level.ERROR) and 'no present motion' in r.message

    def bad():
        raise ValueError("frame 'map' is not the robot base frame 'cdpr_base'")
    [r] = desk.offer(_name(2), bad, motion, gen, 0, 0.0)
    assert r.message == "goal stamped 2.000000005 s: frame 'map' is not the robot base frame 'cdpr_base'"
    assert r.figures() == {'goal_stamp_sec': 2.0, 'goal_stamp_nanosec': 5.0}
    assert desk.pending is None and desk.limit is None
    desk.close()


def test_a_goal_is_switched_to_once_computed_preempting_the_motion_and_reached_later(started):
    gen, motion = started
    desk, release = GoalDesk(), threading.Event()
    assert desk.offer(_name(3), _held(release), motion, gen, 1000, 0.0) == []
    switch = desk.limit
    assert switch is not None and switch > 1000                   # streamed no further while it computes
    assert desk.poll(gen, motion, 1000, 0.0) == (None, [])         # not ready, not late
    release.set()
    new, reports = _poll_until_switched(desk, gen, motion, 1000)
    # the motion ran on
    assert [r.event for r in reports] == [GoalEvent.GOAL_ACCEPTED, GoalEvent.GOAL_PREEMPTED]
    assert all(r.figures() == {'goal_stamp_sec': 3.0, 'goal_stamp_nanosec': 5.0} for r in reports)
    assert reports[0].tick == switch and new.end > switch and desk.pending is None
    assert desk.reached(range(switch, new.end)) == []             # not there yet
    [r] = desk.reached(range(new.end - 5, new.end + 95))
    assert r.event is GoalEvent.GOAL_REACHED and r.tick == new.end and r.figures()['goal_stamp_sec'] == 3.0
    assert desk.reached(range(new.end + 95, new.end + 195)) == []    # said once
    desk.close()


def test_a_second_goal_supersedes_one_still_computed_whose_result_is_never_used(started):
    gen, motion = started
    desk, first, second = GoalDesk(), threading.Event(), threading.Event()
    desk.offer(_name(4), _held(first), motion, gen, 1000, 0.0)
    [r] = desk.offer(_name(5), _held(second), motion, gen, 1000, 0.0)
    assert r.event is GoalEvent.GOAL_REJECTED and r.level is Level.WARN
    assert r.message == ('goal stamped 4.000000005 s: superseded by the goal stamped 5.000000005 s '
                         'before it was ready')
    first.set()
    second.set()
    _, reports = _poll_until_switched(desk, gen, motion, 1000)
    assert [r.figures()['goal_stamp_sec'] for r in reports] == [5.0, 5.0]
    desk.close()


def test_a_goal_late_for_its_switch_is_deferred_then_refused_after_max_deferrals(started):
    gen, motion = started
    planner = SwitchPlanner(SwitchSettings(max_deferrals=2))
    desk, release = GoalDesk(planner), threading.Event()
    desk.offer(_name(6), _held(release), motion, gen, 1000, 0.0)
    events = []
    for step in range(3):                     # the controller reaches each switch before the goal is ready
        planner.observe(desk.limit, float(step + 1))
        _, reports = desk.poll(gen, motion, desk.limit, float(step + 1))
        events += [(r.event, r.level) for r in reports]
    assert events == [(GoalEvent.GOAL_DEFERRED, Level.WARN)] * 2 + [(GoalEvent.GOAL_REJECTED, Level.ERROR)]
    assert desk.pending is None
    release.set()
    desk.close()
