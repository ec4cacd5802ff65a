"""The plant's two message interfaces, one adapter each: the ``cdpr`` messages, or ros2_control's.

The node holds one and never branches on the interface. Each publishes the actuator state, takes the
commands and serves its interface's safety inputs; what to do with them is the supervisor's
(:class:`cdpr_model.control.plant_supervisor.PlantSupervisor`).
"""

from __future__ import annotations

import time
from typing import TYPE_CHECKING, Protocol

from builtin_interfaces.msg import Time
from rclpy.qos import ReliabilityPolicy
from rclpy.subscription import Subscription
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import Trigger

from cdpr_model.control.events import Level, Mode, Report
from cdpr_model.control.joint_interface import effort_command
from cdpr_model.control.latency import StateLatency
from cdpr_model.simulation.plant import PlantOutputs
from cdpr_msgs.msg import ActuatorState, TorqueCommand
from cdpr_ros import intra
from cdpr_ros.convert import stamp
from cdpr_ros.graph import node_name
from cdpr_ros.hot_path import hot_group
from cdpr_ros.qos import BRAKE, CLOCK, CONTROL, per_tick_input
from cdpr_ros.status import NodeEvent

if TYPE_CHECKING:
    from cdpr_sim.elastic_plant_node import ElasticPlantNode

__all__ = ['CdprPort', 'PlantPort', 'Ros2ControlPort', 'make_port']


class PlantPort(Protocol):
    """What the plant node asks of its interface."""

    named_commands: bool        # commands carry the tick they answer (cdpr) or not (ros2_control)
    commands: Subscription
    latency: StateLatency

    def on_command(self, msg: object) -> None:
        """A command message (the hot path calls it too)."""

    def stamp(self, k: int, final: bool) -> Time:
        """The stamp of tick ``k``'s messages (``final``: the run's last tick)."""

    def publish_state(self, s: ActuatorState, out: PlantOutputs, now: float) -> None:
        """Tick ``s.tick``'s actuator state."""

    def republish(self, k: int, states: list[ActuatorState]) -> None:
        """Lockstep, waiting for tick ``k``'s command: the clock and the states it waits on, again."""

    def started(self) -> None:
        """Time has started."""


