"""Queued actuator states the controller skips, counted and reported at most once per report period."""

from __future__ import annotations

from cdpr_model.control.events import Event, Level, Report


class SkippedStates:
    """The first skip after a quiet period is said at once, later ones summed once per report period.

    A loaded controller skips states every few ticks, and a report each time flooded ``status``.
    """

    def __init__(self, report_ticks: int) -> None:
        """``report_ticks``: the shortest interval between two reports, ticks."""
        self.report_ticks = report_ticks
        self.count = 0                      # states skipped since the last report
        self.first = 0                      # the first of them
        self.last = 0                       # the newest of them
        self.reported: int | None = None    # tick of the last report

    def skip(self, first: int, last: int, count: int) -> None:
        """``count`` states of ticks ``first`` .. ``last`` are skipped."""
        if self.count == 0:
            self.first = first
        self.count += count
        self.last = last

    def report(self, tick: int) -> Report | None:
        """At state ``tick``: the report that is due, if any."""
        if self.count == 0 or self.reported is not None and tick - self.reported < self.report_ticks:
            return None
        report = Report(
            Event.STATES_SKIPPED,
            Level.WARN,
            f'{self.count} queued actuator states (ticks {self.first}..{self.last}) '
            'skipped: commands from them would come too late',
            tick,
            (('states', float(self.count)), ('first_tick', float(self.first)),
             ('last_tick', float(self.last))),
        )
        self.count = 0
        self.reported = tick
        return report
