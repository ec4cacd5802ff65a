"""The stack's vocabulary: how the plant steps time, severities, events and the reports that carry them.

Each :class:`Event` value is the ``code`` of a ``cdpr_msgs/Status``; each :class:`Report` is one such
status as a supervisor (or a node) says it.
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


class Event(StrEnum):
    """Every ``Status.code`` of the stack, each defined once: what the supervisors and the nodes report."""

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
    # controller
    INPUT_REJECTED = 'input_rejected'
    STATES_SKIPPED = 'states_skipped'
    STATE_STALE = 'state_stale'
    REFERENCE_STALE = 'reference_stale'
    STATE_GAP = 'state_gap'
    MULTIPLE_STATE_PUBLISHERS = 'multiple_state_publishers'
    JOINT_UNKNOWN = 'joint_unknown'         # ros2_control interface: joint_states names a joint not ours
    JOINT_MISSING = 'joint_missing'         # ... lacks one of ours, or repeats one
    STATE_TOO_OLD = 'state_too_old'         # ... stamped more than max_state_age off this node's clock
    EFFORT_UNAVAILABLE = 'effort_unavailable'   # ... carries no (finite) efforts: the commands stand in
    VELOCITY_ESTIMATED = 'velocity_estimated'   # ... carries no (finite) velocities: from the positions
    BRAKE_LINE_ENGAGED = 'brake_line_engaged'   # ros2_control: 1.0 sent (controller) or taken (plant)
    BRAKE_LINE_RELEASED = 'brake_line_released'
    TRACKING_ERROR = 'tracking_error'
    REJOINING = 'rejoining'
    REJOINED = 'rejoined'
    # node life cycle and inputs (reported by the nodes themselves)
    READY = 'ready'
    REALTIME_UNAVAILABLE = 'realtime_unavailable'
    TRANSPORT_FALLBACK = 'transport_fallback'   # the fast data path cannot run here: stock rclpy instead
    LOCKSTEP_BEST_EFFORT_READER = 'lockstep_best_effort_reader'
    RUN_COMPLETE = 'run_complete'
    TRAJECTORY_ACCEPTED = 'trajectory_accepted'
    TRAJECTORY_REJECTED = 'trajectory_rejected'
    TRAJECTORY_FINISHED = 'trajectory_finished'
    SAMPLE_REJECTED = 'sample_rejected'
    MODEL_REJECTED = 'model_rejected'
    GOAL_ACCEPTED = 'goal_accepted'
    GOAL_REJECTED = 'goal_rejected'
    GOAL_PREEMPTED = 'goal_preempted'
    GOAL_REACHED = 'goal_reached'
    GOAL_DEFERRED = 'goal_deferred'         # its references were not ready in time: a later switch
    RECORDING = 'recording'


@dataclass(frozen=True)
class Report:
    """One event, as the node publishes it on ``status``."""

    event: Event
    level: Level
    message: str
    tick: int = 0
    values: tuple[tuple[str, float], ...] = ()   # figures for programs (key naming its unit, value)

    def figures(self) -> dict[str, float]:
        """The report's figures by key."""
        return dict(self.values)
