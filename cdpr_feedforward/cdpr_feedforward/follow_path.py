"""The ``follow_path`` action (``cdpr_msgs/action/FollowPath``): a goal_path with feedback and an outcome.

A goal is checked when it arrives (frame, poses, stamps, limits: a malformed one is rejected), then
offered to the feed-forward's goal desk like a ``goal_path`` message; the desk's reports about it, the
controller's ``controller_state`` and the plant's ``platform_pose`` decide its outcome
(:class:`cdpr_model.reference.follow_path.FollowedGoal`). A cancel is a smooth stop: a goal from the
first unsent sample to where the motion comes to rest at ``max_acceleration``; CANCELED once it is there.
The action never blocks the reference stream: it only offers goals and reads what is published.
"""

from __future__ import annotations

import itertools
import math
from typing import TYPE_CHECKING, Any

from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseStamped
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.action.server import ServerGoalHandle
from rclpy.task import Future

from cdpr_model.control.events import Report
from cdpr_model.mechanics.goals import retarget, stop_goal
from cdpr_model.mechanics.kinematics import orientation_quaternion
from cdpr_model.reference.follow_path import FollowCode, FollowedGoal, progress
from cdpr_model.reference.goal_desk import GoalName, Make
from cdpr_msgs.action import FollowPath
from cdpr_msgs.msg import ControllerState
from cdpr_ros.qos import POSE

if TYPE_CHECKING:
    from cdpr_feedforward.feedforward_node import FeedforwardNode

__all__ = ['FollowPathServer']

FEEDBACK_PERIOD = 0.1       # s of the node's clock between feedback messages (10 Hz)


class FollowPathServer:
    """Serves ``follow_path`` for a feed-forward node; one goal in force (a new one preempts it)."""

    def __init__(self, node: FeedforwardNode) -> None:
        self.node = node
        self.goals: dict[bytes, tuple[ServerGoalHandle, FollowedGoal, Future]] = {}
        self.phase = 'idle'
        self.pose: tuple[float, float, float] | None = None
        self._stamps = itertools.count(1)
        ActionServer(node, FollowPath, 'follow_path', execute_callback=self._execute,
                     goal_callback=self._check, cancel_callback=self._cancel)
        node.create_subscription(ControllerState, 'controller_state', self._on_state, POSE)
        node.create_subscription(PoseStamped, 'platform_pose', self._on_pose, POSE)
        node.status.listeners.append(self._on_report)
        node.create_timer(FEEDBACK_PERIOD, self._feedback)

    def _reader(self, goal: Any) -> Any:
        asked = (('max_speed', goal.max_speed), ('max_acceleration', goal.max_acceleration))
        changes = {k: v for k, v in asked if v != 0.0}
        return self.node.goals.with_limits(changes)[0]

    def _make(self, goal: Any) -> Make:
        """The motion rule of a goal (raises ValueError when it is malformed)."""
        if not goal.path.poses:
            raise ValueError('the path has no pose')
        if not (goal.goal_tolerance >= 0.0 and math.isfinite(goal.goal_tolerance)):
            raise ValueError(f'goal_tolerance must be >= 0 m, got {goal.goal_tolerance}')
        reader = self._reader(goal)
        if len(goal.path.poses) == 1:
            pose = PoseStamped(header=goal.path.header, pose=goal.path.poses[0].pose)
            return reader.pose(pose)
        return reader.path(goal.path)

    def _check(self, goal: Any) -> GoalResponse:
        if not self.node.active:
            self.node.get_logger().warning('follow_path: goal rejected: the feed-forward is inactive')
            return GoalResponse.REJECT
        try:
            self._make(goal)
        except ValueError as exc:
            self.node.get_logger().warning(f'follow_path: goal rejected: {exc}')
            return GoalResponse.REJECT
        return GoalResponse.ACCEPT

    def _name(self, kind: str) -> GoalName:
        # a stamp of its own, so that the desk's reports name this goal alone
        t = self.node.get_clock().now().nanoseconds
        return GoalName(kind, t // 10**9, (t % 10**9) // 1000 * 1000 + next(self._stamps) % 1000)

    def _offer(self, name: GoalName, make: Make) -> None:
        self.node.offer_goal(name.kind, Time(sec=name.sec, nanosec=name.nanosec), lambda: make)

    async def _execute(self, handle: ServerGoalHandle) -> FollowPath.Result:
        goal = handle.request
        followed = FollowedGoal(self._name('action'), float(goal.goal_tolerance),
                                self.node.robot.control.dt_feedforward)
        done: Future = Future()
        self.goals[bytes(handle.goal_id.uuid)] = (handle, followed, done)
        end = goal.path.poses[-1].pose.position
        followed.target = (end.x, end.y, end.z)
        self._offer(followed.name, self._make(goal))
        await done
        code, message = followed.outcome or (FollowCode.CONTROLLER_FAULT, 'ended without an outcome')
        del self.goals[bytes(handle.goal_id.uuid)]
        if code is FollowCode.SUCCESS:
            handle.succeed()
        elif code is FollowCode.CANCELED:
            handle.canceled()
        else:
            handle.abort()
        error = followed.final_error(self.pose)
        return FollowPath.Result(error_code=int(code), message=message, final_error=error)

    def _cancel(self, handle: ServerGoalHandle) -> CancelResponse:
        entry = self.goals.get(bytes(handle.goal_id.uuid))
        if entry is None or entry[1].outcome is not None:
            return CancelResponse.REJECT
        followed, limits = entry[1], self._reader(handle.request).limits
        followed.stop = self._name('stop')
        self._offer(followed.stop, lambda traj, switch: retarget(
            traj, switch, stop_goal(traj, switch, limits.max_acceleration), limits))
        return CancelResponse.ACCEPT

    def _on_report(self, report: Report) -> None:
        for _, followed, done in list(self.goals.values()):
            followed.on_report(report)
            self._settle(followed, done)

    def _on_state(self, msg: ControllerState) -> None:
        self.phase = msg.phase
        for _, followed, done in list(self.goals.values()):
            followed.on_phase(msg.phase, float(msg.max_abs_error))
            self._settle(followed, done)

    def _on_pose(self, msg: PoseStamped) -> None:
        p = msg.pose.position
        self.pose = (p.x, p.y, p.z)

    def _settle(self, followed: FollowedGoal, done: Future) -> None:
        if followed.outcome is not None and not done.done():
            done.set_result(True)

    def _feedback(self) -> None:
        now = self.node.get_clock().now().nanoseconds * 1e-9
        motion, request = self.node.motion, self.node.last_request
        for handle, followed, done in list(self.goals.values()):
            followed.judge(now, followed.final_error(self.pose))
            self._settle(followed, done)
            if motion is None or request is None or not followed.started or done.done():
                continue
            present, traj = request.present, motion.trajectory
            p = traj.pose[min(max(present - motion.first, 0), len(traj) - 1)]
            done_part, remaining = progress(followed.switch, motion.end, present,
                                            self.node.robot.control.dt_feedforward)
            fb = FollowPath.Feedback(progress=done_part, time_remaining=remaining,
                                     max_joint_error=followed.max_error,
                                     min_tension=float(motion.min_tension), controller_phase=self.phase)
            d = fb.desired_pose
            d.position.x, d.position.y, d.position.z = float(p[0]), float(p[1]), float(p[2])
            o = d.orientation
            o.x, o.y, o.z, o.w = orientation_quaternion(p[3:6]) if len(p) == 6 else (0.0, 0.0, 0.0, 1.0)
            handle.publish_feedback(fb)
