"""``ros2 run cdpr_sim elastic_plant``: the elastic CDPR plant; owns simulated time.

Integrates actuators + elastic cables + end-effector (:class:`cdpr_model.simulation.plant.PlantStepper`) under
the motor torques of ``torque_command``, with the delay j_beta and zero-order hold of Sec. 3.1.2: over
[k, k+1] the actuators hold the command computed from the state of tick k - j_beta (before the first
one, the torque that holds the start pose at rest). Publishes ``/clock`` (t = k dt_a), ``actuator_state``,
``status``, the URDF (latched, ``robot_description``), and while someone subscribes ``plant_state``
(ground truth), ``plant_state_chunk`` and the views of :mod:`cdpr_sim.views` (markers, pose, twist, /tf).

Fault handling is :class:`cdpr_model.control.plant_supervisor.PlantSupervisor`'s: lockstep waits for each
command; free-run follows the wall clock, counts late commands and brakes after ``command_timeout``.
Tick 0 is re-published every ``wait_period`` until the first command arrives; time starts then. The
interfaces (``cdpr``; ``ros2_control``, standing in for hardware) are :mod:`cdpr_sim.ports`.
"""

from __future__ import annotations

import time

import numpy as np
from rclpy.clock import Clock as SteadyClock, ClockType
from std_msgs.msg import Header, String
from std_srvs.srv import Trigger

from cdpr_model.control.events import Mode
from cdpr_model.control.joint_interface import Interface
from cdpr_model.control.plant_supervisor import ForeignCommands, PlantSettings, PlantStep, PlantSupervisor
from cdpr_model.control.run_summary import RunSummary
from cdpr_model.mechanics.description import urdf
from cdpr_model.reference.scenario import rest_at
from cdpr_model.simulation.plant import PlantOutputs, PlantStepper, make_plant_model
from cdpr_model.simulation.sensors import Sensors
from cdpr_msgs.msg import ActuatorState, PlantState, PlantStateChunk, Status
from cdpr_ros.builders import builder
from cdpr_ros.graph import known_node_names
from cdpr_ros.hot_path import HotPath, each
from cdpr_ros.managed import ManagedNode
from cdpr_ros.node_main import run_node
from cdpr_ros.params import ParameterError, joint_interface, load_robot_param
from cdpr_ros.qos import CONTROL, DESCRIPTION
from cdpr_ros.readers import Readers
from cdpr_ros.realtime import make_realtime
from cdpr_ros.status import NodeEvent
from cdpr_ros.truth import TruthChunks, plant_state
from cdpr_sim.params import PARAMS, sensor_settings, start_pose
from cdpr_sim.ports import make_port
from cdpr_sim.views import PlantViews

# per-tick messages, built without rosidl's __init__ (cdpr_ros.builders)
_ACTUATOR_STATE, _HEADER = builder(ActuatorState), builder(Header)


def _wall_clock() -> SteadyClock:
    # Timers of the simulator itself must not run on the sim time it publishes.
    return SteadyClock(clock_type=ClockType.STEADY_TIME)


