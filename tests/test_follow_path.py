"""The follow_path action's rules in simulated time: outcomes from the desk's reports, and the smooth stop."""

import math

import numpy as np
import pytest

from cdpr_model.control.events import Level
from cdpr_model.mechanics.goals import GoalLimits, retarget, stop_goal
from cdpr_model.mechanics.robot import load_robot
from cdpr_model.reference.follow_path import FollowCode, FollowedGoal
from cdpr_model.reference.goal_desk import GoalEvent, GoalName
from cdpr_model.reference.scenario import default_trajectory

MINE, OTHER, STOP = GoalName('action', 10, 5), GoalName('goal', 11, 0), GoalName('stop', 12, 7)
DT = 0.001                  # s a sample: goal_reached at tick 900 is at 0.9 s


def _reached(goal):
    goal.on_report(MINE.report(GoalEvent.GOAL_ACCEPTED, Level.OK, 'from sample 40', 40))
    goal.on_report(MINE.report(GoalEvent.GOAL_REACHED, Level.OK, 'at the goal', 900))    # at 0.9 s


def test_a_reached_goal_is_judged_after_it_settles_against_its_tolerance():
    ok, far, untimed = FollowedGoal(MINE, 1e-3, DT), FollowedGoal(MINE, 1e-3, DT), FollowedGoal(MINE, 0.0, DT)
    for g in (ok, far, untimed):
        _reached(g)
        g.judge(1.2, 5e-3)                                  # 0.3 s after: not yet
        assert g.started and g.switch == 40 and g.outcome is None
    ok.judge(1.4, 0.4e-3)
    far.judge(1.4, 5e-3)
    untimed.judge(1.4, 5e-3)
    assert ok.outcome[0] is FollowCode.SUCCESS and untimed.outcome[0] is FollowCode.SUCCESS
    assert far.outcome[0] is FollowCode.GOAL_TOLERANCE_VIOLATED and '5.000 mm' in far.outcome[1]
    nan = FollowedGoal(MINE, 1e-3, DT)
    _reached(nan)
    nan.judge(2.0, math.nan)                                # no pose heard: not judged
    assert nan.outcome[0] is FollowCode.SUCCESS


def test_infeasible_preempted_and_faulted_goals_end_with_their_codes():
    infeasible = FollowedGoal(MINE, 0.0, DT)
    infeasible.on_report(MINE.report(GoalEvent.GOAL_REJECTED, Level.ERROR, 'cable 2 below tension_min'))
    assert infeasible.outcome == (FollowCode.INFEASIBLE, f'{MINE}cable 2 below tension_min')
    replaced = FollowedGoal(MINE, 0.0, DT)
    replaced.on_report(MINE.report(GoalEvent.GOAL_REJECTED, Level.WARN, 'a new trajectory replaced it'))
    assert replaced.outcome[0] is FollowCode.PREEMPTED
    preempted = FollowedGoal(MINE, 0.0, DT)
    preempted.on_report(OTHER.report(GoalEvent.GOAL_ACCEPTED, Level.OK, 'from sample 3', 3))
    assert preempted.outcome is None                        # not started yet: another goal's switch
    preempted.on_report(MINE.report(GoalEvent.GOAL_ACCEPTED, Level.OK, 'from sample 40', 40))
    preempted.on_report(OTHER.report(GoalEvent.GOAL_ACCEPTED, Level.OK, 'from sample 90', 90))
    assert preempted.outcome[0] is FollowCode.PREEMPTED
    faulted = FollowedGoal(MINE, 0.0, DT)
    faulted.on_phase('braked')
    assert faulted.outcome is None                          # before it started
    faulted.on_report(MINE.report(GoalEvent.GOAL_ACCEPTED, Level.OK, 'from sample 40', 40))
    faulted.on_phase('rejoining')
    assert faulted.outcome is None
    faulted.on_phase('safe')
    assert faulted.outcome[0] is FollowCode.CONTROLLER_FAULT


def test_a_cancel_ends_canceled_once_its_stop_is_reached_and_settled_not_at_its_own_end():
    g = FollowedGoal(MINE, 1e-3, DT)
    g.on_report(MINE.report(GoalEvent.GOAL_ACCEPTED, Level.OK, 'from sample 40', 40))
    g.stop = STOP
    g.on_report(STOP.report(GoalEvent.GOAL_ACCEPTED, Level.OK, 'from sample 200', 200))
    g.on_report(STOP.report(GoalEvent.GOAL_PREEMPTED, Level.OK, 'ends at 200', 200))
    assert g.outcome is None                                # its own stop does not preempt it
    g.on_report(STOP.report(GoalEvent.GOAL_REACHED, Level.OK, 'at rest', 400))     # at 0.4 s
    g.judge(0.95, 0.2)                                      # 0.2 m short of the goal: canceled, not judged
    assert g.outcome[0] is FollowCode.CANCELED


def test_the_stop_goal_brings_a_moving_motion_to_rest_within_the_deceleration():
    robot = load_robot('creator')
    traj = default_trajectory(robot)
    mid = int(np.argmax(np.abs(traj.twist[:, 2])))          # full speed, mid-motion
    a = 1.0
    v = traj.twist[mid, 2]
    stop = stop_goal(traj, mid, a)
    assert stop[2] - traj.pose[mid, 2] == pytest.approx(0.75 * v * abs(v) / a)
    stopped = retarget(traj, mid, stop, GoalLimits(max_acceleration=a))
    after = slice(mid, None)
    assert np.allclose(stopped.pose[-1], stop) and np.allclose(stopped.twist[-1], 0.0)
    assert np.all(stopped.twist[after, 2] * np.sign(v) >= -1e-9)          # m/s: no reversal
    assert np.max(np.abs(stopped.acceleration[after])) <= max(a, np.max(np.abs(traj.acceleration))) + 1e-9
    with pytest.raises(ValueError):
        stop_goal(traj, mid, 0.0)
