"""A managed controller's rules (the ROS 2 node lifecycle): a fresh supervisor if active, brakes if not."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from cdpr_model.control.controller import PidState
from cdpr_model.control.controller_io import Command, Outcome
from cdpr_model.control.controller_supervisor import ControllerSupervisor
from cdpr_model.control.events import Event, Level, Report

__all__ = ['ControllerActivation']


class ControllerActivation:
    """The controller's supervisor across activations, and what it sends when it goes inactive.

    Each activation starts a fresh supervisor (IDLE): it engages from the first state it gets, from where
    the drums are, through the rejoin of :mod:`cdpr_model.control.rejoin`, as a restarted controller does;
    it is built by ``make`` from the parameters in force (run-time gains included). Deactivating sends
    one last command, for the newest state, that asks the actuators for the brakes (``brake``): the
    plant holds the drums from the next tick on until this controller commands again
    (:meth:`cdpr_model.control.plant_supervisor.PlantSupervisor.on_command`). While inactive it
    commands nothing: :attr:`active` is False, and the node hands it no state or reference.
    """

    def __init__(self, make: Callable[[], ControllerSupervisor]) -> None:
        """Inactive, with a supervisor from ``make`` (so that its diagnostics read before activation)."""
        self.make = make
        self.sup = make()
        self.active = False
        self.activations = 0

    def activate(self) -> ControllerSupervisor:
        """A fresh supervisor, engaging on the next state: the one the node now calls.

        From the second activation on it counts as engaged before: its first engagement says ``rejoined``
        (or ``rejoining``), and the saturation count goes on from the previous one's.
        """
        previous = self.sup
        self.sup = self.make()
        if self.activations:
            self.sup.pid = PidState(np.zeros(self.sup.n), previous.saturations)
        self.activations += 1
        self.active = True
        return self.sup

    def deactivate(self) -> Outcome:
        """Stop commanding; the last command asks for the brakes (nothing to send if never active)."""
        if not self.active:
            return Outcome()
        self.active = False
        sup = self.sup
        tick = max(sup.newest_state, 0)
        n = sup.n
        brake = Command(tick, np.zeros(n), np.zeros(n, dtype=bool), sup.saturations, brake=True)
        why = Report(Event.CONTROLLER_INACTIVE, Level.WARN, f'inactive at tick {tick}: the last command asks '
                     'for the brakes; activate rejoins from where the drums are', tick)
        return Outcome([brake], [why])
