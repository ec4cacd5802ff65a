"""The stack's vocabulary: how the plant steps time, severities, status codes and the reports that carry them.

Each :class:`Code` value is the ``code`` of a ``cdpr_msgs/Status``; each :class:`Report` is one such
status as a supervisor (or a node) says it. The supervisors' codes are :class:`Event`; every other
emitter defines its own subclass of :class:`Code` beside the code that emits it.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum, StrEnum


class Mode(StrEnum):
    """How the plant steps time."""

    LOCKSTEP = 'lockstep'       # one tick per command: deterministic whatever the load
    FREE_RUN = 'free_run'       # one tick per dt_a of the wall clock: late commands are not waited for


class Level(IntEnum):
    """Severity, the values of ``cdpr_msgs/Status`` levels."""

    OK = 0
    WARN = 1
    ERROR = 2


class Code(StrEnum):
    """A ``Status.code``: the base of each emitter's codes (no two share a value)."""


class Event(Code):
    """The supervisors' codes: what the plant and the controller supervisors report."""

    # plant
    COMMAND_REJECTED = 'command_rejected'
    COMMAND_TOO_OLD = 'command_too_old'
    COMMAND_TIMEOUT = 'command_timeout'
    BRAKES_RELEASED = 'brakes_released'
    SAFE_STOP = 'safe_stop'
    RESUMED = 'resumed'
    WAITING_FOR_COMMAND = 'waiting_for_command'
    ESTOP = 'estop'
    ESTOP_RESET = 'estop_reset'
    CABLE_SLACK = 'cable_slack'
    CABLES_TAUT = 'cables_taut'
    COMMAND_SATURATED = 'command_saturated'
    COMMAND_UNSATURATED = 'command_unsaturated'
    TENSION_LIMIT = 'tension_limit'
    TENSIONS_WITHIN_LIMIT = 'tensions_within_limit'
    DRUM_END_STOP = 'drum_end_stop'
    DRUMS_OFF_END_STOPS = 'drums_off_end_stops'
    FLOOR_CONTACT = 'floor_contact'
    OFF_THE_FLOOR = 'off_the_floor'
    MULTIPLE_COMMAND_PUBLISHERS = 'multiple_command_publishers'
    BRAKES_ASKED = 'brakes_asked'               # the controller's last command before it goes inactive
    PLANT_INACTIVE = 'plant_inactive'           # the plant's lifecycle: braked until activate
    # controller
    INPUT_REJECTED = 'input_rejected'
    STATES_SKIPPED = 'states_skipped'
    STATE_STALE = 'state_stale'
    REFERENCE_STALE = 'reference_stale'
    STATE_GAP = 'state_gap'
    MULTIPLE_STATE_PUBLISHERS = 'multiple_state_publishers'
    BRAKE_LINE_ENGAGED = 'brake_line_engaged'   # ros2_control: 1.0 sent (controller) or taken (plant)
    BRAKE_LINE_RELEASED = 'brake_line_released'
    TRACKING_ERROR = 'tracking_error'
    REJOINING = 'rejoining'
    REJOINED = 'rejoined'
    GAINS_CHANGED = 'gains_changed'             # run-time gains, taken at a tick (bumpless)
    SETTING_CHANGED = 'setting_changed'         # another run-time setting (max_error), taken at a tick
    CONTROLLER_INACTIVE = 'controller_inactive'   # lifecycle: its last command asks for the brakes


@dataclass(frozen=True)
class Report:
    """One event, as the node publishes it on ``status``."""

    event: Code
    level: Level
    message: str
    tick: int = 0
    values: tuple[tuple[str, float], ...] = ()   # figures for programs (key naming its unit, value)

    def figures(self) -> dict[str, float]:
        """The report's figures by key."""
        return dict(self.values)
