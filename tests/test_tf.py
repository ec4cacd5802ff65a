"""The robot's frames on /tf and /tf_static, in the tf2_msgs interfaces built with the workspace."""

import json
import os
import time
from pathlib import Path

import numpy as np
import pytest

from cdpr_model.mechanics.kinematics import orientation_quaternion
from cdpr_model.mechanics.robot import load_robot


def _installed_hash(kind, name):
    # what rosidl generated for the package built here (its type description, beside the .msg)
    prefixes = os.environ['AMENT_PREFIX_PATH'].split(':')
    prefix = next(p for p in prefixes if (Path(p) / 'share/tf2_msgs').is_dir())
    described = json.loads((Path(prefix) / f'share/tf2_msgs/{kind}/{name}.json').read_text())
    return described['type_hashes'][0]['hash_string']


@pytest.mark.parametrize('name', ['TFMessage', 'TF2Error'])
def test_the_built_tf2_msgs_types_hash_as_jazzys(name):
    # rosbags computes RIHS01 from its own copy of Jazzy's definitions: an independent upstream
    from rosbags.typesys import Stores, get_typestore
    upstream = get_typestore(Stores.ROS2_JAZZY).hash_rihs01(f'tf2_msgs/msg/{name}')
    assert _installed_hash('msg', name) == upstream


def test_frames_are_prefixed_by_namespace_and_carry_the_pose():
    from cdpr_ros.convert import stamp
    from cdpr_ros.frames import Frames, frame_prefix
    assert [frame_prefix(ns) for ns in ('/', '', '/robot_a', '/lab/robot_b/')] == ['', '', 'robot_a/',
                                                                                   'lab/robot_b/']
    robot = load_robot('spatial8')
    frames = Frames.of(robot, '/robot_a', 'cdpr_base', 'cdpr_platform')
    assert (frames.base, frames.platform) == ('robot_a/cdpr_base', 'robot_a/cdpr_platform')
    assert frames.exits == tuple(f'robot_a/{j}_exit' for j in robot.joint_names) and len(frames.exits) == 8
    pose = np.array([0.1, -0.2, 0.3, 0.05, -0.1, 0.2])
    tf = frames.platform_transform(pose, stamp(1.5))
    assert (tf.header.frame_id, tf.child_frame_id, tf.header.stamp.sec) == (frames.base, frames.platform, 1)
    v, r = tf.transform.translation, tf.transform.rotation
    assert [v.x, v.y, v.z] == pose[:3].tolist()
    assert [r.x, r.y, r.z, r.w] == list(orientation_quaternion(pose[3:]))
    point_mass = Frames.of(load_robot('creator'), '/', 'cdpr_base', 'cdpr_platform')
    r = point_mass.platform_transform(np.array([0.3, 0.0, 0.6]), stamp(0.0)).transform.rotation
    assert (point_mass.base, [r.x, r.y, r.z, r.w]) == ('cdpr_base', [0.0, 0.0, 0.0, 1.0])
    exits = frames.exit_transforms(robot, stamp(0.0))
    assert [e.child_frame_id for e in exits] == list(frames.exits)
    assert np.array_equal([[e.transform.translation.x, e.transform.translation.y, e.transform.translation.z]
                           for e in exits], robot.exit_points)


@pytest.mark.ros_process            # DDS entities in the test: a forked child (conftest)
def test_the_plant_publishes_its_frames_on_tf_and_its_exit_points_on_tf_static(ros_context):
    import rclpy

    from cdpr_bringup_scripts.processes import NodeGroup, ros_args
    from cdpr_ros.qos import TF, TF_STATIC
    from tf2_msgs.msg import TFMessage
    robot = load_robot('creator')
    start = [0.3, -0.05, 0.7]
    probe = rclpy.create_node('cdpr_test_tf')
    dynamic, static = [], []
    probe.create_subscription(TFMessage, '/tf', dynamic.append, TF)
    probe.create_subscription(TFMessage, '/tf_static', static.append, TF_STATIC)
    with NodeGroup() as group:
        # a lockstep plant with no controller repeats tick 0 while it waits: its pose goes out each time
        group.start('cdpr_sim', 'elastic_plant', ros_args('/tf_robot', {'initial_pose': start}))
        end = time.monotonic() + 60.0
        while time.monotonic() < end and not (dynamic and static):
            rclpy.spin_once(probe, timeout_sec=0.05)
        assert group.dead() is None, group.dead().last_lines()
    probe.destroy_node()
    assert dynamic and static
    tf = dynamic[0].transforms[0]
    assert (tf.header.frame_id, tf.child_frame_id) == ('tf_robot/cdpr_base', 'tf_robot/cdpr_platform')
    # the platform at its elastic rest below the start pose (the winches at its rigid angles), as the plant
    # computes it with its default friction and cable law
    from cdpr_model.reference.scenario import rest_at
    from cdpr_model.simulation.plant import make_plant_model
    y0, _ = rest_at(robot, make_plant_model(robot), np.array(start))
    at, n = tf.transform.translation, robot.n_cables
    assert np.allclose([at.x, at.y, at.z], y0[2 * n:2 * n + 3], rtol=0.0, atol=1e-12)
    exits = static[0].transforms
    assert [e.child_frame_id for e in exits] == [f'tf_robot/{j}_exit' for j in robot.joint_names]
    assert all(e.header.frame_id == 'tf_robot/cdpr_base' for e in exits)
    assert np.array_equal([[e.transform.translation.x, e.transform.translation.y, e.transform.translation.z]
                           for e in exits], robot.exit_points)
