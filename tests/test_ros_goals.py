"""A goal pose sent to the running node set (geometry_msgs/PoseStamped on goal_pose).

The rule itself is tested offline in tests/test_goals.py. The node set runs free-run with the 4 ms
CREATOR of tests/free_run_robot.py: a lockstep loop runs flat out, and beside it on a busy machine this
process heard the feed-forward's goal status more than 60 s late once (2026-12-17; docs/known-issues.md).
"""

import math
import time

import pytest
import rclpy
from free_run_robot import DT, free_run_robot
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path
from rclpy.qos import QoSProfile, ReliabilityPolicy

from cdpr_bringup_scripts.processes import NodeGroup, ros_args
from cdpr_msgs.msg import Status
from cdpr_ros.qos import GOAL, STATUS_MONITOR
from cdpr_ros.status import figures

# DDS entities in the test (a forked child, conftest); a node set on the wall clock
pytestmark = [pytest.mark.ros_process, pytest.mark.wall_clock]

NS = '/goals'
START, PAUSE_AT = [0.299, -0.047, 0.623], [0.299, -0.047, 0.723]


def _goal(node, z, frame='cdpr_base', x=0.299):
    msg = PoseStamped()
    msg.header.frame_id = frame
    msg.header.stamp = node.get_clock().now().to_msg()
    msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = x, -0.047, z
    msg.pose.orientation.w = 1.0
    return msg


def _path(node, points, frame='cdpr_base'):
    msg = Path()
    msg.header.frame_id = frame
    msg.header.stamp = node.get_clock().now().to_msg()
    for t, z in points:                          # t: s after the path's stamp
        pose = _goal(node, z)
        pose.header.stamp.sec = msg.header.stamp.sec + int(t)
        pose.header.stamp.nanosec = msg.header.stamp.nanosec
        msg.poses.append(pose)
    return msg


class _Watch:
    """The test's node: the robot's status and platform poses heard, goals sent."""

    def __init__(self, name):
        self.node = rclpy.create_node(name)
        self.seen, self.poses = [], []
        self.node.create_subscription(Status, f'{NS}/status', self.seen.append, STATUS_MONITOR)
        self.node.create_subscription(PoseStamped, f'{NS}/platform_pose', self.poses.append,
                                      QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE))
        self.goals = self.node.create_publisher(PoseStamped, f'{NS}/goal_pose', GOAL)
        self.paths = self.node.create_publisher(Path, f'{NS}/goal_path', GOAL)

    def codes(self, code):
        return [s for s in self.seen if s.code == code]

    def spin_until(self, predicate, timeout=60.0):
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            rclpy.spin_once(self.node, timeout_sec=0.05)
            if predicate():
                return True
        return False

    def log(self):
        # a string: pytest shows an assertion's message whole, where it would cut a list's repr short
        return '\n'.join(f'{s.node} tick {s.tick} {s.code}: {s.message}' for s in self.seen)


def _seconds(t):
    return t.sec + 1e-9 * t.nanosec


def _short_motion(tmp_path):
    motion = tmp_path / 'short.yaml'             # 0.1 m up, then at rest
    motion.write_text(f'start: {START}\nsettle: 0.5\nsegments:\n  - {{goal: {PAUSE_AT}, duration: 1.0}}\n')
    return motion


def start_goal_stack(group, tmp_path, **feedforward):
    """The free-run node set of the goal tests in NS: the 4 ms CREATOR from START and its short motion."""
    robot = str(free_run_robot(tmp_path))
    common = {'robot': robot, 'use_sim_time': True}
    group.start('cdpr_sim', 'elastic_plant', ros_args(NS, {'robot': robot, 'end_time': 0.0,
                                                            'initial_pose': START, 'mode': 'free_run'}))
    group.start('cdpr_controller', 'pid_controller', ros_args(NS, {**common, 'mode': 'free_run'}))
    group.start('cdpr_feedforward', 'feedforward', ros_args(NS, {**common, **feedforward}))
    group.start('cdpr_feedforward', 'trajectory_publisher',
                ros_args(NS, {**common, 'trajectory_file': str(_short_motion(tmp_path))}))


