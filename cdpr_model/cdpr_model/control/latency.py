"""Latency statistics in fixed memory: a log-spaced histogram with quantiles, for any uptime."""

from __future__ import annotations

import math

__all__ = ['LatencyHistogram', 'StateLatency']


class LatencyHistogram:
    """Counts of durations in log-spaced bins from ``low`` to ``high`` s (out-of-range ones in the end bins).

    A quantile is the geometric middle of its bin: within a factor 10^(1 / (2 per_decade)) of the true
    value (6 % at the default 20 bins a decade). Memory is the bins alone.
    """

    def __init__(self, low: float = 1e-6, high: float = 10.0, per_decade: int = 20) -> None:
        """Empty."""
        if not (0.0 < low < high and per_decade >= 1):
            raise ValueError(f'need 0 < low < high and per_decade >= 1, got {low}, {high}, {per_decade}')
        self.low = low
        self.per_decade = per_decade
        self.bins = [0] * (math.ceil(math.log10(high / low) * per_decade) + 1)
        self.count = 0
        self.max = 0.0

    def add(self, seconds: float) -> None:
        """One duration, s (NaN and negative ones are not counted)."""
        if not seconds >= 0.0:
            return
        i = 0 if seconds <= self.low else int(math.log10(seconds / self.low) * self.per_decade)
        self.bins[min(i, len(self.bins) - 1)] += 1
        self.count += 1
        self.max = max(self.max, seconds)

    def quantile(self, q: float) -> float:
        """The q-quantile (0 <= q <= 1), s; NaN while empty."""
        if self.count == 0:
            return float('nan')
        rank = q * (self.count - 1)
        seen = 0
        for i, c in enumerate(self.bins):
            seen += c
            if seen > rank:
                return float(min(self.low * 10.0 ** ((i + 0.5) / self.per_decade), self.max))
        return self.max


class StateLatency:
    """State-to-command latency: when each state went out, until its command comes (or ``kept`` ticks pass).

    Memory is the ``kept`` newest send times and the histogram, whatever the uptime.
    """

    def __init__(self, kept: int = 1000) -> None:
        """Nothing sent yet; a state waits ``kept`` ticks for its command, then counts for nothing."""
        self.kept = kept
        self.histogram = LatencyHistogram()
        self._sent: dict[int, float] = {}

    def __len__(self) -> int:
        """States waiting for their command (at most ``kept``)."""
        return len(self._sent)

    def sent(self, tick: int, now: float) -> None:
        """The state of ``tick`` went out at ``now`` (s)."""
        self._sent[tick] = now
        self._sent.pop(tick - self.kept, None)            # its command never came: no latency

    def answered(self, tick: int, now: float, count: bool = True) -> None:
        """The command of ``tick`` came at ``now`` (s): counted (if ``count``) if its state still waits."""
        sent = self._sent.pop(tick, None)
        if sent is not None and count:
            self.histogram.add(now - sent)
