"""The controller's fault handling: PID commands (Eq. 6-8), safe torques or rejoin ramps (no middleware).

Not in the paper, whose loop never loses a message or a process. :class:`ControllerSupervisor` turns
actuator states and feed-forward references into commands, with every rule for bad input, stale data,
state gaps, tracking errors, braked drums and rejoins. The ``cdpr_controller`` node only converts
messages, calls it and publishes; :mod:`cdpr_model.study.outage` drives it in simulated time.
"""

from __future__ import annotations

import math
import operator
from collections import deque
from collections.abc import Mapping, Sequence
from typing import Any, NamedTuple

import numpy as np

from cdpr_model.control.controller import PidGains, PidState, pid_torque
from cdpr_model.control.controller_io import Command, ControllerSettings, Outcome, SafeBehaviour
from cdpr_model.control.controller_phase import ENGAGING, Observer, Phase, PhaseMachine, Stimulus
from cdpr_model.control.events import Event, Level, Mode, Report
from cdpr_model.control.rejoin import RejoinRamp, engage, rejoin_inputs
from cdpr_model.control.skipped_states import SkippedStates
from cdpr_model.control.streaming import ReferenceRequest, RequestPacer
from cdpr_model.control.tick_rate import TickRate
from cdpr_model.control.tracking_monitor import TrackingMonitor
from cdpr_model.control.tuning import RunTimeChanges
from cdpr_model.control.validation import check_arrays, check_samples


class _State(NamedTuple):
    tick: int
    q: np.ndarray
    qd: np.ndarray
    applied: np.ndarray | None    # None: the state carries no efforts (the torque last commanded stands in)
    braked: bool
    stamp: Any


class _Reference(NamedTuple):
    q_ref: np.ndarray
    qd_ref: np.ndarray
    qdd_rg: np.ndarray
    zeta_rg: np.ndarray
    zeta_f: np.ndarray


MAX_REFERENCES_AHEAD = 100_000   # feed-forward samples the controller stores ahead of the next it needs
WATCHDOG_EVENTS = frozenset({Event.STATE_STALE, Event.REFERENCE_STALE})


