"""Offline: the node set's loop with injected faults, through the nodes' supervisors, in simulated time.

Not in the paper. The plant and the controller are the supervisors
(:mod:`cdpr_model.control.plant_supervisor`, :mod:`cdpr_model.control.controller_supervisor`) of
``cdpr_sim`` and ``cdpr_controller`` with the same physics and PID kernels; only the middleware is
replaced by a perfect one (carrying the ``cdpr`` messages or, given joint orders, ros2_control's
``joint_states`` and unnamed effort commands) that can be told to lose a message, to hold the
controller or the feed-forward process up, to kill the controller and start a new one, to deactivate
the controller and activate it again, or to press the operator's e-stop.
References travel as the nodes send them: asked for by the controller, answered by
:class:`cdpr_model.control.streaming.ReferenceStream` in messages of consecutive samples
(:func:`cdpr_model.control.streaming.sample_chunks`). Time is simulated: ``now`` advances
by dt_a per plant tick in free-run, and by dt_a per tick or per wait in lockstep.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from cdpr_model.control.controller_io import ControllerSettings, Outcome
from cdpr_model.control.controller_supervisor import ControllerSupervisor
from cdpr_model.control.events import Event, Report
from cdpr_model.control.joint_interface import JointOrder, JointReading, JointStateReader, effort_command
from cdpr_model.control.lifecycle import ControllerActivation
from cdpr_model.control.plant_supervisor import PlantSettings, PlantSupervisor
from cdpr_model.control.streaming import LOOKAHEAD, ReferenceRequest, ReferenceStream, sample_chunks
from cdpr_model.reference.scenario import Scenario
from cdpr_model.simulation.closed_loop import LoopInputs, reference_arrays
from cdpr_model.simulation.plant import PlantModel, actuate, plant_outputs

__all__ = ['Faults', 'SupervisedLog', 'simulate_supervised']

SETTLE = 2.0                    # s simulated past a restart or a rejoin when no tick count is given


@dataclass(frozen=True)
class Faults:
    """What goes wrong, when (simulated wall time, s; ticks for single messages)."""

    lost_commands: frozenset[int] = frozenset()   # ticks whose command is lost the first time it is sent
    lost_states: frozenset[int] = frozenset()     # ticks whose state is lost the first time it is published
    lost_references: frozenset[int] = frozenset() # ticks whose reference message (all of it) is lost once
    lost_requests: frozenset[int] = frozenset()   # the controller's requests lost (0: its first)
    feedforward_stall: tuple[float, float] | None = None  # (from, for): the feed-forward is not scheduled
    stall: tuple[float, float] | None = None      # (from, for): the controller process is not scheduled
    lost_at: float | None = None                  # the controller process dies
    back_at: float | None = None                  # a new controller process starts
    estop: tuple[float, float] | None = None      # (pressed, reset) e-stop of the plant
    # (deactivated, activated again): the controller's lifecycle (cdpr_model.control.lifecycle; cdpr only)
    inactive: tuple[float, float] | None = None


@dataclass(frozen=True)
class SupervisedLog:
    """What happened, one row per plant tick."""

    time: np.ndarray            # (K,), simulated wall time tick k was stepped at, s
    states: np.ndarray          # (K, size), plant state at tick k
    applied: np.ndarray         # (K, n), torque held over [k, k + 1] (the brakes' when braked), N m
    braked: np.ndarray          # (K,), bool: brakes engaged over [k, k + 1]
    tensions: np.ndarray        # (K, n), N, at tick k
    commands: dict[int, np.ndarray]   # first regular command computed per answered tick, N m
    reports: list[tuple[str, Report]] = field(default_factory=list)   # ('plant' | 'controller', report)

    @property
    def slack_ticks(self) -> np.ndarray:
        """Ticks at which some cable carried no tension."""
        return np.flatnonzero(np.any(self.tensions <= 0.0, axis=1))

    def events(self, event: Event) -> list[Report]:
        """The reports of one kind, in order."""
        return [r for _, r in self.reports if r.event is event]


def simulate_supervised(
    sc: Scenario,
    plant: PlantModel,
    inputs: LoopInputs,
    y0: np.ndarray,
    zeta0: np.ndarray,
    plant_settings: PlantSettings,
    controller_settings: ControllerSettings,
    faults: Faults = Faults(),
    brake_deceleration: float = 20.0,
    ticks: int = 0,
    time_limit: float = 0.0,
    lookahead: int = LOOKAHEAD,
    joint_orders: tuple[JointOrder, JointOrder] | None = None,
    max_state_age: float = 0.1,
    unexported: tuple[str, ...] = (),
) -> SupervisedLog:
    """Run the supervised loop over the inputs (held at their last sample past the end).

    Args:
        sc: the scenario (gains, delay).
        plant: the simulated plant.
        inputs: per-tick references.
        y0: plant state at tick 0.
        zeta0: torque held before the first delayed command, N m.
        plant_settings: the plant supervisor's parameters (mode, command timeout, waits).
        controller_settings: the controller supervisor's parameters (its mode should be the plant's).
        faults: what goes wrong.
        brake_deceleration: the plant's brakes, rad/s^2.
        ticks: plant ticks to simulate (0: the inputs, extended to SETTLE s past a restart or a rejoin).
        time_limit: stop at this simulated wall time even if ticks remain (0: 10 x the ticks' time + 60 s).
        lookahead: the feed-forward's, samples.
        joint_orders: ros2_control (plant settings with ``named_commands=False``): the orders of the joint
            states and of the effort commands; states are stamped when published and numbered by a
            :class:`JointStateReader`; commands carry no tick. None: the cdpr messages.
        max_state_age: ros2_control: the reader's, s.
        unexported: ros2_control: the joint state fields ('velocity', 'effort') the hardware does not
            export, NaN in every state as ``joint_state_broadcaster`` publishes them.

    Returns:
        The log (shorter than ``ticks`` if the time limit stopped a lockstep plant that waited).
    """
    dt = sc.gains.dt
    delay = sc.robot.control.delay_ticks
    n = plant.n
    last = len(inputs.time) - 1
    settle = int(round(SETTLE / dt))
    total = ticks or last + 1
    limit = time_limit or 10.0 * total * dt + 60.0

    reader: JointStateReader | None = None

    def new_controller() -> ControllerSupervisor:
        nonlocal reader
        reader = JointStateReader(sc.robot.joint_names, dt, max_state_age)
        return ControllerSupervisor(controller_settings, sc.gains, n, delay)

    if faults.inactive is not None and joint_orders is not None:
        raise ValueError('the inactive fault is simulated over the cdpr interface only')
    ps = PlantSupervisor(plant_settings, zeta0, 0.0)
    life = ControllerActivation(new_controller)
    ctl: ControllerSupervisor | None = life.activate()
    reports: list[tuple[str, Report]] = []
    queue: list[tuple[int, dict[str, list[float]], bool, float]] = []  # published (and when), not taken
    lost_c, lost_s = set(faults.lost_commands), set(faults.lost_states)
    lost_r, lost_q = set(faults.lost_references), set(faults.lost_requests)
    asked: ReferenceRequest | None = None        # the newest request the feed-forward has not served
    sender = ReferenceStream(lookahead)
    unread = np.zeros_like(inputs.q_ref)           # the arrays the PID law does not read are checked too
    references = reference_arrays(inputs, unread, unread, unread)
    requests = 0
    y = np.asarray(y0, dtype=float).copy()
    applied_before = np.asarray(zeta0, dtype=float).copy()        # over the interval that ended at tick k
    braked_before = False
    log_time, states, applied, braked, tensions = [], [], [], [], []
    commands: dict[int, np.ndarray] = {}
    now = 0.0
    published = -1

    recent: dict[int, tuple[dict[str, list[float]], bool]] = {}    # the newest states, to publish again
    tensions_now = np.zeros(n)                                      # at the newest published tick

    def publish(k: int) -> None:
        nonlocal tensions_now
        if k not in recent:
            out = plant_outputs(plant, y)
            tensions_now = out.tensions
            reports.extend(
                ('plant', r) for r in ps.observe(k, out.slack, out.tensions, out.end_stop, out.on_floor)
            )
            recent[k] = ({'position': out.q.tolist(), 'velocity': out.qd.tolist(),
                          'applied_torque': applied_before.tolist()}, braked_before)
            recent.pop(k - delay - 1, None)
        if ctl is None or not life.active:     # nobody reads it (a new process gets no old state)
            return
        if k in lost_s:
            lost_s.discard(k)
            return
        queue.append((k, *recent[k], now))

    def running(t: float) -> bool:
        if ctl is None or not life.active:
            return False
        return faults.stall is None or not faults.stall[0] <= t < faults.stall[0] + faults.stall[1]

    def deliver(outcome: Outcome, t: float) -> None:
        nonlocal total
        reports.extend(('controller', r) for r in outcome.reports)
        for r in outcome.reports:
            if r.event is Event.REJOINING and not ticks and ctl is not None and ctl.ramp is not None:
                total = max(total, r.tick + ctl.ramp.ticks + settle)
        for cmd in outcome.commands:
            if not cmd.safe_stop:
                commands.setdefault(cmd.tick, cmd.torque)
            if not cmd.safe_stop and cmd.tick in lost_c:
                lost_c.discard(cmd.tick)
                continue
            if joint_orders is None:
                got = ps.on_command(cmd.tick, cmd.torque.tolist(), cmd.safe_stop, t, '', cmd.brake)
            else:                                     # Float64MultiArray: the efforts alone
                torque = effort_command(joint_orders[1].from_robot(cmd.torque), joint_orders[1], ps.k)
                assert isinstance(torque, np.ndarray)
                got = ps.on_command(None, torque.tolist(), False, t, None)
            reports.extend(('plant', r) for r in got)

    def take(
        batch: list[tuple[int, dict[str, list[float]], bool, float]], t: float
    ) -> list[tuple[int, Mapping[str, list[float] | None], bool, None]]:
        """The states as the controller takes them (through the joint-state reader for ros2_control)."""
        if joint_orders is None:
            return [(k, a, b, None) for k, a, b, _ in batch]
        assert ctl is not None and reader is not None
        order = joint_orders[0]
        states: list[tuple[int, Mapping[str, list[float] | None], bool, None]] = []
        nan = [math.nan] * len(order.names)
        for _, a, _, stamp in batch:                  # JointState: no tick, no brake flag
            velocity = nan if 'velocity' in unexported else order.from_robot(a['velocity'])
            effort = nan if 'effort' in unexported else order.from_robot(a['applied_torque'])
            got = reader.read(order.names, order.from_robot(a['position']), velocity, effort, stamp, t,
                              ctl.last is not None)
            if isinstance(got, JointReading):
                states.append((got.tick, got.arrays, False, None))
                reports.extend(('controller', r) for r in got.reports)
            else:
                reports.extend(('controller', r) for r in got)
        return states

    def stream(t: float) -> None:
        nonlocal asked, requests
        assert ctl is not None
        req = ctl.reference_request(t)
        if req is not None:
            if requests not in lost_q:
                asked = req                          # depth 1: a newer request replaces an unserved one
            requests += 1
        stall = faults.feedforward_stall
        if asked is None or stall is not None and stall[0] <= t < stall[0] + stall[1]:
            return
        for first, arrays in sample_chunks(references, sender.on_request(asked, t)):
            lost = lost_r & set(range(first, first + len(arrays['q_ref']) // n))
            if lost:
                lost_r.difference_update(lost)
                continue
            deliver(ctl.on_reference(first, arrays, t), t)
        asked = None

    started = False
    while ps.k < total and now <= limit:
        if faults.lost_at is not None and ctl is not None and now >= faults.lost_at and \
                (faults.back_at is None or now < faults.back_at):
            ctl, queue, asked = None, [], None
        if faults.back_at is not None and ctl is None and now >= faults.back_at:
            ctl = life.sup = new_controller()         # a new process: engaged never before
            if not ticks:
                total = max(total, ps.k + settle)
        if faults.inactive is not None and ctl is not None:
            if life.active and faults.inactive[0] <= now < faults.inactive[1]:
                deliver(life.deactivate(), now)       # its last command asks for the brakes
                queue, asked = [], None
            elif not life.active and now >= faults.inactive[1]:
                ctl = life.activate()                 # a fresh supervisor: it engages through the rejoin
                if not ticks:
                    total = max(total, ps.k + settle)
        if faults.estop is not None:
            if now >= faults.estop[0] and now < faults.estop[1]:
                reports.extend(('plant', r) for r in ps.estop(now))
            elif now >= faults.estop[1]:
                reports.extend(('plant', r) for r in ps.estop_reset(now))
        if published < ps.k:
            publish(ps.k)
            published = ps.k
        if running(now):
            assert ctl is not None
            stream(now)
            batch, queue = queue, []
            if batch:
                deliver(ctl.on_states(take(batch, now), now), now)
            stream(now)
            deliver(ctl.check(now), now)
        if not started and ps.has_command:
            ps.start(now)
            started = True
        step = ps.tick(now) if started else None
        if step is None:  # waiting for the first command, or lockstep for the next
            now += dt
            check = ps.check_wait(now)
            reports.extend(('plant', r) for r in check.reports)
            for k in check.ticks:
                publish(k)
            continue
        reports.extend(('plant', r) for r in step.reports)
        log_time.append(now)
        states.append(y)
        tensions.append(tensions_now)                 # published: y is the state of tick ps.k
        y, held = actuate(plant, y, step.torque, brake_deceleration, dt)
        applied.append(held)
        braked.append(step.torque is None)
        applied_before, braked_before = held, step.torque is None
        now += dt
    empty = np.zeros((0, n))
    return SupervisedLog(np.array(log_time), np.array(states) if states else np.zeros((0, plant.state_size)),
                         np.array(applied) if applied else empty, np.array(braked, dtype=bool),
                         np.array(tensions) if tensions else empty, commands, reports)
