"""``ros2 run cdpr_sim elastic_plant``: the elastic CDPR plant; owns simulated time.

Integrates actuators + elastic cables + end-effector (:class:`cdpr_model.simulation.plant.PlantStepper`) under
the motor torques of ``torque_command``, with the delay j_beta and zero-order hold of Sec. 3.1.2: over
[k, k+1] the actuators hold the command computed from the state of tick k - j_beta (before the first
one, the torque that holds the start pose at rest). Publishes ``/clock`` (t = k dt_a, every
``clock_every`` ticks), ``actuator_state`` (encoders), ``status``, and while someone subscribes
``plant_state`` (ground truth), ``plant_state_chunk`` (the same, ``truth_chunk`` ticks a message),
``markers``, ``platform_pose`` and ``platform_twist``.

Fault handling is :class:`cdpr_model.control.plant_supervisor.PlantSupervisor`'s: in ``lockstep`` a tick
advances only once its command has arrived, and a wait longer than ``wait_period`` publishes ``/clock``
and the state again (``waiting_for_command`` after ``wait_report``); in ``free_run`` ticks follow the
wall clock, late commands are counted, too-old ones dropped, and ``command_timeout`` without a command
engages the brakes (:func:`cdpr_model.simulation.plant.brake_advance`). Services ``estop`` /
``estop_reset`` (``std_srvs/Trigger``) engage and release the brakes in either mode.

With ``interface: ros2_control`` (free-run only) it stands in for ros2_control hardware: it publishes
``sensor_msgs/JointState`` on ``joint_states`` (``joint_names`` order, stamped with this node's clock,
effort = applied torque) instead of ``actuator_state``, takes ``std_msgs/Float64MultiArray`` efforts on
``effort_controller/commands`` (the newest applied from the next tick on), and publishes no ``/clock``.
It honours the controller's brake line (``brake_topic``) and keeps its own ``command_timeout`` brake:
the driver's side of the hardware contract (``docs/integration.md``). The ``estop`` services are then
the controller's.

The robot's URDF (:func:`cdpr_model.mechanics.description.urdf`) is published latched on
``robot_description`` (``std_msgs/String``), as ``robot_state_publisher`` does.

In both modes tick 0 is re-published every ``wait_period`` until the first command arrives; time starts then.
Commands are read reliably in lockstep and best effort in free-run (:func:`cdpr_ros.qos.per_tick_input`).
"""

from __future__ import annotations

import time

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point, PoseStamped, TwistStamped
from rclpy.clock import Clock as SteadyClock, ClockType
from rclpy.node import Node
from rclpy.qos import ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import ColorRGBA, Float64MultiArray, Header, String
from std_srvs.srv import Trigger
from visualization_msgs.msg import Marker, MarkerArray

from cdpr_model.control.events import Event, Mode
from cdpr_model.control.joint_interface import Interface, effort_command
from cdpr_model.control.latency import LatencyHistogram
from cdpr_model.control.plant_supervisor import ForeignCommands, PlantSettings, PlantStep, PlantSupervisor
from cdpr_model.mechanics.description import urdf
from cdpr_model.mechanics.elastic import CableLaw
from cdpr_model.mechanics.kinematics import cable_geometry
from cdpr_model.reference.scenario import rest_at
from cdpr_model.simulation.plant import (
    Friction,
    PlantOutputs,
    PlantStepper,
    make_plant_model,
)
from cdpr_msgs.msg import ActuatorState, PlantState, PlantStateChunk, Status, TorqueCommand
from cdpr_ros import intra
from cdpr_ros.builders import builder
from cdpr_ros.convert import pose_stamped, stamp, twist_stamped
from cdpr_ros.graph import known_node_names, node_name
from cdpr_ros.hot_path import HotPath, each, hot_group
from cdpr_ros.node_main import run_node
from cdpr_ros.params import (
    FRAME_ID,
    HOT_PATH,
    INTERFACE_PARAMS,
    MODE,
    ROBOT,
    Param,
    ParameterError,
    declare,
    joint_interface,
    load_robot_param,
)
from cdpr_ros.qos import BRAKE, CLOCK, CONTROL, DESCRIPTION, MARKERS, POSE, per_tick_input
from cdpr_ros.readers import Readers
from cdpr_ros.realtime import REALTIME_PRIORITY, make_realtime
from cdpr_ros.status import StatusReporter
from cdpr_ros.truth import TruthChunks

