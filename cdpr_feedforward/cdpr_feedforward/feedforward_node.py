"""``ros2 run cdpr_feedforward feedforward``: the feed-forward unit of Sec. 3.1.3 as a node.

Takes a whole desired trajectory (``desired_trajectory``, latched, or ``load_trajectory``), checks it
(finite, sizes, tensions feasible along all of it) and streams the selected reference model's references
on ``feedforward_reference`` as the controller asks on ``reference_request``; past its end the last sample
is held. A rejected trajectory moves nothing: the reason goes to ``status``. A goal (``goal_pose``,
``goal_path``, ``goal_trajectory``, the ``follow_path`` action) replaces the rest of the motion from a
switch sample: checked alike, computed from a bounded window in a worker thread, then switched to or
deferred (:class:`cdpr_model.reference.goal_desk.GoalDesk`). Rules: ``docs/integration.md``.
"""

from __future__ import annotations

import time
from collections.abc import Callable

from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path
from rclpy.clock import Clock, ClockType
from trajectory_msgs.msg import MultiDOFJointTrajectory

from cdpr_feedforward.follow_path import FollowPathServer
from cdpr_feedforward.goal_messages import GoalReader
from cdpr_feedforward.params import PARAMS
from cdpr_feedforward.samples import on_sample
from cdpr_model.control.feedforward import InfeasibleTrajectoryError, ReferenceModel
from cdpr_model.control.streaming import ReferenceRequest as Request, ReferenceStream
from cdpr_model.mechanics.trajectory import SampledTrajectory
from cdpr_model.reference.generator import Motion, ReferenceGenerator
from cdpr_model.reference.goal_desk import GoalDesk, GoalEvent, GoalName, Make, describe
from cdpr_msgs.msg import EndEffectorSample, FeedforwardReference, ReferenceRequest, Status, Trajectory
from cdpr_msgs.srv import LoadTrajectory, SetReferenceModel
from cdpr_ros import intra
from cdpr_ros.convert import references_to_msg, stamp, trajectory_from_msg
from cdpr_ros.hot_path import HotPath, each, hot_group
from cdpr_ros.managed import ManagedNode
from cdpr_ros.node_main import run_node
from cdpr_ros.params import load_robot_param, on_set
from cdpr_ros.qos import CONTROL, GOAL, LATCHED, REQUEST
from cdpr_ros.settings import sim_settings
from cdpr_ros.status import ANSWERS, NodeEvent

POLL_PERIOD = 0.01      # s of wall time between looks at a goal being computed
TRIM_PERIOD = 0.5       # s of wall time between two trims of the motion kept


