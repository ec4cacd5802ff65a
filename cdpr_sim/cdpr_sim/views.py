"""What the plant shows of itself: markers, the platform's pose and twist, and its frames on /tf."""

from __future__ import annotations

from typing import Any

from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseStamped, TwistStamped
from rclpy.node import Node
from visualization_msgs.msg import MarkerArray

from cdpr_model.mechanics.robot import Robot
from cdpr_model.simulation.plant import PlantOutputs
from cdpr_ros.convert import pose_stamped, twist_stamped
from cdpr_ros.frames import Frames
from cdpr_ros.qos import MARKERS, POSE, TF, TF_STATIC
from cdpr_sim.markers import CableMarkers
from tf2_msgs.msg import TFMessage

__all__ = ['PlantViews']


class PlantViews:
    """The plant's visualisation and frame publishers, each at its rate in ticks.

    ``platform_pose`` and ``platform_twist`` are in ``frame_id``; /tf carries the prefixed base frame to
    the platform at ``pose_rate``, /tf_static the exit points once (latched), and the markers are drawn
    in the prefixed base frame, so that RViz shows them with the robot's other frames.
    """

    def __init__(self, node: Node, robot: Robot, p: dict[str, Any], dt: float) -> None:
        self.robot, self.frame_id, self.law = robot, str(p['frame_id']), str(p['law'])
        self.frames = Frames.of(robot, node.get_namespace(), self.frame_id, str(p['platform_frame_id']))
        self.marker_every = max(1, int(round(p['marker_period'] / dt)))
        self.pose_every = max(1, int(round(1.0 / (p['pose_rate'] * dt)))) if p['pose_rate'] > 0.0 else 0
        self.markers: CableMarkers | None = None     # built on first use
        self.marker_pub = node.create_publisher(MarkerArray, 'markers', MARKERS)
        self.pose_pub = node.create_publisher(PoseStamped, 'platform_pose', POSE)
        self.twist_pub = node.create_publisher(TwistStamped, 'platform_twist', POSE)
        self.tf_pub = node.create_publisher(TFMessage, '/tf', TF)
        self.tf_static_pub = node.create_publisher(TFMessage, '/tf_static', TF_STATIC)
        self.static_sent = False

    def publish(self, k: int, out: PlantOutputs, t: Time) -> None:
        """What is due at tick ``k`` (plant outputs ``out``, stamped ``t``); markers only while read."""
        if not self.static_sent:
            self.tf_static_pub.publish(TFMessage(transforms=self.frames.exit_transforms(self.robot, t)))
            self.static_sent = True
        if k % self.marker_every == 0 and self.marker_pub.get_subscription_count() > 0:
            self.markers = self.markers or CableMarkers(self.robot, self.frames.base, self.law)
            self.marker_pub.publish(self.markers.update(out.pose, out.tensions, out.slack, t, out.unstrained))
        if self.pose_every and k % self.pose_every == 0:
            if self.pose_pub.get_subscription_count() > 0:
                self.pose_pub.publish(pose_stamped(out.pose, t, self.frame_id))
            if self.twist_pub.get_subscription_count() > 0:
                self.twist_pub.publish(twist_stamped(out.twist, t, self.frame_id))
            if self.tf_pub.get_subscription_count() > 0:
                self.tf_pub.publish(TFMessage(transforms=[self.frames.platform_transform(out.pose, t)]))
