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
instead, matched by joint name and numbered as ticks from their stamps
(:class:`cdpr_model.control.joint_interface.JointStateReader`, stamps against this node's clock), and
publishes each command as a ``std_msgs/Float64MultiArray`` of efforts on ``effort_controller/commands``
in ``joint_names`` order: what ``joint_state_broadcaster`` and an effort ``forward_command_controller``
speak. Velocities and efforts the hardware does not export (NaN or empty) are estimated or stood in
for. There being no plant node on such a robot, this node then owns the brake line (``brake_topic``,
:class:`cdpr_model.control.brake_line.BrakeLine`: sent on each change and once a second) and serves the
operator's ``estop`` / ``estop_reset``.

``mode`` sets how actuator states are read: reliably and in order in lockstep (every tick is
answered, as the offline loop does), best effort in free-run (only the newest state matters;
:func:`cdpr_ros.qos.per_tick_input`). States and references are served on the hot path
(:mod:`cdpr_ros.hot_path`) under SCHED_FIFO (:mod:`cdpr_ros.realtime`).
"""

from __future__ import annotations

import time

import numpy as np
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.subscription import Subscription
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, Header
from std_srvs.srv import Trigger

from cdpr_model.control.brake_line import BrakeLine
from cdpr_model.control.controller import PidGains, PidState, pid_torque
from cdpr_model.control.controller_io import ControllerSettings, Outcome, SafeBehaviour
from cdpr_model.control.controller_supervisor import ControllerSupervisor
from cdpr_model.control.events import Event, Mode
from cdpr_model.control.joint_interface import Interface, JointReading, JointStateReader
from cdpr_model.control.streaming import REQUEST_PERIOD
from cdpr_model.control.validation import REFERENCE_ARRAYS, STATE_ARRAYS
from cdpr_msgs.msg import (
    ActuatorState,
    FeedforwardReference,
    ReferenceRequest,
    Status,
    TorqueCommand,
    TorqueCommandChunk,
)
from cdpr_ros import intra
from cdpr_ros.builders import builder
from cdpr_ros.cdr import take_decoded
from cdpr_ros.command_chunks import CommandChunks
from cdpr_ros.graph import known_node_names
from cdpr_ros.hot_path import HotPath, each, hot_group
from cdpr_ros.node_main import run_node
from cdpr_ros.params import (
    HOT_PATH,
    INTERFACE_PARAMS,
    MODE,
    ROBOT,
    Param,
    declare,
    joint_interface,
    load_robot_param,
)
from cdpr_ros.qos import BRAKE, CONTROL, REQUEST, per_tick_input
from cdpr_ros.readers import Readers
from cdpr_ros.realtime import REALTIME_PRIORITY, make_realtime
from cdpr_ros.status import StatusReporter

# the per-tick command, built without rosidl's __init__ (cdpr_ros.builders)
_TORQUE_COMMAND, _HEADER = builder(TorqueCommand), builder(Header)

PARAMS = [
    ROBOT,
    MODE,
    HOT_PATH,
    REALTIME_PRIORITY,
    *INTERFACE_PARAMS,
    Param(
        'command_chunk',
        100,
        'commands a torque_command_chunk message holds at most (the held ones also go at each periodic '
        'call: every 50 ms in lockstep, every watchdog_period in free-run)',
        'commands',
        low=1,
        high=1000,
    ),
    Param(
        'max_state_age',
        0.1,
        'ros2_control: a joint state stamped more than this before (or after) this node\'s clock is ignored',
        's',
        low=1e-4,
        high=60.0,
        modes=(Mode.FREE_RUN,),
    ),
    Param(
        'watchdog',
        True,
        'free-run: enable the wall-clock watchdog on stale data (lockstep never uses it: there '
        'time belongs to the plant)',
        modes=(Mode.FREE_RUN,),
    ),
    Param(
        'state_timeout',
        0.25,
        'free-run: no actuator state for this long (wall clock) triggers the safe behaviour; '
        'a state this much sim time past the last command engages afresh (state_gap)',
        's',
        low=0.001,
        high=60.0,
        modes=(Mode.FREE_RUN,),
    ),
    Param(
        'reference_timeout',
        0.5,
        'free-run: a state waiting this long (wall clock) for its reference triggers it too',
        's',
        low=0.001,
        high=60.0,
        modes=(Mode.FREE_RUN,),
    ),
    Param(
        'watchdog_period',
        0.02,
        'how often the watchdog looks',
        's',
        low=0.001,
        high=10.0,
        modes=(Mode.FREE_RUN,),
    ),
    Param(
        'max_error',
        2.0,
        'a joint error |q_ref - q| above this stops tracking (safe behaviour) until it is back under',
        'rad',
        low=1e-6,
        high=1e6,
    ),
    Param(
        'rejoin_speed',
        1.0,
        'engaging away from the reference: peak joint speed at which the offset is removed',
        'rad/s',
        low=1e-6,
        high=1e4,
    ),
    Param(
        'rejoin_tolerance',
        1e-3,
        'engaging closer than this to the reference: no rejoin ramp',
        'rad',
        low=0.0,
        high=1e3,
    ),
    Param(
        'rejoin_deceleration',
        5.0,
        'engaging on moving winches: the rate their motion is brought to rest at while '
        'the reference is blended in',
        'rad/s^2',
        low=1e-3,
        high=1e6,
    ),
    Param(
        'safe_behaviour',
        SafeBehaviour.HOLD.value,
        'torque while it cannot track: hold = balance the last static tensions, zero = none',
        choices=tuple(b.value for b in SafeBehaviour),
    ),
]


class PidControllerNode(Node):
    """Feedback loop node."""

    def __init__(self) -> None:
        super().__init__('pid_controller')
        self.p = declare(self, PARAMS)
        robot = load_robot_param(self.p['robot'])
        self.joints = joint_interface(self.p, robot)
        c = robot.control
        gains = PidGains(c.kp, c.kd, c.ki, robot.actuator.inertia, robot.actuator.torque_max, c.dt_feedback)
        self.n = robot.n_cables
        # Compile (or load) the PID kernel now, not on the first tick of a run.
        z = np.zeros(self.n)
        pid_torque(gains, PidState(z.copy()), z, z, z, z, z, z, z)
        p = self.p
        settings = ControllerSettings(
            Mode(p['mode']),
            p['watchdog'],
            p['state_timeout'],
            p['reference_timeout'],
            p['max_error'],
            p['rejoin_speed'],
            p['rejoin_tolerance'],
            p['rejoin_deceleration'],
            SafeBehaviour(p['safe_behaviour']),
        )
        self.sup = ControllerSupervisor(
            settings, gains, self.n, c.delay_ticks, int(round(c.dt_feedback / c.dt_feedforward))
        )
        self.source_name = self.get_fully_qualified_name()  # the plant applies commands from this source only
        self.status = StatusReporter(self, robot.name, lambda: self.sup.diagnostic_values(time.monotonic()))
        j = self.joints
        self.ros2_control = j.interface is Interface.ROS2_CONTROL
        self.reader = JointStateReader(robot.joint_names, c.dt_feedback, p['max_state_age'])
        self.pub = intra.offer(self, self.create_publisher(
            Float64MultiArray if self.ros2_control else TorqueCommand, j.command_topic, CONTROL
        ))
        self.request_pub = intra.offer(
            self, self.create_publisher(ReferenceRequest, 'reference_request', REQUEST)
        )
        # Every command, in chunks, for a log (the experiment's monitor): no second per-tick reader.
        self.chunk_pub = self.create_publisher(TorqueCommandChunk, 'torque_command_chunk', CONTROL)
        self.chunk_readers = Readers(self.chunk_pub)
        self.chunks = CommandChunks(self.n, int(p['command_chunk']), self.source_name)
        group = hot_group(p['hot_path'])
        self.state_sub = self.create_subscription(
            JointState if self.ros2_control else ActuatorState,
            j.state_topic,
            self._on_state,
            per_tick_input(settings.mode),
            callback_group=group,
        )
        self.ref_sub = self.create_subscription(
            FeedforwardReference, 'feedforward_reference', self._on_reference, CONTROL, callback_group=group
        )
        # Lockstep has no wall-clock watchdog: the periodic call only asks again for references while nothing
        # moves. With a hot path it runs there, on its own grid: as an executor timer it made the executor
        # rebuild the node's whole wait set every 20 ms in free-run.
        period = p['watchdog_period'] if settings.mode is Mode.FREE_RUN else REQUEST_PERIOD / 2.0
        self.hot_path: HotPath | None = None
        if p['hot_path']:
            inputs = [(self.state_sub, self._on_states), (self.ref_sub, each(self._store_reference))]
            self.hot_path = HotPath(self, inputs, period, self._watchdog)
            self.hot_path.start_periodic()
        else:
            self.create_timer(period, self._watchdog, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.create_timer(1.0, self._check_publishers, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.brakes = BrakeLine(self.n)
        self.brake_pub = None
        if self.ros2_control:
            self.create_service(Trigger, 'estop', self._on_estop)
            self.create_service(Trigger, 'estop_reset', self._on_estop_reset)
            if j.brake_topic:
                self.brake_pub = self.create_publisher(Float64MultiArray, j.brake_topic, BRAKE)
                self._send_brakes()
        refused = make_realtime(int(p['realtime_priority']))
        if refused:
            self.status.report(Status.WARN, Event.REALTIME_UNAVAILABLE, refused)
        self.status.report(Status.OK, Event.READY, f'robot {robot.name}: Kp {c.kp}, Kd {c.kd}, Ki {c.ki}')

    def _emit(self, out: Outcome) -> None:
        now = time.monotonic()
        for cmd in out.commands:
            stamp = cmd.stamp if cmd.stamp is not None else self.get_clock().now().to_msg()
            if self.ros2_control:
                intra.publish(self.pub, Float64MultiArray(data=self.joints.order.from_robot(cmd.torque)))
            else:
                msg = _TORQUE_COMMAND(
                    header=_HEADER(stamp=stamp, frame_id=''),
                    tick=cmd.tick,
                    torque=cmd.torque.tolist(),
                    saturated=cmd.saturated.tolist(),
                    saturation_count=cmd.saturation_count,
                    safe_stop=cmd.safe_stop,
                    source=self.source_name,
                )
                intra.publish(self.pub, msg)
            if self.chunk_readers.any(now):
                chunk = self.chunks.add(cmd, stamp)
                if chunk is not None:
                    self.chunk_pub.publish(chunk)
        self.status.publish(out.reports)
        if self.ros2_control:
            changed = self.brakes.update(self.sup)
            if changed:
                self._send_brakes()
                self.status.publish(changed)

    def _send_brakes(self) -> None:
        if self.brake_pub is not None:
            self.brake_pub.publish(Float64MultiArray(data=self.joints.order.from_robot(self.brakes.values)))

    def _on_estop(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        self._emit(Outcome(reports=self.sup.estop()))
        response.success, response.message = True, 'brake line engaged until estop_reset'
        return response

    def _on_estop_reset(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        self._emit(Outcome(reports=self.sup.estop_reset()))
        response.success, response.message = True, 'brake line released: rejoining'
        return response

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
        return take_decoded(sub)

    def _store_reference(self, msg: FeedforwardReference) -> None:
        self._emit(
            self.sup.on_reference(
                int(msg.tick), {f: getattr(msg, f) for f in REFERENCE_ARRAYS}, time.monotonic()
            )
        )

    def _on_states(self, batch: list) -> None:
        if self.ros2_control:
            states = self._joint_states(batch)
        else:
            states = [
                (int(m.tick), {f: getattr(m, f) for f in STATE_ARRAYS}, m.braked, m.header.stamp)
                for m in batch
            ]
        self._emit(self.sup.on_states(states, time.monotonic()))
        self._request()

    def _joint_states(self, batch: list[JointState]) -> list:
        now = self.get_clock().now().nanoseconds * 1e-9
        states = []
        for m in batch:
            stamp = m.header.stamp.sec + m.header.stamp.nanosec * 1e-9
            engaged = self.sup.last is not None
            got = self.reader.read(m.name, m.position, m.velocity, m.effort, stamp, now, engaged)
            if isinstance(got, JointReading):
                states.append((got.tick, got.arrays, False, m.header.stamp))   # JointState has no brake flag
                self.status.publish(got.reports)
            else:
                self.status.publish(got)
        return states

    def _on_state(self, msg: ActuatorState | JointState) -> None:
        self._on_states([msg])

    def _check_publishers(self) -> None:
        names = known_node_names(self.get_publishers_info_by_topic(self.state_sub.topic_name))
        self.status.publish(self.sup.check_publishers(names))
        self._send_brakes()              # once a second too: a brake controller started later hears it

    def _watchdog(self) -> None:
        # Data queued while this process was not scheduled is not stale: handle it before judging.
        self._take_references()
        states = self._pending(self.state_sub)
        if states:
            self._on_states(states)
        self._emit(self.sup.check(time.monotonic()))
        self._request()
        self._flush_commands()


def main(args: list[str] | None = None) -> int:
    """Entry point."""
    return run_node(PidControllerNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