class FeedforwardNode(ManagedNode):
    """Validates desired motions and streams the feed-forward references (while active)."""

    def __init__(self) -> None:
        super().__init__('feedforward', PARAMS, ANSWERS | {GoalEvent.GOAL_REJECTED})

    def build(self) -> None:
        """Configure: the robot, the reference settings, the interfaces (inactive: no reference, no goal)."""
        self.robot = load_robot_param(self.p['robot'])
        self.settings = sim_settings(self.p)
        self.model = self.p['reference_model']
        self.min_tension = float('nan')     # N, along the present trajectory
        self.status.identify(self.robot.name, self._diagnostic_values)
        publisher = self.create_publisher(FeedforwardReference, 'feedforward_reference', CONTROL)
        self.pub = intra.offer(self, publisher)
        self.create_subscription(Trajectory, 'desired_trajectory', self._on_trajectory, LATCHED)
        # Composed, requests come on the shared hot path (by the executor, every 50 ms, references ran out).
        composed = intra.active() is not None and not self.managed
        requests = self.create_subscription(ReferenceRequest, 'reference_request', self._on_request, REQUEST,
                                            callback_group=hot_group(composed))
        self.hot_path = HotPath(self, [(requests, each(self._on_request))]) if composed else None
        self.create_subscription(EndEffectorSample, 'desired_sample', lambda m: on_sample(self, m), CONTROL)
        self.last_good: FeedforwardReference | None = None
        self.create_subscription(PoseStamped, 'goal_pose', self._on_goal, GOAL)
        self.create_subscription(Path, 'goal_path', self._on_path, GOAL)
        self.create_subscription(MultiDOFJointTrajectory, 'goal_trajectory', self._on_multidof, GOAL)
        self.goals = GoalReader.of(self.p, self.robot.dof)   # what a goal message is read with
        on_set(self, PARAMS, self._on_set)                   # the goal limits, for the next goal
        self.motion: Motion | None = None                   # the motion in force (a window of it)
        self.generator: ReferenceGenerator | None = None    # of the motion in force (its model)
        self.desk = GoalDesk()                              # the goal computed and the goal reached
        self.last_request: Request | None = None
        wall = Clock(clock_type=ClockType.STEADY_TIME)      # goal compute times: wall time, also on sim time
        self.poll_timer = self.create_timer(POLL_PERIOD, self._poll, clock=wall, autostart=False)  # a goal's
        self.create_timer(TRIM_PERIOD, self._trim, clock=wall)
        self.create_service(LoadTrajectory, 'load_trajectory', self._on_load)
        self.create_service(SetReferenceModel, 'set_reference_model', self._on_set_model)
        self.ready = self.finished = False   # listeners ready; trajectory_finished said for this trajectory
        self.stream = ReferenceStream(self.p['lookahead'])
        self.follow_path = FollowPathServer(self)           # the follow_path action: goals with outcomes
        self.status.report(Status.OK, NodeEvent.READY, f'robot {self.robot.name}, model {self.model}')

    def _on_set(self, changes: dict) -> str | None:
        try:
            self.goals, text, figures = self.goals.with_limits(changes)
        except ValueError as exc:
            return str(exc)
        self.status.report(Status.OK, NodeEvent.PARAMETER_SET, text, values=figures)
        return None

    def _accept(self, msg: Trajectory) -> tuple[bool, str, float]:
        """A whole trajectory (topic or service): (accepted, why, its lowest tension in N)."""
        try:
            traj = trajectory_from_msg(msg)
            if traj.pose.shape[1] != self.robot.dof:
                raise ValueError(
                    f'trajectory has dof {traj.pose.shape[1]}, robot {self.robot.name!r} has {self.robot.dof}'
                )
        except ValueError as exc:
            self.status.report(Status.ERROR, NodeEvent.TRAJECTORY_REJECTED, str(exc))
            return False, str(exc), float('nan')
        self.desk.target = None
        return self._use(traj)

    def _use(self, traj: SampledTrajectory) -> tuple[bool, str, float]:
        """Check a whole new motion along all of it and stream it from the controller's present on."""
        try:
            generator = ReferenceGenerator(self.robot, self.settings, self.model)
            motion = generator.start(traj)
        except (InfeasibleTrajectoryError, ValueError) as exc:
            self.status.report(Status.ERROR, NodeEvent.TRAJECTORY_REJECTED, str(exc))
            return False, str(exc), float('nan')
        self.status.publish(self.desk.cancel('a new trajectory replaced it'))
        self.generator, self.motion = generator, motion
        self.min_tension = motion.min_tension
        self.stream.restart()
        self.finished = False
        text = f'{len(traj)} samples, {describe(motion)}'
        self.status.report(Status.OK, NodeEvent.TRAJECTORY_ACCEPTED, text)
        return True, text, motion.min_tension

    def _on_goal(self, msg: PoseStamped) -> None:
        self.offer_goal('goal', msg.header.stamp, lambda: self.goals.pose(msg))

    def _on_path(self, msg: Path) -> None:
        self.offer_goal('path', msg.header.stamp, lambda: self.goals.path(msg))

    def _on_multidof(self, msg: MultiDOFJointTrajectory) -> None:
        self.offer_goal('trajectory', msg.header.stamp, lambda: self.goals.multidof(msg))

    def offer_goal(self, kind: str, t: Time, parse: Callable[[], Make]) -> None:
        """A goal of any kind: checked here, computed in the worker thread from a window before its switch."""
        name = GoalName(kind, t.sec, t.nanosec)
        if not self.active:
            self.status.report(Status.WARN, GoalEvent.GOAL_REJECTED, f'{name}: the feed-forward is inactive')
            return
        self.status.publish(self.desk.offer(name, parse, self.motion, self.generator, self.stream.until,
                                            time.monotonic()))
        if self.desk.pending is not None:
            self.poll_timer.reset()

    def _poll(self) -> None:
        """A goal computed is switched to; one late is deferred."""
        motion, reports = self.desk.poll(self.generator, self.motion, self.stream.until, time.monotonic())
        self.status.publish(reports)
        if motion is not None:
            self.motion, self.min_tension, self.finished = motion, motion.min_tension, False
            if self.last_request is not None:
                self._send(self.last_request)    # the controller gets the new samples without asking again
        if self.desk.pending is None:
            self.poll_timer.cancel()

    def _trim(self) -> None:
        """The motion kept moves on with the controller (not while a goal is computed from it)."""
        if self.desk.pending is None and self.motion is not None and self.generator is not None and \
                self.last_request is not None:
            self.motion = self.generator.advance(self.motion, self.last_request.present)

    def release(self) -> None:
        """Stop the worker thread (a goal being computed is dropped)."""
        desk = getattr(self, 'desk', None)
        if desk is not None:
            desk.close()

    def destroy_node(self) -> None:
        """Release, then destroy."""
        self.release()
        super().destroy_node()

    def _diagnostic_values(self) -> dict[str, object]:
        return {'reference model': self.model, 'samples kept': 0 if self.motion is None
                else self.motion.retained_samples, 'minimum tension (N)': self.min_tension,
                'finished': self.finished, 'goal being computed': self.desk.pending is not None,
                'goal compute time (s)': self.desk.switches.cost()}

    def _on_trajectory(self, msg: Trajectory) -> None:
        self._accept(msg)

    def _on_load(self, request: LoadTrajectory.Request, response: LoadTrajectory.Response
                 ) -> LoadTrajectory.Response:
        response.accepted, response.message, response.min_tension = self._accept(request.trajectory)
        return response

    def _on_set_model(self, request: SetReferenceModel.Request, response: SetReferenceModel.Response
                      ) -> SetReferenceModel.Response:
        response.success = request.model in tuple(ReferenceModel)
        if not response.success:
            response.message = (f'unknown reference model {request.model!r}; '
                                f'known: {", ".join(ReferenceModel)}')
            self.status.report(Status.WARN, NodeEvent.MODEL_REJECTED, response.message)
            return response
        self.model = request.model
        response.message = f'reference model {self.model} for the next trajectory'
        return response

    def _on_request(self, msg: ReferenceRequest) -> None:
        request = Request(int(msg.present), int(msg.needed))
        self.last_request = request
        self.desk.switches.observe(request.present, time.monotonic())
        self._send(request)

    def _listeners_ready(self) -> bool:
        if self.ready:
            return True
        names = {i.node_name for i in self.get_subscriptions_info_by_topic(self.pub.topic_name)}
        # a node that reads in batches subscribes through its '<name>_polled' reader (cdpr_ros.polling)
        names |= {n.removesuffix('_polled') for n in names}
        self.ready = set(self.p['wait_for']) <= names
        return self.ready

    def _send(self, request: Request) -> None:
        # Volatile: sent once the wait_for nodes subscribe (the controller asks again until it holds them).
        motion = self.motion
        if motion is None or not self.active or not self._listeners_ready():
            return
        ticks = self.stream.on_request(request, time.monotonic(), self.desk.limit)
        if not ticks:
            return
        self.status.publish(self.desk.reached(ticks))
        if ticks.stop > motion.stop and not self.finished:
            self.finished = True
            self.status.report(Status.OK, NodeEvent.TRAJECTORY_FINISHED,
                               f'holding its last sample from tick {motion.stop}', motion.stop)
        # Past its end the motion's last sample (at rest) is held, so the robot stays at the goal under
        # the PID law instead of the controller's watchdog calling the references stale.
        dt = self.robot.control.dt_feedforward
        for first, arrays in motion.chunks(ticks):
            intra.publish(self.pub, references_to_msg(first, arrays, motion.model, stamp(first * dt)))


def main(args: list[str] | None = None) -> int:
    """Entry point."""
    return run_node(FeedforwardNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
