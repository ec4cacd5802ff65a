"""A lean wait loop for a node's per-tick subscriptions, with the executor for everything else.

rclpy's SingleThreadedExecutor rebuilds its whole wait set in Python at every wake-up (every
subscription, service, timer, QoS event handler of the node: about 20 entities for one of ours),
which cost about 100-250 us per message here, more than the physics of a tick. The hot path waits
on the few per-tick subscriptions alone, takes everything queued on them, and hands the rest of the
node (timers, services, parameters, slower topics) to the executor as often as its shortest timer,
at least every ``HOUSEKEEPING_PERIOD`` (:func:`housekeeping_period`).
The callbacks are the node's own, so behaviour is that of the executor, only with fewer wake-ups.
``rclpy.experimental.EventsExecutor`` would be the standard answer but hung here (see the README).

It uses rclpy's wait set binding (``rclpy.impl.implementation_singleton``), as rclpy's executors do, and
takes the per-tick messages serialized and decodes them itself (:mod:`cdpr_ros.cdr`).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from contextlib import ExitStack

from rclpy.callback_groups import CallbackGroup
from rclpy.executors import Executor, ExternalShutdownException, TimeoutException
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from rclpy.subscription import Subscription

from cdpr_ros import intra
from cdpr_ros.cdr import take_decoded
from cdpr_ros.polling import take_waiting

# Services, parameters and timers are served at least this often (s), and as often as the nodes'
# shortest timer asks (the free-run controller's watchdog: 20 ms by default): fast for a person or a
# launch script, rare for a 1 kHz loop (each time rclpy rebuilds the nodes' whole wait set in Python,
# 0.3-0.8 ms a node here, 1-2 ms for the four composed: every 20 ms that was a sixth of a composed run).
HOUSEKEEPING_PERIOD = 0.05


class HotPathGroup(CallbackGroup):
    """The callback group of a node's hot-path subscriptions: no executor serves them.

    The executor then neither wakes up for per-tick messages nor takes them itself (one whole wait-set
    rebuild per message). Their QoS event handlers share the group, so an incompatible QoS is reported by
    the publishers' side only.
    """

    def can_execute(self, entity: object) -> bool:
        """Never: the hot path takes these messages."""
        return False

    def beginning_execution(self, entity: object) -> bool:
        """Never."""
        return False

    def ending_execution(self, entity: object) -> None:
        """Nothing to release."""


def hot_group(enabled: bool) -> CallbackGroup | None:
    """A node's per-tick subscriptions' group: :class:`HotPathGroup` with a hot path, else the default."""
    return HotPathGroup() if enabled else None


def each(callback: Callable[[object], None]) -> Callable[[list], None]:
    """A batch callback that hands the messages to ``callback`` one by one."""
    def run(batch: list) -> None:
        for msg in batch:
            callback(msg)
    return run


def housekeeping_period(nodes: Sequence[Node]) -> float:
    """How often the executor must serve ``nodes``: their shortest timer, at most HOUSEKEEPING_PERIOD (s)."""
    periods = [t.timer_period_ns * 1e-9 for n in nodes for t in n.timers if not t.is_canceled()]
    return min([HOUSEKEEPING_PERIOD, *(p for p in periods if p > 0.0)])


def _housekeeping(executor: Executor) -> None:
    # Everything ready now, one callback at a time, as the executor would do it.
    while True:
        try:
            handler, _, _ = executor.wait_for_ready_callbacks(timeout_sec=0.0)
        except TimeoutException:
            return
        handler()
        if handler.exception() is not None:
            raise handler.exception()


class HotPath:
    """Serve ``subscriptions`` with a dedicated wait set; optionally run ``periodic`` on a wall-clock grid.

    Args:
        node: the node the subscriptions belong to.
        subscriptions: (subscription, callback(messages)) pairs served on every wake-up; the callback
            gets everything that was queued, oldest first (:func:`each` adapts a per-message one).
        period: if given, ``periodic()`` runs at t0 + k period (monotonic clock) from
            :meth:`start_periodic` on.
        periodic: the callback of ``period``.
    """

    def __init__(self, node: Node, subscriptions: Sequence[tuple[Subscription, Callable[[list], None]]],
                 period: float | None = None, periodic: Callable[[], None] | None = None) -> None:
        self.node = node
        self.subscriptions = list(subscriptions)
        bus = intra.active()
        # (subscription, callback, its in-process side or None): in a composition the bus delivers too
        owner = node.get_fully_qualified_name()
        self.entries = [(sub, callback,
                         bus.subscribe(sub.topic_name, owner, sub.msg_type) if bus is not None else None)
                        for sub, callback in self.subscriptions]
        self.period = period
        self.periodic = periodic
        self._next_tick: float | None = None

    def start_periodic(self) -> None:
        """Start the wall-clock grid now (the first call of ``periodic`` is one period from now)."""
        if self.period is None or self.periodic is None:
            raise ValueError('no periodic callback configured')
        self._next_tick = time.monotonic() + self.period

    def pending(self, sub: Subscription) -> list:
        """The messages waiting for ``sub`` now (in-process ones too), taken, not handed to its callback."""
        bus = intra.active()
        for entry_sub, _, local in self.entries:
            if entry_sub is sub and local is not None and bus is not None:
                batch = list(local.queue)
                local.queue.clear()
                return batch + bus.from_outside(local, take_waiting(sub, raw=True))
        return take_decoded(sub)

    def spin(self, executor: Executor) -> None:
        """Run until the context shuts down (then raise ExternalShutdownException, as executor.spin does).

        Args:
            executor: the executor the node was added to; it serves everything but the hot path.
        """
        spin_together([self], executor)


def spin_together(paths: Sequence[HotPath], executor: Executor) -> None:
    """Serve the hot paths of several nodes in one process with one wait set (composition).

    Every node is in ``executor``, which serves the rest of them as :meth:`HotPath.spin` does; each
    path's ``periodic`` keeps its own grid, and first gets what arrived for the hot paths before it. In a
    composition (:mod:`cdpr_ros.intra`) the in-process messages are delivered first, in publication
    order; at housekeeping the middleware's copies of them are dropped and messages of publishers outside
    the process delivered. Runs until the context shuts down.
    """
    context = paths[0].node.context
    bus = intra.active()
    entries = [entry for path in paths for entry in path.entries]
    local = [(side, callback) for _, callback, side in entries if side is not None]
    # subscriptions whose topic a node here publishes: read from the bus, their DDS copies at housekeeping
    own = [(sub, callback, side) for sub, callback, side in entries
           if bus is not None and side is not None and bus.own_topic(sub.topic_name)]
    waited = [(sub, callback) for sub, callback, side in entries
              if not (bus is not None and side is not None and bus.own_topic(sub.topic_name))]
    wait_set = _rclpy.WaitSet(len(waited), 0, 0, 0, 0, 0, context.handle) if waited else None
    next_housekeeping = 0.0
    while context.ok():
        now = time.monotonic()
        if now >= next_housekeeping:
            _housekeeping(executor)
            if bus is not None:
                bus.refresh(now)
                for sub, callback, side in own:
                    outside = bus.from_outside(side, take_waiting(sub, raw=True))
                    if outside:                # a publisher outside the process on this topic
                        callback(outside)
            next_housekeeping = now + housekeeping_period(executor.get_nodes())
        due = next((p for p in paths if p._next_tick is not None and now >= p._next_tick), None)
        if due is not None:
            assert due.period is not None and due.periodic is not None     # start_periodic() checked both
            # What arrived before the tick is its input: taken first, not after (a command that came
            # while the previous tick published its markers was else applied one tick late).
            _take(waited)
            while _deliver(local):
                pass
            due._next_tick = (due._next_tick or now) + due.period
            if due._next_tick < now:               # fell more than a period behind: skip, do not burst
                due._next_tick = now + due.period
            due.periodic()
            continue
        deadline = min([next_housekeeping] + [p._next_tick for p in paths if p._next_tick is not None])
        if _deliver(local):
            # the messages these callbacks publish in turn, until none is queued or something is due
            while time.monotonic() < deadline and _deliver(local):
                pass
            continue
        timeout = max(0.0, deadline - time.monotonic())
        if wait_set is None:                       # everything comes in-process: nothing to wait on
            time.sleep(timeout)
            continue
        with ExitStack() as stack:
            for sub, _ in waited:
                stack.enter_context(sub.handle)
            stack.enter_context(context.handle)  # type: ignore[arg-type]  # rclpy types it Optional; ok() said it is up
            wait_set.clear_entities()
            for sub, _ in waited:
                wait_set.add_subscription(sub.handle)
            wait_set.wait(int(timeout * 1e9))
        _take(waited)
    raise ExternalShutdownException()


def _take(waited: Sequence[tuple[Subscription, Callable[[list], None]]]) -> None:
    """Hand what waits in the middleware for each subscription to its callback (without waiting)."""
    for sub, callback in waited:
        batch = take_decoded(sub)
        if batch:
            callback(batch)


def _deliver(local: Sequence[tuple[intra.LocalSubscription, Callable[[list], None]]]) -> bool:
    """Hand every queued in-process message to its callback, queue by queue. True if there was any."""
    delivered = False
    for side, callback in local:
        if side.queue:
            batch = list(side.queue)
            side.queue.clear()
            callback(batch)
            delivered = True
    return delivered
