"""Parameter declarations: one :class:`Param` per parameter, from which nodes, checks and docs come.

Each parameter has a type (its default's), default, unit, range or choices, description and the
modes it acts in. A node declares its list with :func:`declare` (ROS descriptors, then
:func:`check_value`); a bad value raises :class:`ParameterError` naming the parameter, which
:func:`cdpr_ros.node_main.run_node` turns into a clear message and exit code 2. The same
:func:`check_value` checks the shipped params files, and :func:`markdown_table` writes
docs/parameters.md (``make docs``).
"""

from __future__ import annotations

import array
import json
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult
from rclpy.node import Node
from rclpy.parameter import Parameter

from cdpr_model.control.events import Mode
from cdpr_model.control.joint_interface import Interface, JointNamesError, JointOrder
from cdpr_model.mechanics.robot import Robot, RobotFileError, load_robot
from cdpr_ros.transport import Transport


class ParameterError(ValueError):
    """A node parameter is missing, of the wrong type or out of range."""


@dataclass(frozen=True)
class Param:
    """A parameter specification."""

    name: str
    default: Any
    description: str
    unit: str = ''
    low: float | None = None
    high: float | None = None
    choices: Sequence[str] | None = None
    check: Callable[[Any], str | None] | None = None   # returns an error text or None
    modes: tuple[Mode, ...] = ()                         # the modes it acts in (): both
    dynamic: bool = False                                # settable at run time (on_set); else read-only

    @property
    def type_name(self) -> str:
        """The ROS parameter type, from the default."""
        return _type_name(self.default)


def _type_name(value: Any) -> str:
    if isinstance(value, bool):
        return 'bool'
    if isinstance(value, int):
        return 'integer'
    if isinstance(value, float):
        return 'double'
    if isinstance(value, str):
        return 'string'
    if isinstance(value, list | tuple) and value:
        return f'{_type_name(value[0])}[]'
    raise TypeError(f'no ROS parameter type for {value!r}')


def check_value(p: Param, value: Any) -> str | None:
    """Why ``value`` is not a valid value of ``p`` (the message names the parameter), or None.

    Args:
        p: the parameter.
        value: a value as ROS or a YAML params file gives it.
    """
    if isinstance(value, array.array):     # rclpy hands numeric arrays over as array.array
        value = value.tolist()
    expected = p.type_name
    got = _type_name(value) if isinstance(value, bool | int | float | str) or (
        isinstance(value, list | tuple) and value) else repr(value)
    if expected == 'double' and got == 'integer':
        got = 'double'                        # YAML and the ros2 CLI write 1 for 1.0
    if expected == 'double[]' and got == 'integer[]':
        got = 'double[]'
    if got != expected:
        return f'parameter {p.name!r} = {value!r} must be of type {expected}'
    if isinstance(value, float) and not math.isfinite(value):
        return f'parameter {p.name!r} must be finite, got {value}'
    if p.choices is not None and value not in p.choices:
        return f'parameter {p.name!r} = {value!r} is unknown; known: {", ".join(p.choices)}'
    if p.low is not None and value < p.low or p.high is not None and value > p.high:
        return f'parameter {p.name!r} = {value} outside [{p.low}, {p.high}] {p.unit}'
    if p.check is not None:
        why = p.check(value)
        if why:
            return f'parameter {p.name!r} = {value!r}: {why}'
    return None


def markdown_table(specs: Sequence[Param]) -> str:
    """The parameters as a Markdown table: name, type, default, unit, range or choices, modes, description."""
    rows = ['| parameter | type | default | unit | range or choices | modes | run time | description |',
            '|---|---|---|---|---|---|---|---|']
    for p in specs:
        if p.choices:
            allowed = ' \\| '.join(p.choices)
        elif p.low is not None and p.high is not None:
            allowed = f'{p.low:g} .. {p.high:g}'
        else:
            allowed = ''
        modes = ', '.join(m.value for m in p.modes) or 'both'
        text = p.description.replace('|', '\\|')
        cells = (f'`{p.name}`', p.type_name, f'`{json.dumps(p.default)}`', p.unit, allowed, modes,
                 'settable' if p.dynamic else 'read-only', text)
        rows.append('| ' + ' | '.join(cells) + ' |')
    return '\n'.join(rows) + '\n'


def _descriptor(p: Param) -> ParameterDescriptor:
    text = p.description + (f' [{p.unit}]' if p.unit else '')
    if p.choices:
        text += f' (one of: {", ".join(p.choices)})'
    if not p.dynamic:
        text += f' ({READ_ONLY})'
    d = ParameterDescriptor(description=text, read_only=not p.dynamic)
    if p.low is not None and p.high is not None:
        if isinstance(p.default, bool):
            pass
        elif isinstance(p.default, int):
            d.integer_range = [IntegerRange(from_value=int(p.low), to_value=int(p.high), step=1)]
        elif isinstance(p.default, float):
            d.floating_point_range = [
                FloatingPointRange(from_value=float(p.low), to_value=float(p.high), step=0.0)
            ]
    return d


# Why the parameters not marked dynamic are read-only (in each one's ROS description).
READ_ONLY = ('read-only: the node builds its topics, model and timing on it at start; restart to change it')


