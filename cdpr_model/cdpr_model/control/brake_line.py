"""The ros2_control brake line: what the controller asks of the winch brakes where no plant node runs."""

from __future__ import annotations

import numpy as np

from cdpr_model.control.controller_io import Command
from cdpr_model.control.controller_supervisor import ControllerSupervisor
from cdpr_model.control.events import Event, Level, Report

ENGAGE, RELEASE = 1.0, 0.0     # the value per joint on the line
# the supervisor's safe stops that holding a torque cannot cover: nothing to close the loop on
BRAKING = (Event.STATE_STALE, Event.REFERENCE_STALE, Event.TRACKING_ERROR)


class BrakeLine:
    """Engaged while the controller is inactive or e-stopped, or safe-stops for one of :data:`BRAKING`.

    It is what a ``forward_command_controller`` on a ``brake`` command interface per joint takes
    (``std_msgs/Float64MultiArray``, :data:`ENGAGE` or :data:`RELEASE` for every joint). It releases by
    itself when the supervisor tracks again (the state or reference is back, the error under
    ``max_error``); the e-stop holds it until ``estop_reset``.
    """

    def __init__(self, n: int) -> None:
        """Released, for ``n`` joints."""
        self.n = n
        self.engaged = False
        self.reason = ''

    @property
    def values(self) -> list[float]:
        """The line's message: one value per joint."""
        return [ENGAGE if self.engaged else RELEASE] * self.n

    def update(self, sup: ControllerSupervisor, active: bool = True) -> list[Report]:
        """Follow the supervisor after each of its outcomes: a report when the line or its reason changes.

        ``active``: the controller's lifecycle; inactive (:mod:`cdpr_model.control.lifecycle`) engages it.
        """
        if not active:
            reason = 'inactive'
        elif sup.estopped:
            reason = 'e-stop'
        elif sup.outage is not None and sup.outage in BRAKING:
            reason = sup.outage.value
        else:
            reason = ''
        if reason == self.reason:
            return []
        self.engaged, was = bool(reason), self.reason
        self.reason = reason
        tick = max(sup.newest_state, 0)
        if self.engaged:                  # on, or on for another reason now (the line is unchanged then)
            return [Report(Event.BRAKE_LINE_ENGAGED, Level.WARN, f'{reason}: brakes requested (1.0 on the '
                           'brake line)', tick)]
        return [Report(Event.BRAKE_LINE_RELEASED, Level.OK, f'{was} over: brakes released (0.0 on the brake '
                       'line)', tick)]


def effort_of(cmd: Command) -> np.ndarray | None:
    """The effort a command puts on the ros2_control effort line, N m; None for a brake command.

    A brake command (:mod:`cdpr_model.control.lifecycle`) goes on the brake line instead: the hardware
    keeps its last effort until the brakes hold, where a zero effort sent first would let the platform
    drop for as long as the brakes take to engage.
    """
    return None if cmd.brake else cmd.torque
