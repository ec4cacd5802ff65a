"""Goal messages to motion rules: a pose, a path, a one-joint multi-DOF trajectory, in the base frame."""

from __future__ import annotations

import numpy as np
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path
from trajectory_msgs.msg import MultiDOFJointTrajectory

from cdpr_model.mechanics.goals import GoalLimits, goal_vector, retarget, retarget_via
from cdpr_model.reference.goal_desk import Make
from cdpr_ros.convert import via_points_from_multidof, via_points_from_path

__all__ = ['multidof_goal', 'path_goal', 'pose_goal']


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