class ElasticPlantNode(ManagedNode):
    """Simulator node (a lifecycle node: inactive, the brakes hold the drums; :mod:`cdpr_ros.managed`)."""

    def __init__(self) -> None:
        super().__init__('elastic_plant', PARAMS)

    def activate_at_start(self) -> bool:
        """Unmanaged: ``autostart`` (else the ``start`` service activates)."""
        return bool(self.p['autostart'])

    def build(self) -> None:
        """Configure: the robot, the plant model at rest, the supervisor, the interface and the views."""
        p = self.p
        self.robot = r = load_robot_param(p['robot'])
        self.joints = joint_interface(p, r)
        ros2_control = self.joints.interface is Interface.ROS2_CONTROL
        self.model = make_plant_model(r, p['friction'], p['law'], int(p['substeps']))
        try:
            y0, self.zeta0 = rest_at(r, self.model, start_pose(p, r))
        except ValueError as exc:
            raise ParameterError(f"parameter 'initial_pose': no elastic rest state: {exc}") from exc
        self.dt = r.control.dt_feedback
        self.plant = PlantStepper(self.model, y0)
        # Compile (or load) the kernels now: a first call during a free-run tick would stall time.
        warm = PlantStepper(self.model, y0)
        warm.actuate(None, p['brake_deceleration'], self.dt)
        warm.actuate(self.zeta0, p['brake_deceleration'], self.dt)
        self.mode = Mode(p['mode'])
        controller = p['controller']
        if controller and not controller.startswith('/'):
            controller = f'{self.get_namespace().rstrip("/")}/{controller}'
        self.sup = PlantSupervisor(
            PlantSettings(self.mode, r.n_cables, r.control.delay_ticks, self.dt, p['command_timeout'],
                          p['wait_period'], p['wait_report'], r.actuator.torque_max,
                          tuple(float(t) for t in r.tension_max), controller,
                          ForeignCommands(p['foreign_commands']), named_commands=not ros2_control),
            self.zeta0, time.monotonic())
        self.saturated = np.zeros(r.n_cables, dtype=bool)
        self.sensors = Sensors(sensor_settings(p), r.n_cables)   # what the drives report (a ParameterError?)
        self.started = self.done = False
        self.applied = self.zeta0.copy()
        self.braked = False  # the brakes held the drums over the interval that ended at tick k
        self.recent: dict[int, ActuatorState] = {}   # the newest j_beta + 1 states
        self.wall_start = time.monotonic()
        self.status.identify(r.name, lambda: self.sup.diagnostic_values(time.monotonic()))
        self.fast = self.data_path(p['transport'])       # the per-tick data path
        self.port = make_port(self, ros2_control)
        self.truth_pub = self.create_publisher(PlantState, 'plant_state', CONTROL)
        self.chunk_pub = self.create_publisher(PlantStateChunk, 'plant_state_chunk', CONTROL)
        self.truth_readers, self.chunk_readers = Readers(self.truth_pub), Readers(self.chunk_pub)
        self.chunks = TruthChunks(r.n_cables, r.dof, int(p['truth_chunk']), p['frame_id'])
        self.views = PlantViews(self, r, p, self.dt)
        self.hot_path = HotPath(self, [(self.port.commands, each(self.port.on_command))], self.dt,
                                self._free_run_tick) if self.fast else None
        self.enabled = False          # time may start: from the first activation on
        self.create_service(Trigger, 'start', self._on_start)
        # latched, as robot_state_publisher's: a node started later gets it
        self.description_pub = self.create_publisher(String, 'robot_description', DESCRIPTION)
        self.description_pub.publish(String(data=urdf(r)))
        self.create_timer(1.0, self._check_publishers, clock=_wall_clock())
        refused = make_realtime(int(p['realtime_priority']))
        if refused:
            self.status.report(Status.WARN, NodeEvent.REALTIME_UNAVAILABLE, refused)
        self.status.report(Status.OK, NodeEvent.READY,
                           f'robot {r.name}, mode {p["mode"]}, friction {p["friction"]}')
        # Tick 0 is repeated until the first command (the controller is up, with its references); only
        # then does time run. In lockstep a wait is repeated the same way.
        self.create_timer(min(p['wait_period'], p['wait_report']) / 2.0, self._check_wait,
                          clock=_wall_clock())
        # Tick 0 goes out on the executor's first turn, once run_nodes has frozen the start-up heap: the
        # controller's watchdog runs from its first answer, and a full collection of that heap after a
        # compiling start held tick 1 back 0.45 s (state_stale, measured 2026-12-20).
        self._first_state = self.create_timer(0.0, self._publish_first, clock=_wall_clock())

    def _publish_first(self) -> None:
        self._first_state.cancel()
        if not self.started:
            self._publish()

    k = property(lambda self: self.sup.k, doc="The plant's tick (the supervisor counts it).")

    def _on_start(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        if not self.active:
            self.trigger_activate()                   # the lifecycle's activate (unmanaged autostart: false)
        response.success = self.active
        response.message = 'running' if self.started else 'starting on the first command'
        return response

    def on_active(self) -> None:
        """Time may start (or go on): the brakes release, commands drive the winches."""
        self.enabled = True
        self.status.publish(self.sup.set_active(True, time.monotonic()))
        self.maybe_start()

    def on_inactive(self) -> None:
        """The brakes hold the drums (free-run ticks on braked; lockstep time waits)."""
        self.status.publish(self.sup.set_active(False, time.monotonic()))

    def _check_publishers(self) -> None:
        names = known_node_names(self.get_publishers_info_by_topic(self.port.commands.topic_name))
        self.status.publish(self.sup.check_publishers(names))

    def maybe_start(self) -> None:
        """Time starts with the first command once enabled; in lockstep each command may step ticks."""
        if not self.enabled or not self.sup.has_command:
            return
        if not self.started:
            self.started = True
            self.wall_start = time.monotonic()
            self.sup.start(self.wall_start)
            self.port.started()
            if self.mode is Mode.FREE_RUN and self.hot_path is not None:
                self.hot_path.start_periodic()
            elif self.mode is Mode.FREE_RUN:
                self.create_timer(self.dt, self._free_run_tick, clock=_wall_clock())
        while self.mode is Mode.LOCKSTEP and not self.done:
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
            self.port.republish(self.k, [self.recent[tick] for tick in check.ticks])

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
            summary = RunSummary.of(self.k, wall, self.dt, self.sup.late, self.port.latency.histogram)
            self.status.submit(summary.report())

    def _publish(self) -> None:
        k, out, now = self.sup.k, self.plant.outputs, time.monotonic()
        t = self.port.stamp(k, self.done)
        q, torque = self.sensors.measure(out.q, self.applied, k)      # what the drives report
        s = _ACTUATOR_STATE(header=_HEADER(stamp=t, frame_id=''), tick=k, position=q,
                            velocity=out.qd.tolist(), applied_torque=torque, braked=self.braked,
                            saturated=self.saturated.tolist())
        self.port.publish_state(s, out, now)
        self.recent[k] = s                 # published again while lockstep waits for its command
        self.recent.pop(k - self.robot.control.delay_ticks - 1, None)
        self.status.publish(self.sup.observe(k, out.slack, out.tensions, out.end_stop, out.on_floor))
        # Ground truth and visualisation are built only while someone subscribes: a reader that has not
        # matched yet would not get them anyway (volatile), and one that has is counted.
        if self.truth_readers.any(now):
            self.truth_pub.publish(plant_state(s, out, self.applied, self.braked, self.p['frame_id']))
        self._chunk_truth(s, out, now)
        self.views.publish(k, out, t)

    def _chunk_truth(self, s: ActuatorState, out: PlantOutputs, now: float) -> None:
        # Tick 0 goes alone, as often as it is repeated before time starts; then full chunks.
        if not self.chunk_readers.any(now):
            self.chunks.clear()
            return
        if not self.started:
            self.chunks.clear()
        chunk = self.chunks.add(s, out, self.applied, self.braked)
        if not self.started:
            chunk = self.chunks.flush()
        if chunk is not None:
            self.chunk_pub.publish(chunk)


def main(args: list[str] | None = None) -> int:
    """Entry point."""
    return run_node(ElasticPlantNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
