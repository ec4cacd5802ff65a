"""The controller's state machine: what it commands (:class:`Phase`) and every transition, in one table."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from enum import StrEnum


class Phase(StrEnum):
    """What the controller commands for the next actuator state."""

    IDLE = 'idle'             # no state engaged yet: the first free state engages
    TRACKING = 'tracking'     # the PID law of Eq. (6)-(8) on the feed-forward reference
    REJOINING = 'rejoining'   # the PID law on a ramp from where the drums are to the reference
    SAFE = 'safe'             # the safe torque: a watchdog (no state, no reference) or a tracking error
    BRAKED = 'braked'         # the brakes hold the drums: the torque they apply, so that release is bumpless


class Stimulus(StrEnum):
    """What moves the controller from one phase to another."""

    WATCHDOG = 'watchdog'                  # free-run: no state for state_timeout, or no reference in time
    BRAKED = 'braked'                      # a state with the drums braked, or this controller's e-stop
    ENGAGE_ON = 'engage_on'                # engaging within rejoin_tolerance of the reference: no ramp
    ENGAGE_AWAY = 'engage_away'            # engaging further away: a rejoin ramp
    RAMP_DONE = 'ramp_done'                # the rejoin ramp has reached the reference
    ERROR_OVER = 'error_over'              # a joint error above max_error
    ERROR_UNDER = 'error_under'            # the error is back under max_error
    ERROR_UNDER_RAMPING = 'error_under_ramping'   # ... while the rejoin ramp still runs


P, S = Phase, Stimulus

# Engaging (a free state after IDLE, BRAKED, a watchdog's SAFE, or after a state gap in TRACKING or
# REJOINING) starts from where the drums are; each disengagement ends in one `rejoined`. The outage that
# made a watchdog's SAFE lasts through BRAKED until the PID law runs again, when `resumed` is said.
TRANSITIONS: Mapping[tuple[Phase, Stimulus], Phase] = {
    (P.TRACKING, S.WATCHDOG): P.SAFE,
    (P.REJOINING, S.WATCHDOG): P.SAFE,
    (P.SAFE, S.WATCHDOG): P.SAFE,               # a watchdog's cause may change (state -> reference)
    (P.BRAKED, S.WATCHDOG): P.SAFE,
    (P.IDLE, S.BRAKED): P.BRAKED,
    (P.TRACKING, S.BRAKED): P.BRAKED,
    (P.REJOINING, S.BRAKED): P.BRAKED,
    (P.SAFE, S.BRAKED): P.BRAKED,
    (P.BRAKED, S.BRAKED): P.BRAKED,
    (P.IDLE, S.ENGAGE_ON): P.TRACKING,
    (P.IDLE, S.ENGAGE_AWAY): P.REJOINING,
    (P.TRACKING, S.ENGAGE_ON): P.TRACKING,      # a state gap: this process was held up
    (P.TRACKING, S.ENGAGE_AWAY): P.REJOINING,
    (P.REJOINING, S.ENGAGE_ON): P.TRACKING,
    (P.REJOINING, S.ENGAGE_AWAY): P.REJOINING,
    (P.SAFE, S.ENGAGE_ON): P.TRACKING,          # a watchdog's SAFE: fresh data again
    (P.SAFE, S.ENGAGE_AWAY): P.REJOINING,
    (P.BRAKED, S.ENGAGE_ON): P.TRACKING,
    (P.BRAKED, S.ENGAGE_AWAY): P.REJOINING,
    (P.REJOINING, S.RAMP_DONE): P.TRACKING,
    (P.SAFE, S.RAMP_DONE): P.SAFE,              # a tracking error during the ramp: still safe
    (P.TRACKING, S.ERROR_OVER): P.SAFE,
    (P.REJOINING, S.ERROR_OVER): P.SAFE,
    (P.SAFE, S.ERROR_OVER): P.SAFE,
    (P.SAFE, S.ERROR_UNDER): P.TRACKING,
    (P.SAFE, S.ERROR_UNDER_RAMPING): P.REJOINING,
}

# phases that engage afresh on the next free state (a watchdog's SAFE too: ControllerSupervisor.outage)
ENGAGING = frozenset({P.IDLE, P.BRAKED})

Observer = Callable[[Phase, Stimulus, Phase], None]


class PhaseMachine:
    """The controller's phase, moved only along :data:`TRANSITIONS`."""

    def __init__(self, observer: Observer | None = None) -> None:
        """Start IDLE; ``observer`` hears each transition (from, stimulus, to)."""
        self.phase = Phase.IDLE
        self.observer = observer

    def go(self, stimulus: Stimulus) -> Phase:
        """Take the transition of ``stimulus`` from the present phase; one not in the table is a bug."""
        start = self.phase
        try:
            self.phase = TRANSITIONS[start, stimulus]
        except KeyError:
            raise RuntimeError(f'controller: no transition from {start} on {stimulus}') from None
        if self.observer is not None:
            self.observer(start, stimulus, self.phase)
        return self.phase
