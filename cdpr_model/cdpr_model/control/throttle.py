"""Repeated faults throttled: at most one report of a kind a period, with the count it stands for."""

from __future__ import annotations

import re
from collections.abc import Collection
from dataclasses import dataclass, replace

from cdpr_model.control.events import Code, Level, Report

THROTTLE_PERIOD = 1.0      # s between two reports of one kind of fault
_NUMBER = re.compile(r'[-+]?\d+(?:\.\d*)?(?:[eE][-+]?\d+)?')


def kind_of(report: Report) -> tuple[Code, str]:
    """A report's kind: its event and its text with the numbers taken out (ticks, values, stamps)."""
    return report.event, _NUMBER.sub('#', report.message)


@dataclass
class _Held:
    """The reports of one kind kept back since the last one that went out."""

    newest: Report
    count: int
    level: Level


class ReportThrottle:
    """Lets a fault (``warn`` and ``error``) of one kind (:func:`kind_of`) through at most once a ``period``.

    The first of a kind goes out at once. Those that follow within the period are counted, and the
    newest is kept: :meth:`flush` sends it once the period is over, its message followed by how many
    reports it stands for, at the highest level among them. Nothing is lost but repetition. ``ok``
    reports (state changes) and ``answers`` always go out at once.
    """

    def __init__(self, period: float = THROTTLE_PERIOD, answers: Collection[Code] = ()) -> None:
        """Start with nothing reported.

        Args:
            period: the shortest time between two reports of one kind, s (0: no throttling).
            answers: codes that each answer one request (a service call, a goal message) and name what
                was wrong with it: never held.
        """
        self.period = period
        self.answers = frozenset(answers)
        self._sent: dict[tuple[Code, str], float] = {}     # when the last report of each kind went out
        self._held: dict[tuple[Code, str], _Held] = {}
        self.suppressed = 0                     # reports kept back so far and not yet counted out

    def offer(self, report: Report, now: float) -> list[Report]:
        """What goes out now for ``report`` at time ``now`` (s): itself, or nothing (kept back)."""
        if report.level < Level.WARN or report.event in self.answers or self.period <= 0.0:
            return [report]
        kind = kind_of(report)
        sent = self._sent.get(kind)
        if sent is None or now - sent >= self.period:
            self._sent[kind] = now
            held = self._held.pop(kind, None)
            if held is None or sent is None:
                return [report]
            self.suppressed -= held.count
            return [_counted(report, held.count + 1, max(held.level, report.level), now - sent)]
        held = self._held.get(kind)
        if held is None:
            self._held[kind] = _Held(report, 1, report.level)
        else:
            held.newest, held.count, held.level = report, held.count + 1, max(held.level, report.level)
        self.suppressed += 1
        return []

    def flush(self, now: float) -> list[Report]:
        """The kept-back reports whose period is over at ``now`` (s): call it a few times a period."""
        out = []
        for kind in [k for k in self._held if now - self._sent[k] >= self.period]:
            held = self._held.pop(kind)
            self.suppressed -= held.count
            out.append(_counted(held.newest, held.count, held.level, now - self._sent[kind]))
            self._sent[kind] = now
        return out


def _counted(report: Report, count: int, level: Level, span: float) -> Report:
    """The newest report of a kind, standing for ``count`` over ``span`` s (text; ``reports``, ``over_s``)."""
    if count == 1:
        return replace(report, level=level)
    return replace(report, level=level, message=f'{report.message} [{count} such reports in {span:.1f} s]',
                   values=(*report.values, ('reports', float(count)), ('over_s', span)))
