"""The README's by-hand recipe, timed: the four executables with the shipped params, as ``ros2 run`` does.

Each run starts the plant, the controller, the feed-forward and the trajectory publisher in a fresh
namespace with ``--params-file cdpr_bringup_scripts/config/creator.yaml`` and waits for the plant's
``run_complete`` (its ``end_time``). Prints one line per run and exits 1 if any run did not complete.

    python tools/run_by_hand.py --runs 20 [--timeout 120] [--extra-params FILE]
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import rclpy
from ament_index_python.packages import get_package_share_directory
from rclpy.node import Node

from cdpr_bringup_scripts.parameters import STACK
from cdpr_bringup_scripts.processes import NodeGroup, NodeSpec
from cdpr_msgs.msg import Status
from cdpr_ros.qos import STATUS_MONITOR


def params_file() -> str:
    """The shipped parameters of the node set."""
    return os.path.join(get_package_share_directory('cdpr_bringup_scripts'), 'config', 'creator.yaml')


def one_run(namespace: str, timeout: float, extra: list[str]) -> tuple[bool, float, str]:
    """Start the four nodes, wait for run_complete. Returns (completed, wall seconds, what was seen)."""
    watch = Node('cdpr_by_hand_watch')
    seen: list[Status] = []
    watch.create_subscription(Status, f'{namespace}/status', seen.append, STATUS_MONITOR)
    t0 = time.monotonic()
    try:
        with NodeGroup() as group:
            for package, name in STACK:
                group.start_node(NodeSpec(package, name, namespace, params_files=(params_file(),),
                                          extra=tuple(extra)))
            while time.monotonic() - t0 < timeout:
                rclpy.spin_once(watch, timeout_sec=0.05)
                done = next((s for s in seen if s.code == 'run_complete'), None)
                if done is not None:
                    return True, time.monotonic() - t0, f'tick {done.tick}: {done.message}'
                dead = group.dead()
                if dead is not None:
                    return (
                        False,
                        time.monotonic() - t0,
                        f'{dead.label} exited {dead.proc.returncode}: {dead.last_lines()}',
                    )
            events = ', '.join(
                f'{s.node.rsplit("/", 1)[-1]}:{s.code}@{s.tick}' for s in seen if s.code != 'ready'
            )
            tails = ''.join(f'\n--- {n.label}:\n{n.last_lines()}' for n in group.nodes)
            return False, time.monotonic() - t0, f'not complete within {timeout} s; status: {events}{tails}'
    finally:
        watch.destroy_node()


def main(argv: list[str] | None = None) -> int:
    """Entry point."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--runs', type=int, default=1)
    parser.add_argument('--timeout', type=float, default=120.0, help='per run, s of wall time')
    parser.add_argument(
        '-p', dest='params', action='append', default=[], help='extra NAME:=VALUE for every node'
    )
    args = parser.parse_args(argv)
    extra = [a for p in args.params for a in ('-p', p)]
    rclpy.init()
    failed = 0
    try:
        for i in range(args.runs):
            ok, wall, what = one_run(f'/by_hand_{os.getpid()}_{i}', args.timeout, extra)
            failed += not ok
            print(
                f'run {i + 1}/{args.runs}: {"completed" if ok else "FAILED"} in {wall:.1f} s; {what}',
                flush=True,
            )
    finally:
        rclpy.try_shutdown()
    print(f'{args.runs - failed} of {args.runs} runs reached the end of the motion')
    return 1 if failed else 0


if __name__ == '__main__':
    sys.exit(main())
