"""The ros2_control joint interface: joint states matched by name, effort commands in a named order.

``sensor_msgs/JointState`` (what ``joint_state_broadcaster`` publishes) carries names, positions,
velocities and efforts in any order, stamped, with no tick; an effort ``forward_command_controller``
takes a ``std_msgs/Float64MultiArray`` in its ``joints`` order. :class:`JointOrder` maps between such
an order and the robot file's cable order; :class:`JointStateReader` checks each state (every robot
joint present once, no other joint, stamp age) and numbers the accepted ones as feedback ticks from
their stamps, so :class:`cdpr_model.control.supervision.ControllerSupervisor` runs on them unchanged.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from enum import StrEnum
from functools import cached_property

import numpy as np

from cdpr_model.control.supervision import Event, Level, Report


class Interface(StrEnum):
    """The messages the controller and the plant exchange."""

    CDPR = 'cdpr'                   # cdpr_msgs ActuatorState / TorqueCommand, ticked (lockstep or free-run)
    ROS2_CONTROL = 'ros2_control'   # sensor_msgs/JointState / std_msgs/Float64MultiArray, free-run, stamps


class JointNamesError(ValueError):
    """A joint name list does not name the robot's winches exactly once each."""


@dataclass(frozen=True)
class JointOrder:
    """An order of the robot's joints (a ``joint_names`` parameter) against the robot file's cable order."""

    robot: tuple[str, ...]          # the robot file's joint names, cable order
    names: tuple[str, ...]          # the same names in the external order

    @classmethod
    def of(cls, robot: Sequence[str], names: Sequence[str]) -> JointOrder:
        """Check ``names`` (empty: the robot's own order) against the robot's joint names.

        Raises:
            JointNamesError: a name missing, unknown or repeated (the message names it).
        """
        robot, names = tuple(robot), tuple(names) or tuple(robot)
        missing = [n for n in robot if n not in names]
        unknown = [n for n in names if n not in robot]
        repeated = sorted({n for n in names if names.count(n) > 1})
        if missing or unknown or repeated:
            why = [f'missing {missing}'] * bool(missing) + [f'unknown {unknown}'] * bool(unknown) + [
                f'repeated {repeated}'] * bool(repeated)
            raise JointNamesError(f'joint names {list(names)} against the robot file\'s {list(robot)}: '
                                  + ', '.join(why))
        return cls(robot, names)

    @cached_property
    def index(self) -> np.ndarray:
        """External position of each robot joint: ``external[index] == robot order`` (computed once)."""
        return np.array([self.names.index(n) for n in self.robot])

    def to_robot(self, values: Sequence[float]) -> np.ndarray:
        """Values in the external order -> the robot file's cable order."""
        out: np.ndarray = np.asarray(values, dtype=float)[self.index]
        return out

    def from_robot(self, values: Sequence[float] | np.ndarray) -> list[float]:
        """Values in the robot file's cable order -> the external order."""
        out = [0.0] * len(self.names)
        for i, j in enumerate(self.index):
            out[j] = float(values[i])
        return out


@dataclass(frozen=True)
class JointReading:
    """An accepted joint state, as :meth:`ControllerSupervisor.on_states` takes it."""

    tick: int                               # feedback tick numbered from the stamps
    arrays: dict[str, list[float]]  # position (rad), velocity (rad/s), applied_torque (N m), cable order