class ControllerSupervisor:
    """The PID loop of Eq. (6)-(8) with its fault handling, one command per actuator state.

    A state waits for the reference of its tick (the controller never invents one). Bad arrays are
    rejected by name. States queued while the process was held up: only the newest j_beta + 1 are
    answered. Engaging (the first state, the first after a stall or a stop of the watchdog, the first
    after the brakes held the drums) away from the reference starts a rejoin ramp
    (:mod:`cdpr_model.control.rejoin`); while the brakes hold the drums the command is the torque they apply,
    so that releasing them is bumpless. Free-run only, the watchdog (:meth:`check`): no state for
    ``state_timeout`` or a state waiting ``reference_timeout`` for its reference gives the safe torque.
    A joint error above ``max_error`` gives it too, until the error is back under.

    What it commands is its :attr:`phase`, moved only along the table of
    :mod:`cdpr_model.control.controller_phase`.
    """

    def __init__(
        self,
        settings: ControllerSettings,
        gains: PidGains,
        n: int,
        delay: int,
        ratio: int = 1,
        observer: Observer | None = None,
    ) -> None:
        """Start before the first state.

        Args:
            settings: the parameters.
            gains: PID gains and limits (dt = Delta t_a).
            n: winches.
            delay: j_beta, ticks.
            ratio: Delta t_a / Delta t_b (state tick k reads reference tick k ratio).
            observer: hears each phase transition (from, stimulus, to).
        """
        self.s = settings
        self.gains = gains
        self.n = n
        self.delay = delay
        self.ratio = ratio
        # States this far past the last command mean this process was held up for longer than a
        # stale state would be tolerated: the plant may have braked meanwhile.
        self.gap_ticks = math.ceil(settings.state_timeout / gains.dt)
        self.machine = PhaseMachine(observer)
        self.pid: PidState | None = None         # from the first engagement on
        self.ramp: RejoinRamp | None = None      # REJOINING (and SAFE on a tracking error during the ramp)
        self.refs: dict[int, _Reference] = {}
        self.pending: dict[int, _State] = {}
        self.pending_since: float | None = None
        self.newest_state = -1
        self.last: Command | None = None
        self.commanded: np.ndarray | None = None    # N m, the torque of the newest command (safe ones too)
        self.recent: deque[Command] = deque(maxlen=delay + 1)   # sent again for a repeated state
        self.last_state_time: float | None = None
        # SAFE's cause (STATE_STALE, REFERENCE_STALE or TRACKING_ERROR), kept through BRAKED until the
        # PID law runs again, when RESUMED is said
        self.outage: Event | None = None
        self.estopped = False            # ros2_control: this controller's own e-stop (the brake line's)
        self.hold_torque = np.zeros(n)
        self.state_publishers: tuple[str, ...] = ()
        self.skipped = SkippedStates(max(1, round(settings.report_period / gains.dt)))
        self.pacer = RequestPacer()
        self.ref_floor = 0                   # references before this tick were used or are too old
        self.rate = TickRate()
        self.changes = RunTimeChanges()      # gains and max_error asked for at run time
        self.monitor = TrackingMonitor(max(1, round(settings.state_period / gains.dt)))   # controller_state

    # -- inputs

    def on_reference(
        self, tick: int, arrays: Mapping[str, Sequence[float] | np.ndarray], now: float
    ) -> Outcome:
        """Feed-forward references of ticks ``tick``, ``tick + 1``, ... (:func:`check_samples`).

        Every array of :data:`REFERENCE_ARRAYS`, ``k n`` values: sample j of winch i at ``j n + i``.
        """
        out = Outcome()
        k, bad = check_samples('reference', tick, arrays, self.n)
        if bad is not None:
            out.reports.append(bad)
            return out
        rows = [np.array(arrays[f], dtype=float).reshape(k, self.n)
                for f in ('q_ref', 'qd_ref', 'qdd_rg', 'zeta_rg', 'zeta_f')]
        ahead = self.ref_floor + MAX_REFERENCES_AHEAD
        for t, parts in enumerate(zip(*rows, strict=True), start=tick):
            if not self.ref_floor <= t < ahead:
                continue                        # used already, or beyond what is ever kept (bounded store)
            ref = _Reference._make(parts)
            self.refs[t] = ref
            if t % self.ratio == 0 and t // self.ratio in self.pending:
                st = self.pending[t // self.ratio]
                if self.s.mode is Mode.FREE_RUN or self.last is None or st.tick == self.last.tick + 1:
                    self._unpend(st.tick)
                    self._compute(st, ref, now, out)
                    self._drain(now, out)
        return out

    def on_states(
        self, states: Sequence[tuple[int, Mapping[str, Sequence[float] | None], bool, Any]], now: float
    ) -> Outcome:
        """Actuator states, oldest first: (tick, arrays of :data:`STATE_ARRAYS`, braked, stamp) each.

        ``applied_torque`` may be None (hardware that exports no effort): the torque this controller
        commanded last stands in for it, and before its first command the reference's zeta_rg.

        The plant applies the command of state k over [k + j_beta, k + j_beta + 1]: one for an older
        state than the newest j_beta + 1 would come after its interval and close the loop on stale
        measurements (measured: a restarted controller answering 0.5 s of backlog shook CREATOR's
        cables slack). In lockstep at most j_beta + 1 states are ever outstanding.
        """
        out = Outcome()
        valid = []
        for tick, arrays, braked, stamp in states:
            effort = arrays['applied_torque']        # alone of the three, it may be None
            given = arrays if effort is not None else {k: v for k, v in arrays.items() if v is not None}
            if len(given) < len(arrays) - (effort is None):
                bad: Report | None = Report(Event.INPUT_REJECTED, Level.ERROR,
                                            f'actuator state tick {tick}: no position or velocity', tick)
            else:
                bad = check_arrays('actuator state', tick, given, self.n)    # type: ignore[arg-type]
            if bad is not None:
                out.reports.append(bad)
                continue
            valid.append(
                _State(
                    tick,
                    np.array(arrays['position'], dtype=float),
                    np.array(arrays['velocity'], dtype=float),
                    np.array(effort, dtype=float) if effort is not None else None,
                    bool(braked),
                    stamp,
                )
            )
        keep = self.delay + 1
        if len(valid) > keep:
            self.skipped.skip(valid[0].tick, valid[-keep - 1].tick, len(valid) - keep)
        if valid and (skipped := self.skipped.report(valid[-1].tick)) is not None:
            out.reports.append(skipped)
        for st in valid[-keep:]:
            self._handle_state(st, now, out)
        return out

    def check(self, now: float) -> Outcome:
        """The free-run watchdog (call it periodically, after taking every queued input)."""
        out = Outcome()
        if (
            self.s.mode is not Mode.FREE_RUN or not self.s.watchdog or self.last is None
        ):  # armed by the first command
            return out
        if self.last_state_time is not None and now - self.last_state_time > self.s.state_timeout:
            self._safe(
                Event.STATE_STALE, f'no actuator state for {now - self.last_state_time:.3f} s', None, out
            )
        elif self.pending_since is not None and now - self.pending_since > self.s.reference_timeout:
            tick = max(self.pending)
            self._safe(
                Event.REFERENCE_STALE,
                f'no reference for tick {tick} after {now - self.pending_since:.3f} s',
                tick,
                out,
            )
        return out

    def estop(self) -> list[Report]:
        """ros2_control: the e-stop (no plant node): the brake line, and each state answered as braked."""
        if self.estopped:
            return []
        self.estopped, tick = True, max(self.newest_state, 0)
        return [Report(Event.ESTOP, Level.WARN, f'e-stop at tick {tick}: brakes on until estop_reset', tick)]

    def estop_reset(self) -> list[Report]:
        """Release this controller's e-stop: the brake line releases, and the next state engages afresh."""
        if not self.estopped:
            return []
        self.estopped = False
        tick = max(self.newest_state, 0)
        return [Report(Event.ESTOP_RESET, Level.OK, f'e-stop released at tick {tick}: rejoining', tick)]

    def check_publishers(self, names: Sequence[str]) -> list[Report]:
        """The graph's publishers of actuator states: a report when more than one node publishes them."""
        found = tuple(sorted(set(names)))
        if len(found) < 2 or found == self.state_publishers:
            return []
        self.state_publishers = found
        return [
            Report(
                Event.MULTIPLE_STATE_PUBLISHERS,
                Level.WARN,
                f'{", ".join(found)} all publish actuator states: states from any of them are taken',
                0,
            )
        ]

    def diagnostic_values(self, now: float) -> dict[str, object]:
        """The controller's key values for ``/diagnostics`` at wall time ``now`` (s)."""
        return {
            'mode': self.s.mode.value, 'newest state tick': self.newest_state,
            'tick rate (1/s)': self.rate.update(self.newest_state, now),
            'phase': self.phase.value, 'tracking': self.phase is Phase.TRACKING,
            'outage': self.outage.value if self.outage is not None else '',
            'rejoining': self.phase is Phase.REJOINING,
            'references held': len(self.refs),
            'saturation count': int(self.last.saturation_count) if self.last is not None else 0,
        }

    def reference_request(self, now: float) -> ReferenceRequest | None:
        """The references to ask the feed-forward for, when a request is due (:mod:`.streaming`).

        The present tick is the next state to answer: in lockstep the one after the last answered, in
        free-run the oldest waiting for its reference, else the one after the newest. The request names
        the first reference from there on that this controller does not hold.
        """
        if self.newest_state < 0:
            return None                 # which tick is present is known from the first state on
        answered = -1 if self.last is None else self.last.tick
        if self.s.mode is Mode.LOCKSTEP and self.last is not None:
            present = answered + 1
        elif self.pending:
            present = min(self.pending)
        else:
            present = max(self.newest_state, answered) + 1
        if not self.pacer.due(present, now):
            return None
        needed = present * self.ratio
        while needed in self.refs:
            needed += 1
        return ReferenceRequest(present * self.ratio, needed)

    @property
    def phase(self) -> Phase:
        """What this controller commands now."""
        return self.machine.phase

    @property
    def saturations(self) -> int:
        """Winch-ticks clamped so far."""
        return self.pid.saturations if self.pid is not None else 0

    # -- internals

    def _handle_state(self, st: _State, now: float, out: Outcome) -> None:
        self.last_state_time = now
        lockstep = self.s.mode is Mode.LOCKSTEP
        if st.tick > self.newest_state:
            self.newest_state = st.tick
            if not lockstep:
                for t in [t for t in self.pending if t < self.newest_state - self.delay]:
                    del self.pending[t]         # waiting for a reference but already too old to act on
                if not self.pending:
                    self.pending_since = None
        if self.last is not None and st.tick <= self.last.tick:
            # The plant repeats a state until it hears a command: answer again (the commands it may
            # still need too), never integrate twice.
            if st.tick == self.last.tick:
                out.commands.extend(self.recent)
            return
        ref = self.refs.get(st.tick * self.ratio)
        # Lockstep answers every tick in order, as the offline loop does: a state past a missing one
        # waits for it (the plant publishes the states a missing command may answer again).
        if ref is None or lockstep and self.last is not None and st.tick > self.last.tick + 1:
            self.pending[st.tick] = st
            if self.pending_since is None:
                self.pending_since = now
            return
        self._compute(st, ref, now, out)
        self._drain(now, out)

    def _drain(self, now: float, out: Outcome) -> None:
        """Lockstep: answer the waiting states that are next in order and have their reference."""
        while self.s.mode is Mode.LOCKSTEP and self.last is not None:
            nxt = self.pending.get(self.last.tick + 1)
            ref = None if nxt is None else self.refs.get(nxt.tick * self.ratio)
            if nxt is None or ref is None:
                return
            self._unpend(nxt.tick)
            self._compute(nxt, ref, now, out)

    def _unpend(self, tick: int) -> None:
        """A waiting state is answered: with the last one goes the wait's start (the watchdog's clock)."""
        del self.pending[tick]
        if not self.pending:
            self.pending_since = None

    def _send(self, cmd: Command, out: Outcome) -> None:
        self.last = cmd
        self.commanded = cmd.torque
        self.recent.append(cmd)
        out.commands.append(cmd)

    def _applied(self, st: _State, ref: _Reference) -> np.ndarray:
        """What the winches apply at ``st``: its efforts, else the torque commanded last, else zeta_rg."""
        if st.applied is not None:
            return st.applied
        return self.commanded if self.commanded is not None else ref.zeta_rg

    def _safe(self, event: Event, why: str, tick: int | None, out: Outcome) -> None:
        self.machine.go(Stimulus.ERROR_OVER if event is Event.TRACKING_ERROR else Stimulus.WATCHDOG)
        if self.outage is not event:
            self.outage = event
            out.reports.append(
                Report(
                    event,
                    Level.WARN,
                    f'{why}: commanding {self.s.safe_behaviour.value} torque',
                    tick if tick is not None else 0,
                )
            )
        torque = self.hold_torque.copy() if self.s.safe_behaviour is SafeBehaviour.HOLD else np.zeros(self.n)
        tmax = self.gains.torque_max
        sat = np.abs(torque) > tmax                 # like every command: never beyond the actuators' limit
        if tick is None:
            tick = self.last.tick if self.last is not None else 0
        cmd = Command(int(tick), np.clip(torque, -tmax, tmax), sat, self.saturations, safe_stop=True)
        if event is Event.TRACKING_ERROR:
            self._send(cmd, out)                 # it answers a state: the tick is accounted for
        else:
            self.commanded = cmd.torque
            out.commands.append(cmd)

    def _engage(self, st: _State, ref: _Reference, out: Outcome) -> None:
        count = self.saturations
        self.ramp, integral = engage(
            st.q,
            ref.q_ref,
            self._applied(st, ref),
            ref.zeta_rg,
            ref.zeta_f,
            self.gains,
            self.s.rejoin_speed,
            self.s.rejoin_tolerance,
            st.tick,
            st.qd,
            self.s.rejoin_deceleration,
        )
        self.pid = PidState(integral, count)
        self.machine.go(Stimulus.ENGAGE_ON if self.ramp is None else Stimulus.ENGAGE_AWAY)
        if self.ramp is not None:
            worst = float(np.max(np.abs(self.ramp.offset)))
            out.reports.append(
                Report(
                    Event.REJOINING,
                    Level.WARN,
                    f'engaging at tick {st.tick} {worst:.4f} rad from the '
                    f'reference: joining it over {self.ramp.ticks * self.gains.dt:.3f} s',
                    st.tick,
                    (('offset_rad', worst), ('ramp_s', self.ramp.ticks * self.gains.dt)),
                )
            )

    def _compute(self, st: _State, ref: _Reference, now: float, out: Outcome) -> None:
        self.s = self.changes.settings(self.s, st.tick, out.reports)
        g = self.gains
        gap = (self.outage is None and self.pid is not None and self.last is not None
               and st.tick - self.last.tick > self.gap_ticks)
        if gap:
            assert self.last is not None
            # Measured: carrying on after a 0.7 s SIGSTOP, with the integrator and reference of before
            # against drums the brakes were stopping, slackened all three CREATOR cables again and again.
            out.reports.append(
                Report(
                    Event.STATE_GAP,
                    Level.WARN,
                    f'{st.tick - self.last.tick} ticks since the last '
                    f'command (tick {self.last.tick}): this process was held up; engaging afresh',
                    st.tick,
                )
            )
        if st.braked or self.estopped:
            # The brakes hold the drums (e-stop, or no command for command_timeout): command the torque they
            # apply, so that their release is bumpless, and engage afresh on the first free tick.
            self.machine.go(Stimulus.BRAKED)
            applied = self._applied(st, ref)
            sat = np.abs(applied) > g.torque_max
            self.hold_torque = ref.zeta_rg
            self._send(
                Command(
                    st.tick,
                    np.clip(applied, -g.torque_max, g.torque_max),
                    sat,
                    self.saturations,
                    stamp=st.stamp,
                ),
                out,
            )
            return
        if gap or self.phase in ENGAGING or self.outage in WATCHDOG_EVENTS:
            again = self.pid is not None                 # not the first engagement of this process
            self._engage(st, ref, out)
            if again and self.ramp is None:
                # on the reference already: tracking again at once (each disengagement ends in one
                # 'rejoined', with or without a ramp, so a monitor knows when tracking is back)
                out.reports.append(
                    Report(
                        Event.REJOINED,
                        Level.OK,
                        f'tracking the feed-forward reference from tick {st.tick} (within rejoin_tolerance)',
                        st.tick,
                    )
                )
        q_ref, qd_ref, qdd_rg, zeta_rg, zeta_f = ref.q_ref, ref.qd_ref, ref.qdd_rg, ref.zeta_rg, ref.zeta_f
        if self.ramp is not None:
            b = rejoin_inputs(self.ramp, st.tick, q_ref, qd_ref, qdd_rg, zeta_rg, zeta_f, g.dt)
            q_ref, qd_ref, qdd_rg, zeta_rg, zeta_f = b.q_ref, b.qd_ref, b.qdd_rg, b.zeta_rg, b.zeta_f
            if self.ramp.finished(st.tick):
                self.ramp = None
                self.machine.go(Stimulus.RAMP_DONE)
                out.reports.append(
                    Report(
                        Event.REJOINED,
                        Level.OK,
                        f'tracking the feed-forward reference from tick {st.tick}',
                        st.tick,
                    )
                )
        err = max(map(abs, map(operator.sub, q_ref.tolist(), st.q.tolist())))
        self.monitor.observe(st.tick, q_ref, st.q, err)
        if err > self.s.max_error:
            # e.g. a blocked platform: pulling harder would only load the cables more
            if self.outage is not Event.TRACKING_ERROR:
                self.hold_torque = zeta_rg
            self._safe(
                Event.TRACKING_ERROR,
                f'joint error {err:.3f} rad > max_error {self.s.max_error} rad',
                st.tick,
                out,
            )
            return
        if self.outage is not None:
            out.reports.append(
                Report(Event.RESUMED, Level.OK, f'fresh data at tick {st.tick}: PID law again', st.tick)
            )
            self.outage = None
        if self.phase is Phase.SAFE:                     # a tracking error's: the error is back under
            self.machine.go(Stimulus.ERROR_UNDER if self.ramp is None else Stimulus.ERROR_UNDER_RAMPING)
        self.pending_since = now if self.pending else None
        self.hold_torque = zeta_rg
        assert self.pid is not None
        self.gains = g = self.changes.gains(g, self.pid, q_ref - st.q, qd_ref - st.qd, st.tick, out.reports)
        zeta, sat = pid_torque(g, self.pid, st.q, st.qd, q_ref, qd_ref, qdd_rg, zeta_rg, zeta_f)
        self._send(Command(st.tick, zeta, sat, self.pid.saturations, stamp=st.stamp), out)
        # the samples of this tick and of every older one (skipped in free-run) are never needed again
        base = st.tick * self.ratio
        for k in range(min(self.ref_floor, base), base + self.ratio):
            self.refs.pop(k, None)
        self.ref_floor = base + self.ratio
