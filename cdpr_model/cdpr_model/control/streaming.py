"""Flow control of the feed-forward reference stream: the controller asks, the feed-forward answers.

Not in the paper, whose feed-forward unit hands the feedback loop each sample in time (Sec. 3.1.3). Over
topics the references must arrive ahead of the ticks that use them, whatever the loop's speed. The
controller, which consumes them, sends a :class:`ReferenceRequest` (its present tick and the first one
it lacks) every :data:`REQUEST_EVERY` ticks of progress and every :data:`REQUEST_PERIOD` s of wall time;
the feed-forward answers through a :class:`ReferenceStream`. No clock is involved: the stream follows the
controller in lockstep, free-run, on a plant's ``/clock`` or on hardware with no clock at all; a lost
request, a lost reference or a restarted node is repaired by the next request. :class:`ReferenceStream`
keeps the feed-forward from sending again what is still on its way (sent less than
:data:`RESEND_AFTER` ago): every reference then travels once unless it was lost. The ticks it sends
travel in messages of up to :data:`MAX_SAMPLES` consecutive samples (:func:`sample_chunks`): one
message a tick cost the feed-forward about 0.3 ms of CPU each, a third of a core at 1 kHz.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass

import numpy as np

__all__ = [
    'LOOKAHEAD',
    'MAX_SAMPLES',
    'REQUEST_EVERY',
    'REQUEST_PERIOD',
    'RESEND_AFTER',
    'ReferenceRequest',
    'ReferenceStream',
    'RequestPacer',
    'sample_chunks',
]

LOOKAHEAD = 200             # feed-forward samples the controller is sent ahead of its present tick
REQUEST_EVERY = 20          # feedback ticks of progress between two requests
REQUEST_PERIOD = 0.1        # s of wall time between two requests while there is no progress
RESEND_AFTER = 0.2          # s: a reference the controller still lacks this long after it was sent is lost
MAX_SAMPLES = 100           # feed-forward samples per message at most (25 KB for 4 cables)


@dataclass(frozen=True)
class ReferenceRequest:
    """What the controller holds: references from ``present`` up to (excluding) ``needed``."""

    present: int            # feed-forward tick of the controller's present state
    needed: int             # first feed-forward tick at or after ``present`` it has no reference for


class ReferenceStream:
    """The feed-forward's side: what to send for each request, without sending twice what is in flight."""

    def __init__(self, lookahead: int = LOOKAHEAD, resend_after: float = RESEND_AFTER) -> None:
        """Nothing sent yet.

        Args:
            lookahead: samples the controller should hold ahead of its present tick.
            resend_after: s after which a reference the controller still lacks counts as lost.
        """
        self.lookahead = lookahead
        self.resend_after = resend_after
        self.sent: dict[int, float] = {}      # first tick of each batch sent -> when; batches are contiguous
        self.until = 0                        # one past the newest tick sent
        self.replaced = False                 # the controller holds references of an earlier trajectory

    def restart(self) -> None:
        """A new trajectory: what the controller holds is obsolete; the next request gets all again."""
        self.replaced = self.replaced or self.until > 0        # anything sent before is obsolete
        self.sent.clear()
        self.until = 0

    def on_request(self, request: ReferenceRequest, now: float, limit: int | None = None) -> range:
        """The ticks to send now (oldest first) for ``request`` at wall time ``now`` (s).

        What the controller lacks from its present tick up to ``lookahead`` ahead (and before ``limit``,
        a goal's switch while its references are computed), but for what was sent less than
        ``resend_after`` ago (on its way); after :meth:`restart`, everything from its present tick.
        """
        first = request.present if self.replaced else max(request.present, request.needed)
        self.replaced = False
        if first < self.until:
            starts = [t for t in self.sent if t <= first]
            batch_time = self.sent[max(starts)] if starts else -float('inf')
            if now - batch_time < self.resend_after:
                first = self.until                  # on its way: not again
        for t in [t for t in self.sent if t < request.present - self.lookahead]:
            del self.sent[t]                        # long past: forget
        stop = request.present + self.lookahead
        out = range(first, stop if limit is None else min(stop, limit))
        if len(out):
            for t in [t for t in self.sent if first < t < out.stop]:
                del self.sent[t]                    # sent again as one batch
            self.sent[first] = now
            self.until = out.stop
        return out


class RequestPacer:
    """When the controller asks: on progress of :data:`REQUEST_EVERY` ticks, or after a quiet period."""

    def __init__(self, every: int = REQUEST_EVERY, period: float = REQUEST_PERIOD) -> None:
        """Nothing asked yet: the first call asks.

        Args:
            every: feedback ticks of progress between two requests.
            period: s of wall time after which the same request is sent again.
        """
        self.every = every
        self.period = period
        self.tick: int | None = None        # feedback tick of the last request
        self.at = -float('inf')             # wall time of the last request

    def due(self, tick: int, now: float) -> bool:
        """Whether to ask now, at feedback tick ``tick`` and wall time ``now`` (s); if so, noted as asked."""
        if self.tick is not None and abs(tick - self.tick) < self.every and now - self.at < self.period:
            return False
        self.tick, self.at = tick, now
        return True


def sample_chunks(
    values: Mapping[str, np.ndarray], ticks: range, size: int = MAX_SAMPLES
) -> Iterator[tuple[int, dict[str, np.ndarray]]]:
    """``ticks`` in runs of at most ``size``: (first tick, flat arrays), sample by sample.

    Args:
        values: (K, n) arrays, one row per tick; past the last row the last is held.
        ticks: the ticks to send, oldest first.
        size: samples per run at most.

    Yields:
        (t, arrays): each array's rows ``min(t + j, K - 1)`` for the run's j, flattened (j n + i).
    """
    if size < 1:
        raise ValueError(f'samples per message must be at least 1, got {size}')
    last = min(v.shape[0] for v in values.values()) - 1
    for start in range(ticks.start, ticks.stop, size):
        rows = np.minimum(np.arange(start, min(start + size, ticks.stop)), last)
        yield start, {name: v[rows].ravel() for name, v in values.items()}