class CdprPort:
    """``actuator_state`` out, ``torque_command`` in, ``/clock``, the ``estop`` services; latency per tick."""

    named_commands = True

    def __init__(self, node: ElasticPlantNode) -> None:
        """Publishers, the command subscription and the services, on ``node``."""
        self.node = node
        self.latency = StateLatency()
        self.clock_pub = node.create_publisher(Clock, '/clock', CLOCK)
        publisher = node.create_publisher(ActuatorState, node.joints.state_topic, CONTROL)
        self.state_pub = intra.offer(node, publisher)
        self.commands = node.create_subscription(TorqueCommand, node.joints.command_topic, self.on_command,
                                                 per_tick_input(node.mode),
                                                 callback_group=hot_group(node.fast))
        node.create_service(Trigger, 'estop', self._on_estop)
        node.create_service(Trigger, 'estop_reset', self._on_estop_reset)

    def on_command(self, msg: TorqueCommand) -> None:
        """A ``torque_command``: to the supervisor; its state's latency; time may start or step."""
        node, now = self.node, time.monotonic()
        node.status.publish(node.sup.on_command(int(msg.tick), msg.torque, msg.safe_stop, now, msg.source,
                                                    msg.brake))
        self.latency.answered(int(msg.tick), time.monotonic(), count=node.started)
        node.maybe_start()

    def stamp(self, k: int, final: bool) -> Time:
        """The sim time k dt_a; ``/clock`` every ``clock_every`` ticks and at the end."""
        t = stamp(k * self.node.dt)
        if k % self.node.p['clock_every'] == 0 or final:
            self.clock_pub.publish(Clock(clock=t))
        return t

    def publish_state(self, s: ActuatorState, out: PlantOutputs, now: float) -> None:
        """``actuator_state``, its send time kept for the latency."""
        self.latency.sent(s.tick, now)
        intra.publish(self.state_pub, s)

    def republish(self, k: int, states: list[ActuatorState]) -> None:
        """``/clock`` and the states tick ``k``'s command waits on, again."""
        self.clock_pub.publish(Clock(clock=stamp(k * self.node.dt)))
        for s in states:
            intra.publish(self.state_pub, s)

    def started(self) -> None:
        """Lockstep: a best-effort reader of the states is reported."""
        if self.node.mode is Mode.LOCKSTEP:
            self._check_lockstep_readers()

    def _check_lockstep_readers(self) -> None:
        # A best-effort reader (a controller left in free_run mode) may lose a state, and lockstep
        # would then wait for its command for ever: say so before that happens.
        readers = self.node.get_subscriptions_info_by_topic(self.state_pub.topic_name)
        lossy = sorted({node_name(i) or 'a reader whose node is not yet known to the graph' for i in readers
                        if i.qos_profile.reliability == ReliabilityPolicy.BEST_EFFORT})
        if lossy:
            self.node.status.publish([Report(
                NodeEvent.LOCKSTEP_BEST_EFFORT_READER, Level.WARN,
                f'{", ".join(lossy)} read actuator_state best effort: a lost state would stall lockstep '
                '(start a controller with mode:=lockstep)', self.node.k)])

    def _on_estop(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        self.node.status.publish(self.node.sup.estop(time.monotonic()))
        response.success = True
        response.message = f'brakes engaged at tick {self.node.k}'
        return response

    def _on_estop_reset(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        self.node.status.publish(self.node.sup.estop_reset(time.monotonic()))
        response.success = True
        response.message = f'brakes released at tick {self.node.k}: commands drive the winches again'
        return response


class Ros2ControlPort:
    """ros2_control hardware's side: ``joint_states`` out, unnamed efforts and the brake line in, no clock.

    States are stamped with this node's clock when measured, as hardware stamps them; efforts carry no
    tick, so no latency is measured. The ``estop`` services are the controller's.
    """

    named_commands = False

    def __init__(self, node: ElasticPlantNode) -> None:
        """Publishers and subscriptions on ``node``."""
        self.node = node
        self.order = node.joints.order
        self.latency = StateLatency()
        publisher = node.create_publisher(JointState, node.joints.state_topic, CONTROL)
        self.state_pub = intra.offer(node, publisher)
        self.commands = node.create_subscription(
            Float64MultiArray, node.joints.command_topic, self.on_command, per_tick_input(node.mode),
            callback_group=hot_group(node.fast))
        if node.joints.brake_topic:
            node.create_subscription(Float64MultiArray, node.joints.brake_topic, self._on_brake_line, BRAKE)

    def on_command(self, msg: Float64MultiArray) -> None:
        """An effort command in the joints' order: to the supervisor, or rejected naming its length."""
        node = self.node
        torque = effort_command(msg.data, self.order, node.k)
        if isinstance(torque, Report):
            node.status.publish([torque])
            return
        node.status.publish(node.sup.on_command(None, torque.tolist(), False, time.monotonic(), None))
        node.maybe_start()

    def stamp(self, k: int, final: bool) -> Time:
        """This node's clock now, as hardware stamps a measurement."""
        return self.node.get_clock().now().to_msg()

    def publish_state(self, s: ActuatorState, out: PlantOutputs, now: float) -> None:
        """``joint_states`` in the joints' order, as ``s`` measured them (effort: the applied torque)."""
        order = self.order
        js = JointState(name=list(order.names), position=order.from_robot(s.position),
                        velocity=order.from_robot(out.qd), effort=order.from_robot(s.applied_torque))
        js.header.stamp = s.header.stamp
        intra.publish(self.state_pub, js)

    def republish(self, k: int, states: list[ActuatorState]) -> None:
        """Never called: ros2_control runs free-run only."""
        raise AssertionError('ros2_control runs free-run only: nothing waits for a command')

    def started(self) -> None:
        """Nothing to check."""
        pass

    def _on_brake_line(self, msg: Float64MultiArray) -> None:
        values = list(msg.data)
        if len(values) == len(self.order.names):
            values = self.order.to_robot(values).tolist()
        self.node.status.publish(self.node.sup.on_brake_line(values))


def make_port(node: ElasticPlantNode, ros2_control: bool) -> PlantPort:
    """The adapter of the node's ``interface``."""
    return Ros2ControlPort(node) if ros2_control else CdprPort(node)