# per-tick messages, built without rosidl's __init__ (cdpr_ros.builders)
_ACTUATOR_STATE, _PLANT_STATE, _HEADER = builder(ActuatorState), builder(PlantState), builder(Header)
SENT_KEPT = 1000        # ticks a published state waits for its command in the latency statistics

PARAMS = [
    ROBOT,
    HOT_PATH,
    REALTIME_PRIORITY,
    MODE,
    *INTERFACE_PARAMS,
    Param('friction', 'literal', 'plant friction: Eq. (9) as printed or near-dry', choices=tuple(Friction)),
    Param('law', 'eq13', 'cable law', choices=tuple(CableLaw)),
    Param('substeps', 0, "RK4 sub-steps per tick (0: the robot file's control.substeps)", low=0, high=1000),
    Param('initial_pose', [0.0], "start pose, m (and rad); [0.0]: the robot file's trajectory start"),
    Param('end_time', 0.0, 'stop stepping at this sim time (0: never)', 's', low=0.0, high=1e9),
    Param(
        'clock_every',
        10,
        'publish /clock every this many ticks (nodes act on message ticks, not on the clock)',
        'ticks',
        low=1,
        high=100000,
    ),
    Param(
        'truth_chunk',
        100,
        'ticks of ground truth a plant_state_chunk message holds (the last one of a run: what is left)',
        'ticks',
        low=1,
        high=1000,
    ),
    Param('marker_period', 0.05, 'period of the visualisation markers', 's', low=0.001, high=10.0),
    Param('pose_rate', 100.0, 'rate of platform_pose and platform_twist in sim time (0: not published)', 'Hz',
          low=0.0, high=1000.0),
    FRAME_ID,
    Param(
        'command_timeout',
        0.5,
        'free-run: with no regular command for this long the winch brakes engage; a command '
        'more than this late is dropped',
        's',
        low=0.001,
        high=60.0,
        modes=(Mode.FREE_RUN,),
    ),
    Param(
        'brake_deceleration',
        20.0,
        'engaged brakes (free-run command timeout, e-stop) stop each drum at this angular deceleration, '
        'then hold it '
        '(locking a moving drum at once jolts the platform and slackens cables)',
        'rad/s^2',
        low=0.01,
        high=1e7,
    ),
    Param(
        'wait_period',
        0.1,
        'waiting this long for a command (lockstep, or the first one), /clock and the state are published '
        'again '
        '(a reader that matched late or missed one catches up)',
        's',
        low=0.001,
        high=60.0,
    ),
    Param(
        'wait_report',
        1.0,
        'lockstep: waiting this long for a command is reported (waiting_for_command), once per '
        'wait; the plant waits on',
        's',
        low=0.001,
        high=3600.0,
        modes=(Mode.LOCKSTEP,),
    ),
    Param(
        'controller',
        'pid_controller',
        'the node whose commands are applied (relative to the namespace, or '
        "absolute); others are dropped and reported (multiple_command_publishers); '' accepts any source",
    ),
    Param(
        'foreign_commands',
        ForeignCommands.IGNORE.value,
        'commands from another source: ignore, or brake (as the e-stop, until estop_reset)',
        choices=tuple(f.value for f in ForeignCommands),
    ),
    Param(
        'autostart',
        True,
        "start on the first command; false: wait for the 'start' service too "
        '(so a recorder can subscribe first)',
    ),
]


