"""``ros2 run cdpr_controller pid_controller``: the PID torque loop of Eq. (6)-(8) at Delta t_a.

On each ``actuator_state`` (tick beta) it takes the feed-forward reference of that tick from
``feedforward_reference`` (held per tick, Sec. 3.1.3; asked for ahead on ``reference_request``,
:mod:`cdpr_model.control.streaming`) and publishes a ``TorqueCommand`` for tick beta; the plant applies
it j_beta ticks later. What to command, and every fault rule (bad input, stale data in free-run, state
gaps, tracking errors, braked drums, rejoin ramps), is
:class:`cdpr_model.control.controller_supervisor.ControllerSupervisor`'s; this node converts messages,
calls it, publishes its commands and its events on ``status``. While someone subscribes, the same
commands go in ``torque_command_chunk`` too, up to ``command_chunk`` a message
(:mod:`cdpr_ros.command_chunks`): a log of every command without a second per-tick reader.

With ``interface: ros2_control`` (free-run only) it reads ``sensor_msgs/JointState`` on ``joint_states``
instead, matched by joint name and numbered as ticks from their stamps (stamps against this node's
clock), and publishes each command as a ``std_msgs/Float64MultiArray`` of efforts on
``effort_controller/commands`` in ``joint_names`` order: what ``joint_state_broadcaster`` and an effort
``forward_command_controller`` speak. It then owns the brake line (``brake_topic``) and serves the
operator's ``estop`` / ``estop_reset``. The interfaces are :mod:`cdpr_controller.ports`, the parameters
:mod:`cdpr_controller.params`.

``mode`` sets how actuator states are read: reliably and in order in lockstep (every tick is
answered, as the offline loop does), best effort in free-run (only the newest state matters;
:func:`cdpr_ros.qos.per_tick_input`). States and references are served on the hot path
(:mod:`cdpr_ros.hot_path`) under SCHED_FIFO (:mod:`cdpr_ros.realtime`).
"""

from __future__ import annotations

import time

import numpy as np
from rclpy.clock import Clock, ClockType
from rclpy.subscription import Subscription

from cdpr_controller.params import PARAMS, gains_of
from cdpr_controller.ports import make_port
from cdpr_model.control.controller import PidGains, PidState, pid_torque
from cdpr_model.control.controller_io import ControllerSettings, Outcome, SafeBehaviour
from cdpr_model.control.controller_supervisor import ControllerSupervisor
from cdpr_model.control.events import Mode
from cdpr_model.control.joint_interface import Interface
from cdpr_model.control.lifecycle import ControllerActivation
from cdpr_model.control.streaming import REQUEST_PERIOD
from cdpr_model.control.tuning import instability
from cdpr_model.control.validation import REFERENCE_ARRAYS
from cdpr_msgs.msg import (
    ActuatorState,
    ControllerState,
    FeedforwardReference,
    ReferenceRequest,
    Status,
    TorqueCommandChunk,
)
from cdpr_ros import intra
from cdpr_ros.command_chunks import CommandChunks
from cdpr_ros.convert import controller_state
from cdpr_ros.graph import known_node_names
from cdpr_ros.hot_path import HotPath, each, hot_group
from cdpr_ros.managed import ManagedNode
from cdpr_ros.node_main import run_node
from cdpr_ros.params import ParameterError, joint_interface, load_robot_param, on_set
from cdpr_ros.polling import take_waiting
from cdpr_ros.qos import CONTROL, POSE, REQUEST
from cdpr_ros.readers import Readers
from cdpr_ros.realtime import make_realtime
from cdpr_ros.status import NodeEvent


