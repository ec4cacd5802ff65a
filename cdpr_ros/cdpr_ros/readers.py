"""Whether a publisher has readers, asked of the middleware at most every ``READERS_PERIOD`` of wall time."""

from __future__ import annotations

import math

from rclpy.publisher import Publisher

# s. rclpy's get_subscription_count costs about 1 us and the 1 kHz nodes ask it of several publishers a
# tick (to build ground truth and its chunks only for someone); a reader matched since the last look is
# seen within this time, shorter than discovery's own matching.
READERS_PERIOD = 0.01


class Readers:
    """A publisher's "has it a matched subscription?", looked up at most every ``period`` s.

    Args:
        pub: the publisher.
        period: how long an answer is reused, s (wall time, monotonic).
    """

    def __init__(self, pub: Publisher, period: float = READERS_PERIOD) -> None:
        if not period >= 0.0:
            raise ValueError(f'period must be >= 0 s, got {period}')
        self.pub = pub
        self.period = period
        self._next = -math.inf
        self._any = False

    def any(self, now: float) -> bool:
        """True if ``pub`` had a matched subscription at the last look (a new look if ``period`` passed).

        Args:
            now: monotonic wall time, s.
        """
        if now >= self._next:
            self._next = now + self.period
            self._any = self.pub.get_subscription_count() > 0
        return self._any