class JointStateReader:
    """Checks ``joint_states`` and numbers them as feedback ticks.

    A state is rejected, with a report naming why and nothing applied, when a robot joint is missing,
    a joint is unknown or repeated, an array's length differs from the names', or its stamp is more
    than ``max_age`` old (or ahead) against the reader's clock, or not newer than the last accepted
    one. Until the controller engages every accepted state is tick 0; then each next one is its stamp's
    distance from the last tick 0 in ticks of ``dt``, and at least one past the previous one (hardware
    stamps jitter). Reports of the same kind
    are repeated at most once per ``report_period`` with a count.
    """

    def __init__(
        self, joint_names: Sequence[str], dt: float, max_age: float, report_period: float = 1.0
    ) -> None:
        """Start before the first state.

        Args:
            joint_names: the robot's joint names, cable order.
            dt: Delta t_a, s.
            max_age: the largest stamp age accepted, s.
            report_period: the shortest time between two reports of one kind of rejection, s.
        """
        self.names = tuple(joint_names)
        self.dt = dt
        self.max_age = max_age
        self.report_period = report_period
        self.tick = -1
        self.last_stamp = -math.inf
        self.first_stamp = 0.0
        self.rejected = 0
        self._reported: dict[Event, float] = {}
        self._counts: dict[Event, int] = {}

    def read(
        self,
        names: Sequence[str],
        position: Sequence[float],
        velocity: Sequence[float],
        effort: Sequence[float],
        stamp: float,
        now: float,
        engaged: bool = True,
    ) -> JointReading | list[Report]:
        """One ``sensor_msgs/JointState``: its reading, or the reports of its rejection (none: throttled).

        Args:
            names: its joint names.
            position: rad, in the order of ``names``.
            velocity: rad/s.
            effort: N m (the torque applied).
            stamp: its header stamp, s.
            now: the reader's clock, s (the same time base as the stamps).
            engaged: the controller has answered a state; until then every state is tick 0 (time starts
                with the first command, as the cdpr plant repeats tick 0 until then).
        """
        names = list(names)
        known = set(self.names)
        unknown = [n for n in names if n not in known]
        if unknown:
            return self._reject(Event.JOINT_UNKNOWN, f'joint_states names unknown joints {unknown} '
                                f'(this robot\'s: {list(self.names)}): state ignored', now)
        missing = [n for n in self.names if n not in names]
        repeated = sorted({n for n in names if names.count(n) > 1})
        if missing or repeated:
            what = ' and '.join([f'lacks joints {missing}'] * bool(missing)
                                + [f'repeats joints {repeated}'] * bool(repeated))
            return self._reject(Event.JOINT_MISSING, f'joint_states {what}: state ignored', now)
        for field, values in (('position', position), ('velocity', velocity), ('effort', effort)):
            if len(values) != len(names):
                return self._reject(Event.INPUT_REJECTED, f'joint_states {field} has {len(values)} '
                                    f'values for {len(names)} names (position, velocity and effort are '
                                    'all required): state ignored', now)
        age = now - stamp
        if not (abs(age) <= self.max_age):
            ahead = f"{-age:.3f} s ahead of this node's clock (use_sim_time?)"
            side = f'{age:.3f} s old' if age > 0 else ahead
            return self._reject(Event.STATE_TOO_OLD, f'joint_states stamped {side}, more than max_state_age '
                                f'{self.max_age} s: state ignored', now)
        if stamp <= self.last_stamp:
            return self._reject(Event.STATE_TOO_OLD, f'joint_states stamp {stamp:.6f} s not newer than the '
                                f'last one taken ({self.last_stamp:.6f} s): state ignored', now)
        if self.tick < 0 or not engaged:
            self.first_stamp, self.tick = stamp, -1
        # ticks of dt from the first stamp: jitter does not accumulate; at least one tick per state
        self.tick = max(self.tick + 1, round((stamp - self.first_stamp) / self.dt))
        self.last_stamp = stamp
        where = [names.index(n) for n in self.names]
        return JointReading(self.tick, {
            'position': [float(position[i]) for i in where],
            'velocity': [float(velocity[i]) for i in where],
            'applied_torque': [float(effort[i]) for i in where],
        })

    def _reject(self, event: Event, text: str, now: float) -> list[Report]:
        self.rejected += 1
        self._counts[event] = self._counts.get(event, 0) + 1
        last = self._reported.get(event)
        if last is not None and now - last < self.report_period:
            return []
        self._reported[event] = now
        count, self._counts[event] = self._counts[event], 0
        return [Report(event, Level.ERROR, f'{text} ({count} since the last such report)', max(self.tick, 0))]


def effort_command(values: Sequence[float], order: JointOrder, tick: int) -> np.ndarray | Report:
    """A ``Float64MultiArray`` effort command (N m, external order) in cable order, or why it is rejected."""
    if len(values) != len(order.names):
        return Report(Event.COMMAND_REJECTED, Level.ERROR,
                      f'effort command of {len(values)} values for the {len(order.names)} joints '
                      f'{list(order.names)}: not applied', tick)
    return order.to_robot(values)
