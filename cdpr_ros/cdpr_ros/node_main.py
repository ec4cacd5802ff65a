"""The one ``main`` every node uses: the Jazzy shutdown idiom plus clear start-up errors."""

from __future__ import annotations

import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Sequence

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node

from cdpr_ros import intra
from cdpr_ros.hot_path import spin_together
from cdpr_ros.params import ParameterError
from cdpr_ros.realtime import freeze_startup_heap

EXIT_BAD_PARAMETER = 2
EXIT_SHUTDOWN_HUNG = 3
# s a node may take to clean up once it stops; past it the process ends anyway. A guard only: Fast DDS
# was seen to deadlock while destroying entities (docs/known-issues.md). An orphan outliving its
# bring-up is a different failure (its stop signal never came) that the parent watch handles.
SHUTDOWN_GRACE = 10.0
# Set by the project's bring-up (cdpr_bringup_scripts.processes) to its pid: a node it started stops
# (SIGINT to itself) when that process is gone, besides the kernel's parent-death signal, which that
# same run showed not delivered (the orphan spun on for 8 minutes, and stopped at once on a SIGINT).
STOP_WITH_PARENT = 'CDPR_STOP_WITH_PARENT'
PARENT_CHECK = 0.5              # s between two looks at the parent


def run_node(factory: Callable[[], Node], args: list[str] | None = None) -> int:
    """Create a node, spin it until shutdown, and clean up.

    Args:
        factory: builds the node (after rclpy.init).
        args: command-line arguments (ROS arguments included).

    Returns:
        The process exit code: 0, or 2 for a bad parameter or robot file (message on stderr).
    """
    return run_nodes([factory], args)


def run_nodes(factories: Sequence[Callable[[], Node]], args: list[str] | None = None) -> int:
    """Create nodes in one process, one executor for all, spin them until shutdown, and clean up.

    The nodes' hot paths (:mod:`cdpr_ros.hot_path`) share one wait set; with none, the executor spins.

    Args:
        factories: build the nodes (after rclpy.init), in this order.
        args: command-line arguments (ROS arguments included).

    Returns:
        As :func:`run_node`.
    """
    rclpy.init(args=args)
    _stop_with_parent(os.environ.get(STOP_WITH_PARENT, ''))
    if len(factories) > 1:
        intra.activate()                 # composed: per-tick messages between these nodes in-process
    nodes: list[Node] = []
    try:
        executor = SingleThreadedExecutor()
        for factory in factories:
            nodes.append(factory())
            executor.add_node(nodes[-1])
        hot_paths = [p for p in (getattr(n, 'hot_path', None) for n in nodes) if p is not None]
        freeze_startup_heap()            # no full garbage collection of start-up objects while it runs
        if hot_paths:
            spin_together(hot_paths, executor)
        else:
            executor.spin()
    except ParameterError as exc:
        print(f'[FATAL] {exc}', file=sys.stderr, flush=True)
        return EXIT_BAD_PARAMETER
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        guard = threading.Timer(SHUTDOWN_GRACE, _hung_shutdown)
        guard.daemon = True
        guard.start()
        for node in reversed(nodes):
            node.destroy_node()
        rclpy.try_shutdown()
        guard.cancel()
    return 0


def _hung_shutdown() -> None:
    print(f'[FATAL] cleanup did not finish within {SHUTDOWN_GRACE} s: exiting without it', file=sys.stderr,
          flush=True)
    os._exit(EXIT_SHUTDOWN_HUNG)


def _stop_with_parent(parent: str) -> None:
    """If ``parent`` is a pid: SIGINT this process once it is no longer this process's parent."""
    if not parent.isdigit():
        return

    def watch() -> None:
        while os.getppid() == int(parent):
            time.sleep(PARENT_CHECK)
        os.kill(os.getpid(), signal.SIGINT)

    threading.Thread(target=watch, name='stop_with_parent', daemon=True).start()
