"""``ros2 run cdpr_feedforward feedforward``: the feed-forward unit of Sec. 3.1.3 as a node.

Takes a whole desired trajectory (topic ``desired_trajectory``, latched, or service
``load_trajectory``), checks it (finite, sizes, tensions feasible along all of it), computes the
tension distribution, zeta_rg, zeta_f, q_rg and its derivatives, and the pre-compensated q_ref of the
selected reference model (all by cdpr_model), then streams its Delta t_b samples on
``feedforward_reference``, as the controller asks for them on ``reference_request``: up to
``lookahead`` samples ahead of its present tick, up to 100 consecutive samples a message
(:mod:`cdpr_model.control.streaming`; no clock is involved). Past its end the last sample is held
(sent on for later ticks) until the next trajectory.
A rejected trajectory moves nothing: the reason goes to ``status`` and the log.

A goal pose (``geometry_msgs/PoseStamped`` on ``goal_pose``, in the base frame) replaces the rest of
the motion from a switch sample (:func:`cdpr_model.mechanics.goals.retarget`): checked like a
trajectory; ``goal_accepted`` (``goal_preempted`` when it cut a motion short), then ``goal_reached`` once
the references reach it; a bad one is ``goal_rejected`` and changes nothing. Its references are computed
by :class:`cdpr_model.reference.generator.ReferenceGenerator` from a window before the switch, in a worker
thread, while the motion in force is streamed up to the switch, chosen ahead of what the controller will
have consumed by then (:class:`cdpr_model.control.goal_timing.SwitchPlanner`); a goal not ready in time
is ``goal_deferred`` to a later switch. The node keeps about ``KEEP`` s of samples before the controller's
present tick and the motion ahead: its memory does not grow with uptime.
A ``nav_msgs/Path`` on ``goal_path`` or a one-joint ``trajectory_msgs/MultiDOFJointTrajectory`` on
``goal_trajectory`` does the same through via points, timed by their stamps / ``time_from_start`` from
the first sample not yet sent (:func:`cdpr_model.mechanics.goals.retarget_via`).

Set-points may also be streamed one by one on ``desired_sample`` (rigid and elasto-static models
only: the elasto-dynamic ones need the whole motion). Each is checked the same way; a bad one is
dropped with a ``sample_rejected`` status and the last good reference is published again, held.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from std_msgs.msg import Header
from trajectory_msgs.msg import MultiDOFJointTrajectory

from cdpr_model.control.events import Event
from cdpr_model.control.feedforward import InfeasibleTrajectoryError, ReferenceModel, sample_feedforward
from cdpr_model.control.goal_timing import SwitchPlanner
from cdpr_model.control.streaming import LOOKAHEAD, ReferenceRequest as Request, ReferenceStream
from cdpr_model.mechanics.goals import GoalLimits, goal_vector, retarget, retarget_via
from cdpr_model.mechanics.trajectory import SampledTrajectory
from cdpr_model.reference.generator import Motion, ReferenceGenerator
from cdpr_msgs.msg import EndEffectorSample, FeedforwardReference, ReferenceRequest, Status, Trajectory
from cdpr_msgs.srv import LoadTrajectory, SetReferenceModel
from cdpr_ros import intra
from cdpr_ros.convert import (
    references_to_msg,
    stamp,
    trajectory_from_msg,
    via_points_from_multidof,
    via_points_from_path,
)
from cdpr_ros.hot_path import HotPath, each, hot_group
from cdpr_ros.node_main import run_node
from cdpr_ros.params import FRAME_ID, ROBOT, Param, declare, load_robot_param
from cdpr_ros.qos import CONTROL, GOAL, LATCHED, REQUEST
from cdpr_ros.settings import MODEL_PARAMS, sim_settings
from cdpr_ros.status import StatusReporter

PARAMS = [
    ROBOT,
    Param(
        'reference_model',
        'elasto_static_consistent',
        'reference model giving q_ref (Sec. 3.2); the default: the best here at a millisecond a motion '
        '(docs/reference-models.md), elasto_static is the paper\'s',
        choices=tuple(ReferenceModel),
    ),
    Param('wait_for', ['pid_controller'], 'node names that must subscribe before references are sent'),
    Param(
        'lookahead',
        LOOKAHEAD,
        "references sent ahead of the controller's present tick",
        'samples',
        low=1,
        high=100000,
    ),
    Param('max_speed', 0.5, 'goal_pose and untimed goal_path / goal_trajectory: peak speed of the motion '
          'to a goal (rad/s for angles)', 'm/s', low=1e-6, high=100.0),
    Param('max_acceleration', 1.0, 'goal_pose and untimed goal_path / goal_trajectory: peak acceleration '
          'of the motion to a goal', 'm/s^2', low=1e-6, high=1000.0),
    Param('goal_duration', 0.0, 'goal_pose: duration of the motion to a goal (0: from the limits)', 's',
          low=0.0, high=600.0),
    FRAME_ID,
    *MODEL_PARAMS,
]


POLL_PERIOD = 0.01      # s of wall time between looks at a goal being computed
TRIM_PERIOD = 0.5       # s of wall time between two trims of the motion kept


@dataclass
class _Goal:
    """A goal being computed in the worker thread."""

    label: str
    make: Callable[[SampledTrajectory, int], SampledTrajectory]
    switch: int
    old_end: int
    future: Future[Motion]
    started: float          # wall time, s
    deferrals: int = 0


class FeedforwardNode(Node):
    """Validates desired motions and streams the feed-forward references."""

    def __init__(self) -> None:
        super().__init__('feedforward')
        self.p = declare(self, PARAMS)
        self.robot = load_robot_param(self.p['robot'])
        self.settings = sim_settings(self.p)
        self.model = self.p['reference_model']
        self.min_tension = float('nan')     # N, along the present trajectory
        self.status = StatusReporter(self, self.robot.name, self._diagnostic_values)
        self.pub = intra.offer(
            self, self.create_publisher(FeedforwardReference, 'feedforward_reference', CONTROL)
        )
        self.create_subscription(Trajectory, 'desired_trajectory', self._on_trajectory, LATCHED)
        # Composed, the controller's requests come in-process, on the process's shared hot path: served by
        # the executor only at housekeeping (every 50 ms), the lockstep loop at 3-4x real time ran out of
        # references and slept about 22 ms of every 50 (measured 2026-12-17).
        composed = intra.active() is not None
        requests = self.create_subscription(ReferenceRequest, 'reference_request', self._on_request, REQUEST,
                                            callback_group=hot_group(composed))
        self.hot_path = HotPath(self, [(requests, each(self._on_request))]) if composed else None
        self.create_subscription(EndEffectorSample, 'desired_sample', self._on_sample, CONTROL)
        self.last_good: FeedforwardReference | None = None
        self.create_subscription(PoseStamped, 'goal_pose', self._on_goal, GOAL)
        self.create_subscription(Path, 'goal_path', self._on_path, GOAL)
        self.create_subscription(MultiDOFJointTrajectory, 'goal_trajectory', self._on_multidof, GOAL)
        self.limits = GoalLimits(self.p['max_speed'], self.p['max_acceleration'], self.p['goal_duration'])
        self.motion: Motion | None = None                   # the motion in force (a window of it)
        self.generator: ReferenceGenerator | None = None    # of the motion in force (its model)
        self.goal: tuple[int, str] | None = None            # (sample where it is reached, its name)
        self.pending: _Goal | None = None                   # a goal being computed
        self.switches = SwitchPlanner()
        self.worker = ThreadPoolExecutor(max_workers=1, thread_name_prefix='goal')
        self.last_request: Request | None = None
        wall = Clock(clock_type=ClockType.STEADY_TIME)      # goal compute times: wall time, also on sim time
        self.poll_timer = self.create_timer(POLL_PERIOD, self._poll, clock=wall)   # while a goal is computed
        self.poll_timer.cancel()
        self.create_timer(TRIM_PERIOD, self._trim, clock=wall)
        self.create_service(LoadTrajectory, 'load_trajectory', self._on_load)
        self.create_service(SetReferenceModel, 'set_reference_model', self._on_set_model)
        self.ready = False
        self.finished = False        # trajectory_finished reported for the present trajectory
        self.stream = ReferenceStream(self.p['lookahead'])
        self.status.report(Status.OK, Event.READY, f'robot {self.robot.name}, model {self.model}')

    def _accept(self, msg: Trajectory) -> tuple[bool, str, float]:
        try:
            traj = trajectory_from_msg(msg)
            if traj.pose.shape[1] != self.robot.dof:
                raise ValueError(
                    f'trajectory has dof {traj.pose.shape[1]}, robot {self.robot.name!r} has {self.robot.dof}'
                )
        except ValueError as exc:
            self.status.report(Status.ERROR, Event.TRAJECTORY_REJECTED, str(exc))
            return False, str(exc), float('nan')
        self.goal = None
        return self._use(traj)

    def _use(self, traj: SampledTrajectory) -> tuple[bool, str, float]:
        """Check a whole new motion along all of it and stream it from the controller's present on."""
        try:
            generator = ReferenceGenerator(self.robot, self.settings, self.model)
            motion = generator.start(traj)
        except (InfeasibleTrajectoryError, ValueError) as exc:
            self.status.report(Status.ERROR, Event.TRAJECTORY_REJECTED, str(exc))
            return False, str(exc), float('nan')
        self._cancel_goal('a new trajectory replaced it')
        self.generator, self.motion = generator, motion
        self.min_tension = motion.min_tension
        self.stream.restart()
        self.finished = False
        text = f'{len(traj)} samples, {self._describe(motion)}'
        self.status.report(Status.OK, Event.TRAJECTORY_ACCEPTED, text)
        return True, text, motion.min_tension

    def _describe(self, motion: Motion) -> str:
        info = ', '.join(f'{k} {v}' for k, v in motion.info.items())
        return f'model {motion.model}, min tension {motion.min_tension:.4g} N' + (f', {info}' if info else '')

    def _on_goal(self, msg: PoseStamped) -> None:
        def parse() -> Callable[[SampledTrajectory, int], SampledTrajectory]:
            frame = self.p['frame_id']
            if msg.header.frame_id != frame:
                raise ValueError(f'frame {msg.header.frame_id!r} is not the robot base frame {frame!r}')
            p, q = msg.pose.position, msg.pose.orientation
            goal = goal_vector(self.robot.dof, np.array([p.x, p.y, p.z]), np.array([q.x, q.y, q.z, q.w]))
            return lambda traj, switch: retarget(traj, switch, goal, self.limits)

        self._retarget('goal', msg.header.stamp, parse)

    def _on_path(self, msg: Path) -> None:
        self._retarget('path', msg.header.stamp,
                       lambda: self._via(*via_points_from_path(msg, self.p['frame_id'])))

    def _on_multidof(self, msg: MultiDOFJointTrajectory) -> None:
        self._retarget('trajectory', msg.header.stamp,
                       lambda: self._via(*via_points_from_multidof(msg, self.p['frame_id'])))

    def _via(self, times: np.ndarray, positions: np.ndarray, quaternions: np.ndarray
             ) -> Callable[[SampledTrajectory, int], SampledTrajectory]:
        dof = self.robot.dof
        poses = np.array([goal_vector(dof, p, q) for p, q in zip(positions, quaternions, strict=True)])
        return lambda traj, switch: retarget_via(traj, switch, times, poses, self.limits)

    def _retarget(
        self, kind: str, t: Time, parse: Callable[[], Callable[[SampledTrajectory, int], SampledTrajectory]]
    ) -> None:
        """A goal of any kind: checked here, computed in the worker thread from a window before its switch."""
        label = f'{kind} stamped {t.sec}.{t.nanosec:09d} s: '
        if self.motion is None or self.generator is None:
            self.status.report(Status.ERROR, Event.GOAL_REJECTED, f'{label}no present motion to start from')
            return
        try:
            motion = parse()
        except ValueError as exc:
            self.status.report(Status.ERROR, Event.GOAL_REJECTED, f'{label}{exc}')
            return
        self._cancel_goal(f'superseded by the {label.rstrip(": ")}')
        now = time.monotonic()
        switch = self.switches.switch(self.stream.until, now)
        self.pending = _Goal(label, motion, switch, self.motion.end, self._submit(switch, motion), now)
        self.poll_timer.reset()

    def _submit(self, switch: int, make: Callable[[SampledTrajectory, int], SampledTrajectory]
                ) -> Future[Motion]:
        assert self.motion is not None and self.generator is not None
        return self.worker.submit(self.generator.plan, self.motion, switch, make)

    def _cancel_goal(self, why: str) -> None:
        """A goal still being computed is dropped (its result, when it comes, is not used)."""
        if self.pending is None:
            return
        self.pending.future.cancel()
        self.status.report(Status.WARN, Event.GOAL_REJECTED, f'{self.pending.label}{why} before it was ready')
        self.pending = None

    def _poll(self) -> None:
        """A goal computed is switched to; one late is deferred."""
        goal, now = self.pending, time.monotonic()
        if goal is not None and goal.future.done():
            self.pending = None
            self._switch(goal, now)
        elif goal is not None and self.switches.late(goal.switch):
            self._defer(goal, now)
        if self.pending is None:
            self.poll_timer.cancel()

    def _trim(self) -> None:
        """The motion kept moves on with the controller (not while a goal is computed from it)."""
        if self.pending is None and self.motion is not None and self.generator is not None and \
                self.last_request is not None:
            self.motion = self.generator.advance(self.motion, self.last_request.present)

    def _switch(self, goal: _Goal, now: float) -> None:
        try:
            motion = goal.future.result()
        except (InfeasibleTrajectoryError, ValueError) as exc:
            self.status.report(Status.ERROR, Event.GOAL_REJECTED, f'{goal.label}{exc}')
            return
        self.switches.measured(now - goal.started)
        self.motion = motion
        self.min_tension = motion.min_tension
        self.finished = False
        self.status.report(Status.OK, Event.GOAL_ACCEPTED, f'{goal.label}from sample {goal.switch} '
                           f'(computed in {now - goal.started:.3f} s), {self._describe(motion)}', goal.switch)
        if goal.switch < goal.old_end:
            self.status.report(Status.OK, Event.GOAL_PREEMPTED, f'{goal.label}the motion before it ends at '
                               f'sample {goal.switch} instead of {goal.old_end}', goal.switch)
        self.goal = (motion.end, goal.label)
        if self.last_request is not None:
            self._send(self.last_request)        # the controller gets the new samples without asking again

    def _defer(self, goal: _Goal, now: float) -> None:
        """Not ready before the controller needs the switch sample: a later one, or refused."""
        goal.future.cancel()
        switch = self.switches.defer(goal.deferrals, now - goal.started, self.stream.until, now)
        if switch is None:
            self.pending = None
            self.status.report(Status.ERROR, Event.GOAL_REJECTED, f'{goal.label}not computed in time after '
                               f'{goal.deferrals} deferrals (planned {self.switches.cost():.3f} s a goal)')
            return
        self.status.report(Status.WARN, Event.GOAL_DEFERRED,
                           f'{goal.label}not ready {now - goal.started:.3f} s '
                           f'after it came: switches at sample {switch} instead of {goal.switch}', switch)
        self.pending = _Goal(goal.label, goal.make, switch, goal.old_end, self._submit(switch, goal.make),
                             now, goal.deferrals + 1)

    def destroy_node(self) -> None:
        """Stop the worker thread (a goal being computed is dropped)."""
        self.worker.shutdown(wait=False, cancel_futures=True)
        super().destroy_node()

    def _diagnostic_values(self) -> dict[str, object]:
        return {'reference model': self.model, 'samples kept': 0 if self.motion is None
                else self.motion.retained_samples, 'minimum tension (N)': self.min_tension,
                'finished': self.finished, 'goal being computed': self.pending is not None,
                'goal compute time (s)': self.switches.cost()}

    def _on_trajectory(self, msg: Trajectory) -> None:
        self._accept(msg)

    def _on_load(
        self, request: LoadTrajectory.Request, response: LoadTrajectory.Response
    ) -> LoadTrajectory.Response:
        response.accepted, response.message, response.min_tension = self._accept(request.trajectory)
        return response

    def _on_set_model(
        self, request: SetReferenceModel.Request, response: SetReferenceModel.Response
    ) -> SetReferenceModel.Response:
        if request.model not in tuple(ReferenceModel):
            response.success = False
            response.message = (
                f'unknown reference model {request.model!r}; known: {", ".join(ReferenceModel)}'
            )
            self.status.report(Status.WARN, Event.MODEL_REJECTED, response.message)
            return response
        self.model = request.model
        response.success = True
        response.message = f'reference model {self.model} for the next trajectory'
        return response

    def _on_sample(self, msg: EndEffectorSample) -> None:
        """A streamed set-point: checked like a trajectory; a bad one is dropped and the last good held."""
        if self.motion is not None:
            return                      # a whole trajectory is being streamed: it has priority
        prev = self.last_good
        dt = self.robot.control.dt_feedforward
        try:
            r = sample_feedforward(
                self.robot,
                msg.pose,
                msg.twist,
                msg.acceleration,
                self.model,
                None if prev is None else np.array(prev.qd_rg),
                dt,
                self.settings.model_friction_scale,
            )
        except (InfeasibleTrajectoryError, ValueError) as exc:
            self.status.report(
                Status.WARN, Event.SAMPLE_REJECTED, f'sample tick {msg.tick}: {exc}', int(msg.tick)
            )
            if prev is not None:
                held = FeedforwardReference(
                    **{f: getattr(prev, f) for f in prev.get_fields_and_field_types()}
                )
                held.tick = msg.tick
                held.qd_ref = [0.0] * len(prev.q_ref)
                held.qdd_rg = [0.0] * len(prev.q_ref)
                held.header = Header(stamp=msg.header.stamp)     # a new one: prev was sent already
                intra.publish(self.pub, held)
            return
        qd_ref = np.zeros_like(r.q_ref) if prev is None else (r.q_ref - np.array(prev.q_ref)) / dt
        m = FeedforwardReference(
            tick=msg.tick,
            reference_model=self.model,
            q_ref=r.q_ref.tolist(),
            qd_ref=qd_ref.tolist(),
            q_rg=r.q_rg.tolist(),
            qd_rg=r.qd_rg.tolist(),
            qdd_rg=r.qdd_rg.tolist(),
            zeta_rg=r.zeta_rg.tolist(),
            zeta_f=r.zeta_f.tolist(),
            tensions=r.tensions.tolist(),
            feasible=True,
        )
        m.header.stamp = msg.header.stamp
        intra.publish(self.pub, m)
        self.last_good = m

    def _on_request(self, msg: ReferenceRequest) -> None:
        request = Request(int(msg.present), int(msg.needed))
        self.last_request = request
        self.switches.observe(request.present, time.monotonic())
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
        # References are volatile: send only once the controller (and a recorder, if asked) subscribes,
        # or the first ones are lost to it; the controller asks again until it holds them.
        motion = self.motion
        if motion is None or not self._listeners_ready():
            return
        limit = None if self.pending is None else self.pending.switch
        ticks = self.stream.on_request(request, time.monotonic(), limit)
        if not ticks:
            return
        if self.goal is not None and ticks.stop > self.goal[0]:
            at = max(ticks.start, self.goal[0])
            self.status.report(Status.OK, Event.GOAL_REACHED,
                               f'{self.goal[1]}the references are at the goal from tick {at}', at)
            self.goal = None
        if ticks.stop > motion.stop and not self.finished:
            self.finished = True
            self.status.report(Status.OK, Event.TRAJECTORY_FINISHED,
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
