"""In-process delivery between the nodes of one composed process (rclcpp's intra-process pattern, for rclpy).

rclpy has no intra-process communication: two nodes in one process still serialise, write, wake up,
take and deserialise every message through the middleware. In a composition
(:func:`cdpr_ros.node_main.run_nodes` with several nodes) a :class:`Bus` hands the per-tick messages
(``actuator_state``, ``torque_command``, ``feedforward_reference``, ``reference_request``) from a node's
publisher to the hot-path subscriptions of the same process directly, as Python objects, in publication
order. The middleware still carries them to every subscriber outside the bus (a monitor, a recorder,
``ros2 topic echo``): a publisher writes to DDS whenever the graph shows a subscriber that the bus does
not serve.

The in-process subscriptions then also receive those DDS copies. They take them serialized (no
deserialisation), and :meth:`Bus.from_outside` tells them from messages of publishers outside the process.
Jazzy's rclpy gives no publisher GID in the message info (Rolling added it: ros2/rclpy#1466, 2025-06), so
a copy is recognised by what the info does give: the same bytes, the bus writer's publication sequence
number (DDS numbers each writer's samples 1, 2, ...) and a source timestamp taken during the bus's write
call (2,000 of 2,000 were, Fast DDS, 2026-12-20). A byte-identical message of another publisher is heard.
Messages of outside publishers are deserialised and delivered as before, late by up to one housekeeping
period. A publisher must not change a message after publishing it: the subscribers hold the same object.
"""

from __future__ import annotations

import time
from collections import Counter, deque
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from rclpy.node import Node
from rclpy.publisher import Publisher
from rclpy.serialization import serialize_message

from cdpr_ros.cdr import decode
from cdpr_ros.graph import node_name

_ACTIVE: Bus | None = None
# Messages written to DDS whose copy an in-process subscription has not yet taken, at most (a copy lost
# to a best-effort reader leaves its entry, dropped once a later copy arrives or by this bound).
UNMATCHED_COPIES = 1000
QUEUE_DEPTH = 10000      # messages an in-process subscription holds at most (the CONTROL QoS depth)
# s between two full looks at the graph (in between, only a change of a publisher's matched readers)
LOOK_PERIOD = 1.0


@dataclass(frozen=True)
class Copy:
    """A message the bus wrote to DDS, as its copy will come back."""

    number: int             # the writer's publication sequence number
    written_from: int       # ns (system clock) just before the write call
    written_to: int         # ns just after it
    data: bytes             # serialized

    def is_copy(self, raw: bytes, info: dict) -> bool:
        """Whether a message taken with its info is this one (what the rmw leaves out is not judged)."""
        number, stamp = info.get('publication_sequence_number'), info.get('source_timestamp')
        return raw == self.data and (number is None or number == self.number) and (
            not stamp or self.written_from <= stamp <= self.written_to)


@dataclass
class LocalSubscription:
    """An in-process subscription: its queue, and the messages written to DDS whose copies it awaits."""

    topic: str
    owner: str                                          # fully qualified name of the subscribing node
    msg_type: Any                                       # the message class
    queue: deque[Any] = field(default_factory=lambda: deque(maxlen=QUEUE_DEPTH))   # keep-last, as DDS
    copies: deque[Copy] = field(default_factory=lambda: deque(maxlen=UNMATCHED_COPIES))


