"""The controller's two message interfaces, one adapter each: the ``cdpr`` messages, or ros2_control's.

The node holds one and never branches on the interface. Each reads the actuator states, sends the
commands and, for ros2_control, owns the brake line and the operator's e-stop; the rules are the
supervisor's (:class:`cdpr_model.control.controller_supervisor.ControllerSupervisor`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Protocol

from rclpy.subscription import Subscription
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, Header
from std_srvs.srv import Trigger

from cdpr_model.control.brake_line import BrakeLine, effort_of
from cdpr_model.control.controller_io import Command, Outcome
from cdpr_model.control.joint_interface import JointReading, JointStateReader
from cdpr_model.control.validation import STATE_ARRAYS
from cdpr_msgs.msg import ActuatorState, TorqueCommand
from cdpr_ros import intra
from cdpr_ros.builders import builder
from cdpr_ros.hot_path import hot_group
from cdpr_ros.qos import BRAKE, CONTROL, per_tick_input

if TYPE_CHECKING:
    from cdpr_controller.pid_controller_node import PidControllerNode

__all__ = ['CdprPort', 'ControllerPort', 'Ros2ControlPort', 'make_port']

# the per-tick command, built without rosidl's __init__ (cdpr_ros.builders)
_TORQUE_COMMAND, _HEADER = builder(TorqueCommand), builder(Header)
State = tuple[int, dict[str, Any], bool, Any]       # (tick, arrays, braked, stamp): the supervisor's input


class ControllerPort(Protocol):
    """What the controller node asks of its interface."""

    states: Subscription

    def read(self, batch: list) -> list[State]:
        """The supervisor's inputs from a batch of state messages (faults go to ``status``)."""

    def send(self, cmd: Command, stamp: Any) -> None:
        """One command."""

    def after(self, out: Outcome) -> None:
        """What an outcome changes beyond its commands."""

    def every_second(self) -> None:
        """The 1 Hz duties."""


class CdprPort:
    """``actuator_state`` in, ``torque_command`` out (ticked, named by this node as its source)."""

    def __init__(self, node: PidControllerNode) -> None:
        """The subscription and the publisher, on ``node``."""
        self.source = node.get_fully_qualified_name()    # the plant applies commands from this source only
        self.pub = intra.offer(node, node.create_publisher(TorqueCommand, node.joints.command_topic, CONTROL))
        self.states = node.create_subscription(ActuatorState, node.joints.state_topic, node.on_state,
                                               per_tick_input(node.sup.s.mode),
                                               callback_group=hot_group(node.fast))

    def read(self, batch: list) -> list[State]:
        """Every field as the message has it (the supervisor validates)."""
        return [(int(m.tick), {f: getattr(m, f) for f in STATE_ARRAYS}, m.braked, m.header.stamp)
                for m in batch]

    def send(self, cmd: Command, stamp: Any) -> None:
        """A ``TorqueCommand`` for the tick it answers."""
        intra.publish(self.pub, _TORQUE_COMMAND(
            header=_HEADER(stamp=stamp, frame_id=''), tick=cmd.tick, torque=cmd.torque.tolist(),
            saturated=cmd.saturated.tolist(), saturation_count=cmd.saturation_count, safe_stop=cmd.safe_stop,
            brake=cmd.brake, source=self.source))

    def after(self, out: Outcome) -> None:
        """Nothing: the plant brakes by itself."""

    def every_second(self) -> None:
        """Nothing."""


class Ros2ControlPort:
    """``joint_states`` in (by name, ticks from stamps), unnamed efforts out, the brake line, the e-stop.

    There being no plant node on such a robot, this node owns the brake line
    (:class:`cdpr_model.control.brake_line.BrakeLine`: sent on each change and once a second) and serves
    the operator's ``estop`` / ``estop_reset``.
    """

    def __init__(self, node: PidControllerNode) -> None:
        """The subscription, the publishers and the services, on ``node``."""
        self.node = node
        j = node.joints
        self.order = j.order
        self.reader = JointStateReader(node.robot.joint_names, node.robot.control.dt_feedback,
                                       node.p['max_state_age'])
        self.pub = intra.offer(node, node.create_publisher(Float64MultiArray, j.command_topic, CONTROL))
        self.states = node.create_subscription(JointState, j.state_topic, node.on_state,
                                               per_tick_input(node.sup.s.mode),
                                               callback_group=hot_group(node.fast))
        self.brakes = BrakeLine(node.n)
        self.brake_pub = (node.create_publisher(Float64MultiArray, j.brake_topic, BRAKE)
                          if j.brake_topic else None)
        node.create_service(Trigger, 'estop', self._on_estop)
        node.create_service(Trigger, 'estop_reset', self._on_estop_reset)
        self._send_brakes()

    def read(self, batch: list[JointState]) -> list[State]:
        """States matched by name and numbered from their stamps (JointState has no brake flag)."""
        node = self.node
        now = node.get_clock().now().nanoseconds * 1e-9
        states: list[State] = []
        for m in batch:
            stamp = m.header.stamp.sec + m.header.stamp.nanosec * 1e-9
            engaged = node.sup.last is not None
            got = self.reader.read(m.name, m.position, m.velocity, m.effort, stamp, now, engaged)
            if isinstance(got, JointReading):
                states.append((got.tick, got.arrays, False, m.header.stamp))
                node.status.publish(got.reports)
            else:
                node.status.publish(got)
        return states

    def send(self, cmd: Command, stamp: Any) -> None:
        """The efforts in the joints' order; a brake command goes on the brake line (:meth:`after`)."""
        effort = effort_of(cmd)
        if effort is not None:
            intra.publish(self.pub, Float64MultiArray(data=self.order.from_robot(effort)))

    def after(self, out: Outcome) -> None:
        """The brake line follows the supervisor's condition; a change is sent and said."""
        changed = self.brakes.update(self.node.sup, self.node.life.active)
        if changed:
            self._send_brakes()
            self.node.status.publish(changed)

    def every_second(self) -> None:
        """The brake line again: a brake controller started later hears it."""
        self._send_brakes()

    def _send_brakes(self) -> None:
        if self.brake_pub is not None:
            self.brake_pub.publish(Float64MultiArray(data=self.order.from_robot(self.brakes.values)))

    def _on_estop(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        self.node.emit(Outcome(reports=self.node.sup.estop()))
        response.success, response.message = True, 'brake line engaged until estop_reset'
        return response

    def _on_estop_reset(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        self.node.emit(Outcome(reports=self.node.sup.estop_reset()))
        response.success, response.message = True, 'brake line released: rejoining'
        return response


def make_port(node: PidControllerNode, ros2_control: bool) -> ControllerPort:
    """The adapter of the node's ``interface``."""
    return Ros2ControlPort(node) if ros2_control else CdprPort(node)
