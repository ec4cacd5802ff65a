"""Conversions between cdpr_msgs messages and the numpy arrays of cdpr_model."""

from __future__ import annotations

import array
from collections.abc import Mapping

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseStamped, TwistStamped
from nav_msgs.msg import Path
from trajectory_msgs.msg import MultiDOFJointTrajectory

from cdpr_model.control.tracking_monitor import TrackingSample
from cdpr_model.mechanics.kinematics import orientation_quaternion
from cdpr_model.mechanics.trajectory import SampledTrajectory
from cdpr_msgs.msg import ControllerState, FeedforwardReference, Trajectory
from cdpr_ros.builders import builder

_TIME = builder(Time)


def stamp(seconds: float) -> Time:
    """A builtin_interfaces/Time for a non-negative time in seconds."""
    ns = int(round(seconds * 1e9))
    return _TIME(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def seconds(t: Time) -> float:
    """Seconds of a builtin_interfaces/Time."""
    return t.sec + t.nanosec * 1e-9


def _frame_error(kind: str, got: str, frame: str) -> ValueError:
    return ValueError(f'{kind} frame {got!r} is not the robot base frame {frame!r}')


def via_points_from_path(msg: Path, frame: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A ``nav_msgs/Path`` as via points: times (s after the path's stamp), positions (m), quaternions.

    A pose's stamp is its time; all zero: untimed. A pose's own frame may be empty (the path's).

    Raises:
        ValueError: no pose, a frame other than ``frame``, or stamps before the path's.
    """
    if msg.header.frame_id != frame:
        raise _frame_error('path', msg.header.frame_id, frame)
    if not msg.poses:
        raise ValueError('path has no poses')
    for i, p in enumerate(msg.poses):
        if p.header.frame_id not in ('', frame):
            raise _frame_error(f'path pose {i}', p.header.frame_id, frame)
    stamps = np.array([seconds(p.header.stamp) for p in msg.poses])
    times = np.zeros(len(stamps)) if not np.any(stamps) else stamps - seconds(msg.header.stamp)
    return times, *_positions_quaternions([p.pose for p in msg.poses])


def via_points_from_multidof(
    msg: MultiDOFJointTrajectory, frame: str
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A ``trajectory_msgs/MultiDOFJointTrajectory`` of one joint (the platform) as via points.

    Times are the points' ``time_from_start``; translations m, rotations quaternions. Velocities and
    accelerations in it are not used (the motion's own are continuous through the points).

    Raises:
        ValueError: no point, not exactly one joint or one transform per point, or another frame.
    """
    if msg.header.frame_id != frame:
        raise _frame_error('trajectory', msg.header.frame_id, frame)
    if len(msg.joint_names) != 1:
        raise ValueError(f'trajectory must have one joint (the platform), got {list(msg.joint_names)}')
    if not msg.points:
        raise ValueError('trajectory has no points')
    for i, p in enumerate(msg.points):
        if len(p.transforms) != 1:
            raise ValueError(f'trajectory point {i} has {len(p.transforms)} transforms for 1 joint')
    times = np.array([p.time_from_start.sec + p.time_from_start.nanosec * 1e-9 for p in msg.points])
    t = [p.transforms[0] for p in msg.points]
    positions = np.array([[x.translation.x, x.translation.y, x.translation.z] for x in t])
    quats = np.array([[x.rotation.x, x.rotation.y, x.rotation.z, x.rotation.w] for x in t])
    return times, positions, quats


def _positions_quaternions(poses: list) -> tuple[np.ndarray, np.ndarray]:
    positions = np.array([[p.position.x, p.position.y, p.position.z] for p in poses])
    quats = np.array([[p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w] for p in poses])
    return positions, quats


def pose_stamped(pose: np.ndarray, t: Time, frame_id: str) -> PoseStamped:
    """A platform pose (m; and XYZ Euler angles, rad, for 6 DOF) as ``geometry_msgs/PoseStamped``.

    A point mass (3 DOF) has no orientation: the identity quaternion.
    """
    msg = PoseStamped()
    msg.header.stamp, msg.header.frame_id = t, frame_id
    p, o = msg.pose.position, msg.pose.orientation
    p.x, p.y, p.z = float(pose[0]), float(pose[1]), float(pose[2])
    o.x, o.y, o.z, o.w = orientation_quaternion(pose[3:6]) if len(pose) == 6 else (0.0, 0.0, 0.0, 1.0)
    return msg


def twist_stamped(twist: np.ndarray, t: Time, frame_id: str) -> TwistStamped:
    """A platform twist (m/s; and the angular velocity in the base frame, rad/s) as ``TwistStamped``."""
    msg = TwistStamped()
    msg.header.stamp, msg.header.frame_id = t, frame_id
    v, w = msg.twist.linear, msg.twist.angular
    v.x, v.y, v.z = float(twist[0]), float(twist[1]), float(twist[2])
    if len(twist) == 6:
        w.x, w.y, w.z = float(twist[3]), float(twist[4]), float(twist[5])
    return msg


def float64_array(values: np.ndarray) -> array.array:
    """A float64[] field's value from a numpy array, without a Python loop over its elements."""
    out = array.array('d')
    out.frombytes(np.ascontiguousarray(values, dtype=np.float64).tobytes())
    return out


def references_to_msg(
    tick: int, arrays: Mapping[str, np.ndarray], model: str, t: Time
) -> FeedforwardReference:
    """A FeedforwardReference of the samples from ``tick`` (flat arrays, sample by sample), stamped ``t``."""
    msg = FeedforwardReference(tick=tick, reference_model=model)
    msg.header.stamp = t
    for name, values in arrays.items():
        setattr(msg, name, float64_array(values))
    msg.feasible = bool(np.all(np.isfinite(arrays['tensions'])))
    return msg


def reference_ticks(msg: FeedforwardReference, n: int) -> range:
    """The ticks a FeedforwardReference holds samples of, for a robot of ``n`` winches."""
    return range(int(msg.tick), int(msg.tick) + len(msg.q_ref) // n)


def trajectory_to_msg(traj: SampledTrajectory, name: str, frame_id: str) -> Trajectory:
    """A Trajectory message of a sampled trajectory (message time 0 is traj.time[0])."""
    msg = Trajectory()
    msg.motion_start = float(-traj.time[0])
    msg.motion_end = float(traj.motion_end - traj.time[0])
    msg.header.frame_id = frame_id
    msg.name = name
    msg.dof = int(traj.pose.shape[1])
    msg.sample_period = float(traj.dt)
    msg.poses = traj.pose.ravel().tolist()
    msg.twists = traj.twist.ravel().tolist()
    msg.accelerations = traj.acceleration.ravel().tolist()
    return msg


def trajectory_from_msg(msg: Trajectory) -> SampledTrajectory:
    """A sampled trajectory from a Trajectory message, on the axis where the motion starts at 0.

    Times are rebuilt as (k - k_start) * dt, exactly as
    :func:`cdpr_model.mechanics.trajectory.sample_segments` makes them, so a trajectory that went
    through a message gives bit-identical feed-forward.

    Args:
        msg: the message.

    Raises:
        ValueError: inconsistent sizes or a non-positive period (names the field).
    """
    m = int(msg.dof)
    if m not in (3, 6):
        raise ValueError(f'dof must be 3 or 6, got {m}')
    if not (np.isfinite(msg.sample_period) and msg.sample_period > 0.0):
        raise ValueError(f'sample_period must be finite and > 0, got {msg.sample_period}')
    arrays = {}
    for field in ('poses', 'twists', 'accelerations'):
        a = np.asarray(getattr(msg, field), dtype=float)
        if a.size == 0 or a.size % m:
            raise ValueError(f'{field} has {a.size} values, not a positive multiple of dof = {m}')
        arrays[field] = a.reshape(-1, m)
    n = arrays['poses'].shape[0]
    if any(a.shape[0] != n for a in arrays.values()):
        raise ValueError('poses, twists and accelerations must have the same number of samples')
    if not (
        np.isfinite(msg.motion_start)
        and np.isfinite(msg.motion_end)
        and 0.0 <= msg.motion_start <= msg.motion_end
    ):
        raise ValueError(
            f'motion_start {msg.motion_start} and motion_end {msg.motion_end} must be finite with 0 <= '
            'start <= end'
        )
    dt = float(msg.sample_period)
    k_start = int(round(msg.motion_start / dt))
    time = np.arange(-k_start, n - k_start) * dt
    return SampledTrajectory(time, arrays['poses'], arrays['twists'], arrays['accelerations'], dt,
                             float(msg.motion_end - msg.motion_start))


def controller_state(sample: TrackingSample, phase: str, t: Time) -> ControllerState:
    """A :class:`cdpr_model.control.tracking_monitor.TrackingSample` as ``cdpr_msgs/ControllerState``."""
    msg = ControllerState(tick=sample.tick, phase=phase, q_ref=float64_array(sample.q_ref),
                          q=float64_array(sample.q), error=float64_array(sample.q_ref - sample.q),
                          max_abs_error=float(sample.max_abs_error))
    msg.header.stamp = t
    return msg
