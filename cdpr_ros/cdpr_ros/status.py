"""Status reporting: every event goes to the ``status`` topic and to the node's log."""

from __future__ import annotations

from collections.abc import Iterable

from rclpy.node import Node

from cdpr_model.control.supervision import Event, Report
from cdpr_msgs.msg import Status
from cdpr_ros.qos import STATUS


class StatusReporter:
    """Publishes :class:`cdpr_msgs.msg.Status` and logs the same text."""

    def __init__(self, node: Node) -> None:
        self._node = node
        self._pub = node.create_publisher(Status, 'status', STATUS)

    def report(self, level: int, code: Event, message: str, tick: int = 0, quiet: bool = False) -> None:
        """Publish and log one event (``quiet``: publish only, for periodic progress reports)."""
        msg = Status(
            node=self._node.get_fully_qualified_name(),
            level=level,
            code=code.value,
            message=message,
            tick=int(tick),
        )
        msg.header.stamp = self._node.get_clock().now().to_msg()
        self._pub.publish(msg)
        if quiet:
            return
        log = self._node.get_logger()
        text = f'{code.value}: {message}'
        # rclpy ties a severity to each call site, so every level needs a call of its own.
        if level == Status.OK:
            log.info(text)
        elif level == Status.WARN:
            log.warning(text)
        elif level == Status.ERROR:
            log.error(text)
        else:
            log.fatal(text)

    def publish(self, reports: Iterable[Report]) -> None:
        """Report what a supervisor (:mod:`cdpr_model.control.supervision`) said, event by event."""
        for r in reports:
            self.report(int(r.level), r.event, r.message, r.tick)
