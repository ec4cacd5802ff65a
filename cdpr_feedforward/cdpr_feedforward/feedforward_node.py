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
the motion from the first sample not yet sent (:func:`cdpr_model.mechanics.goals.retarget`): checked
like a trajectory; ``goal_accepted`` (``goal_preempted`` when it cut a motion short), then
``goal_reached`` once the references reach it; a bad one is ``goal_rejected`` and changes nothing.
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

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path
from rclpy.node import Node
from std_msgs.msg import Header
from trajectory_msgs.msg import MultiDOFJointTrajectory

from cdpr_model.control.feedforward import InfeasibleTrajectoryError, ReferenceModel, sample_feedforward
from cdpr_model.control.streaming import (
    LOOKAHEAD,
    ReferenceRequest as Request,
    ReferenceStream,
    sample_chunks,
)
from cdpr_model.control.supervision import Event
from cdpr_model.mechanics.goals import GoalLimits, end_sample, goal_vector, retarget, retarget_via
from cdpr_model.mechanics.trajectory import SampledTrajectory
from cdpr_model.simulation.closed_loop import reference_arrays
from cdpr_model.study.reference_models import reference_trajectory
from cdpr_model.study.scenario import build_scenario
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
        'elasto_dynamic',
        'reference model giving q_ref (Sec. 3.2)',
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
        self.traj: SampledTrajectory | None = None          # the present motion
        self.goal: tuple[int, str] | None = None            # (sample where it is reached, its name)
        self.create_service(LoadTrajectory, 'load_trajectory', self._on_load)
        self.create_service(SetReferenceModel, 'set_reference_model', self._on_set_model)
        self.samples: dict[str, np.ndarray] | None = None   # (K, n) per array of FeedforwardReference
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
        return self._use(traj, Event.TRAJECTORY_ACCEPTED, Event.TRAJECTORY_REJECTED, restart=True)

    def _use(
        self, traj: SampledTrajectory, accepted: Event, rejected: Event, restart: bool, label: str = ''
    ) -> tuple[bool, str, float]:
        """Check a motion along all of it and stream it (``restart``: from the present again)."""
        try:
            sc = build_scenario(self.robot, self.settings, traj)
            ref = reference_trajectory(sc, self.model)
        except (InfeasibleTrajectoryError, ValueError) as exc:
            self.status.report(Status.ERROR, rejected, f'{label}{exc}')
            return False, str(exc), float('nan')
        inputs = sc.reference_samples(ref.q_ref, ref.setpoints)
        r = sc.rigid
        self.samples = reference_arrays(inputs, r.q_rg, r.qd_rg, r.tensions)
        self.traj = traj
        self.min_tension = r.min_tension
        if restart:
            self.stream.restart()
        self.finished = False
        info = ', '.join(f'{k} {v}' for k, v in ref.info.items() if isinstance(v, (int, float)))
        text = f'{len(traj)} samples, model {self.model}, min tension {r.min_tension:.4g} N' + (
            f', {info}' if info else ''
        )
        self.status.report(Status.OK, accepted, f'{label}{text}')
        return True, text, r.min_tension

    def _on_goal(self, msg: PoseStamped) -> None:
        def motion(traj: SampledTrajectory, switch: int) -> SampledTrajectory:
            frame = self.p['frame_id']
            if msg.header.frame_id != frame:
                raise ValueError(f'frame {msg.header.frame_id!r} is not the robot base frame {frame!r}')
            p, q = msg.pose.position, msg.pose.orientation
            goal = goal_vector(self.robot.dof, np.array([p.x, p.y, p.z]), np.array([q.x, q.y, q.z, q.w]))
            return retarget(traj, switch, goal, self.limits)

        self._retarget('goal', msg.header.stamp, motion)

    def _on_path(self, msg: Path) -> None:
        self._retarget('path', msg.header.stamp, lambda traj, switch: self._via(
            traj, switch, *via_points_from_path(msg, self.p['frame_id'])))

    def _on_multidof(self, msg: MultiDOFJointTrajectory) -> None:
        self._retarget('trajectory', msg.header.stamp, lambda traj, switch: self._via(
            traj, switch, *via_points_from_multidof(msg, self.p['frame_id'])))

    def _via(self, traj: SampledTrajectory, switch: int, times: np.ndarray, positions: np.ndarray,
             quaternions: np.ndarray) -> SampledTrajectory:
        dof = self.robot.dof
        poses = np.array([goal_vector(dof, p, q) for p, q in zip(positions, quaternions, strict=True)])
        return retarget_via(traj, switch, times, poses, self.limits)

    def _retarget(
        self, kind: str, t: Time, motion: Callable[[SampledTrajectory, int], SampledTrajectory]
    ) -> None:
        """A goal of any kind: the motion from the first sample not yet sent, checked along all of it."""
        label = f'{kind} stamped {t.sec}.{t.nanosec:09d} s: '
        if self.traj is None:
            self.status.report(Status.ERROR, Event.GOAL_REJECTED, f'{label}no present motion to start from')
            return
        switch = self.stream.until        # the first sample not sent: what the controller holds stays
        old_end = end_sample(self.traj)
        try:
            traj = motion(self.traj, switch)
        except ValueError as exc:
            self.status.report(Status.ERROR, Event.GOAL_REJECTED, f'{label}{exc}')
            return
        ok, _, _ = self._use(traj, Event.GOAL_ACCEPTED, Event.GOAL_REJECTED, restart=False, label=label)
        if not ok:
            return
        if switch < old_end:
            self.status.report(Status.OK, Event.GOAL_PREEMPTED, f'{label}the motion before it ends at sample '
                               f'{switch} instead of {old_end}', switch)
        self.goal = (end_sample(traj), label)

    def _diagnostic_values(self) -> dict[str, object]:
        return {'reference model': self.model, 'trajectory samples': 0 if self.samples is None
                else len(self.samples['q_ref']), 'minimum tension (N)': self.min_tension,
                'finished': self.finished}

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
        if self.samples is not None:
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
        self._send(Request(int(msg.present), int(msg.needed)))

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
        if self.samples is None or not self._listeners_ready():
            return
        ticks = self.stream.on_request(request, time.monotonic())
        if not ticks:
            return
        total = len(self.samples['q_ref'])
        if self.goal is not None and ticks.stop > self.goal[0]:
            at = max(ticks.start, self.goal[0])
            self.status.report(Status.OK, Event.GOAL_REACHED,
                               f'{self.goal[1]}the references are at the goal from tick {at}', at)
            self.goal = None
        if ticks.stop > total and not self.finished:
            self.finished = True
            self.status.report(
                Status.OK, Event.TRAJECTORY_FINISHED, f'holding its last sample from tick {total}', total
            )
        # Past its end the motion's last sample (at rest) is held, so the robot stays at the goal under
        # the PID law instead of the controller's watchdog calling the references stale.
        dt = self.robot.control.dt_feedforward
        for first, arrays in sample_chunks(self.samples, ticks):
            intra.publish(self.pub, references_to_msg(first, arrays, self.model, stamp(first * dt)))


def main(args: list[str] | None = None) -> int:
    """Entry point."""
    return run_node(FeedforwardNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
