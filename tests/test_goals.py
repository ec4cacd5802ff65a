"""Goals re-aiming the desired motion (cdpr_model.mechanics.goals), and the closed loop following them."""

import numpy as np
import pytest

from cdpr_model.mechanics.goals import GoalLimits, quintic, quintic_to_rest, retarget, retarget_via
from cdpr_model.mechanics.kinematics import euler_from_quaternion, orientation_quaternion
from cdpr_model.mechanics.robot import load_robot
from cdpr_model.reference.scenario import SimSettings, build_scenario, default_trajectory
from cdpr_model.study.experiment import run_model

CREATOR = load_robot('creator')


def test_the_quintic_starts_in_the_given_state_and_ends_at_rest_on_the_goal():
    p0, v0, a0, p1 = np.array([0.1, 2.0]), np.array([0.3, -0.2]), np.array([-1.0, 0.5]), np.array([0.5, 1.0])
    p, v, a = quintic_to_rest(p0, v0, a0, p1, 1.5, np.array([0.0, 1.5, 2.0]))
    assert np.allclose([p[0], v[0], a[0]], [p0, v0, a0], atol=1e-12)
    assert np.allclose([p[1], v[1], a[1]], [p1, 0 * p1, 0 * p1], atol=1e-12)
    assert np.array_equal(p[2], p1) and not v[2].any() and not a[2].any()


def test_the_general_quintic_meets_both_end_states():
    p0, v0, a0 = np.array([0.1]), np.array([0.3]), np.array([-1.0])
    p1, v1, a1 = np.array([0.5]), np.array([-0.2]), np.array([0.4])
    p, v, a = quintic(p0, v0, a0, p1, v1, a1, 1.5, np.array([0.0, 1.5]))
    assert np.allclose([p[0], v[0], a[0], p[1], v[1], a[1]], [p0, v0, a0, p1, v1, a1], atol=1e-12)


def test_via_points_are_passed_at_their_times_continuously_and_untimed_ones_keep_the_limits():
    traj = default_trajectory(CREATOR)
    switch = int(np.searchsorted(traj.time, 1.2))         # at speed
    vias = np.array([[0.32, -0.04, 1.0], [0.30, -0.05, 1.3], [0.299, -0.047, 1.1]])
    new = retarget_via(traj, switch, np.array([0.8, 1.6, 2.5]), vias, GoalLimits())
    for a, b in ((new.pose, traj.pose), (new.twist, traj.twist), (new.acceleration, traj.acceleration)):
        assert np.allclose(a[switch], b[switch], atol=1e-12)
    for t, pose in zip((0.8, 1.6, 2.5), vias, strict=True):
        assert np.allclose(new.pose[switch + round(t / new.dt)], pose, atol=1e-12)
    jerk = np.abs(np.diff(new.acceleration[switch:], axis=0)) / new.dt
    assert np.max(jerk) < 100.0                           # m/s^3: no jump in acceleration anywhere
    assert np.array_equal(new.pose[-1], vias[-1]) and not new.twist[-1].any()
    assert new.motion_end == pytest.approx(new.time[switch] + 2.5, abs=new.dt)
    limits = GoalLimits(max_speed=0.2, max_acceleration=0.5)
    untimed = retarget_via(traj, len(traj), np.zeros(3), vias, limits)     # from rest: within the limits
    rest = slice(len(traj), None)
    assert np.max(np.abs(untimed.twist[rest])) <= 0.2 and np.max(np.abs(untimed.acceleration[rest])) <= 0.5
    for times, text in ((np.array([1.0, 0.5, 2.0]), 'increase'), (np.array([0.0, 1.0, 2.0]), 'increase'),
                        (np.array([1.0, 2.0]), 'one finite time each')):
        with pytest.raises(ValueError, match=text):
            retarget_via(traj, switch, times, vias, limits)
    with pytest.raises(ValueError, match='finite'):
        retarget_via(traj, switch, np.array([1.0]), np.array([[0.3, np.nan, 1.0]]), limits)


def test_path_and_multidof_trajectory_messages_become_via_points_or_are_refused_by_name():
    from geometry_msgs.msg import PoseStamped, Transform
    from nav_msgs.msg import Path
    from trajectory_msgs.msg import MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint

    from cdpr_ros.convert import via_points_from_multidof, via_points_from_path
    path = Path()
    path.header.frame_id = 'cdpr_base'
    path.header.stamp.sec = 100
    for sec, z in ((101, 0.8), (102, 0.9)):
        pose = PoseStamped()
        pose.header.stamp.sec, pose.pose.position.z, pose.pose.orientation.w = sec, z, 1.0
        path.poses.append(pose)
    times, positions, quats = via_points_from_path(path, 'cdpr_base')
    assert times.tolist() == [1.0, 2.0] and positions[:, 2].tolist() == [0.8, 0.9] and quats[0, 3] == 1.0
    for p in path.poses:
        p.header.stamp.sec = 0
    assert via_points_from_path(path, 'cdpr_base')[0].tolist() == [0.0, 0.0]           # untimed
    path.poses[1].header.frame_id = 'map'
    with pytest.raises(ValueError, match="path pose 1 frame 'map' is not the robot base frame 'cdpr_base'"):
        via_points_from_path(path, 'cdpr_base')
    traj = MultiDOFJointTrajectory(joint_names=['platform'])
    traj.header.frame_id = 'cdpr_base'
    for t, z in ((0.5, 0.7), (1.5, 0.8)):
        point = MultiDOFJointTrajectoryPoint(transforms=[Transform()])
        point.transforms[0].translation.z, point.transforms[0].rotation.w = z, 1.0
        point.time_from_start.sec, point.time_from_start.nanosec = int(t), int(t % 1 * 1e9)
        traj.points.append(point)
    times, positions, _ = via_points_from_multidof(traj, 'cdpr_base')
    assert times.tolist() == [0.5, 1.5] and positions[:, 2].tolist() == [0.7, 0.8]
    traj.joint_names = ['a', 'b']
    with pytest.raises(ValueError, match="one joint"):
        via_points_from_multidof(traj, 'cdpr_base')


