"""Reading high-rate topics in batches instead of one executor wake-up per message.

rclpy's SingleThreadedExecutor rebuilds its wait set in Python for every wake-up: measured here
(2 cores, Fast DDS over UDP loopback) a ping-pong of two small messages costs about 300 us of CPU
per round trip and process, most of it executor overhead, not the DDS take (about 30 us). A node
that only *collects* 1 kHz data (the experiment monitor, the recorder) does not need a wake-up per
message: it can let messages queue (the CONTROL QoS keeps 10 s at 1 kHz) and take them all at once.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from rclpy.node import Node
from rclpy.qos import QoSProfile
from rclpy.subscription import Subscription


def take_waiting(sub: Subscription, limit: int = 100000, raw: bool | None = None) -> list[tuple[Any, dict]]:
    """Take every message already waiting in a subscription's queue, oldest first.

    Args:
        sub: a subscription (of any node; raw ones give ``bytes``).
        limit: stop after this many, so a flooding publisher cannot starve the caller.
        raw: take serialized ``bytes`` (True) or messages (False); None: as the subscription was made.

    Returns:
        (message, message info) pairs; empty if nothing waits.
    """
    out: list[tuple[Any, dict]] = []
    with sub.handle:
        while len(out) < limit:
            got = sub.handle.take_message(sub.msg_type, sub.raw if raw is None else raw)
            if got is None:
                break
            out.append(got)
    return out


class PolledSubscriptions:
    """Subscriptions that no executor waits on; :meth:`poll` hands their queued messages to callbacks.

    They live on a private node (``<owner>_polled``, same namespace and context) that is never added
    to an executor, so their traffic wakes nothing; the owner calls :meth:`poll` from a timer or its
    own loop. Matching and queueing still happen in the DDS threads, so nothing is missed as long as
    the poll period stays well under the QoS history (10 s for CONTROL at 1 kHz).
    """

    def __init__(self, owner: Node) -> None:
        """Create the polling node.

        Args:
            owner: the node the subscriptions belong to logically (its name, namespace and context).
        """
        self.node = Node(f'{owner.get_name()}_polled', namespace=owner.get_namespace(), context=owner.context,
                         start_parameter_services=False)
        self._subs: list[tuple[Subscription, Callable[..., None], bool]] = []

    def add(self, msg_type: Any, topic: str, callback: Callable[..., None], qos: QoSProfile,
            raw: bool = False, with_info: bool = False) -> Subscription:
        """Subscribe; ``callback(msg)`` (``callback(msg, info)`` with ``with_info``) runs in :meth:`poll`."""
        sub = self.node.create_subscription(msg_type, topic, lambda *_: None, qos, raw=raw)
        self._subs.append((sub, callback, with_info))
        return sub

    def poll(self) -> int:
        """Deliver every queued message, topic by topic. Returns how many were delivered."""
        count = 0
        for sub, callback, with_info in self._subs:
            for msg, info in take_waiting(sub):
                if with_info:
                    callback(msg, info)
                else:
                    callback(msg)
                count += 1
        return count

    def destroy(self) -> None:
        """Destroy the private node and its subscriptions."""
        self.node.destroy_node()
