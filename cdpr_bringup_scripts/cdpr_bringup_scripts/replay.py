"""``ros2 run cdpr_bringup_scripts replay BAG [--rate R] [--topics T ...] [--loop] [--wait-for-subscribers]``.

Republishes a bag. Each message goes out on its recorded topic, serialized as recorded, at its recorded
receive time (scaled by 1/rate) and with the recorded QoS; a recorded ``/clock`` is replayed with the
rest, so any node on ``use_sim_time`` can be fed from the bag. Playing starts 0.5 s after the
publishers are created (volatile topics: a subscriber not matched by then misses the first messages),
or with ``--wait-for-subscribers`` once every replayed topic has a subscriber.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import rclpy
import yaml
from mcap.reader import make_reader
from rclpy.duration import Duration
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.publisher import Publisher
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.utilities import remove_ros_args

from cdpr_bringup_scripts.bag_io import mcap_file

ACK_TIMEOUT = 10.0    # s, how long the replay waits at its end for subscribers to acknowledge everything
MATCH_WAIT = 0.5      # s between creating the publishers and the first message, by default


def _qos(metadata: dict[str, str]) -> QoSProfile:
    offered = yaml.safe_load(metadata.get('offered_qos_profiles', '') or '[]') or []
    reliable = all(q.get('reliability') == 'reliable' for q in offered) if offered else True
    latched = bool(offered) and all(q.get('durability') == 'transient_local' for q in offered)
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10000,
                      reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)


def _msg_class(msgtype: str) -> type:
    package, _, name = msgtype.partition('/msg/')
    return getattr(__import__(f'{package}.msg', fromlist=[name]), name)


class Replay(Node):
    """Publishes the messages of one bag with their recorded timing."""

    def __init__(self, bag: Path, rate: float, topics: list[str]) -> None:
        super().__init__('replay')
        self.bag, self.rate, self.topics = bag, rate, set(topics)
        self.pubs: dict[int, Publisher] = {}
        self.published = 0
        with open(mcap_file(self.bag), 'rb') as f:
            summary = make_reader(f).get_summary()
        if summary is None:                      # a bag without its summary: repair it first
            raise ValueError(f'{self.bag}: no MCAP summary (cdpr-bag-repair rebuilds it)')
        for channel in summary.channels.values():
            if self.topics and channel.topic not in self.topics:
                continue
            schema = summary.schemas.get(channel.schema_id)
            if schema is None:
                raise ValueError(f'{self.bag}: channel {channel.topic} has no schema')
            self.pubs[channel.id] = self.create_publisher(
                _msg_class(schema.name), channel.topic, _qos(channel.metadata)
            )
        unknown = sorted(self.topics - {c.topic for c in summary.channels.values()})
        if unknown:
            raise ValueError(f'{self.bag}: no topic {", ".join(unknown)} in the bag')
        self.created = time.monotonic()

    def wait_for_subscribers(self, timeout: float) -> list[str]:
        """Spin until every publisher has a matched subscriber, at most ``timeout`` s; the topics without."""
        end = time.monotonic() + timeout
        while rclpy.ok():
            missing = sorted({p.topic_name for p in self.pubs.values() if p.get_subscription_count() == 0})
            if not missing or time.monotonic() >= end:
                return missing
            rclpy.spin_once(self, timeout_sec=0.05)
        return []

    def play_once(self) -> int:
        """Play the bag once; returns the number of messages published."""
        count = 0
        with open(mcap_file(self.bag), 'rb') as f:
            reader = make_reader(f)
            start_wall: float | None = None
            t0: int | None = None
            for _, channel, message in reader.iter_messages(log_time_order=True):
                if channel.id not in self.pubs:
                    continue
                if t0 is None or start_wall is None:
                    t0 = message.log_time
                    time.sleep(max(0.0, self.created + MATCH_WAIT - time.monotonic()))
                    start_wall = time.monotonic()
                due = start_wall + (message.log_time - t0) * 1e-9 / self.rate
                delay = due - time.monotonic()
                if delay > 0:
                    time.sleep(delay)
                if not rclpy.ok():
                    break
                self.pubs[channel.id].publish(message.data)
                count += 1
        self.published += count
        return count


def main(args: list[str] | None = None) -> int:
    """Entry point."""
    argv = remove_ros_args(args if args is not None else sys.argv)[1:]
    parser = argparse.ArgumentParser(prog='replay', description=__doc__)
    parser.add_argument('bag', type=Path, help='bag directory (or .mcap file)')
    parser.add_argument('--rate', type=float, default=1.0, help='playback speed factor (> 0)')
    parser.add_argument('--topics', nargs='*', default=[], help='only these topics')
    parser.add_argument('--loop', action='store_true', help='play again and again until stopped')
    parser.add_argument('--wait-for-subscribers', type=float, nargs='?', const=60.0, default=None,
                        metavar='TIMEOUT', help='start once every replayed topic has a subscriber '
                        '(at most TIMEOUT s, default 60; then exit 3 naming the topics without one)')
    opts = parser.parse_args(argv)
    if not opts.rate > 0:
        parser.error('--rate must be > 0')
    if opts.wait_for_subscribers is not None and not opts.wait_for_subscribers > 0:
        parser.error('--wait-for-subscribers TIMEOUT must be > 0')
    try:
        mcap_file(opts.bag)
    except FileNotFoundError as exc:
        print(f'replay: error: {exc}', file=sys.stderr)
        return 2
    rclpy.init(args=args)
    try:
        node = Replay(opts.bag, opts.rate, opts.topics)
    except ValueError as exc:
        print(f'replay: error: {exc}', file=sys.stderr)
        rclpy.try_shutdown()
        return 2
    try:
        if opts.wait_for_subscribers is not None:
            missing = node.wait_for_subscribers(opts.wait_for_subscribers)
            if missing:
                node.get_logger().error(f'no subscriber within {opts.wait_for_subscribers} s on '
                                        f'{", ".join(missing)}: nothing replayed')
                return 3
        while True:
            n = node.play_once()
            node.get_logger().info(f'replayed {n} messages from {opts.bag}')
            if not opts.loop or not rclpy.ok():
                break
        # A reliable subscriber that is behind loses what is still in flight when the publisher goes
        # away (with a fixed 0.5 s wait a fresh-clone test run once got 1,606 of 2,005 messages, the last 399
        # lost): wait for
        # every acknowledgement, up to ACK_TIMEOUT, and say so if some never came.
        unacked = [
            p.topic_name
            for p in node.pubs.values()
            if not p.wait_for_all_acked(Duration(seconds=ACK_TIMEOUT))
        ]
        if unacked:
            node.get_logger().warning(
                f'not every subscriber acknowledged every message within {ACK_TIMEOUT} s: '
                f'{", ".join(unacked)}'
            )
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