def on_set(node: Node, specs: Sequence[Param], apply: Callable[[dict[str, Any]], str | None]) -> None:
    """Take run-time values of the dynamic parameters of ``specs`` if each is valid and ``apply`` takes them.

    rclpy refuses a read-only parameter, a wrong type and a value out of its range before this callback; it
    then checks every value (:func:`check_value`: finite, choices, its own rule) and hands the batch to
    ``apply``, which returns the reason it refuses them, or None once it has taken them. Parameters not in
    ``specs`` (rclpy's own, such as use_sim_time) are left to rclpy.
    """
    by_name = {p.name: p for p in specs}

    def callback(params: list[Parameter]) -> SetParametersResult:
        changes: dict[str, Any] = {}
        for prm in params:
            spec = by_name.get(prm.name)
            if spec is None:
                continue
            why = check_value(spec, prm.value) if spec.dynamic else f'parameter {prm.name!r} is {READ_ONLY}'
            if why:
                return SetParametersResult(successful=False, reason=why)
            changes[prm.name] = prm.value
        why = apply(changes) if changes else None
        return SetParametersResult(successful=why is None, reason=why or '')

    node.add_on_set_parameters_callback(callback)


def declare(node: Node, specs: Sequence[Param]) -> dict[str, Any]:
    """Declare and validate parameters; returns their values by name.

    Args:
        node: the node.
        specs: the parameter specifications.

    Returns:
        {name: value}.

    Raises:
        ParameterError: the message names the parameter and the accepted values.
    """
    values: dict[str, Any] = {}
    for p in specs:
        try:
            value = node.declare_parameter(p.name, p.default, _descriptor(p)).value
        except Exception as exc:   # rclpy raises several types for type and range violations
            raise ParameterError(f'parameter {p.name!r}: {exc}') from exc
        why = check_value(p, value)
        if why:
            raise ParameterError(why)
        values[p.name] = value
    return values


ROBOT = Param('robot', 'creator', 'shipped robot name or path to a robot YAML file')
FRAME_ID = Param('frame_id', 'cdpr_base', "the robot's base frame (REP-103: z up) in headers and markers")
MODE = Param(
    'mode',
    Mode.LOCKSTEP.value,
    'time stepping: lockstep (the plant waits for every command; per-tick inputs reliable '
    'and in order) or free_run (wall-clock ticks; per-tick inputs best effort, newest wins; cdpr_ros.qos)',
    choices=tuple(m.value for m in Mode),
)
TRANSPORT = Param(
    'transport',
    Transport.FAST.value,
    'per-tick data path: fast (a lean wait loop, serialized takes, in-process hand-over; checked at '
    'start-up, else rclpy and status transport_fallback) or rclpy (its executor, take and publish; '
    'cdpr_ros.transport)',
    choices=tuple(t.value for t in Transport),
)

MANAGED = Param(
    'managed',
    False,
    'lifecycle: false configures and activates at start (autostart permitting); true waits unconfigured for '
    'a lifecycle manager (configure, activate, deactivate, cleanup, shutdown; docs/integration.md)',
)

# The ros2_control joint interface of the plant and the controller (cdpr_model.control.joint_interface).
INTERFACE_PARAMS = [
    Param(
        'interface',
        Interface.CDPR.value,
        'per-tick messages: cdpr (ActuatorState / TorqueCommand, ticked) or ros2_control '
        '(sensor_msgs/JointState on joint_states, std_msgs/Float64MultiArray efforts on '
        'effort_controller/commands; free_run only, wall-clock stamps)',
        choices=tuple(i.value for i in Interface),
    ),
    Param(
        'joint_names',
        [''],
        "ros2_control: the effort command's joint order (each robot joint once); ['']: the robot file's "
        'order (cables[].joint)',
    ),
    Param(
        'state_topic', '', "the per-tick state topic ('': actuator_state, or joint_states for ros2_control)"
    ),
    Param(
        'command_topic',
        '',
        "the per-tick command topic ('': torque_command, or effort_controller/commands for ros2_control)",
    ),
    Param(
        'brake_topic',
        'brake_controller/commands',
        'ros2_control: the brake request (std_msgs/Float64MultiArray in joint_names order, 1.0 engage, '
        "0.0 release), sent by the controller, honoured by the plant; '': none"
    ),
]
_TOPICS = {
    Interface.CDPR: ('actuator_state', 'torque_command'),
    Interface.ROS2_CONTROL: ('joint_states', 'effort_controller/commands'),
}


@dataclass(frozen=True)
class JointInterface:
    """The joint interface a node's parameters chose."""

    interface: Interface
    order: JointOrder
    state_topic: str
    command_topic: str
    brake_topic: str


def joint_interface(values: dict[str, Any], robot: Robot) -> JointInterface:
    """The parameters of :data:`INTERFACE_PARAMS` (and ``mode``) checked together.

    Raises:
        ParameterError: ros2_control in lockstep, or joint names that are not the robot's.
    """
    interface = Interface(values['interface'])
    if interface is Interface.ROS2_CONTROL and Mode(values['mode']) is not Mode.FREE_RUN:
        raise ParameterError("parameter 'interface' = 'ros2_control' has no tick to wait on: it runs on the "
                             "wall clock, set mode to free_run")
    try:
        names = list(values['joint_names'])
        order = JointOrder.of(robot.joint_names, [] if names == [''] else names)
    except JointNamesError as exc:
        raise ParameterError(f"parameter 'joint_names': {exc}") from exc
    state, command = _TOPICS[interface]
    return JointInterface(
        interface, order, values['state_topic'] or state, values['command_topic'] or command,
        values['brake_topic'],
    )


def load_robot_param(value: str) -> Robot:
    """Load the robot named by the ``robot`` parameter.

    Raises:
        ParameterError: the robot file is unknown or invalid.
    """
    try:
        return load_robot(value)
    except RobotFileError as exc:
        raise ParameterError(f"parameter 'robot': {exc}") from exc
