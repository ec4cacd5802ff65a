"""In-process delivery between the nodes of one composed process (rclcpp's intra-process pattern, for rclpy).

rclpy has no intra-process communication: two nodes in one process still serialise, write, wake up,
take and deserialise every message through the middleware. In a composition
(:func:`cdpr_ros.node_main.run_nodes` with several nodes) a :class:`Bus` hands the per-tick messages
(``actuator_state``, ``torque_command``, ``feedforward_reference``) from a node's publisher to the hot-path
subscriptions of the same process directly, as Python objects, in publication order. The middleware
still carries them to every subscriber outside the bus (a monitor, a recorder, ``ros2 topic echo``): a
publisher writes to DDS whenever the graph shows a subscriber that the bus does not serve.

The DDS copies of bus-delivered messages that reach the in-process subscriptions are taken and dropped
(:meth:`Bus.own_topic`). So on such a topic a publisher outside the process is not applied; the nodes'
graph checks report it (``multiple_command_publishers``, ``multiple_state_publishers``). A publisher
must not change a message after publishing it: the subscribers hold the same object.
"""

from __future__ import annotations

from collections import deque
from typing import Any

from rclpy.node import Node
from rclpy.publisher import Publisher

_ACTIVE: Bus | None = None


class Bus:
    """A composed process's in-process subscriptions by topic, and whether DDS must carry a topic too."""

    def __init__(self) -> None:
        self._queues: dict[str, list[deque[Any]]] = {}
        self._publishers: dict[str, tuple[Node, Publisher]] = {}
        self._outside: dict[str, bool] = {}          # topic -> a subscriber the bus does not serve exists

    def subscribe(self, topic: str) -> deque[Any]:
        """A queue that receives every message published on ``topic`` (fully qualified) in this process."""
        queue: deque[Any] = deque()
        self._queues.setdefault(topic, []).append(queue)
        return queue

    def offer(self, node: Node, pub: Publisher) -> None:
        """Deliver what ``pub`` (of ``node``) publishes in-process from now on."""
        self._publishers[pub.topic_name] = (node, pub)
        self._outside[pub.topic_name] = True

    def own_topic(self, topic: str) -> bool:
        """True if a node of this process publishes on ``topic`` through the bus."""
        return topic in self._publishers

    def publish(self, pub: Publisher, msg: Any) -> None:
        """Hand ``msg`` to the in-process subscriptions; write it to DDS too if others subscribe."""
        topic = pub.topic_name
        if topic not in self._publishers:            # not offered: the middleware only
            pub.publish(msg)
            return
        for queue in self._queues.get(topic, ()):
            queue.append(msg)
        if self._outside[topic]:
            pub.publish(msg)

    def refresh(self) -> None:
        """Look at the graph again: which bus topics have a subscriber the bus does not serve."""
        for topic, (node, _) in self._publishers.items():
            # The graph holds this process's subscriptions from their creation and the others' once
            # discovered: a count above the bus's own means someone else listens.
            self._outside[topic] = node.count_subscribers(topic) > len(self._queues.get(topic, ()))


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
