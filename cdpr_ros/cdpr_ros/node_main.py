"""The one ``main`` every node uses: the Jazzy shutdown idiom plus clear start-up errors."""

from __future__ import annotations

import sys
from collections.abc import Callable

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node

from cdpr_ros.params import ParameterError

EXIT_BAD_PARAMETER = 2


def run_node(factory: Callable[[], Node], args: list[str] | None = None) -> int:
    """Create a node, spin it until shutdown, and clean up.

    Args:
        factory: builds the node (after rclpy.init).
        args: command-line arguments (ROS arguments included).

    Returns:
        The process exit code: 0, or 2 for a bad parameter or robot file (message on stderr).
    """
    rclpy.init(args=args)
    node = None
    try:
        node = factory()
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        hot_path = getattr(node, 'hot_path', None)
        if hot_path is not None:
            hot_path.spin(executor)
        else:
            executor.spin()
    except ParameterError as exc:
        print(f'[FATAL] {exc}', file=sys.stderr, flush=True)
        return EXIT_BAD_PARAMETER
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0
