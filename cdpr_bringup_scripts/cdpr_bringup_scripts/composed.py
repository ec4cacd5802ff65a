r"""``ros2 run cdpr_bringup_scripts composed NODE... [--ros-args ...]``: several nodes in one process.

The ROS composition pattern for rclpy: the same node classes, topics and parameters as their own
executables, built in one process and served by one executor (their per-tick subscriptions by one
shared wait set, :func:`cdpr_ros.hot_path.spin_together`). Messages between them skip the
process switches of separate processes. Give each node its parameters in a ``--params-file`` keyed by
its name (``/ns/elastic_plant: {ros__parameters: ...}``); ``-p`` applies to every node.

    ros2 run cdpr_bringup_scripts composed elastic_plant pid_controller feedforward trajectory_publisher \\
        --ros-args -r __ns:=/cdpr --params-file params.yaml
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Callable

from rclpy.node import Node

from cdpr_bringup_scripts.parameters import NODES
from cdpr_ros.node_main import run_nodes

EXIT_USAGE = 64


def node_class(name: str) -> Callable[[], Node]:
    """The class of the stack's node ``name``.

    Raises:
        KeyError: an unknown node name.
    """
    if name not in NODES:
        raise KeyError(f'unknown node {name!r}; known: {", ".join(NODES)}')
    info = NODES[name]
    cls: Callable[[], Node] = getattr(importlib.import_module(info.module), info.cls)
    return cls


def main(args: list[str] | None = None) -> int:
    """Entry point: the node names, then the ROS arguments for all of them."""
    argv = list(sys.argv[1:] if args is None else args)
    split = argv.index('--ros-args') if '--ros-args' in argv else len(argv)
    names, ros = argv[:split], argv[split:]
    try:
        factories = [node_class(n) for n in names]
    except KeyError as exc:
        print(f'error: {exc.args[0]}', file=sys.stderr)
        return EXIT_USAGE
    if not factories or len(set(names)) != len(names):
        print(f'usage: composed NODE... [--ros-args ...], each once, from: {", ".join(NODES)}',
              file=sys.stderr)
        return EXIT_USAGE
    return run_nodes(factories, ['composed', *ros])


if __name__ == '__main__':
    sys.exit(main())
