"""``ros2 run cdpr_controller pid_controller``: the PID torque loop of Eq. (6)-(8) at Delta t_a.

On each ``actuator_state`` (tick beta) it takes the feed-forward reference of that tick from
``feedforward_reference`` (held per tick, Sec. 3.1.3), computes zeta_m with
:func:`cdpr_model.controller.pid_torque` and publishes a ``TorqueCommand`` for tick beta; the plant
applies it j_beta ticks later. A state whose reference has not arrived yet waits for it (lockstep
and free-run alike: the controller never invents a reference). The integrator starts bumpless from
the torque the actuators report holding.

Safety: a state or reference with a non-finite value or the wrong size is dropped and reported
(``input_rejected``). A wall-clock watchdog checks every ``watchdog_period``: if no actuator state
arrived for ``state_timeout`` s, or a state waits longer than ``reference_timeout`` s for its
reference, the controller publishes the ``safe_behaviour`` torque (``hold``: the torque balancing the
last known static tensions, -chi tau_rg; ``zero``: no torque) for the newest state tick and reports
``state_stale`` or ``reference_stale``; it resumes the PID law on the next fresh state and reference.

Engaging (the first state of a run, or the first fresh one after a watchdog stop) on joints more than
``rejoin_tolerance`` away from the reference, as a controller restarted mid-motion does, every input
of the PID law (reference angles, speeds and accelerations, torque set-point, friction term) starts on
the winches as they are, under the torque the actuators report (the brakes' when braked), drums still
turning brought to rest at ``rejoin_deceleration``, and blends into the feed-forward one at
``rejoin_speed`` (:mod:`cdpr_model.rejoin`; status ``rejoining``, then ``rejoined``): the first
command equals the applied torque. While tracking, a joint error
above ``max_error`` (say, the platform is blocked) switches to the safe behaviour
(``tracking_error``) until the error is back under it. A state more than ``state_timeout`` of ticks
past the last command (this process was stopped or starved, the plant may have braked meanwhile)
engages afresh the same way (``state_gap``).

Timing: ``mode`` sets how actuator states are read: reliably and in order in lockstep (every tick is
answered, as the offline loop does), best effort in free-run (only the newest state matters, and a
reliable reader would wait for a lost one's repair; :func:`cdpr_ros.qos.per_tick_input`). States and
references are served on the hot path (:mod:`cdpr_ros.hot_path`) under SCHED_FIFO
(:mod:`cdpr_ros.realtime`); of a batch of states queued while the process was held up only the newest
j_beta + 1 are answered (``states_skipped``), since a command for an older one would come too late.
"""

from __future__ import annotations

import math
import time

import numpy as np
from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from cdpr_model.controller import PidGains, PidState, pid_torque
from cdpr_model.rejoin import RejoinRamp, engage, rejoin_inputs
from cdpr_msgs.msg import ActuatorState, FeedforwardReference, Status, TorqueCommand
from cdpr_ros.node_main import run_node
from cdpr_ros.hot_path import HotPath, each
from cdpr_ros.params import HOT_PATH, MODE, ROBOT, Param, declare, load_robot_param
from cdpr_ros.polling import take_waiting
from cdpr_ros.realtime import REALTIME_PRIORITY, make_realtime
from cdpr_ros.qos import CONTROL, per_tick_input
from cdpr_ros.status import StatusReporter

PARAMS = [
    ROBOT,
    MODE,
    HOT_PATH,
    REALTIME_PRIORITY,
    Param('watchdog', True, 'enable the wall-clock watchdog (off for lockstep runs, where the plant waits anyway)'),
    Param('state_timeout', 0.25, 'actuator state older than this (wall clock) triggers the safe behaviour', 's', low=0.001, high=60.0),
    Param('reference_timeout', 0.5, 'a state waiting this long (wall clock) for its reference triggers it too', 's',
          low=0.001, high=60.0),
    Param('watchdog_period', 0.02, 'how often the watchdog looks', 's', low=0.001, high=10.0),
    Param('max_error', 2.0, 'a joint error |q_ref - q| above this stops tracking (safe behaviour) until it is back under',
          'rad', low=1e-6, high=1e6),
    Param('rejoin_speed', 2.0, 'engaging away from the reference: peak joint speed at which the offset is removed', 'rad/s',
          low=1e-6, high=1e4),
    Param('rejoin_tolerance', 1e-3, 'engaging closer than this to the reference: no rejoin ramp', 'rad', low=0.0, high=1e3),
    Param('rejoin_deceleration', 5.0, 'engaging on moving winches: the rate their motion is brought to rest at while '
          'the reference is blended in', 'rad/s^2', low=1e-3, high=1e6),
    Param('safe_behaviour', 'hold', 'torque while data is stale: hold = balance the last static tensions, zero = none',
          choices=('hold', 'zero')),
]