class Bus:
    """A composed process's in-process subscriptions by topic, and whether DDS must carry a topic too."""

    def __init__(self) -> None:
        self._subs: dict[str, list[LocalSubscription]] = {}
        self._publishers: dict[str, tuple[Node, Publisher]] = {}
        self._topics: dict[Publisher, str] = {}       # offered publisher -> its topic (asking costs a lock)
        self._outside: dict[str, bool] = {}          # topic -> a subscriber the bus does not serve exists
        self._matched: dict[str, int] = {}           # topic -> its publisher's readers at the last look
        self._written: dict[str, int] = {}           # topic -> messages its publisher wrote to DDS
        self._next_look = 0.0                        # monotonic s: the graph is read again by then anyway

    def subscribe(self, topic: str, owner: str, msg_type: Any) -> LocalSubscription:
        """Receive every ``msg_type`` on ``topic`` (fully qualified) through this bus, for ``owner``."""
        sub = LocalSubscription(topic, owner, msg_type)
        self._subs.setdefault(topic, []).append(sub)
        return sub

    def offer(self, node: Node, pub: Publisher) -> None:
        """Deliver what ``pub`` (of ``node``) publishes in-process from now on."""
        self._publishers[pub.topic_name] = (node, pub)
        self._topics[pub] = pub.topic_name
        self._outside[pub.topic_name] = True          # until the first look at the graph
        self._matched[pub.topic_name] = -1
        self._written[pub.topic_name] = 0

    def own_topic(self, topic: str) -> bool:
        """True if a node of this process publishes on ``topic`` through the bus."""
        return topic in self._publishers

    def publish(self, pub: Publisher, msg: Any) -> None:
        """Hand ``msg`` to the in-process subscriptions; write it to DDS too if others subscribe."""
        topic = self._topics.get(pub)
        if topic is None:                            # not offered: the middleware only
            pub.publish(msg)
            return
        subs = self._subs.get(topic, ())
        for sub in subs:
            sub.queue.append(msg)
        if not self._outside[topic]:
            return
        data = serialize_message(msg)
        self._written[topic] += 1
        before = time.time_ns()
        pub.publish(data)
        copy = Copy(self._written[topic], before, time.time_ns(), data)
        for sub in subs:
            sub.copies.append(copy)

    def from_outside(self, sub: LocalSubscription, taken: Sequence[tuple[bytes, dict]]) -> list[Any]:
        """The messages ``sub`` took from DDS (serialized, with their info) that are not this bus's copies.

        Returned deserialised, in order.
        """
        out = []
        for raw, info in taken:
            for i, sent in enumerate(sub.copies):
                if sent.is_copy(raw, info):          # copies arrive in order: earlier ones were lost
                    for _ in range(i + 1):
                        sub.copies.popleft()
                    break
            else:
                out.append(decode(raw, sub.msg_type))
        return out

    def refresh(self, now: float) -> None:
        """Look at the graph again: which bus topics have a subscriber the bus does not serve.

        Reading the graph costs a query per topic, so a topic is looked at again only when its publisher's
        count of matched readers changed, and every topic each ``LOOK_PERIOD`` s (``now``, monotonic s).
        """
        every = now >= self._next_look
        if every:
            self._next_look = now + LOOK_PERIOD
        for topic, (node, pub) in self._publishers.items():
            matched = pub.get_subscription_count()
            if matched == self._matched[topic] and not every:
                continue
            self._matched[topic] = matched
            # Every subscription of the graph not matched by one of the bus's own, by node: someone else
            # (an endpoint whose node the graph does not know yet counts as someone else).
            ours = Counter(sub.owner for sub in self._subs.get(topic, ()))
            seen = Counter(node_name(info) for info in node.get_subscriptions_info_by_topic(topic))
            self._outside[topic] = any(name is None or count > ours[name] for name, count in seen.items())


def activate() -> Bus:
    """Start delivering in-process (before the composed nodes are built). Returns the process's bus."""
    global _ACTIVE
    _ACTIVE = Bus()
    return _ACTIVE


def active() -> Bus | None:
    """The process's bus, or None outside a composition."""
    return _ACTIVE


def offer(node: Node, pub: Publisher) -> Publisher:
    """Register a per-tick publisher with the bus, in a composition. Returns ``pub``."""
    if _ACTIVE is not None:
        _ACTIVE.offer(node, pub)
    return pub


def publish(pub: Publisher, msg: Any) -> None:
    """Publish a per-tick message: through the bus in a composition, else as ``pub.publish``."""
    if _ACTIVE is None:
        pub.publish(msg)
    else:
        _ACTIVE.publish(pub, msg)
