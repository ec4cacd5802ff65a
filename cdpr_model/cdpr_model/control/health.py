"""A node's health for ``/diagnostics``: its condition from the events it reported.

Some events start a condition that lasts until a matching event ends it (``command_timeout`` engages
the brakes until ``brakes_released``; a controller's outage lasts until its ``rejoined``). Any other
fault (a rejected input, a late command) counts for ``hold`` seconds. The level is the worst of what is
active, as ``diagnostic_msgs/DiagnosticStatus`` levels (OK 0, WARN 1, ERROR 2).
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field

from cdpr_model.control.events import Code, Event, Level, Report

# event that starts a condition -> the events that end it
CONDITIONS: dict[Event, frozenset[Event]] = {
    Event.COMMAND_TIMEOUT: frozenset({Event.BRAKES_RELEASED}),
    Event.ESTOP: frozenset({Event.ESTOP_RESET}),
    Event.SAFE_STOP: frozenset({Event.RESUMED}),
    Event.CABLE_SLACK: frozenset({Event.CABLES_TAUT}),
    Event.COMMAND_SATURATED: frozenset({Event.COMMAND_UNSATURATED}),
    Event.TENSION_LIMIT: frozenset({Event.TENSIONS_WITHIN_LIMIT}),
    Event.DRUM_END_STOP: frozenset({Event.DRUMS_OFF_END_STOPS}),
    Event.FLOOR_CONTACT: frozenset({Event.OFF_THE_FLOOR}),
    # the controller: every disengagement ends in one 'rejoined' (cdpr_model.control.controller_supervisor)
    Event.STATE_STALE: frozenset({Event.REJOINED}),
    Event.REFERENCE_STALE: frozenset({Event.REJOINED}),
    Event.STATE_GAP: frozenset({Event.REJOINED}),
    Event.TRACKING_ERROR: frozenset({Event.REJOINED}),
    Event.REJOINING: frozenset({Event.REJOINED}),
}
_ENDS: dict[Code, set[Event]] = {}
for _start, _ends in CONDITIONS.items():
    for _end in _ends:
        _ENDS.setdefault(_end, set()).add(_start)

HOLD = 5.0        # s a fault that starts no condition keeps the level up (five 1 Hz diagnostics)


@dataclass
class Health:
    """Folds a node's reports into one level and message.

    Args:
        hold: s a one-off fault (one that starts no condition) counts.
    """

    hold: float = HOLD
    active: dict[Code, Report] = field(default_factory=dict)      # conditions on now
    recent: list[tuple[float, Report]] = field(default_factory=list)  # one-off faults, newest last
    counts: Counter[str] = field(default_factory=Counter)          # every event reported, by code

    def note(self, report: Report, now: float) -> None:
        """Take one report made at ``now`` (s, any monotonic clock)."""
        self.counts[report.event.value] += 1
        for start in _ENDS.get(report.event, ()):
            self.active.pop(start, None)
        if report.event in CONDITIONS:
            self.active[report.event] = report
        elif report.level > Level.OK:
            self.recent.append((now, report))

    def status(self, now: float) -> tuple[Level, str]:
        """The level and the message of the worst fault that counts at ``now`` ('ok' if none)."""
        self.recent = [(t, r) for t, r in self.recent if now - t < self.hold]
        faults = [r for r in self.active.values() if r.level > Level.OK] + [r for _, r in self.recent]
        if not faults:
            return Level.OK, 'ok'
        worst = max(faults, key=lambda r: r.level)      # the first reported of the worst level
        others = len(faults) - 1
        more = f' (+{others} more)' if others else ''
        return Level(worst.level), f'{worst.event.value}: {worst.message}{more}'

