"""The middleware's floor under the loop: bare round trips between two processes, no physics.

A "plant" process publishes an ``ActuatorState`` (and, with ``--lockstep``, every ``CHUNK`` ticks a
``PlantStateChunk`` of those ticks, as the plant does for the experiment's monitor) and waits for the
``TorqueCommand`` that answers it; an "echo" process answers each state at once (and, with
``--lockstep``, every ``CHUNK`` answers a ``TorqueCommandChunk`` of them, as the controller does).
No physics, no PID law, no other nodes: what is left is DDS and the wake-ups, served by the same hot path
(:mod:`cdpr_ros.hot_path`), QoS (:mod:`cdpr_ros.qos`) and scheduling (:mod:`cdpr_ros.realtime`) as the
node set.

- free-run (default): states on a wall-clock grid of 1 ms; compare the round-trip percentiles with the
  free-run state-to-command latency of ``bench_ros_loop.py``.
- ``--lockstep``: the next state as soon as the answer is in, reliable both ways; its ticks per second
  over 1000 is the lockstep floor's real-time factor, which ``bench_ros_loop.py`` divides the loop's by.

Run: ``python benchmarks/bench_dds_floor.py [round_trips] [realtime_priority] [--lockstep] [--json]``
(defaults 8000, 50); ``--json`` prints one object with the figures ``bench_ros_loop.py --json`` reports
for the loop (``late_ticks``: round trips over 1 ms or unanswered).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time

os.environ.setdefault('ROS_DOMAIN_ID', str(1 + os.getpid() % 100))
os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')

import numpy as np  # noqa: E402
import rclpy  # noqa: E402
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor  # noqa: E402
from rclpy.node import Node  # noqa: E402

from cdpr_model.control.events import Mode  # noqa: E402
from cdpr_msgs.msg import ActuatorState, PlantStateChunk, TorqueCommand, TorqueCommandChunk  # noqa: E402
from cdpr_ros.hot_path import HotPath, each  # noqa: E402
from cdpr_ros.qos import CONTROL, per_tick_input  # noqa: E402
from cdpr_ros.realtime import freeze_startup_heap, make_realtime  # noqa: E402

PERIOD = 0.001   # s
CHUNK = 100      # ticks a PlantStateChunk and a TorqueCommandChunk hold (truth_chunk, command_chunk defaults)


class Echo(Node):
    """Answers every state with a command of the same tick."""

    def __init__(self, mode: Mode) -> None:
        super().__init__('floor_echo')
        self.mode = mode
        self.pub = self.create_publisher(TorqueCommand, 'floor/torque_command', CONTROL)
        self.chunk_pub = self.create_publisher(TorqueCommandChunk, 'floor/torque_command_chunk', CONTROL)
        sub = self.create_subscription(ActuatorState, 'floor/actuator_state', self._on_state,
                                       per_tick_input(mode))
        self.hot_path = HotPath(self, [(sub, each(self._on_state))])

    def _on_state(self, msg: ActuatorState) -> None:
        self.pub.publish(TorqueCommand(tick=msg.tick, torque=list(msg.applied_torque)))
        if self.mode is Mode.LOCKSTEP and msg.tick % CHUNK == CHUNK - 1:   # the controller's log, same size
            k = CHUNK
            self.chunk_pub.publish(TorqueCommandChunk(
                tick=list(range(msg.tick - k + 1, msg.tick + 1)), torque=[-0.2] * 3 * k,
                saturated=[False] * 3 * k, saturation_count=[0] * k, safe_stop=[False] * k))


class Pinger(Node):
    """Publishes states on a 1 ms grid and times each answer."""

    def __init__(self, count: int, mode: Mode) -> None:
        super().__init__('floor_pinger')
        self.count = count
        self.mode = mode
        self.k = 0
        self.sent: dict[int, float] = {}
        self.rtt: list[float] = []
        self.pub = self.create_publisher(ActuatorState, 'floor/actuator_state', CONTROL)
        self.truth_pub = self.create_publisher(PlantStateChunk, 'floor/plant_state_chunk', CONTROL)
        sub = self.create_subscription(TorqueCommand, 'floor/torque_command', self._on_command,
                                       per_tick_input(mode))
        grid = (PERIOD, self._tick) if mode is Mode.FREE_RUN else (None, None)
        self.hot_path = HotPath(self, [(sub, each(self._on_command))], *grid)

    def _tick(self) -> None:
        if self.k >= self.count:
            raise SystemExit(0)
        msg = ActuatorState(tick=self.k, position=[40.0] * 3, velocity=[0.0] * 3, applied_torque=[-0.2] * 3)
        self.sent[self.k] = time.monotonic()
        self.pub.publish(msg)
        if self.mode is Mode.LOCKSTEP and self.k % CHUNK == CHUNK - 1:   # the plant's ground truth, same size
            k = CHUNK
            self.truth_pub.publish(PlantStateChunk(
                tick=self.k - k + 1, joint_position=[40.0] * 3 * k, joint_velocity=[0.0] * 3 * k,
                pose=[0.3, 0.0, 0.6] * k, twist=[0.0] * 3 * k, tensions=[3.0] * 3 * k,
                elongations=[0.004] * 3 * k, unstrained_lengths=[2.3] * 3 * k, applied_torque=[-0.2] * 3 * k,
                slack=[False] * 3 * k, saturated=[False] * 3 * k, braked=[False] * k))
        self.k += 1

    def _on_command(self, msg: TorqueCommand) -> None:
        sent = self.sent.pop(int(msg.tick), None)
        if sent is not None:
            self.rtt.append(time.monotonic() - sent)
        if self.mode is Mode.LOCKSTEP and int(msg.tick) == self.k - 1:
            self._tick()                          # back to back: the next state once this one is answered


def _spin(node: Echo | Pinger) -> None:
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    freeze_startup_heap()                  # as the nodes do (cdpr_ros.node_main)
    node.hot_path.spin(executor)


def main() -> None:
    """Run the benchmark and print its table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('count', type=int, nargs='?', default=8000, help='round trips')
    parser.add_argument('priority', type=int, nargs='?', default=50, help='SCHED_FIFO priority (0: none)')
    parser.add_argument('--lockstep', action='store_true',
                        help='back to back, reliable, with PlantStateChunk')
    parser.add_argument('--json', action='store_true', help='print one JSON object of the figures')
    parser.add_argument('--echo', action='store_true', help=argparse.SUPPRESS)
    args = parser.parse_args()
    count, priority = args.count, args.priority
    mode = Mode.LOCKSTEP if args.lockstep else Mode.FREE_RUN
    if args.echo:
        rclpy.init()
        refused = make_realtime(priority)
        if refused:
            print(f'echo: {refused}', file=sys.stderr)
        try:
            _spin(Echo(mode))
        except (KeyboardInterrupt, ExternalShutdownException):   # the pinger's SIGINT at the end
            pass
        rclpy.try_shutdown()
        return
    echo = subprocess.Popen([sys.executable, __file__, str(count), str(priority), '--echo',
                             *(['--lockstep'] if args.lockstep else [])])
    try:
        rclpy.init()
        refused = make_realtime(priority)
        node = Pinger(count, mode)
        while node.pub.get_subscription_count() == 0 or node.count_publishers('floor/torque_command') == 0:
            rclpy.spin_once(node, timeout_sec=0.05)
        time.sleep(1.0)                               # let the match settle both ways
        t0 = time.monotonic()
        if mode is Mode.FREE_RUN:
            node.hot_path.start_periodic()
        else:
            node._tick()
        try:
            _spin(node)
        except SystemExit:
            pass
        wall = time.monotonic() - t0
        time.sleep(0.05)
        lost = len(node.sent)
        rtt = np.array(node.rtt) * 1e6
        p50, p90, p99, p999 = np.percentile(rtt, [50, 90, 99, 99.9])
        sched = f'SCHED_FIFO {priority}' if priority and not refused else 'normal scheduling'
        if args.json:
            echo.send_signal(2)
            echo.wait(timeout=10)
            late = 0 if mode is Mode.LOCKSTEP else int(np.sum(rtt > PERIOD * 1e6)) + lost
            print(json.dumps({
                'ticks': int(rtt.size), 'wall_s': round(wall, 3),
                'real_time_factor': round(rtt.size * PERIOD / wall, 3), 'late_ticks': late,
                'latency_p50_us': round(float(p50), 1), 'latency_p99_us': round(float(p99), 1),
                'cpu_s': {'pinger': round(time.process_time(), 2),
                          'echo': round(sum(resource.getrusage(resource.RUSAGE_CHILDREN)[:2]), 2)},
                'scheduling': sched,
            }))
            return
        if mode is Mode.LOCKSTEP:
            print(f'bare lockstep round trips, 2 processes, {os.cpu_count()} cores, {sched}: {rtt.size} in '
                  f'{wall:.2f} s, real-time factor {rtt.size * PERIOD / wall:.2f}, '
                  f'round trip p50 {p50:.0f} us, p99 {p99:.0f} us')
            return
        print(
            f'bare 1 kHz round trip, 2 processes, {os.cpu_count()} cores, {sched}: {count} states, '
            f'{rtt.size} answered, '
            f'{lost} unanswered; round trip p50 {p50:.0f} us, p90 {p90:.0f} us, p99 {p99:.0f} us, p99.9 '
            f'{p999:.0f} us, '
            f'over 1 ms: {int(np.sum(rtt > 1000))}'
        )
    finally:
        if echo.poll() is None:
            echo.send_signal(2)
            echo.wait(timeout=10)
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