def test_goals_are_followed_to_1_mm_a_second_preempts_the_first_and_bad_ones_move_nothing(
    ros_context, tmp_path
):
    w = _Watch('cdpr_test_goal_watch')
    watch, seen, poses, goals, paths = w.node, w.seen, w.poses, w.goals, w.paths
    codes, spin_until, log = w.codes, w.spin_until, w.log

    def z():
        return poses[-1].pose.position.z

    def one_second_after(status):       # the newest pose heard is 1 s of sim time after the status's tick
        t = poses[-1].header.stamp
        return t.sec + t.nanosec * 1e-9 > status.tick * DT + 1.0

    with NodeGroup() as group:
        start_goal_stack(group, tmp_path, reference_model='elasto_static', goal_duration=4.0)
        assert spin_until(lambda: codes('trajectory_finished') and goals.get_subscription_count() > 0
                          and paths.get_subscription_count() > 0), log()
        # bad goals: each refused by name, and the platform stays where the motion left it
        assert spin_until(lambda: poses and abs(z() - PAUSE_AT[2]) < 2e-3)
        for bad, reason in ((_goal(watch, math.nan), 'finite'), (_goal(watch, 0.7, frame='world'), "'world'"),
                            (_goal(watch, 5.0), 'infeasible'), (_goal(watch, 0.7, x=3.0), 'infeasible')):
            before = len(codes('goal_rejected'))
            goals.publish(bad)
            assert spin_until(lambda n=before: len(codes('goal_rejected')) > n), log()
            assert reason in codes('goal_rejected')[-1].message
        for bad, reason in ((_path(watch, [(2, 0.75), (1, 0.8)]), 'increase'),
                            (_path(watch, [(1, 0.75)], frame='map'), "'map'")):
            before = len(codes('goal_rejected'))
            paths.publish(bad)
            assert spin_until(lambda n=before: len(codes('goal_rejected')) > n), log()
            assert reason in codes('goal_rejected')[-1].message
        assert not codes('goal_accepted') and abs(z() - PAUSE_AT[2]) < 2e-3
        # a goal 0.2 m up in 4 s of sim time, replaced by one lower down once the platform is 1 cm on its way
        # (0.6 s in: this process may hear the platform late on a loaded machine, and 3 s late still preempts)
        goals.publish(_goal(watch, 0.923))
        assert spin_until(lambda: codes('goal_accepted'))
        assert spin_until(lambda: z() > PAUSE_AT[2] + 0.01), z()
        second = _goal(watch, 0.80)
        goals.publish(second)
        assert spin_until(lambda: codes('goal_preempted') and len(codes('goal_reached')) >= 1), log()
        # each report names its goal by stamp, in figures a program matches on (here: the second goal's)
        stamp = {'goal_stamp_sec': second.header.stamp.sec, 'goal_stamp_nanosec': second.header.stamp.nanosec}
        assert [figures(s) for s in (codes('goal_accepted')[-1], codes('goal_preempted')[-1],
                                     codes('goal_reached')[-1])] == [stamp] * 3, log()
        reached = codes('goal_reached')[-1]
        assert spin_until(lambda: one_second_after(reached)), log()
        at_goal = poses[-1].pose.position
        # a path through 0.85 m 1 s from now to 0.75 m 2 s from now
        paths.publish(_path(watch, [(1, 0.85), (2, 0.75)]))
        assert spin_until(lambda: len(codes('goal_reached')) == 2), log()
        reached = codes('goal_reached')[-1]
        assert spin_until(lambda: one_second_after(reached)), log()
        assert group.dead() is None, group.dead().last_lines()
    watch.destroy_node()
    assert len(codes('goal_accepted')) == 3 and len(codes('goal_reached')) == 2
    assert codes('goal_accepted')[-1].message.startswith('path stamped')
    # no slack at all; no watchdog from the end of the start-up motion on (the goals' part): a start-up
    # stall of a loaded machine is the robustness tests' subject (one in a fresh clone 2026-12-20, tick 0)
    served = codes('trajectory_finished')[0].tick
    assert not [s for s in seen if s.code == 'cable_slack'], log()
    assert not [s for s in seen if s.code in ('state_stale', 'reference_stale') and s.tick >= served], log()
    assert abs(at_goal.z - 0.80) < 1e-3 and abs(at_goal.x - 0.299) < 1e-3
    assert abs(poses[-1].pose.position.z - 0.75) < 1e-3 and abs(poses[-1].pose.position.x - 0.299) < 1e-3
    assert max(p.pose.position.z for p in poses) > 0.84             # through the via point on its way


def test_ten_goals_in_free_run_are_each_reached_without_a_watchdog_status(ros_context, tmp_path):
    """The service wiring: each goal computed off the executor, switched ahead of the controller."""
    w = _Watch('cdpr_test_goal_service')
    watch, seen, poses, goals = w.node, w.seen, w.poses, w.goals
    codes, spin_until, log = w.codes, w.spin_until, w.log

    errors = []
    with NodeGroup() as group:
        start_goal_stack(group, tmp_path, reference_model='elasto_dynamic')
        assert spin_until(lambda: codes('trajectory_finished') and goals.get_subscription_count() > 0), log()
        for i in range(10):
            z = START[2] if i % 2 else PAUSE_AT[2] + 0.1
            goals.publish(_goal(watch, z))
            assert spin_until(lambda n=i: len(codes('goal_reached')) > n), log()
            reached = codes('goal_reached')[-1]
            settled = reached.tick * DT + 0.5
            assert spin_until(lambda t=settled: poses and _seconds(poses[-1].header.stamp) > t), log()
            errors.append(abs(poses[-1].pose.position.z - z))
        assert group.dead() is None, group.dead().last_lines()
    watch.destroy_node()
    assert len(codes('goal_accepted')) == 10, log()
    faults = ('reference_stale', 'safe_stop', 'command_timeout', 'state_gap', 'rejoining', 'cable_slack',
              'state_stale', 'goal_deferred', 'goal_rejected')
    # from the end of the start-up motion on (every node's ticks are DT here): the service; a start-up
    # stall of a loaded machine is the robustness tests' subject (one in CI 2026-12-19: docs/known-issues.md)
    served = codes('trajectory_finished')[0].tick
    assert not [s for s in seen if s.code in faults and s.tick >= served], log()
    assert max(errors) < 2e-3, errors
