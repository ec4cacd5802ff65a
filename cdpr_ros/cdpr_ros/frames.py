"""The robot's coordinate frames on /tf: base to platform, and the cables' exit points on /tf_static."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import TransformStamped

from cdpr_model.mechanics.kinematics import orientation_quaternion
from cdpr_model.mechanics.robot import Robot

__all__ = ['Frames', 'frame_prefix']


def frame_prefix(namespace: str) -> str:
    """A namespace's prefix of its frames on the shared /tf: ``'robot_a/'`` for ``/robot_a``, '' for ``/``."""
    name = namespace.strip('/')
    return f'{name}/' if name else ''


@dataclass(frozen=True)
class Frames:
    """The frame names of one robot on /tf (REP-103: x forward, z up; m, quaternions)."""

    base: str               # the robot's base frame (the plant's frame_id), prefixed
    platform: str           # the platform's frame, prefixed
    exits: tuple[str, ...]  # one per cable: '<prefix><joint>_exit', at its exit point in the base frame

    @classmethod
    def of(cls, robot: Robot, namespace: str, frame_id: str, platform_frame_id: str) -> Frames:
        """The frames of ``robot`` in ``namespace`` (prefixed by :func:`frame_prefix`)."""
        prefix = frame_prefix(namespace)
        return cls(f'{prefix}{frame_id}', f'{prefix}{platform_frame_id}',
                   tuple(f'{prefix}{joint}_exit' for joint in robot.joint_names))

    def platform_transform(self, pose: np.ndarray, t: Time) -> TransformStamped:
        """Base to platform at ``pose`` (m; and XYZ Euler angles, rad, for 6 DOF; 3 DOF: no rotation)."""
        msg = TransformStamped()
        msg.header.stamp, msg.header.frame_id, msg.child_frame_id = t, self.base, self.platform
        v, r = msg.transform.translation, msg.transform.rotation
        v.x, v.y, v.z = float(pose[0]), float(pose[1]), float(pose[2])
        r.x, r.y, r.z, r.w = orientation_quaternion(pose[3:6]) if len(pose) == 6 else (0.0, 0.0, 0.0, 1.0)
        return msg

    def exit_transforms(self, robot: Robot, t: Time) -> list[TransformStamped]:
        """Base to each cable's exit point (fixed: /tf_static), not rotated."""
        out = []
        for name, b in zip(self.exits, robot.exit_points, strict=True):
            msg = TransformStamped()
            msg.header.stamp, msg.header.frame_id, msg.child_frame_id = t, self.base, name
            v = msg.transform.translation
            v.x, v.y, v.z = float(b[0]), float(b[1]), float(b[2])
            msg.transform.rotation.w = 1.0
            out.append(msg)
        return out
