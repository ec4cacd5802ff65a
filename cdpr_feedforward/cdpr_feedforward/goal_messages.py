"""Goal messages to motion rules: a pose, a path, a one-joint multi-DOF trajectory, in the base frame."""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path
from trajectory_msgs.msg import MultiDOFJointTrajectory

from cdpr_model.mechanics.goals import GoalLimits, goal_vector, retarget, retarget_via
from cdpr_model.reference.goal_desk import Make
from cdpr_ros.convert import via_points_from_multidof, via_points_from_path

__all__ = ['GoalReader', 'multidof_goal', 'path_goal', 'pose_goal']


def pose_goal(msg: PoseStamped, frame: str, dof: int, limits: GoalLimits) -> Make:
    """A point-to-point motion to the pose (:func:`cdpr_model.mechanics.goals.retarget`).

    Raises:
        ValueError: the pose is in another frame than ``frame``.
    """
    if msg.header.frame_id != frame:
        raise ValueError(f'frame {msg.header.frame_id!r} is not the robot base frame {frame!r}')
    p, q = msg.pose.position, msg.pose.orientation
    goal = goal_vector(dof, np.array([p.x, p.y, p.z]), np.array([q.x, q.y, q.z, q.w]))
    return lambda traj, switch: retarget(traj, switch, goal, limits)


def _via(times: np.ndarray, positions: np.ndarray, quaternions: np.ndarray, dof: int,
         limits: GoalLimits) -> Make:
    poses = np.array([goal_vector(dof, p, q) for p, q in zip(positions, quaternions, strict=True)])
    return lambda traj, switch: retarget_via(traj, switch, times, poses, limits)


def path_goal(msg: Path, frame: str, dof: int, limits: GoalLimits) -> Make:
    """A motion through the path's poses, timed by their stamps.

    Raises:
        ValueError: a bad frame, stamp or pose.
    """
    return _via(*via_points_from_path(msg, frame), dof, limits)


def multidof_goal(msg: MultiDOFJointTrajectory, frame: str, dof: int, limits: GoalLimits) -> Make:
    """A motion through the trajectory's points, timed by their ``time_from_start``.

    Raises:
        ValueError: a bad frame, joint, time or pose.
    """
    return _via(*via_points_from_multidof(msg, frame), dof, limits)


LIMIT_PARAMS = ('max_speed', 'max_acceleration', 'goal_duration')      # settable at run time
_UNITS = {'max_speed': 'm/s', 'max_acceleration': 'm/s2', 'goal_duration': 's'}


@dataclass(frozen=True)
class GoalReader:
    """What a goal message is read with: the base frame, the robot's DOF and the limits of a motion."""

    frame: str
    dof: int
    limits: GoalLimits

    @classmethod
    def of(cls, p: dict[str, Any], dof: int) -> GoalReader:
        """From the feed-forward's parameters."""
        return cls(p['frame_id'], dof, GoalLimits(*(float(p[k]) for k in LIMIT_PARAMS)))

    def with_limits(self, changes: dict[str, Any]) -> tuple[GoalReader, str, dict[str, float]]:
        """The reader with run-time values of :data:`LIMIT_PARAMS` (for the next goal), said and in figures.

        Raises:
            ValueError: limits that no motion can meet (GoalLimits' own checks).
        """
        values = {**dict(zip(LIMIT_PARAMS, (self.limits.max_speed, self.limits.max_acceleration,
                                            self.limits.duration), strict=True)), **changes}
        reader = replace(self, limits=GoalLimits(*(float(values[k]) for k in LIMIT_PARAMS)))
        text = ', '.join(f'{k} {float(v):g} {_UNITS[k]}' for k, v in changes.items()) + ' for the next goal'
        return reader, text, {f'{k}_{_UNITS[k].replace("/", "_per_")}': float(v) for k, v in changes.items()}

    def pose(self, msg: PoseStamped) -> Make:
        """:func:`pose_goal` of ``msg``."""
        return pose_goal(msg, self.frame, self.dof, self.limits)

    def path(self, msg: Path) -> Make:
        """:func:`path_goal` of ``msg``."""
        return path_goal(msg, self.frame, self.dof, self.limits)

    def multidof(self, msg: MultiDOFJointTrajectory) -> Make:
        """:func:`multidof_goal` of ``msg``."""
        return multidof_goal(msg, self.frame, self.dof, self.limits)
