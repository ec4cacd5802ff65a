"""One switch for the per-tick data path: the fast path, or stock rclpy.

``fast`` serves the per-tick topics with :mod:`cdpr_ros.hot_path` (a lean wait loop on rclpy's
``WaitSet``), takes them serialized and decodes them with :mod:`cdpr_ros.cdr`, and in a composition
hands them over in-process (:mod:`cdpr_ros.intra`). It leans on rclpy and rosidl internals (the
``WaitSet``, a subscription handle's ``take_message``, the generated classes' slots), so at start-up
:func:`fast_path_problem` checks the versions it was built for and probes those layouts; on a mismatch a
node runs on ``rclpy`` instead and says so (``transport_fallback``). ``rclpy`` is rclpy's executor with
its own take, deserialisation and publish. Both give the same lockstep run, bit for bit
(``tests/test_ros_nodes.py``). Messages are built by :mod:`cdpr_ros.builders` either way: a class whose
slots do not follow rosidl's layout is built by its ``__init__``.
"""

from __future__ import annotations

import importlib.metadata
from collections.abc import Mapping
from enum import StrEnum
from typing import TYPE_CHECKING

from cdpr_model.control.events import Level
from cdpr_ros.status import NodeEvent

if TYPE_CHECKING:
    from cdpr_ros.status import StatusReporter

__all__ = ['BUILT_FOR', 'Transport', 'fast_path_problem', 'fast_transport', 'installed_versions', 'select']


class Transport(StrEnum):
    """The per-tick data path."""

    FAST = 'fast'
    RCLPY = 'rclpy'


# distribution -> the major.minor versions the fast path was written and tested against (Jazzy)
BUILT_FOR = {'rclpy': ('7.1',), 'rosidl-parser': ('4.6',)}


def installed_versions() -> dict[str, str | None]:
    """The installed versions of :data:`BUILT_FOR`'s distributions.

    None: no package metadata, as on a source or apt install, where the layout probes alone decide.
    """
    out: dict[str, str | None] = {}
    for name in BUILT_FOR:
        try:
            out[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            out[name] = None
    return out


def _layout_problem() -> str | None:
    """What of the internals the fast path uses is missing or behaves otherwise here, or None."""
    from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
    from rclpy.serialization import deserialize_message, serialize_message
    from std_msgs.msg import Header

    from cdpr_msgs.msg import ActuatorState
    from cdpr_ros.builders import builder
    from cdpr_ros.cdr import decode

    for name in ('WaitSet', 'Subscription'):
        if not hasattr(_rclpy, name):
            return f'rclpy has no _rclpy.{name}'
    for attr in ('clear_entities', 'add_subscription', 'wait'):
        if not hasattr(_rclpy.WaitSet, attr):
            return f'rclpy WaitSet has no {attr}'
    if not hasattr(_rclpy.Subscription, 'take_message'):
        return 'rclpy subscription handles have no take_message'
    fields = {'header': Header(frame_id='probe'), 'tick': 7, 'position': [1.0, 2.0], 'velocity': [0.5, -0.5],
              'applied_torque': [-0.2, 0.1], 'braked': True, 'saturated': [False, True]}
    msg = ActuatorState(**fields)
    if decode(serialize_message(msg), ActuatorState) != msg:
        return 'the CDR decoder does not read back what rclpy serialises'
    built = builder(ActuatorState)(**fields)
    # judged as messages, not bytes: a serialisation's alignment padding is whatever its buffer held
    if built != msg or deserialize_message(serialize_message(built), ActuatorState) != msg:
        return 'a built message does not serialise as the generated one'
    return None


def fast_path_problem(versions: Mapping[str, str | None] | None = None) -> str | None:
    """Why the fast path cannot run here (a version or a layout it was not built for), or None.

    Args:
        versions: distribution -> version (None: unknown); default: :func:`installed_versions`.
    """
    found = installed_versions() if versions is None else versions
    for name, supported in BUILT_FOR.items():
        version = found.get(name)
        if version is not None and '.'.join(version.split('.')[:2]) not in supported:
            return f'{name} {version} is not a version the fast path was built for ({", ".join(supported)})'
    try:
        return _layout_problem()
    except Exception as exc:            # an internal that changed shape: refuse, never crash  # noqa: BLE001
        return f'probing the internals failed: {type(exc).__name__}: {exc}'


def select(requested: Transport, versions: Mapping[str, str | None] | None = None) -> tuple[Transport, str]:
    """The transport to run: the one requested, or ``rclpy`` and why when the fast path cannot run.

    Returns:
        (transport, '' or why the fast path was refused).
    """
    if requested is Transport.RCLPY:
        return requested, ''
    problem = fast_path_problem(versions)
    return (Transport.FAST, '') if problem is None else (Transport.RCLPY, problem)


def fast_transport(requested: str, status: StatusReporter) -> bool:
    """Whether a node runs the fast path: as its ``transport`` parameter asks, unless refused.

    A refusal is said on ``status`` (``transport_fallback``), and the node runs on rclpy.
    """
    transport, refused = select(Transport(requested))
    if refused:
        status.report(int(Level.WARN), NodeEvent.TRANSPORT_FALLBACK,
                      f'transport fast refused: {refused}; running on rclpy')
    return transport is Transport.FAST
