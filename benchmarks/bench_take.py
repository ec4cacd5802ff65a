"""Taking a per-tick message: rclpy's take against the hot path's (serialized, :mod:`cdpr_ros.cdr`).

One process publishes batches of ``ActuatorState`` and ``TorqueCommand`` to a reader of its own
(reliable, 1000 deep); each batch is taken whole, alternately by rclpy's ``take_message`` (a message
built by rclpy) and by :func:`cdpr_ros.cdr.take_decoded`. Figures are thread CPU per message, medians
of the batches, measured side by side.

Run: ``python benchmarks/bench_take.py [batches]``
"""

from __future__ import annotations

import os
import statistics
import sys
import time

os.environ.setdefault('ROS_DOMAIN_ID', str(1 + os.getpid() % 100))
os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')

import rclpy  # noqa: E402
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402

from cdpr_msgs.msg import ActuatorState, TorqueCommand  # noqa: E402
from cdpr_ros.cdr import take_decoded  # noqa: E402
from cdpr_ros.polling import take_waiting  # noqa: E402

BATCH = 500
MESSAGES = {
    ActuatorState: ActuatorState(tick=5, position=[40.1, 41.2, 39.3], velocity=[0.1, 0.2, 0.3],
                                 applied_torque=[-0.2, -0.3, -0.25], saturated=[False] * 3),
    TorqueCommand: TorqueCommand(tick=5, torque=[-0.2, -0.3, -0.25], saturated=[False] * 3,
                                 source='/cdpr/pid_controller'),
}


def main() -> None:
    """Print the medians (us a message) and their ratio."""
    batches = int(sys.argv[1]) if len(sys.argv) > 1 else 20
    rclpy.init()
    node = rclpy.create_node('bench_take')
    qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST)
    try:
        for msg_type, msg in MESSAGES.items():
            pub = node.create_publisher(msg_type, 'bench_take_' + msg_type.__name__, qos)
            sub = node.create_subscription(msg_type, pub.topic_name, lambda _: None, qos)
            deadline = time.monotonic() + 10.0
            while pub.get_subscription_count() < 1 and time.monotonic() < deadline:
                time.sleep(0.01)
            cost: dict[str, list[float]] = {'rclpy': [], 'decoded': []}
            for k in range(2 * batches):
                way = 'rclpy' if k % 2 == 0 else 'decoded'
                for _ in range(BATCH):
                    pub.publish(msg)
                time.sleep(0.05)                       # delivered to the reader's queue
                t0 = time.thread_time()
                taken = [m for m, _ in take_waiting(sub)] if way == 'rclpy' else take_decoded(sub)
                cost[way].append((time.thread_time() - t0) / max(len(taken), 1))
                if len(taken) != BATCH or taken[-1] != msg:
                    raise RuntimeError(f'{way} took {len(taken)} of {BATCH} messages, or a wrong one')
            rclpy_us, decoded_us = (1e6 * statistics.median(cost[w]) for w in ('rclpy', 'decoded'))
            print(f'{msg_type.__name__:14s} take: rclpy {rclpy_us:5.1f} us, serialized + cdpr_ros.cdr '
                  f'{decoded_us:5.1f} us a message ({rclpy_us / decoded_us:.1f}x), medians of {batches} '
                  f'batches of {BATCH}')
            node.destroy_subscription(sub)
            node.destroy_publisher(pub)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
