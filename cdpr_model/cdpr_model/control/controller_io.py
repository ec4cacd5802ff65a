"""What the controller supervisor is set with and gives: its settings, commands and outcomes."""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any, NamedTuple

import numpy as np

from cdpr_model.control.events import Mode, Report


class SafeBehaviour(StrEnum):
    """The controller's torque while it cannot track."""

    HOLD = 'hold'               # the torque balancing the last static tensions, -chi tau_rg
    ZERO = 'zero'               # no torque


@dataclass(frozen=True)
class ControllerSettings:
    """The controller supervisor's parameters (the ``pid_controller`` node's)."""

    mode: Mode
    watchdog: bool = True               # free-run only: in lockstep time belongs to the plant
    state_timeout: float = 0.25         # s
    reference_timeout: float = 0.5      # s
    max_error: float = 2.0              # rad
    rejoin_speed: float = 1.0           # rad/s
    rejoin_tolerance: float = 1e-3      # rad
    rejoin_deceleration: float = 5.0    # rad/s^2
    safe_behaviour: SafeBehaviour = SafeBehaviour.HOLD
    report_period: float = 1.0          # s of ticks: states_skipped at most this often, counts summed
    state_period: float = 0.02          # s of ticks: a controller_state sample (TrackingMonitor) per window


class Command(NamedTuple):
    """A torque command for the plant (a tuple: one is built a tick)."""

    tick: int                   # the state's tick it answers (a safe stop: the last answered one)
    torque: np.ndarray          # N m
    saturated: np.ndarray       # bool per winch
    saturation_count: int
    safe_stop: bool = False
    stamp: Any = None           # the answered state's stamp (None: a safe stop, stamped when sent)
    brake: bool = False         # the last command before the controller goes inactive: brakes, please


@dataclass
class Outcome:
    """Commands to publish and events to report."""

    commands: list[Command] = field(default_factory=list)
    reports: list[Report] = field(default_factory=list)
