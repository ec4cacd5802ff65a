"""``ros2 run cdpr_bringup_scripts recorder``: records topics to a rosbag2-compatible MCAP bag.

Subscribes (serialized, no deserialization cost) to every topic of its namespace plus ``/clock``, or to
the ``topics`` listed, with a QoS compatible with each publisher's, and writes each message as received
with its receive time and its publisher's source time. Of every topic it records the 1 kHz ones of the
stack (``plant_state``, ``actuator_state``, ``torque_command``) only with ``per_tick``: their samples are in
``plant_state_chunk`` and ``torque_command_chunk``, and each reader of a 1 kHz topic costs the loop's
processes CPU at every tick. New topics are picked up every ``discovery_period``. Its ``recording``
status reports, as JSON, the messages per topic and, for topics of ticks, the newest tick up to which
every tick is in the bag (``through``, -1: not tick 0 yet). SIGINT and SIGTERM finish the bag
(summary, footer, metadata.yaml); see :mod:`cdpr_bringup_scripts.bag_io` for what a SIGKILL loses and
``cdpr-bag-repair``.
"""

from __future__ import annotations

import importlib
import json
import sys
import time
from collections.abc import Sequence
from typing import Any

from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from cdpr_bringup_scripts.bag_io import DEFAULT_CHUNK_SIZE, BagWriter, qos_dicts
from cdpr_bringup_scripts.progress import RecordingProgress
from cdpr_model.control.events import Event
from cdpr_msgs.msg import Status
from cdpr_ros.cdr import decode
from cdpr_ros.node_main import run_node
from cdpr_ros.params import Param, ParameterError, declare
from cdpr_ros.polling import PolledSubscriptions
from cdpr_ros.status import NodeEvent, StatusReporter
from cdpr_ros.ticks import CHUNKED_BY, TICKED, TickCoverage, message_ticks

PARAMS = [
    Param('output', '', 'bag directory to create (must not exist)'),
    Param('topics', [''], "topics to record ([''] = every topic of the namespace and /clock)"),
    Param('per_tick', False, "with topics [''], also the 1 kHz topics of types PlantState, ActuatorState, "
          'TorqueCommand, whose samples plant_state_chunk and torque_command_chunk hold too (each reader '
          'of them costs the loop CPU every tick)'),
    Param(
        'chunk_size',
        DEFAULT_CHUNK_SIZE,
        'MCAP chunk size: the most a SIGKILL can lose',
        'bytes',
        low=1024,
        high=2**30,
    ),
    Param('discovery_period', 0.5, 'how often new topics are looked for', 's', low=0.05, high=60.0),
    Param('run_info', '{}', 'JSON object of run settings stored in the bag custom data'),
    Param(
        'poll_period',
        0.05,
        'queued messages are taken in batches this often (one wake-up per message costs '
        'more CPU than the 1 kHz loop can spare)',
        's',
        low=0.001,
        high=1.0,
    ),
]