def test_a_goal_mid_motion_keeps_the_past_and_is_continuous_in_pose_speed_and_acceleration():
    traj = default_trajectory(CREATOR)
    switch = int(np.searchsorted(traj.time, 1.2))         # 1.2 s into the 3 s motion: at speed
    goal = np.array([0.35, -0.02, 1.2])
    limits = GoalLimits(max_speed=0.4, max_acceleration=2.0)
    new = retarget(traj, switch, goal, limits)
    assert np.array_equal(new.pose[:switch], traj.pose[:switch]) and np.array_equal(new.time[:switch],
                                                                                   traj.time[:switch])
    for a, b in ((new.pose, traj.pose), (new.twist, traj.twist), (new.acceleration, traj.acceleration)):
        assert np.allclose(a[switch], b[switch], atol=1e-12)      # the same state where the goal takes over
    peak = float(np.max(np.abs(traj.twist[switch:])))      # of the motion it replaces
    assert np.max(np.abs(traj.twist[switch])) > 0.4       # m/s: faster than the goal's limit at the switch
    assert np.max(np.abs(new.twist[switch:])) <= peak * (1 + 1e-9)
    assert np.max(np.abs(new.acceleration[switch:])) <= 2.0 * (1 + 1e-9)
    slow = retarget(traj, len(traj), goal, limits)          # from rest at the end: within the limits
    assert np.max(np.abs(slow.twist[len(traj):])) <= 0.4 * (1 + 1e-9)
    assert np.max(np.abs(slow.acceleration[len(traj):])) <= 2.0 * (1 + 1e-9)
    assert np.array_equal(new.pose[-1], goal) and new.motion_end == pytest.approx(new.time[-1], abs=new.dt)


def test_a_goal_after_the_motion_starts_from_rest_at_its_end_and_a_fixed_duration_is_kept():
    traj = default_trajectory(CREATOR)
    switch = len(traj) + 500                        # 0.5 s after the motion's last sample
    new = retarget(traj, switch, np.array([0.299, -0.047, 1.0]), GoalLimits(duration=2.0))
    assert np.array_equal(new.pose[len(traj):switch + 1], np.tile(traj.pose[-1], (switch + 1 - len(traj), 1)))
    assert new.motion_end == pytest.approx(new.time[switch] + 2.0)
    with pytest.raises(ValueError, match='goal must be 3 finite numbers'):
        retarget(traj, 10, np.array([0.3, np.nan, 1.0]), GoalLimits())


def test_a_rigid_body_goal_is_continuous_in_angular_velocity_and_the_quaternion_converts_back():
    robot = load_robot('spatial8')
    traj = default_trajectory(robot)
    switch = int(np.searchsorted(traj.time, 0.5 * traj.motion_end))
    goal = traj.pose[-1] + np.array([0.02, 0.0, -0.03, 0.05, -0.04, 0.1])
    new = retarget(traj, switch, goal, GoalLimits(max_speed=0.3, max_acceleration=1.0))
    assert np.allclose(new.twist[switch], traj.twist[switch], atol=1e-12)        # omega, base frame
    assert np.allclose(new.pose[-1], goal, atol=1e-12)
    rng = np.random.default_rng(3)
    for o in rng.uniform(-1.4, 1.4, (100, 3)):
        assert np.allclose(euler_from_quaternion(*orientation_quaternion(o)), o, atol=1e-12)


def test_the_closed_loop_follows_a_goal_given_mid_motion_to_1_mm_with_every_cable_taut():
    # the stack's use: the elasto-static reference, literal friction, a goal 1.2 s into the motion
    traj = default_trajectory(CREATOR)
    switch = int(np.searchsorted(traj.time, 1.2))
    goal = np.array([0.35, -0.02, 1.2])
    new = retarget(traj, switch, goal, GoalLimits(max_speed=0.4, max_acceleration=2.0))
    sc = build_scenario(CREATOR, SimSettings(), new)
    run = run_model(sc, 'elasto_static')
    final = run.log.poses(sc.plant)[-1]
    assert np.max(np.abs(final - goal)) < 1e-3, final - goal          # m
    assert run.log.tensions(sc.plant).min() > 0.5                      # N: no cable slackens
