"""The middleware's floor under the free-run loop: a bare 1 kHz round trip between two processes.

A "plant" process publishes an ``ActuatorState`` on a wall-clock grid of 1 ms and waits for the
``TorqueCommand`` that answers it; an "echo" process answers each state at once. No physics, no PID
law, no other nodes: what is left is DDS and the wake-ups, served by the same hot path
(:mod:`cdpr_ros.hot_path`), QoS (:mod:`cdpr_ros.qos`, free-run) and scheduling
(:mod:`cdpr_ros.realtime`) as the node set. Compare its percentiles with the free-run
state-to-command latency of ``bench_ros_loop.py``: the loop cannot beat this floor.

Run: ``python benchmarks/bench_dds_floor.py [round_trips] [realtime_priority]`` (defaults 8000, 50).
"""

from __future__ import annotations

import os
import subprocess
import sys
import time

os.environ.setdefault('ROS_DOMAIN_ID', str(1 + os.getpid() % 100))
os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')

import numpy as np  # noqa: E402
import rclpy  # noqa: E402
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor  # noqa: E402
from rclpy.node import Node  # noqa: E402

from cdpr_model.supervision import Mode  # noqa: E402
from cdpr_msgs.msg import ActuatorState, TorqueCommand  # noqa: E402
from cdpr_ros.hot_path import HotPath, each  # noqa: E402
from cdpr_ros.qos import CONTROL, per_tick_input  # noqa: E402
from cdpr_ros.realtime import make_realtime  # noqa: E402

PERIOD = 0.001   # s


class Echo(Node):
    """Answers every state with a command of the same tick."""

    def __init__(self) -> None:
        super().__init__('floor_echo')
        self.pub = self.create_publisher(TorqueCommand, 'floor/torque_command', CONTROL)
        sub = self.create_subscription(
            ActuatorState, 'floor/actuator_state', self._on_state, per_tick_input(Mode.FREE_RUN)
        )
        self.hot_path = HotPath(self, [(sub, each(self._on_state))])

    def _on_state(self, msg: ActuatorState) -> None:
        self.pub.publish(TorqueCommand(tick=msg.tick, torque=list(msg.applied_torque)))


class Pinger(Node):
    """Publishes states on a 1 ms grid and times each answer."""

    def __init__(self, count: int) -> None:
        super().__init__('floor_pinger')
        self.count = count
        self.k = 0
        self.sent: dict[int, float] = {}
        self.rtt: list[float] = []
        self.pub = self.create_publisher(ActuatorState, 'floor/actuator_state', CONTROL)
        sub = self.create_subscription(
            TorqueCommand, 'floor/torque_command', self._on_command, per_tick_input(Mode.FREE_RUN)
        )
        self.hot_path = HotPath(self, [(sub, each(self._on_command))], PERIOD, self._tick)

    def _tick(self) -> None:
        if self.k >= self.count:
            raise SystemExit(0)
        msg = ActuatorState(tick=self.k, position=[40.0] * 3, velocity=[0.0] * 3, applied_torque=[-0.2] * 3)
        self.sent[self.k] = time.monotonic()
        self.pub.publish(msg)
        self.k += 1

    def _on_command(self, msg: TorqueCommand) -> None:
        sent = self.sent.pop(int(msg.tick), None)
        if sent is not None:
            self.rtt.append(time.monotonic() - sent)


def _spin(node: Echo | Pinger) -> None:
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    node.hot_path.spin(executor)


def main() -> None:
    """Run the benchmark and print its table."""
    count = int(sys.argv[1]) if len(sys.argv) > 1 else 8000
    priority = int(sys.argv[2]) if len(sys.argv) > 2 else 50
    if len(sys.argv) > 3 and sys.argv[3] == '--echo':
        rclpy.init()
        refused = make_realtime(priority)
        if refused:
            print(f'echo: {refused}', file=sys.stderr)
        try:
            _spin(Echo())
        except (KeyboardInterrupt, ExternalShutdownException):   # the pinger's SIGINT at the end
            pass
        rclpy.try_shutdown()
        return
    echo = subprocess.Popen([sys.executable, __file__, str(count), str(priority), '--echo'])
    try:
        rclpy.init()
        refused = make_realtime(priority)
        node = Pinger(count)
        while node.pub.get_subscription_count() == 0 or node.count_publishers('floor/torque_command') == 0:
            rclpy.spin_once(node, timeout_sec=0.05)
        time.sleep(1.0)                               # let the match settle both ways
        node.hot_path.start_periodic()
        try:
            _spin(node)
        except SystemExit:
            pass
        time.sleep(0.05)
        lost = len(node.sent)
        rtt = np.array(node.rtt) * 1e6
        p50, p90, p99, p999 = np.percentile(rtt, [50, 90, 99, 99.9])
        sched = f'SCHED_FIFO {priority}' if priority and not refused else 'normal scheduling'
        print(
            f'bare 1 kHz round trip, 2 processes, {os.cpu_count()} cores, {sched}: {count} states, '
            f'{rtt.size} answered, '
            f'{lost} unanswered; round trip p50 {p50:.0f} us, p90 {p90:.0f} us, p99 {p99:.0f} us, p99.9 '
            f'{p999:.0f} us, '
            f'over 1 ms: {int(np.sum(rtt > 1000))}'
        )
    finally:
        echo.send_signal(2)
        echo.wait(timeout=10)
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
