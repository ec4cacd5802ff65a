"""Managed nodes (``rclpy.lifecycle``): ``configure`` builds a node, ``activate``, ``deactivate`` its hooks.

With ``managed: false`` (the default) a node configures and activates itself at start, as the nodes always
did: a bad parameter ends the process with exit code 2. With ``managed: true`` it waits in
``unconfigured`` for a lifecycle manager (``ros2 lifecycle set``, Nav2's ``lifecycle_manager``):

- ``configure`` loads and checks the robot and the parameters; a bad one is FAILURE, its reason on
  ``status`` (``configure_failed``) and in the log, and the node stays unconfigured;
- ``activate`` and ``deactivate`` call the node's :meth:`ManagedNode.on_active` and
  :meth:`ManagedNode.on_inactive` (what they mean for each node: its module's docstring);
- ``cleanup`` destroys what the node created since it started (its ``status`` and lifecycle services
  stay); ``shutdown`` and error processing deactivate first.

The rules about brakes are the core's (:mod:`cdpr_model.control.lifecycle`). A managed node's data path
is the executor's: the hot path of ``transport: fast`` (:mod:`cdpr_ros.hot_path`) is built at start-up,
before any transition, so a managed node runs on rclpy and says so on ``status``.
"""

from __future__ import annotations

from collections.abc import Collection, Sequence
from typing import Any

from rclpy.lifecycle import LifecycleNode, LifecycleState, TransitionCallbackReturn

from cdpr_msgs.msg import Status
from cdpr_ros.params import Param, ParameterError, declare
from cdpr_ros.status import ANSWERS, Code, NodeEvent, StatusReporter
from cdpr_ros.transport import fast_transport

__all__ = ['ManagedNode']

# a node's entity lists, and the method that destroys one of each (waitables: see _destroy_created)
_DESTROY = {'publishers': 'destroy_publisher', 'subscriptions': 'destroy_subscription',
            'clients': 'destroy_client', 'services': 'destroy_service', 'timers': 'destroy_timer',
            'guards': 'destroy_guard_condition'}
SUCCESS, FAILURE = TransitionCallbackReturn.SUCCESS, TransitionCallbackReturn.FAILURE


class ManagedNode(LifecycleNode):
    """A lifecycle node built by :meth:`build`; its ``status`` lives as long as the node."""

    def __init__(self, name: str, params: Sequence[Param], answers: Collection[Code] = ANSWERS) -> None:
        """Declare ``params`` (``managed`` among them); unmanaged, build and activate now."""
        super().__init__(name)
        self.p: dict[str, Any] = declare(self, params)
        self.managed = bool(self.p['managed'])
        self.status = StatusReporter(self, '', None, answers)
        self.active = False
        self.hot_path: Any = None
        self._base = self._entities()          # the node's own; cleanup destroys every other one
        self.configured = False
        if not self.managed:
            self._configure()              # a ParameterError ends the process (exit code 2)
            self.trigger_configure()
            if self.activate_at_start():
                self.trigger_activate()

    # -- what a node defines

    def build(self) -> None:
        """Load and check the robot and parameters, create the node's entities (ParameterError: bad)."""
        raise NotImplementedError

    def on_active(self) -> None:
        """The node's work starts (``activate``)."""

    def on_inactive(self) -> None:
        """The node's work stops (``deactivate``, and before ``shutdown`` or on an error)."""

    def release(self) -> None:
        """What ``cleanup`` frees besides the node's entities (threads, files)."""

    def activate_at_start(self) -> bool:
        """Unmanaged: activate at start (the plant's ``autostart`` may say no)."""
        return True

    def data_path(self, requested: str) -> bool:
        """Whether the node runs the hot path: as ``transport`` asks, unmanaged only."""
        if not self.managed:
            return fast_transport(requested, self.status)
        if requested == 'fast':
            self.status.report(Status.OK, NodeEvent.TRANSPORT_FALLBACK, 'managed: the executor serves the '
                               'per-tick data (the hot path is built at start-up only)')
        return False

    # -- the transitions

    def _entities(self) -> dict[str, list[Any]]:
        found = {kind: list(getattr(self, kind)) for kind in _DESTROY}
        found['waitables'] = list(self.waitables)
        return found

    def _configure(self) -> None:
        self.build()
        self.configured = True

    def on_configure(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Build the node, unless it was built at start (unmanaged)."""
        if self.configured:
            return SUCCESS
        try:
            self._configure()
        except ParameterError as exc:
            self._destroy_created()
            self.status.report(Status.ERROR, NodeEvent.CONFIGURE_FAILED, f'configure failed: {exc}')
            return FAILURE
        return SUCCESS

    def on_activate(self, state: LifecycleState) -> TransitionCallbackReturn:
        """The node's work starts."""
        self.active = True
        self.on_active()
        self.status.report(Status.OK, NodeEvent.ACTIVATED, 'active')
        return SUCCESS

    def on_deactivate(self, state: LifecycleState) -> TransitionCallbackReturn:
        """The node's work stops."""
        self._stop('inactive')
        return SUCCESS

    def on_cleanup(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Destroy what configure created (not with a hot path: it holds them until the process ends)."""
        if self.hot_path is not None:
            self.status.report(Status.ERROR, NodeEvent.CONFIGURE_FAILED, 'cleanup refused: the hot path '
                               '(transport fast, unmanaged) holds the entities; run with managed:=true')
            return FAILURE
        self._destroy_created()
        self.status.report(Status.OK, NodeEvent.DEACTIVATED, 'unconfigured: cleaned up')
        return SUCCESS

    def on_shutdown(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Stop first if active; the process then ends the node."""
        self._stop('finalized')
        return SUCCESS

    def on_error(self, state: LifecycleState) -> TransitionCallbackReturn:
        """A transition raised: stop, destroy what configure created, and go back to unconfigured."""
        self._stop('error processing')
        if self.hot_path is None:
            self._destroy_created()
        return SUCCESS

    def _stop(self, then: str) -> None:
        if self.active:
            self.on_inactive()
            self.active = False
            self.status.report(Status.WARN, NodeEvent.DEACTIVATED, then)

    def _destroy_created(self) -> None:
        now, self.configured = self._entities(), False
        created = {kind: [e for e in now[kind] if e not in self._base[kind]] for kind in now}
        for kind, method in _DESTROY.items():
            for entity in created[kind]:
                getattr(self, method)(entity)
        for waitable in created['waitables']:
            if waitable in list(self.waitables):
                destroy_waitable = getattr(waitable, 'destroy', None)
                if destroy_waitable is not None:
                    destroy_waitable()
                else:
                    self.remove_waitable(waitable)
        self.status.listeners.clear()
        self.release()