class ElasticPlantNode(Node):
    """Simulator node."""

    def __init__(self) -> None:
        super().__init__('elastic_plant')
        self.p = declare(self, PARAMS)
        self.robot = load_robot_param(self.p['robot'])
        r = self.robot
        self.joints = joint_interface(self.p, r)
        self.ros2_control = self.joints.interface is Interface.ROS2_CONTROL
        self.model = make_plant_model(r, self.p['friction'], self.p['law'], int(self.p['substeps']))
        pose = np.array(self.p['initial_pose'], dtype=float)
        if pose.size == 1:
            if r.trajectory is None:
                raise ParameterError(
                    f"parameter 'initial_pose' is required: robot {r.name!r} has no trajectory section"
                )
            pose = r.trajectory.start
        if pose.shape != (r.dof,) or not np.all(np.isfinite(pose)):
            raise ParameterError(
                f"parameter 'initial_pose' must be {r.dof} finite numbers, got {pose.tolist()}"
            )
        try:
            y0, self.zeta0 = rest_at(r, self.model, pose)
        except ValueError as exc:
            raise ParameterError(f"parameter 'initial_pose': no elastic rest state: {exc}") from exc
        self.dt = r.control.dt_feedback
        self.plant = PlantStepper(self.model, y0)
        # Compile (or load) the kernels now: a first call during a free-run tick would stall time.
        warm = PlantStepper(self.model, y0)
        warm.actuate(None, self.p['brake_deceleration'], self.dt)
        warm.actuate(self.zeta0, self.p['brake_deceleration'], self.dt)
        self.mode = Mode(self.p['mode'])
        controller = self.p['controller']
        if controller and not controller.startswith('/'):
            controller = f'{self.get_namespace().rstrip("/")}/{controller}'
        self.sup = PlantSupervisor(
            PlantSettings(
                self.mode,
                r.n_cables,
                r.control.delay_ticks,
                self.dt,
                self.p['command_timeout'],
                self.p['wait_period'],
                self.p['wait_report'],
                r.actuator.torque_max,
                tuple(float(t) for t in r.tension_max),
                controller,
                ForeignCommands(self.p['foreign_commands']),
                named_commands=not self.ros2_control,
            ),
            self.zeta0,
            time.monotonic(),
        )
        self.saturated = np.zeros(r.n_cables, dtype=bool)
        self.started = False
        self.done = False
        self.applied = self.zeta0.copy()
        self.braked = False  # the brakes held the drums over the interval that ended at tick k
        self.recent: dict[int, ActuatorState] = {}   # the newest j_beta + 1 states
        self.wall_start = time.monotonic()
        self.sent_at: dict[int, float] = {}     # wall time each state was published, for latency
        self.latencies = LatencyHistogram()      # state k published -> command k received, s (fixed size)
        self.marker_every = max(1, int(round(self.p['marker_period'] / self.dt)))
        self.marker_array: MarkerArray | None = None    # built on first use, then updated in place
        rate = self.p['pose_rate']
        self.pose_every = max(1, int(round(1.0 / (rate * self.dt)))) if rate > 0.0 else 0
        self.status = StatusReporter(self, r.name, lambda: self.sup.diagnostic_values(time.monotonic()))
        self.clock_pub = self.create_publisher(Clock, '/clock', CLOCK)
        self.state_pub = intra.offer(self, self.create_publisher(
            JointState if self.ros2_control else ActuatorState, self.joints.state_topic, CONTROL
        ))
        self.truth_pub = self.create_publisher(PlantState, 'plant_state', CONTROL)
        self.chunk_pub = self.create_publisher(PlantStateChunk, 'plant_state_chunk', CONTROL)
        self.truth_readers, self.chunk_readers = Readers(self.truth_pub), Readers(self.chunk_pub)
        self.chunks = TruthChunks(r.n_cables, r.dof, int(self.p['truth_chunk']), self.p['frame_id'])
        self.marker_pub = self.create_publisher(MarkerArray, 'markers', MARKERS)
        self.pose_pub = self.create_publisher(PoseStamped, 'platform_pose', POSE)
        self.twist_pub = self.create_publisher(TwistStamped, 'platform_twist', POSE)
        on_command = self._on_effort if self.ros2_control else self._on_command
        commands = self.create_subscription(
            Float64MultiArray if self.ros2_control else TorqueCommand,
            self.joints.command_topic,
            on_command,
            per_tick_input(self.mode),
            callback_group=hot_group(self.p['hot_path']),
        )
        self.command_topic = commands.topic_name
        self.hot_path = (
            HotPath(self, [(commands, each(on_command))], self.dt, self._free_run_tick)
            if self.p['hot_path']
            else None
        )
        self.enabled = bool(self.p['autostart'])
        self.create_service(Trigger, 'start', self._on_start)
        if self.ros2_control:
            if self.joints.brake_topic:
                self.create_subscription(Float64MultiArray, self.joints.brake_topic, self._on_brake_line,
                                         BRAKE)
        else:
            self.create_service(Trigger, 'estop', self._on_estop)
            self.create_service(Trigger, 'estop_reset', self._on_estop_reset)
        # latched, as robot_state_publisher's: a node started later gets it
        self.description_pub = self.create_publisher(String, 'robot_description', DESCRIPTION)
        self.description_pub.publish(String(data=urdf(r)))
        self.create_timer(1.0, self._check_publishers, clock=self._wall_clock())
        refused = make_realtime(int(self.p['realtime_priority']))
        if refused:
            self.status.report(Status.WARN, Event.REALTIME_UNAVAILABLE, refused)
        self.status.report(
            Status.OK, Event.READY, f'robot {r.name}, mode {self.p["mode"]}, friction {self.p["friction"]}'
        )
        # Tick 0 is repeated until the first command arrives (the controller is up and has its
        # references); only then does time start to run. In lockstep a wait is repeated the same way.
        self.create_timer(
            min(self.p['wait_period'], self.p['wait_report']) / 2.0,
            self._check_wait,
            clock=self._wall_clock(),
        )
        # Tick 0 goes out on the executor's first turn, once run_nodes has frozen the start-up heap: the
        # controller's watchdog runs from its first answer, and a full collection of that heap after a
        # compiling start held tick 1 back 0.45 s (state_stale, measured 2026-12-20).
        self._first_state = self.create_timer(0.0, self._publish_first, clock=self._wall_clock())

    def _publish_first(self) -> None:
        self._first_state.cancel()
        if not self.started:
            self._publish()

    @property
    def k(self) -> int:
        """The plant's tick (the supervisor counts it)."""
        return self.sup.k

    @staticmethod
    def _wall_clock() -> SteadyClock:
        # Timers of the simulator itself must not run on the sim time it publishes.
        return SteadyClock(clock_type=ClockType.STEADY_TIME)

    def _on_command(self, msg: TorqueCommand) -> None:
        self.status.publish(
            self.sup.on_command(int(msg.tick), msg.torque, msg.safe_stop, time.monotonic(), msg.source)
        )
        sent = self.sent_at.pop(int(msg.tick), None)
        if sent is not None and self.started:
            self.latencies.add(time.monotonic() - sent)
        self._maybe_start()

    def _on_effort(self, msg: Float64MultiArray) -> None:
        torque = effort_command(msg.data, self.joints.order, self.k)
        if isinstance(torque, np.ndarray):
            self.status.publish(self.sup.on_command(None, torque.tolist(), False, time.monotonic(), None))
            self._maybe_start()
        else:
            self.status.publish([torque])

    def _on_start(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        self.enabled = True
        response.success = True
        response.message = 'running' if self.started else 'starting on the first command'
        self._maybe_start()
        return response

    def _on_brake_line(self, msg: Float64MultiArray) -> None:
        values = list(msg.data)
        if len(values) == len(self.joints.order.names):
            values = self.joints.order.to_robot(values).tolist()
        self.status.publish(self.sup.on_brake_line(values))

    def _on_estop(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        self.status.publish(self.sup.estop(time.monotonic()))
        response.success = True
        response.message = f'brakes engaged at tick {self.k}'
        return response

    def _on_estop_reset(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        self.status.publish(self.sup.estop_reset(time.monotonic()))
        response.success = True
        response.message = f'brakes released at tick {self.k}: commands drive the winches again'
        return response

    def _check_publishers(self) -> None:
        names = known_node_names(self.get_publishers_info_by_topic(self.command_topic))
        self.status.publish(self.sup.check_publishers(names))

    def _maybe_start(self) -> None:
        if not self.enabled or not self.sup.has_command:
            return
        if not self.started:
            self.started = True
            self.wall_start = time.monotonic()
            self.sup.start(self.wall_start)
            if self.mode is Mode.LOCKSTEP:
                self._check_lockstep_readers()
            else:
                if self.hot_path is not None:
                    self.hot_path.start_periodic()
                else:
                    self.create_timer(self.dt, self._free_run_tick, clock=self._wall_clock())
        if self.mode is Mode.LOCKSTEP:
            self._pump()

    def _check_lockstep_readers(self) -> None:
        # A best-effort reader (a controller left in free_run mode) may lose a state, and lockstep
        # would then wait for its command for ever: say so before that happens.
        def name(info) -> str:
            return node_name(info) or 'a reader whose node is not yet known to the graph'

        readers = self.get_subscriptions_info_by_topic(self.state_pub.topic_name)
        lossy = sorted(
            {name(i) for i in readers if i.qos_profile.reliability == ReliabilityPolicy.BEST_EFFORT}
        )
        if lossy:
            self.status.report(
                Status.WARN,
                Event.LOCKSTEP_BEST_EFFORT_READER,
                f'{", ".join(lossy)} read actuator_state best effort: a lost state would stall lockstep '
                "(start a controller with mode:=lockstep)",
                self.k,
            )

    def _pump(self) -> None:
        while not self.done:
            step = self.sup.tick(time.monotonic())
            if step is None:
                return
            self._advance(step)

    def _check_wait(self) -> None:
        if self.done:
            return
        check = self.sup.check_wait(time.monotonic())
        self.status.publish(check.reports)
        if check.republish and not self.started:
            self._publish()                      # tick 0 whole, until time starts
        elif check.republish:
            self.clock_pub.publish(Clock(clock=stamp(self.k * self.dt)))
            for tick in check.ticks:
                intra.publish(self.state_pub, self.recent[tick])

    def _free_run_tick(self) -> None:
        if not self.done:
            step = self.sup.tick(time.monotonic())
            assert step is not None                  # free-run never waits
            self._advance(step)

    def _advance(self, step: PlantStep) -> None:
        """One tick under what the supervisor decided."""
        self.status.publish(step.reports)
        self.applied = self.plant.actuate(step.torque, self.p['brake_deceleration'], self.dt)
        self.braked = step.torque is None
        self.saturated = step.saturated
        self._publish()
        end = self.p['end_time']
        if end > 0.0 and self.k * self.dt >= end - 1e-12:
            self.done = True
            last = self.chunks.flush()
            if last is not None:
                self.chunk_pub.publish(last)
            wall = time.monotonic() - self.wall_start
            lat = [self.latencies.quantile(0.5) * 1e6, self.latencies.quantile(0.99) * 1e6]
            self.status.report(
                Status.OK,
                Event.RUN_COMPLETE,
                f'{self.k} ticks in {wall:.3f} s wall '
                f'(real-time factor {self.k * self.dt / wall:.2f}), {self.sup.late} late commands, '
                f'state-to-command latency p50 {lat[0]:.0f} us p99 {lat[1]:.0f} us',
                self.k,
            )

    def _publish(self) -> None:
        k = self.sup.k
        if self.ros2_control:
            t = self.get_clock().now().to_msg()       # like hardware: stamped when measured, no /clock
        else:
            t = stamp(k * self.dt)
            if k % self.p['clock_every'] == 0 or self.done:
                self.clock_pub.publish(Clock(clock=t))
        out = self.plant.outputs
        if self.ros2_control:
            order = self.joints.order
            js = JointState(
                name=list(order.names),
                position=order.from_robot(out.q),
                velocity=order.from_robot(out.qd),
                effort=order.from_robot(self.applied),
            )
            js.header.stamp = t
            intra.publish(self.state_pub, js)
        s = _ACTUATOR_STATE(
            header=_HEADER(stamp=t, frame_id=''),
            tick=k,
            position=out.q.tolist(),
            velocity=out.qd.tolist(),
            applied_torque=self.applied.tolist(),
            braked=self.braked,
            saturated=self.saturated.tolist(),
        )
        now = time.monotonic()
        if not self.ros2_control:
            self.sent_at[k] = now
            self.sent_at.pop(k - SENT_KEPT, None)     # its command never came: no latency
            intra.publish(self.state_pub, s)
        self.recent[k] = s                 # published again while lockstep waits for its command
        self.recent.pop(k - self.robot.control.delay_ticks - 1, None)
        self.status.publish(self.sup.observe(k, out.slack, out.tensions, out.end_stop, out.on_floor))
        # Ground truth and visualisation are built only while someone subscribes: a reader that has not
        # matched yet would not get them anyway (volatile), and one that has is counted.
        if self.truth_readers.any(now):
            self._publish_truth(s, out, t)
        self._chunk_truth(out, t, now)
        if k % self.marker_every == 0 and self.marker_pub.get_subscription_count() > 0:
            self.marker_pub.publish(self._markers(out, t))
        if self.pose_every and k % self.pose_every == 0:
            if self.pose_pub.get_subscription_count() > 0:
                self.pose_pub.publish(pose_stamped(out.pose, t, self.p['frame_id']))
            if self.twist_pub.get_subscription_count() > 0:
                self.twist_pub.publish(twist_stamped(out.twist, t, self.p['frame_id']))

    def _chunk_truth(self, out: PlantOutputs, t: Time, now: float) -> None:
        # Tick 0 goes alone, as often as it is repeated before time starts; then full chunks.
        if not self.chunk_readers.any(now):
            self.chunks.clear()
            return
        if not self.started:
            self.chunks.clear()
        chunk = self.chunks.add(self.k, t, out, self.applied, self.saturated, self.braked)
        if not self.started:
            chunk = self.chunks.flush()
        if chunk is not None:
            self.chunk_pub.publish(chunk)

    def _publish_truth(self, s: ActuatorState, out: PlantOutputs, t: Time) -> None:
        g = _PLANT_STATE(
            header=_HEADER(stamp=t, frame_id=self.p['frame_id']),
            tick=self.k,
            joint_position=s.position,
            joint_velocity=s.velocity,
            pose=out.pose.tolist(),
            twist=out.twist.tolist(),
            tensions=out.tensions.tolist(),
            elongations=out.elongations.tolist(),
            unstrained_lengths=out.unstrained.tolist(),
            applied_torque=s.applied_torque,
            slack=out.slack.tolist(),
            saturated=s.saturated,
            braked=self.braked,
        )
        self.truth_pub.publish(g)

    def _markers(self, out: PlantOutputs, t: Time) -> MarkerArray:
        # The markers are built once and updated in place: building them took 158 us a publication here,
        # updating them 49 us, on the plant's tick (publish serialises them, so reuse is safe).
        if self.marker_array is None:
            self.marker_array = self._build_markers()
        cables, exits, body = self.marker_array.markers
        for marker in self.marker_array.markers:
            marker.header.stamp = t
        geom = cable_geometry(self.robot, out.pose)
        p = out.pose[:3]
        tmax = float(np.max(self.robot.tension_max))
        for i in range(self.robot.n_cables):
            a = p + geom.anchors_base[i]
            end = cables.points[2 * i + 1]
            end.x, end.y, end.z = float(a[0]), float(a[1]), float(a[2])
            level = min(1.0, float(out.tensions[i]) / tmax)
            rgb = (0.5, 0.5, 0.5) if out.slack[i] else (level, 1.0 - level, 0.0)
            for color in cables.colors[2 * i: 2 * i + 2]:
                color.r, color.g, color.b = rgb
        position = body.pose.position
        position.x, position.y, position.z = float(p[0]), float(p[1]), float(p[2])
        return self.marker_array

    def _build_markers(self) -> MarkerArray:
        """Cables (a line from each exit point to its anchor, coloured by tension), exit points, platform."""
        frame = self.p['frame_id']
        exit_points = [Point(x=float(b[0]), y=float(b[1]), z=float(b[2])) for b in self.robot.exit_points]
        cables = Marker(ns='cables', id=0, type=Marker.LINE_LIST, action=Marker.ADD)
        cables.scale.x = 0.005
        cables.points = [q for b in exit_points for q in (Point(x=b.x, y=b.y, z=b.z), Point())]
        cables.colors = [ColorRGBA(a=1.0) for _ in cables.points]
        exits = Marker(ns='exit_points', id=1, type=Marker.SPHERE_LIST, action=Marker.ADD)
        exits.scale.x = exits.scale.y = exits.scale.z = 0.04
        exits.color = ColorRGBA(r=0.2, g=0.2, b=1.0, a=1.0)
        exits.points = exit_points
        body = Marker(
            ns='platform', id=2, type=Marker.SPHERE if self.robot.dof == 3 else Marker.CUBE, action=Marker.ADD
        )
        body.scale.x = body.scale.y = body.scale.z = 0.06
        body.color = ColorRGBA(r=0.9, g=0.6, b=0.1, a=1.0)
        for marker in (cables, exits, body):
            marker.header.frame_id = frame
            marker.pose.orientation.w = 1.0
        return MarkerArray(markers=[cables, exits, body])


def main(args: list[str] | None = None) -> int:
    """Entry point."""
    return run_node(ElasticPlantNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