# Every array of a reference is checked, the ones the PID law does not read too: a NaN anywhere
# means the sender is broken, and its other numbers cannot be trusted either.
REFERENCE_ARRAYS = ('q_ref', 'qd_ref', 'q_rg', 'qd_rg', 'qdd_rg', 'zeta_rg', 'zeta_f', 'tensions')


class PidControllerNode(Node):
    """Feedback loop node."""

    def __init__(self) -> None:
        super().__init__('pid_controller')
        self.p = declare(self, PARAMS)
        robot = load_robot_param(self.p['robot'])
        c = robot.control
        self.gains = PidGains(c.kp, c.kd, c.ki, robot.actuator.inertia, robot.actuator.torque_max, c.dt_feedback)
        self.ratio = int(round(c.dt_feedback / c.dt_feedforward))
        self.n = robot.n_cables
        # Compile (or load) the PID kernel now, not on the first tick of a run.
        z = np.zeros(self.n)
        pid_torque(self.gains, PidState(z.copy()), z, z, z, z, z, z, z)
        self.state: PidState | None = None
        self.ramp: RejoinRamp | None = None
        self.dt = c.dt_feedback
        self.delay = c.delay_ticks
        # States this far past the last command mean this process was held up (stopped, starved) for
        # longer than a stale state would be tolerated: the plant may have braked meanwhile.
        self.gap_ticks = math.ceil(self.p['state_timeout'] / self.dt)
        self.newest_state = -1
        self.refs: dict[int, FeedforwardReference] = {}
        self.pending: dict[int, ActuatorState] = {}
        self.last: TorqueCommand | None = None
        self.last_state_wall: float | None = None
        self.pending_since: float | None = None
        self.stale = ''
        self.hold_torque = np.zeros(self.n)
        self.status = StatusReporter(self)
        self.pub = self.create_publisher(TorqueCommand, 'torque_command', CONTROL)
        self.state_sub = self.create_subscription(ActuatorState, 'actuator_state', self._on_state, per_tick_input(self.p['mode']))
        self.ref_sub = self.create_subscription(FeedforwardReference, 'feedforward_reference', self._on_reference, CONTROL)
        self.hot_path = HotPath(self, [(self.state_sub, self._on_states), (self.ref_sub, each(self._store_reference))]) \
            if self.p['hot_path'] else None
        self.create_timer(self.p['watchdog_period'], self._watchdog, clock=Clock(clock_type=ClockType.STEADY_TIME))
        refused = make_realtime(int(self.p['realtime_priority']))
        if refused:
            self.status.report(Status.WARN, 'realtime_unavailable', refused)
        self.status.report(Status.OK, 'ready', f'robot {robot.name}: Kp {c.kp}, Kd {c.kd}, Ki {c.ki}')

    def _valid(self, kind: str, tick: int, arrays: dict[str, object]) -> bool:
        # Plain-Python checks: for 3-8 values they cost a tenth of the numpy ones, on every message.
        for name, values in arrays.items():
            if len(values) != self.n or not all(map(math.isfinite, values)):
                self.status.report(Status.ERROR, 'input_rejected',
                                   f'{kind} tick {tick}: {name} must be {self.n} finite numbers, got {list(values)}', tick)
                return False
        return True

    def _on_reference(self, msg: FeedforwardReference) -> None:
        self._store_reference(msg)
        # References come in bursts ahead of time: take the rest of the burst now, not one wake-up each.
        self._take_references()

    def _take_references(self) -> None:
        for m, _ in take_waiting(self.ref_sub):
            self._store_reference(m)

    def _store_reference(self, msg: FeedforwardReference) -> None:
        tick = int(msg.tick)
        if not self._valid('reference', tick, {f: getattr(msg, f) for f in REFERENCE_ARRAYS}):
            return
        self.refs[tick] = msg
        if tick % self.ratio == 0 and tick // self.ratio in self.pending:
            self._compute(self.pending.pop(tick // self.ratio), msg)

    def _on_states(self, batch: list[ActuatorState]) -> None:
        """States queued while this process was busy or not scheduled: only the newest still matter.

        The plant applies the command of state k over [k + j_beta, k + j_beta + 1]; a command for an
        older state arrives after its interval and would close the loop on stale measurements (measured:
        a restarted controller answering 0.5 s of backlog shook CREATOR's cables slack). In lockstep at
        most j_beta + 1 states are ever outstanding, so lockstep runs never skip one.
        """
        valid = [m for m in batch if self._valid_state(m)]         # every bad one is reported
        keep = self.delay + 1
        if len(valid) > keep:
            old = valid[:-keep]
            self.status.report(Status.WARN, 'states_skipped', f'{len(old)} queued actuator states (ticks {old[0].tick}..'
                               f'{old[-1].tick}) skipped: commands from them would come too late', int(valid[-1].tick))
        for msg in valid[-keep:]:
            self._handle_state(msg)

    def _valid_state(self, msg: ActuatorState) -> bool:
        return self._valid('actuator state', int(msg.tick), {'position': msg.position, 'velocity': msg.velocity,
                                                             'applied_torque': msg.applied_torque})

    def _on_state(self, msg: ActuatorState) -> None:
        if self._valid_state(msg):
            self._handle_state(msg)

    def _handle_state(self, msg: ActuatorState) -> None:
        self.last_state_wall = time.monotonic()
        if msg.tick > self.newest_state:
            self.newest_state = int(msg.tick)
            # states still waiting for a reference but already too old to act on (see _on_states)
            for t in [t for t in self.pending if t < self.newest_state - self.delay]:
                del self.pending[t]
            if not self.pending:
                self.pending_since = None
        if self.last is not None and msg.tick <= self.last.tick:
            # The plant repeats a state until it hears a command: answer again, never integrate twice.
            if msg.tick == self.last.tick:
                self.pub.publish(self.last)
            return
        ref = self.refs.get(int(msg.tick) * self.ratio)
        if ref is None:
            self._take_references()
            ref = self.refs.get(int(msg.tick) * self.ratio)
        if ref is None:
            self.pending[int(msg.tick)] = msg
            if self.pending_since is None:
                self.pending_since = time.monotonic()
            return
        self._compute(msg, ref)

    def _watchdog(self) -> None:
        if not self.p['watchdog'] or self.last is None:   # armed by the first regular command
            return
        # Data queued while this process was not scheduled is not stale: handle it before judging.
        self._take_references()
        states = [m for m, _ in take_waiting(self.state_sub)]
        if states:
            self._on_states(states)
        now = time.monotonic()
        if self.last_state_wall is not None and now - self.last_state_wall > self.p['state_timeout']:
            self._safe('state_stale', f'no actuator state for {now - self.last_state_wall:.3f} s')
        elif self.pending_since is not None and now - self.pending_since > self.p['reference_timeout']:
            tick = max(self.pending)
            self._safe('reference_stale', f'no reference for tick {tick} after {now - self.pending_since:.3f} s', tick)

    def _safe(self, code: str, why: str, tick: int | None = None) -> TorqueCommand:
        if self.stale != code:
            self.stale = code
            self.status.report(Status.WARN, code, f'{why}: commanding {self.p["safe_behaviour"]} torque')
        torque = self.hold_torque if self.p['safe_behaviour'] == 'hold' else np.zeros(self.n)
        tick = tick if tick is not None else (self.last.tick if self.last is not None else 0)
        cmd = TorqueCommand(tick=int(tick), torque=torque.tolist(), saturated=[False] * self.n,
                            saturation_count=self.state.saturations if self.state else 0, safe_stop=True)
        cmd.header.stamp = self.get_clock().now().to_msg()
        self.pub.publish(cmd)
        return cmd

    def _engage(self, state: ActuatorState, q: np.ndarray, qd: np.ndarray, q_ref: np.ndarray, zeta_rg: np.ndarray,
                zeta_f: np.ndarray) -> None:
        count = self.state.saturations if self.state is not None else 0
        self.ramp, integral = engage(q, q_ref, np.array(state.applied_torque), zeta_rg, zeta_f, self.gains,
                                     self.p['rejoin_speed'], self.p['rejoin_tolerance'], int(state.tick),
                                     qd, self.p['rejoin_deceleration'])
        self.state = PidState(integral, count)
        if self.ramp is not None:
            worst = float(np.max(np.abs(self.ramp.offset)))
            self.status.report(Status.WARN, 'rejoining', f'engaging at tick {state.tick} {worst:.4f} rad from the reference: '
                               f'joining it over {self.ramp.ticks * self.dt:.3f} s', state.tick)

    def _compute(self, state: ActuatorState, ref: FeedforwardReference) -> None:
        q = np.array(state.position)
        qd = np.array(state.velocity)
        zeta_rg = np.array(ref.zeta_rg)
        zeta_f = np.array(ref.zeta_f)
        q_ref, qd_ref, qdd_rg = np.array(ref.q_ref), np.array(ref.qd_ref), np.array(ref.qdd_rg)
        # (after a watchdog stop the stale path below engages afresh anyway)
        gap = (not self.stale and self.state is not None and self.last is not None
               and state.tick - self.last.tick > self.gap_ticks)
        if gap:
            # Measured: carrying on after a 0.7 s SIGSTOP, with the integrator and reference of before
            # against drums the brakes were stopping, slackened all three CREATOR cables again and again.
            self.status.report(Status.WARN, 'state_gap', f'{state.tick - self.last.tick} ticks since the last command '
                               f'(tick {self.last.tick}): this process was held up; engaging afresh', state.tick)
        if self.state is None or gap or self.stale in ('state_stale', 'reference_stale'):
            self._engage(state, q, qd, q_ref, zeta_rg, zeta_f)
        if self.ramp is not None:
            b = rejoin_inputs(self.ramp, int(state.tick), q_ref, qd_ref, qdd_rg, zeta_rg, zeta_f, self.dt)
            q_ref, qd_ref, qdd_rg, zeta_rg, zeta_f = b.q_ref, b.qd_ref, b.qdd_rg, b.zeta_rg, b.zeta_f
            if self.ramp.finished(int(state.tick)):
                self.ramp = None
                self.status.report(Status.OK, 'rejoined', f'tracking the feed-forward reference from tick {state.tick}', state.tick)
        err = float(np.max(np.abs(q_ref - q)))
        if err > self.p['max_error']:
            # e.g. a blocked platform: pulling harder would only load the cables more
            self.hold_torque = zeta_rg if self.stale != 'tracking_error' else self.hold_torque
            self.last = self._safe('tracking_error', f'joint error {err:.3f} rad > max_error {self.p["max_error"]} rad',
                                   int(state.tick))
            return
        if self.stale:
            self.status.report(Status.OK, 'resumed', f'fresh data at tick {state.tick}: PID law again', state.tick)
            self.stale = ''
        self.pending_since = time.monotonic() if self.pending else None
        self.hold_torque = zeta_rg
        zeta, sat = pid_torque(self.gains, self.state, q, qd, q_ref, qd_ref, qdd_rg, zeta_rg, zeta_f)
        cmd = TorqueCommand(tick=state.tick, torque=zeta.tolist(), saturated=sat.tolist(),
                            saturation_count=self.state.saturations)
        cmd.header.stamp = state.header.stamp
        self.pub.publish(cmd)
        self.last = cmd
        # keep the buffer bounded: the samples of this tick are never needed again
        base = int(state.tick) * self.ratio
        for k in range(base, base + self.ratio):
            self.refs.pop(k, None)


def main(args: list[str] | None = None) -> int:
    """Entry point."""
    return run_node(PidControllerNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
