"""The follow_path action from an rclpy ActionClient, against the running node set (free-run, 4 ms CREATOR).

Its rules (outcomes, the smooth stop) are tested in simulated time: tests/test_follow_path.py.
"""

import time

import pytest
import rclpy
from action_msgs.msg import GoalStatus
from rclpy.action import ActionClient
from test_ros_goals import NS, START, _goal, _Watch, start_goal_stack

from cdpr_bringup_scripts.processes import NodeGroup
from cdpr_msgs.action import FollowPath

# DDS entities in the test (a forked child, conftest); a node set on the wall clock
pytestmark = [pytest.mark.ros_process, pytest.mark.wall_clock]


def _spin(node, future, timeout):
    end = time.monotonic() + timeout
    while not future.done() and time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.05)
    assert future.done(), 'no answer in time'
    return future.result()


def _send(watch, client, z, feedback, tolerance=1e-3, max_speed=0.0):
    goal = FollowPath.Goal(goal_tolerance=tolerance, max_speed=max_speed)
    goal.path.header.frame_id = 'cdpr_base'
    goal.path.poses = [_goal(watch.node, z)]
    handle = _spin(watch.node, client.send_goal_async(goal, feedback_callback=feedback.append), 30.0)
    assert handle.accepted
    return handle


def test_follow_path_reaches_the_goal_a_cancel_stops_smoothly_and_an_unreachable_goal_aborts(
        ros_context, tmp_path):
    w = _Watch('cdpr_test_follow_path')
    client = ActionClient(w.node, FollowPath, f'{NS}/follow_path')
    with NodeGroup() as group:
        start_goal_stack(group, tmp_path, reference_model='elasto_static')
        assert client.wait_for_server(timeout_sec=60.0)
        assert w.spin_until(lambda: w.codes('trajectory_finished')), w.log()
        # back to the start of the motion (0.1 m down): SUCCESS within 1 mm, with feedback on the way
        feedback = []
        done = _spin(w.node, _send(w, client, START[2], feedback).get_result_async(), 60.0)
        assert done.status == GoalStatus.STATUS_SUCCEEDED, done.result.message
        assert done.result.error_code == FollowPath.Result.SUCCESS and done.result.final_error <= 1e-3
        seen = [f.feedback for f in feedback]
        assert seen and max(f.progress for f in seen) > 0.5 and all(f.min_tension > 0.0 for f in seen)
        assert {f.controller_phase for f in seen} <= {'tracking'}
        # 0.3 m up at 0.1 m/s (5.6 s), cancelled a third of the way: the stop starts at the first sample not
        # sent yet (the feed-forward's lookahead ahead), and comes to rest short of the goal, CANCELED
        feedback = []
        handle = _send(w, client, START[2] + 0.3, feedback, tolerance=0.0, max_speed=0.1)
        assert w.spin_until(lambda: feedback and feedback[-1].feedback.progress > 0.3)
        _spin(w.node, handle.cancel_goal_async(), 30.0)
        done = _spin(w.node, handle.get_result_async(), 60.0)
        assert done.status == GoalStatus.STATUS_CANCELED, done.result.message
        assert done.result.error_code == FollowPath.Result.CANCELED
        assert 0.01 < done.result.final_error < 0.29                       # m: stopped on the way
        # out of reach: accepted, then aborted as infeasible with the reason
        handle = _send(w, client, 5.0, [])
        done = _spin(w.node, handle.get_result_async(), 60.0)
        assert done.status == GoalStatus.STATUS_ABORTED
        assert done.result.error_code == FollowPath.Result.INFEASIBLE and 'infeasible' in done.result.message
        assert group.dead() is None, group.dead().last_lines()
    client.destroy()
    w.node.destroy_node()
    assert not w.codes('cable_slack'), w.log()
