"""Flow control of the feed-forward reference stream: the controller asks, the feed-forward answers.

Not in the paper, whose feed-forward unit hands the feedback loop each sample in time (Sec. 3.1.3). Over
topics the references must arrive ahead of the ticks that use them, whatever the loop's speed. The
controller, which consumes them, sends a :class:`ReferenceRequest` (its present tick and the first one
it lacks) every :data:`REQUEST_EVERY` ticks of progress and every :data:`REQUEST_PERIOD` s of wall time;
the feed-forward answers with :func:`samples_to_send`. No clock is involved: the stream follows the
controller in lockstep, free-run, on a plant's ``/clock`` or on hardware with no clock at all; a lost
request, a lost reference or a restarted node is repaired by the next request.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = [
    'LOOKAHEAD',
    'REQUEST_EVERY',
    'REQUEST_PERIOD',
    'ReferenceRequest',
    'RequestPacer',
    'samples_to_send',
]

LOOKAHEAD = 200             # feed-forward samples the controller is sent ahead of its present tick
REQUEST_EVERY = 20          # feedback ticks of progress between two requests
REQUEST_PERIOD = 0.1        # s of wall time between two requests while there is no progress


@dataclass(frozen=True)
class ReferenceRequest:
    """What the controller holds: references from ``present`` up to (excluding) ``needed``."""

    present: int            # feed-forward tick of the controller's present state
    needed: int             # first feed-forward tick at or after ``present`` it has no reference for


def samples_to_send(request: ReferenceRequest, lookahead: int, resend: bool = False) -> range:
    """The feed-forward ticks to send for ``request``: what it lacks, up to ``lookahead`` ahead.

    Args:
        request: the controller's request.
        lookahead: samples the controller should hold ahead of its present tick.
        resend: the references it holds are obsolete (a new trajectory): send all from its present on.

    Returns:
        The ticks, oldest first (empty when it holds enough). References in flight when the
        controller asked are sent again; they are the same samples, stored twice.
    """
    first = request.present if resend else max(request.present, request.needed)
    return range(first, request.present + lookahead)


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
