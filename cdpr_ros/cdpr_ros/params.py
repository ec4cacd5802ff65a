"""Parameter declaration with descriptors and validation, shared by every node.

Each parameter has a type, default, unit, description and a check; a bad value raises
:class:`ParameterError` naming the parameter, and :func:`cdpr_ros.node_main.run_node` turns that into
a clear message and exit code 2.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.node import Node

from cdpr_model.robot import Robot, RobotFileError, load_robot
from cdpr_model.supervision import Mode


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


def _descriptor(p: Param) -> ParameterDescriptor:
    text = p.description + (f' [{p.unit}]' if p.unit else '')
    if p.choices:
        text += f' (one of: {", ".join(p.choices)})'
    d = ParameterDescriptor(description=text, read_only=True)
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
        if isinstance(value, float) and not math.isfinite(value):
            raise ParameterError(f'parameter {p.name!r} must be finite, got {value}')
        if p.choices is not None and value not in p.choices:
            raise ParameterError(
                f'parameter {p.name!r} = {value!r} is unknown; known: {", ".join(p.choices)}'
            )
        if p.low is not None and value < p.low or p.high is not None and value > p.high:
            raise ParameterError(f'parameter {p.name!r} = {value} outside [{p.low}, {p.high}] {p.unit}')
        if p.check is not None:
            why = p.check(value)
            if why:
                raise ParameterError(f'parameter {p.name!r} = {value!r}: {why}')
        values[p.name] = value
    return values


ROBOT = Param('robot', 'creator', 'shipped robot name or path to a robot YAML file')
MODE = Param(
    'mode',
    'lockstep',
    'time stepping: lockstep (the plant waits for every command; per-tick inputs reliable '
    'and in order) or free_run (wall-clock ticks; per-tick inputs best effort, newest wins; cdpr_ros.qos)',
    choices=tuple(m.value for m in Mode),
)
HOT_PATH = Param(
    'hot_path',
    True,
    'serve the per-tick topics with a lean wait loop, the rest with the executor '
    '(false: the SingleThreadedExecutor alone; cdpr_ros.hot_path)',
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