class Recorder(Node):
    """Records topics to a bag."""

    def __init__(self) -> None:
        super().__init__('recorder')
        self.p = declare(self, PARAMS)
        if not self.p['output']:
            raise ParameterError("parameter 'output' must name the bag directory to create")
        try:
            info = json.loads(self.p['run_info'])
            assert isinstance(info, dict)
        except (ValueError, AssertionError) as exc:
            raise ParameterError(f"parameter 'run_info' must be a JSON object: {exc}") from exc
        try:
            self.bag = BagWriter(
                self.p['output'], int(self.p['chunk_size']), {k: str(v) for k, v in info.items()}
            )
        except (FileExistsError, OSError) as exc:
            raise ParameterError(f"parameter 'output': {exc}") from exc
        self.wanted = [t for t in self.p['topics'] if t]
        self.subs: dict[str, object] = {}
        self.coverage: dict[str, tuple[str, Any, TickCoverage]] = {}     # topic -> type, class, ticks
        self.unreadable: set[str] = set()      # topics of ticks with a message whose ticks were unreadable
        self.received = 0
        self.status = StatusReporter(self, values=lambda: {
            'output': self.p['output'], 'topics': len(self.subs), 'messages': self.received})
        self.polled = PolledSubscriptions(self)
        self._discover()
        self.create_timer(self.p['discovery_period'], self._discover)
        self.create_timer(self.p['poll_period'], self.polled.poll)
        self.create_timer(0.25, self._progress)
        self.status.report(Status.OK, NodeEvent.READY, f'recording to {self.p["output"]}')

    def _discover(self) -> None:
        for topic, types in self.get_topic_names_and_types():
            if topic in self.subs or not records(topic, types[0], self.get_namespace(), self.wanted,
                                                 bool(self.p['per_tick'])):
                continue
            infos = self.get_publishers_info_by_topic(topic)
            if not infos:
                continue
            offered = [i.qos_profile for i in infos]
            reliable = all(q.reliability == ReliabilityPolicy.RELIABLE for q in offered)
            latched = all(q.durability == DurabilityPolicy.TRANSIENT_LOCAL for q in offered)
            qos = QoSProfile(
                history=HistoryPolicy.KEEP_LAST,
                depth=10000,
                reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
                durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
            )
            msgtype = types[0]
            th = infos[0].topic_type_hash
            type_hash = f'RIHS{th.version:02d}_{bytes(th.value).hex()}' if th.version else ''
            cls = message_class(msgtype)
            self.bag.add_topic(topic, msgtype, qos_dicts(offered), type_hash)
            if msgtype in TICKED:
                self.coverage[topic] = (msgtype, cls, TickCoverage())
            self.subs[topic] = self.polled.add(
                cls,
                topic,
                lambda raw, info, topic=topic: self._on(topic, raw, info),
                qos,
                raw=True,
                with_info=True,
            )

    def _progress(self) -> None:
        self.polled.poll()      # counts that include everything received so far
        # What the bag holds, so a bring-up knows when it holds everything before stopping it.
        progress = RecordingProgress({t.name: t.count for t in self.bag.topics.values()},
                                     {topic: c.through for topic, (_, _, c) in self.coverage.items()})
        self.status.report(Status.OK, NodeEvent.RECORDING, progress.text(), quiet=True,
                           values=progress.values())

    def _on(self, topic: str, raw: bytes, info: dict) -> None:
        now = time.time_ns()
        self.bag.write(topic, raw, now, int(info.get('source_timestamp', now)))
        self.received += 1
        ticked = self.coverage.get(topic)
        if ticked is not None:
            type_name, cls, coverage = ticked
            try:
                coverage.add(message_ticks(type_name, decode(raw, cls)))
            except ValueError as exc:       # recorded as received; its ticks do not count as in the bag
                if topic not in self.unreadable:
                    self.unreadable.add(topic)
                    self.status.report(Status.WARN, Event.INPUT_REJECTED,
                                       f'{topic}: a message recorded, but its ticks unreadable ({exc})')

    def destroy_node(self) -> None:
        """Close the bag, then the node."""
        self.polled.poll()
        self.bag.close()
        self.polled.destroy()
        super().destroy_node()


def message_class(type_name: str) -> Any:
    """The rosidl class of ``type_name``: 'pkg/msg/Name', or an action's 'pkg/action/Name_FeedbackMessage'."""
    package, kind, name = type_name.split('/')
    module = importlib.import_module(f'{package}.{kind}')
    if kind == 'action' and '_' in name:          # the types of an action's topics and services
        action, _, part = name.partition('_')
        return getattr(getattr(module, action).Impl, part)
    return getattr(module, name)


def records(topic: str, type_name: str, namespace: str, wanted: Sequence[str], per_tick: bool) -> bool:
    """Whether a recorder in ``namespace`` records ``topic`` of ``type_name`` ('pkg/msg/Name').

    Listed topics (``wanted``) are recorded whatever their type. Otherwise every topic of the namespace
    and ``/clock``, but not ``rosout`` and ``parameter_events``, nor hidden topics (a name part that
    starts with ``_``: an action's ``_action/feedback`` and ``_action/status``), as ``ros2 bag record``
    leaves them out; and the 1 kHz types chunks carry too (:data:`cdpr_ros.ticks.CHUNKED_BY`) only with
    ``per_tick``.
    """
    if wanted:
        return topic in wanted
    if any(part.startswith('_') for part in topic.split('/')):
        return False
    if topic in ('/rosout', '/parameter_events') or topic.endswith(('/rosout', '/parameter_events')):
        return False
    if type_name in CHUNKED_BY and not per_tick:
        return False
    return topic == '/clock' or topic.startswith(namespace.rstrip('/') + '/')


def main(args: list[str] | None = None) -> int:
    """Entry point (rclpy turns SIGINT and SIGTERM into a shutdown; destroy_node then finishes the bag)."""
    return run_node(Recorder, args)


if __name__ == '__main__':
    sys.exit(main())