class PidControllerNode(ManagedNode):
    """Feedback loop node (a lifecycle node: :mod:`cdpr_ros.managed`)."""

    def __init__(self) -> None:
        super().__init__('pid_controller', PARAMS)

    def build(self) -> None:
        """Configure: the robot, the gains, the supervisor, the interface and the hot path."""
        p = self.p
        self.robot = robot = load_robot_param(p['robot'])
        self.joints = joint_interface(p, robot)
        g = gains_of(p, robot)
        why = instability(g)
        if why:
            raise ParameterError(f"parameters 'gains.*': {why}")
        self.n = robot.n_cables
        # a fresh supervisor at each activation, from the parameters in force (cdpr_model.control.lifecycle)
        self.life = ControllerActivation(self._supervisor)
        self.sup = self.life.sup
        # Compile (or load) the PID kernel now, not on the first tick of a run.
        z = np.zeros(self.n)
        pid_torque(self.sup.gains, PidState(z.copy()), z, z, z, z, z, z, z)
        settings = self.sup.s
        self.status.identify(robot.name, lambda: self.sup.diagnostic_values(time.monotonic()))
        self.fast = self.data_path(p['transport'])       # the per-tick data path
        self.request_pub = intra.offer(
            self, self.create_publisher(ReferenceRequest, 'reference_request', REQUEST)
        )
        # Every command, in chunks, for a log (the experiment's monitor): no second per-tick reader.
        self.chunk_pub = self.create_publisher(TorqueCommandChunk, 'torque_command_chunk', CONTROL)
        self.chunk_readers = Readers(self.chunk_pub)
        self.chunks = CommandChunks(self.n, int(p['command_chunk']), self.get_fully_qualified_name())
        self.state_pub = self.create_publisher(ControllerState, 'controller_state', POSE)   # monitors
        self.port = make_port(self, self.joints.interface is Interface.ROS2_CONTROL)
        self.ref_sub = self.create_subscription(
            FeedforwardReference, 'feedforward_reference', self._on_reference, CONTROL,
            callback_group=hot_group(self.fast))
        # Lockstep has no wall-clock watchdog: the periodic call only asks again for references while nothing
        # moves. With a hot path it runs there, on its own grid: as an executor timer it made the executor
        # rebuild the node's whole wait set every 20 ms in free-run.
        period = p['watchdog_period'] if settings.mode is Mode.FREE_RUN else REQUEST_PERIOD / 2.0
        if self.fast:
            inputs = [(self.port.states, self._on_states), (self.ref_sub, each(self._store_reference))]
            self.hot_path = HotPath(self, inputs, period, self._watchdog)
            self.hot_path.start_periodic()
        else:
            self.create_timer(period, self._watchdog, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.create_timer(1.0, self._check_publishers, clock=Clock(clock_type=ClockType.STEADY_TIME))
        refused = make_realtime(int(p['realtime_priority']))
        if refused:
            self.status.report(Status.WARN, NodeEvent.REALTIME_UNAVAILABLE, refused)
        on_set(self, PARAMS, self._on_set)     # gains and max_error: the supervisor takes them at a tick
        self.status.report(Status.OK, NodeEvent.READY, f'robot {robot.name}: Kp {g.kp}, Kd {g.kd}, Ki {g.ki}')

    def _supervisor(self) -> ControllerSupervisor:
        p, r = self.p, self.robot
        g = gains_of(p, r)
        gains = PidGains(g.kp, g.kd, g.ki, r.actuator.inertia, r.actuator.torque_max, r.control.dt_feedback)
        settings = ControllerSettings(
            Mode(p['mode']), p['watchdog'], p['state_timeout'], p['reference_timeout'], p['max_error'],
            p['rejoin_speed'], p['rejoin_tolerance'], p['rejoin_deceleration'],
            SafeBehaviour(p['safe_behaviour']), state_period=p['state_period'])
        c = r.control
        return ControllerSupervisor(settings, gains, self.n, c.delay_ticks,
                                    int(round(c.dt_feedback / c.dt_feedforward)))

    def on_active(self) -> None:
        """Engage through the rejoin: a fresh supervisor asks for references and takes the next state."""
        self.sup = self.life.activate()

    def on_inactive(self) -> None:
        """The last command asks for the brakes (the plant, or the brake line, holds the drums)."""
        self.emit(self.life.deactivate())
        self._flush_commands()

    def _on_set(self, changes: dict) -> str | None:
        gains = gains_of({**self.p, **changes}, self.robot) if any(k.startswith('gains.') for k in changes) \
            else None
        try:
            self.sup.changes.ask(gains, changes.get('max_error'))
        except ValueError as exc:
            return str(exc)
        self.p.update(changes)
        return None

    def emit(self, out: Outcome) -> None:
        """Publish a supervisor's outcome: its commands (and their log chunks), its reports."""
        now = time.monotonic()
        for cmd in out.commands:
            stamp = cmd.stamp if cmd.stamp is not None else self.get_clock().now().to_msg()
            self.port.send(cmd, stamp)
            if self.chunk_readers.any(now):
                chunk = self.chunks.add(cmd, stamp)
                if chunk is not None:
                    self.chunk_pub.publish(chunk)
        self.status.publish(out.reports)
        self.port.after(out)

    def _flush_commands(self) -> None:
        chunk = self.chunks.flush()
        if chunk is not None and self.chunk_pub.get_subscription_count() > 0:
            self.chunk_pub.publish(chunk)

    def _request(self) -> None:
        req = self.sup.reference_request(time.monotonic())
        if req is not None:
            msg = ReferenceRequest(present=req.present, needed=req.needed)
            msg.header.stamp = self.get_clock().now().to_msg()
            intra.publish(self.request_pub, msg)

    def _on_reference(self, msg: FeedforwardReference) -> None:
        self._store_reference(msg)
        # References come in bursts ahead of time: take the rest of the burst now, not one wake-up each.
        self._take_references()

    def _take_references(self) -> None:
        for m in self._pending(self.ref_sub):
            self._store_reference(m)

    def _pending(self, sub: Subscription) -> list:
        # what waits for sub now, in-process messages of a composition included (cdpr_ros.intra)
        if self.hot_path is not None:
            return self.hot_path.pending(sub)
        return [m for m, _ in take_waiting(sub, raw=False)]          # rclpy's take, deserialised

    def _store_reference(self, msg: FeedforwardReference) -> None:
        if not self.life.active:
            return                          # inactive: no command, so no reference is needed
        arrays = {f: getattr(msg, f) for f in REFERENCE_ARRAYS}
        self.emit(self.sup.on_reference(int(msg.tick), arrays, time.monotonic()))

    def _on_states(self, batch: list) -> None:
        if not self.life.active:
            return                          # inactive: the last command asked for the brakes
        self.emit(self.sup.on_states(self.port.read(batch), time.monotonic()))
        self._request()
        sample = self.sup.monitor.take()            # every state_period of ticks the PID law ran on
        if sample is not None and self.state_pub.get_subscription_count() > 0:
            now = self.get_clock().now().to_msg()
            self.state_pub.publish(controller_state(sample, self.sup.phase.value, now))

    def on_state(self, msg: ActuatorState) -> None:
        """One state message (an executor's callback; the hot path takes them in batches)."""
        self._on_states([msg])

    def _check_publishers(self) -> None:
        names = known_node_names(self.get_publishers_info_by_topic(self.port.states.topic_name))
        self.status.publish(self.sup.check_publishers(names))
        self.port.every_second()

    def _watchdog(self) -> None:
        # Data queued while this process was not scheduled is not stale: handle it before judging.
        self._take_references()
        states = self._pending(self.port.states)
        if states:
            self._on_states(states)
        if self.life.active:
            self.emit(self.sup.check(time.monotonic()))
            self._request()
        self._flush_commands()


def main(args: list[str] | None = None) -> int:
    """Entry point."""
    return run_node(PidControllerNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
