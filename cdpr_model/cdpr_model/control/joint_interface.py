"""The ros2_control joint interface: joint states matched by name, effort commands in a named order.

``sensor_msgs/JointState`` (what ``joint_state_broadcaster`` publishes) carries names, positions,
velocities and efforts in any order, stamped, with no tick; an effort ``forward_command_controller``
takes a ``std_msgs/Float64MultiArray`` in its ``joints`` order. :class:`JointOrder` maps between such
an order and the robot file's cable order; :class:`JointStateReader` checks each state (every robot
joint present once, no other joint, stamp age) and numbers the accepted ones as feedback ticks from
their stamps, so :class:`cdpr_model.control.controller_supervisor.ControllerSupervisor` runs on
them unchanged; velocities and efforts the hardware does not export are estimated or stood in for.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from enum import StrEnum
from functools import cached_property

import numpy as np

from cdpr_model.control.events import Code, Event, Level, Report


class JointEvent(Code):
    """What the joint_states reader reports."""

    JOINT_UNKNOWN = 'joint_unknown'             # joint_states names a joint not ours
    JOINT_MISSING = 'joint_missing'             # ... lacks one of ours, or repeats one
    STATE_TOO_OLD = 'state_too_old'             # ... stamped more than max_state_age off this node's clock
    EFFORT_UNAVAILABLE = 'effort_unavailable'   # ... carries no (finite) efforts: the commands stand in
    VELOCITY_ESTIMATED = 'velocity_estimated'   # ... carries no (finite) velocities: from the positions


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
    # position (rad), velocity (rad/s), applied_torque (N m or None: no efforts), cable order
    arrays: dict[str, list[float] | None]
    reports: tuple[Report, ...] = ()        # what changed in what the state carries (said once)


class JointStateReader:
    """Checks ``joint_states`` and numbers them as feedback ticks.

    A state is rejected, with a report naming why and nothing applied, when a robot joint is missing,
    a joint is unknown or repeated, a position is not finite, an array's length differs from the names'
    (velocity and effort may be empty), or its stamp is more than ``max_age`` old (or ahead) against the
    reader's clock, or not newer than the last accepted one. Until the controller engages every
    accepted state is tick 0; then each next one is its stamp's distance from the last tick 0 in ticks
    of ``dt``, and at least one past the previous one (hardware stamps jitter).

    What ``joint_state_broadcaster`` publishes for an interface the hardware does not export is NaN
    (its ``kUninitializedValue``); newer ones may leave the array empty. Either way:

    - velocity: each missing one is estimated by the backward difference of its joint's positions over
      their stamps, (q_k - q_k-1) / (t_k - t_k-1): first order, it lags half a sample period (dt / 2),
      and the first state's is 0;
    - effort (any one missing): ``applied_torque`` is None, and the supervisor takes the torque it
      commanded last instead (:class:`cdpr_model.control.controller_supervisor.ControllerSupervisor`).

    Each is said once when it starts (``velocity_estimated``, ``effort_unavailable``), and again if it
    stops and starts again. The node's status reporter throttles repeated rejections.
    """

    def __init__(self, joint_names: Sequence[str], dt: float, max_age: float) -> None:
        """Start before the first state.

        Args:
            joint_names: the robot's joint names, cable order.
            dt: Delta t_a, s.
            max_age: the largest stamp age accepted, s.
        """
        self.names = tuple(joint_names)
        self.dt = dt
        self.max_age = max_age
        self.tick = -1
        self.last_stamp = -math.inf
        self.first_stamp = 0.0
        self.rejected = 0
        self.last_position: list[float] | None = None      # the last accepted state's, cable order
        self.estimating: tuple[str, ...] = ()           # joints whose velocity is estimated
        self.effort_missing = False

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
        """One ``sensor_msgs/JointState``: its reading, or the report of its rejection.

        Args:
            names: its joint names.
            position: rad, in the order of ``names``.
            velocity: rad/s (empty, or NaN for a joint: estimated).
            effort: N m, the torque applied (empty, or NaN for a joint: none used).
            stamp: its header stamp, s.
            now: the reader's clock, s (the same time base as the stamps).
            engaged: the controller has answered a state; until then every state is tick 0 (time starts
                with the first command, as the cdpr plant repeats tick 0 until then).
        """
        names = list(names)
        known = set(self.names)
        unknown = [n for n in names if n not in known]
        if unknown:
            return self._reject(JointEvent.JOINT_UNKNOWN, f'joint_states names unknown joints {unknown} '
                                f'(this robot\'s: {list(self.names)}): state ignored')
        missing = [n for n in self.names if n not in names]
        repeated = sorted({n for n in names if names.count(n) > 1})
        if missing or repeated:
            what = ' and '.join([f'lacks joints {missing}'] * bool(missing)
                                + [f'repeats joints {repeated}'] * bool(repeated))
            return self._reject(JointEvent.JOINT_MISSING, f'joint_states {what}: state ignored')
        for field, values, optional in (('position', position, False), ('velocity', velocity, True),
                                        ('effort', effort, True)):
            if len(values) != len(names) and not (optional and len(values) == 0):
                return self._reject(Event.INPUT_REJECTED, f'joint_states {field} has {len(values)} '
                                    f'values for {len(names)} names (position is required, velocity and '
                                    'effort may be empty): state ignored')
        where = [names.index(n) for n in self.names]
        q = [float(position[i]) for i in where]
        bad = [n for n, v in zip(self.names, q, strict=True) if not math.isfinite(v)]
        if bad:
            return self._reject(Event.INPUT_REJECTED, f'joint_states position of {bad} is not finite '
                                f'({[q[self.names.index(n)] for n in bad]}): state ignored')
        age = now - stamp
        if not (abs(age) <= self.max_age):
            ahead = f"{-age:.3f} s ahead of this node's clock (use_sim_time?)"
            side = f'{age:.3f} s old' if age > 0 else ahead
            return self._reject(JointEvent.STATE_TOO_OLD, f'joint_states stamped {side}, more than '
                                f'max_state_age {self.max_age} s: state ignored')
        if stamp <= self.last_stamp:
            return self._reject(JointEvent.STATE_TOO_OLD, f'joint_states stamp {stamp:.6f} s not newer than '
                                f'the last one taken ({self.last_stamp:.6f} s): state ignored')
        reports = []
        qd = [float(velocity[i]) for i in where] if velocity else [math.nan] * len(q)
        estimated = tuple(n for n, v in zip(self.names, qd, strict=True) if not math.isfinite(v))
        if estimated:
            span = stamp - self.last_stamp
            for i, v in enumerate(qd):
                if not math.isfinite(v):
                    qd[i] = 0.0 if self.last_position is None else (q[i] - self.last_position[i]) / span
            if estimated != self.estimating:
                reports.append(Report(
                    JointEvent.VELOCITY_ESTIMATED, Level.WARN,
                    f'joint_states carry no velocity for {list(estimated)}: estimated from the positions '
                    f'and stamps by a backward difference (it lags half a sample period, {self.dt / 2:g} s '
                    'at this loop)', max(self.tick, 0)))
        self.estimating = estimated
        tau: list[float] | None = [float(effort[i]) for i in where] if effort else None
        if tau is not None and not all(map(math.isfinite, tau)):
            tau = None
        if tau is None and not self.effort_missing:
            reports.append(Report(
                JointEvent.EFFORT_UNAVAILABLE, Level.WARN,
                'joint_states carry no (finite) effort: the torque last commanded stands for the applied '
                'one (a rejoin starts from it)', max(self.tick, 0)))
        self.effort_missing = tau is None
        if self.tick < 0 or not engaged:
            self.first_stamp, self.tick = stamp, -1
        # ticks of dt from the first stamp: jitter does not accumulate; at least one tick per state
        self.tick = max(self.tick + 1, round((stamp - self.first_stamp) / self.dt))
        self.last_stamp = stamp
        self.last_position = q
        return JointReading(self.tick, {'position': q, 'velocity': qd, 'applied_torque': tau}, tuple(reports))

    def _reject(self, event: Code, text: str) -> list[Report]:
        self.rejected += 1
        return [Report(event, Level.ERROR, text, max(self.tick, 0))]


def effort_command(values: Sequence[float], order: JointOrder, tick: int) -> np.ndarray | Report:
    """A ``Float64MultiArray`` effort command (N m, external order) in cable order, or why it is rejected."""
    if len(values) != len(order.names):
        return Report(Event.COMMAND_REJECTED, Level.ERROR,
                      f'effort command of {len(values)} values for the {len(order.names)} joints '
                      f'{list(order.names)}: not applied', tick)
    return order.to_robot(values)
