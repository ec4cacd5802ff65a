"""When a goal takes over: a switch sample far enough ahead that its references are ready in time.

Not in the paper. A goal's references are computed off the executor while the controller goes on
consuming the motion in force; the feed-forward sends nothing at or past the switch meanwhile, so the
controller never holds samples that a goal changes. :class:`SwitchPlanner` picks the switch from the
controller's measured progress (samples per second of wall time) and the measured cost of recent goals,
and says when a goal is late: the controller is within ``guard`` samples of the switch without its new
references. A late goal is deferred to a later switch (``goal_deferred``), at most ``max_deferrals`` times,
then refused. No clock is read here: every call takes ``now``.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

__all__ = ['SwitchPlanner', 'SwitchSettings']


@dataclass(frozen=True)
class SwitchSettings:
    """How far ahead a goal switches."""

    first_cost: float = 0.3         # s: compute time assumed before any goal has been measured
    safety: float = 2.0             # the lead covers this many times the slowest recent goal
    min_lead: float = 0.1           # s of the controller's progress, at least
    guard: int = 100                # samples: closer than this to the switch without references is late
    max_deferrals: int = 3          # then the goal is refused
    history: int = 20               # goals whose compute time is remembered

    def __post_init__(self) -> None:
        if not (self.first_cost > 0.0 and self.safety >= 1.0 and self.min_lead >= 0.0 and self.guard >= 0
                and self.max_deferrals >= 0 and self.history >= 1):
            raise ValueError(f'invalid switch settings {self}')


class SwitchPlanner:
    """Progress rate and goal cost, measured; switch samples and lateness, decided."""

    def __init__(self, settings: SwitchSettings | None = None) -> None:
        """Nothing measured yet."""
        self.s = settings or SwitchSettings()
        self.costs: deque[float] = deque(maxlen=self.s.history)   # s, compute time of recent goals
        self._seen: deque[tuple[float, int]] = deque(maxlen=64)    # (now, present sample) of recent requests
        self.present = -1

    def observe(self, present: int, now: float) -> None:
        """The controller's present sample at wall time ``now`` (s), from its reference requests."""
        self.present = max(self.present, int(present))
        if not self._seen or now > self._seen[-1][0]:
            self._seen.append((now, self.present))

    def rate(self) -> float:
        """Samples per second of wall time over the recent requests (0 before two, or standing still)."""
        if len(self._seen) < 2:
            return 0.0
        (t0, k0), (t1, k1) = self._seen[0], self._seen[-1]
        return max(0.0, (k1 - k0) / (t1 - t0))

    def cost(self) -> float:
        """s: the compute time a goal is planned for (the slowest recent one, or ``first_cost``)."""
        return max(self.costs) if self.costs else self.s.first_cost

    def measured(self, seconds: float) -> None:
        """A goal's compute took ``seconds``."""
        if math.isfinite(seconds) and seconds >= 0.0:
            self.costs.append(float(seconds))

    def switch(self, until: int, now: float, rate: float | None = None) -> int:
        """The switch sample for a goal computed from ``now`` on: past ``until`` (the first sample not sent).

        The lead is what the controller consumes in ``safety`` times the planned cost (at least
        ``min_lead`` s of it), plus the guard.
        """
        r = self.rate() if rate is None else rate
        lead = math.ceil(r * max(self.s.safety * self.cost(), self.s.min_lead))
        return max(int(until), self.present + 1) + lead + self.s.guard

    def late(self, switch: int) -> bool:
        """Whether the controller is too close to ``switch`` for a goal still being computed."""
        return self.present >= switch - self.s.guard

    def defer(self, deferrals: int, elapsed: float, until: int, now: float) -> int | None:
        """A late goal's new switch sample, or None when it has been deferred ``max_deferrals`` times already.

        Args:
            deferrals: how often it was deferred before.
            elapsed: s it has been computed so far (at least its cost: the new lead covers it).
            until: the first sample not sent.
            now: wall time, s.
        """
        if deferrals >= self.s.max_deferrals:
            return None
        self.measured(elapsed)
        return self.switch(until, now)
