"""Status reporting: every event goes to ``status``, to the node's log and into its ``/diagnostics``.

Repeated faults are throttled first (:class:`cdpr_model.control.throttle.ReportThrottle`), for the topic
and the log alike: one of a kind a second, with the count it stands for.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Collection, Iterable, Mapping

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from cdpr_model.control.events import Code, Level, Report
from cdpr_model.control.health import Health
from cdpr_model.control.throttle import THROTTLE_PERIOD, ReportThrottle
from cdpr_msgs.msg import Status
from cdpr_ros.qos import DIAGNOSTICS, STATUS


class NodeEvent(Code):
    """What the nodes report themselves: their life cycle, and the feed-forward's trajectories."""

    READY = 'ready'
    REALTIME_UNAVAILABLE = 'realtime_unavailable'
    TRANSPORT_FALLBACK = 'transport_fallback'   # the fast data path cannot run here: stock rclpy instead
    LOCKSTEP_BEST_EFFORT_READER = 'lockstep_best_effort_reader'
    TRAJECTORY_ACCEPTED = 'trajectory_accepted'
    TRAJECTORY_REJECTED = 'trajectory_rejected'
    TRAJECTORY_FINISHED = 'trajectory_finished'
    SAMPLE_REJECTED = 'sample_rejected'
    MODEL_REJECTED = 'model_rejected'
    RECORDING = 'recording'
    PARAMETER_SET = 'parameter_set'     # a run-time parameter taken (the controller's: gains_changed, ...)
    CONFIGURE_FAILED = 'configure_failed'   # lifecycle: a bad robot or parameter (it stays unconfigured)
    ACTIVATED = 'activated'             # lifecycle: the node's work starts
    DEACTIVATED = 'deactivated'         # lifecycle: it stops (inactive, finalized, or after an error)


# Each answers one request (a service call, a goal message) and names what was wrong with it: never held.
ANSWERS = frozenset({NodeEvent.TRAJECTORY_REJECTED, NodeEvent.MODEL_REJECTED})
DIAGNOSTICS_PERIOD = 1.0       # s of wall time between /diagnostics messages (diagnostic_updater's rate)


class StatusReporter:
    """Publishes :class:`cdpr_msgs.msg.Status`, logs the same text, and the node's health at 1 Hz.

    The health (:class:`cdpr_model.control.health.Health`) goes to ``/diagnostics`` as one
    ``diagnostic_msgs/DiagnosticStatus`` named after the node, ``hardware_id`` the robot's name, with
    ``values()`` and the count of each event reported as key values. Its timer runs on wall time, also
    under sim time: a stopped simulation is exactly when a monitor wants to know why.
    """

    def __init__(
        self,
        node: Node,
        hardware_id: str = '',
        values: Callable[[], Mapping[str, object]] | None = None,
        answers: Collection[Code] = ANSWERS,
    ) -> None:
        """Publish on ``status`` and ``/diagnostics``; ``answers`` go out unthrottled (ReportThrottle)."""
        self._node = node
        self._pub = node.create_publisher(Status, 'status', STATUS)
        self.health = Health()
        self._hardware_id = hardware_id
        self._values = values
        self._diag_pub = node.create_publisher(DiagnosticArray, '/diagnostics', DIAGNOSTICS)
        self.throttle = ReportThrottle(answers=answers)
        self.listeners: list[Callable[[Report], None]] = []    # hear every report, before the throttle
        wall = Clock(clock_type=ClockType.STEADY_TIME)
        node.create_timer(DIAGNOSTICS_PERIOD, self._diagnose, clock=wall)
        node.create_timer(THROTTLE_PERIOD / 4.0, self._flush, clock=wall)

    def identify(self, hardware_id: str, values: Callable[[], Mapping[str, object]] | None) -> None:
        """The robot's name and the node's key values, once known (a managed node's configure)."""
        self._hardware_id, self._values = hardware_id, values

    def report(self, level: int, code: Code, message: str, tick: int = 0, quiet: bool = False,
               values: Mapping[str, float] | None = None) -> None:
        """Publish and log one event, unless it repeats a fault (``quiet``: publish only, for progress).

        ``values`` are the event's figures for programs (``Status.keys`` and ``values``), each key ending
        in its unit; the message is for people.
        """
        now = time.monotonic()
        figures = tuple((k, float(v)) for k, v in (values or {}).items())
        self.submit(Report(code, Level(min(level, Level.ERROR)), message, int(tick), figures), quiet, now,
                    level)

    def submit(self, report: Report, quiet: bool = False, now: float | None = None,
               level: int | None = None) -> None:
        """Publish and log a supervisor's report (throttled like :meth:`report`)."""
        now = time.monotonic() if now is None else now
        for listen in self.listeners:                # in-process readers (the follow_path action)
            listen(report)
        self.health.note(report, now)
        for r in self.throttle.offer(report, now):
            self._send(r, max(int(r.level) if level is None else level, int(r.level)), quiet)

    def _flush(self) -> None:
        for r in self.throttle.flush(time.monotonic()):
            self._send(r, int(r.level), False)

    def _send(self, report: Report, level: int, quiet: bool) -> None:
        code, message = report.event, report.message
        msg = Status(
            node=self._node.get_fully_qualified_name(),
            level=level,
            code=code.value,
            message=message,
            tick=int(report.tick),
            keys=[k for k, _ in report.values],
            values=[v for _, v in report.values],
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
        """Report what a supervisor (:mod:`cdpr_model.control.plant_supervisor`, ...) said, event by event."""
        for r in reports:
            self.submit(r)

    def _diagnose(self) -> None:
        level, message = self.health.status(time.monotonic())
        values = {**(self._values() if self._values is not None else {}),
                  **{f'events {code}': n for code, n in sorted(self.health.counts.items())}}
        status = DiagnosticStatus(
            level=bytes([int(level)]),
            name=self._node.get_fully_qualified_name(),
            message=message,
            hardware_id=self._hardware_id,
            values=[KeyValue(key=k, value=_text(v)) for k, v in values.items()],
        )
        msg = DiagnosticArray(status=[status])
        msg.header.stamp = self._node.get_clock().now().to_msg()
        self._diag_pub.publish(msg)


def figures(status: Status) -> dict[str, float]:
    """A received status's figures by key (``Status.keys`` and ``values``)."""
    return dict(zip(status.keys, status.values, strict=True))


def _text(value: object) -> str:
    if isinstance(value, float):
        return f'{value:.6g}'
    return str(value)
