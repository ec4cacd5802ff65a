"""Fault handling of the node set as plain objects driven by ticks and a ``now`` (no middleware).

Not in the paper, whose loop never loses a message or a process. :class:`PlantSupervisor` decides,
tick by tick, what the actuators of the simulated robot hold (a command, a watchdog's safe torque,
or the brakes); :class:`ControllerSupervisor` turns actuator states and feed-forward references into
PID commands (Eq. 6-8), safe torques or rejoin ramps. The ``cdpr_sim`` and ``cdpr_controller`` nodes
only convert messages, call these and publish; :mod:`cdpr_model.study.outage` drives the same objects in
simulated time. Every call returns what to do and a list of :class:`Report`; each report's
:class:`Event` value is the ``code`` of the ``cdpr_msgs/Status`` the node publishes.
"""

from __future__ import annotations

import math
import operator
from collections import deque
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from enum import IntEnum, StrEnum
from itertools import compress
from typing import Any, NamedTuple

import numpy as np

from cdpr_model.control.controller import PidGains, PidState, applied_command_tick, pid_torque
from cdpr_model.control.rejoin import RejoinRamp, engage, rejoin_inputs
from cdpr_model.control.streaming import ReferenceRequest, RequestPacer
from cdpr_model.control.tick_rate import TickRate

__all__ = [
    'Command',
    'ControllerSettings',
    'ControllerSupervisor',
    'Event',
    'ForeignCommands',
    'Level',
    'Mode',
    'PlantSettings',
    'PlantStep',
    'PlantSupervisor',
    'REFERENCE_ARRAYS',
    'Report',
    'SafeBehaviour',
    'STATE_ARRAYS',
    'WaitCheck',
    'check_arrays',
    'check_samples',
]


class Mode(StrEnum):
    """How the plant steps time."""

    LOCKSTEP = 'lockstep'       # one tick per command: deterministic whatever the load
    FREE_RUN = 'free_run'       # one tick per dt_a of the wall clock: late commands are not waited for


class SafeBehaviour(StrEnum):
    """The controller's torque while it cannot track."""

    HOLD = 'hold'               # the torque balancing the last static tensions, -chi tau_rg
    ZERO = 'zero'               # no torque


class ForeignCommands(StrEnum):
    """What the plant does with commands from another source than its controller."""

    IGNORE = 'ignore'           # drop them (counted, reported)
    BRAKE = 'brake'             # drop them and engage the brakes until ``estop_reset``


class Level(IntEnum):
    """Severity, the values of ``cdpr_msgs/Status`` levels."""

    OK = 0
    WARN = 1
    ERROR = 2


class Event(StrEnum):
    """Every ``Status.code`` of the stack, each defined once: what the supervisors and the nodes report."""

    # plant
    COMMAND_REJECTED = 'command_rejected'
    COMMAND_TOO_OLD = 'command_too_old'
    COMMAND_TIMEOUT = 'command_timeout'
    BRAKES_RELEASED = 'brakes_released'
    SAFE_STOP = 'safe_stop'
    RESUMED = 'resumed'
    WAITING_FOR_COMMAND = 'waiting_for_command'
    ESTOP = 'estop'
    ESTOP_RESET = 'estop_reset'
    CABLE_SLACK = 'cable_slack'
    CABLES_TAUT = 'cables_taut'
    COMMAND_SATURATED = 'command_saturated'
    COMMAND_UNSATURATED = 'command_unsaturated'
    TENSION_LIMIT = 'tension_limit'
    TENSIONS_WITHIN_LIMIT = 'tensions_within_limit'
    DRUM_END_STOP = 'drum_end_stop'
    DRUMS_OFF_END_STOPS = 'drums_off_end_stops'
    FLOOR_CONTACT = 'floor_contact'
    OFF_THE_FLOOR = 'off_the_floor'
    MULTIPLE_COMMAND_PUBLISHERS = 'multiple_command_publishers'
    # controller
    INPUT_REJECTED = 'input_rejected'
    STATES_SKIPPED = 'states_skipped'
    STATE_STALE = 'state_stale'
    REFERENCE_STALE = 'reference_stale'
    STATE_GAP = 'state_gap'
    MULTIPLE_STATE_PUBLISHERS = 'multiple_state_publishers'
    JOINT_UNKNOWN = 'joint_unknown'         # ros2_control interface: joint_states names a joint not ours
    JOINT_MISSING = 'joint_missing'         # ... lacks one of ours, or repeats one
    STATE_TOO_OLD = 'state_too_old'         # ... stamped more than max_state_age off this node's clock
    EFFORT_UNAVAILABLE = 'effort_unavailable'   # ... carries no (finite) efforts: the commands stand in
    VELOCITY_ESTIMATED = 'velocity_estimated'   # ... carries no (finite) velocities: from the positions
    BRAKE_LINE_ENGAGED = 'brake_line_engaged'   # ros2_control: 1.0 sent (controller) or taken (plant)
    BRAKE_LINE_RELEASED = 'brake_line_released'
    TRACKING_ERROR = 'tracking_error'
    REJOINING = 'rejoining'
    REJOINED = 'rejoined'
    # node life cycle and inputs (reported by the nodes themselves)
    READY = 'ready'
    REALTIME_UNAVAILABLE = 'realtime_unavailable'
    LOCKSTEP_BEST_EFFORT_READER = 'lockstep_best_effort_reader'
    RUN_COMPLETE = 'run_complete'
    TRAJECTORY_ACCEPTED = 'trajectory_accepted'
    TRAJECTORY_REJECTED = 'trajectory_rejected'
    TRAJECTORY_FINISHED = 'trajectory_finished'
    SAMPLE_REJECTED = 'sample_rejected'
    MODEL_REJECTED = 'model_rejected'
    GOAL_ACCEPTED = 'goal_accepted'
    GOAL_REJECTED = 'goal_rejected'
    GOAL_PREEMPTED = 'goal_preempted'
    GOAL_REACHED = 'goal_reached'
    GOAL_DEFERRED = 'goal_deferred'         # its references were not ready in time: a later switch
    RECORDING = 'recording'


@dataclass(frozen=True)
class Report:
    """One event, as the node publishes it on ``status``."""

    event: Event
    level: Level
    message: str
    tick: int = 0


# Every array of a reference is checked, the ones the PID law does not read too: a NaN anywhere
# means the sender is broken, and its other numbers cannot be trusted either.
REFERENCE_ARRAYS = ('q_ref', 'qd_ref', 'q_rg', 'qd_rg', 'qdd_rg', 'zeta_rg', 'zeta_f', 'tensions')
STATE_ARRAYS = ('position', 'velocity', 'applied_torque')


# Beyond any CDPR's drum angles (rad), speeds (rad/s), tensions (N) or torques (N m): a sender this far
# off is broken, and arithmetic on such numbers overflows (a state at 1e300 rad crashed the rejoin).
MAX_MAGNITUDE = 1e9
_WITHIN = float(MAX_MAGNITUDE)          # a float: its __ge__ compares with any float (NaN: False)


def _as_list(values: Sequence[Any] | np.ndarray) -> list[Any]:
    """Values as a list of Python scalars."""
    return values.tolist() if isinstance(values, np.ndarray) else list(values)


def check_arrays(
    kind: str, tick: int, arrays: Mapping[str, Sequence[float] | np.ndarray], n: int
) -> Report | None:
    """None if every array has ``n`` finite numbers within ``MAX_MAGNITUDE``, else ``input_rejected``."""
    for name, values in arrays.items():
        # plain Python: for 3-8 values a tenth of the cost of numpy's checks, on every message
        if len(values) != n or not all(map(_WITHIN.__ge__, map(abs, values))):    # NaN fails too
            return Report(Event.INPUT_REJECTED, Level.ERROR,
                          f'{kind} tick {tick}: {name} must be {n} finite numbers within '
                          f'+-{MAX_MAGNITUDE:g}, got {list(values)}', tick)
    return None


def check_samples(
    kind: str, tick: int, arrays: Mapping[str, Sequence[float] | np.ndarray], n: int
) -> tuple[int, Report | None]:
    """Samples of consecutive ticks, ``n`` values each, sample by sample (``k n`` values per array).

    Returns:
        (k, None) if every array holds the same k >= 1 samples of finite numbers within
        ``MAX_MAGNITUDE``, else (0, ``input_rejected``).
    """
    sizes = {name: len(values) for name, values in arrays.items()}
    size = next(iter(sizes.values()), 0)
    if size == n:
        bad = check_arrays(kind, tick, arrays, n)
        return (0, bad) if bad is not None else (1, None)
    k = size // n
    if k == 0 or size % n or len(set(sizes.values())) != 1:
        return 0, Report(Event.INPUT_REJECTED, Level.ERROR,
                         f'{kind} tick {tick}: every array must hold the same k >= 1 samples of {n} '
                         f'numbers (k x {n} values), got sizes {sizes}', tick)
    for name, values in arrays.items():
        a = np.asarray(values, dtype=float)
        if not np.all(np.abs(a) <= MAX_MAGNITUDE):                                # NaN fails too
            bad_at = int(np.flatnonzero(~(np.abs(a) <= MAX_MAGNITUDE))[0]) // n
            return 0, Report(Event.INPUT_REJECTED, Level.ERROR,
                             f'{kind} tick {tick}: {name} must be {k} x {n} finite numbers within '
                             f'+-{MAX_MAGNITUDE:g}, got {a[bad_at * n:(bad_at + 1) * n].tolist()} '
                             f'for tick {tick + bad_at}', tick)
    return k, None


# ---------------------------------------------------------------------------------------------- plant


@dataclass(frozen=True)
class PlantSettings:
    """The plant supervisor's parameters (the ``elastic_plant`` node's)."""

    mode: Mode
    n: int                      # winches
    delay: int                  # j_beta, ticks
    dt: float                   # Delta t_a, s
    command_timeout: float = 0.5  # s, free-run: no regular command for this long engages the brakes
    # s, waiting this long (lockstep, or for the first command), /clock and the state are published again
    wait_period: float = 0.1
    wait_report: float = 1.0         # s, lockstep: waiting this long is reported (once per wait)
    torque_max: float = math.inf     # N m, the actuators' peak torque: every applied torque is clamped at it
    tension_max: tuple[float, ...] = ()   # N per cable: a tension above it is reported (empty: none)
    controller: str = ''             # the only source commands are taken from ('': any)
    foreign_commands: ForeignCommands = ForeignCommands.IGNORE
    named_commands: bool = True      # False: commands carry no source or tick (the ros2_control interface)


@dataclass(frozen=True)
class PlantStep:
    """What the actuators hold over [k, k + 1]."""

    tick: int  # k
    # motor torques, N m (clamped at torque_max); None: the winch brakes hold the drums
    torque: np.ndarray | None
    reports: list[Report]
    saturated: np.ndarray       # bool per winch: the command asked for more than torque_max


@dataclass(frozen=True)
class WaitCheck:
    """The lockstep plant's verdict on a wait."""

    republish: bool  # publish /clock and the states of ``ticks`` again (a message may have been missed)
    reports: list[Report]
    ticks: tuple[int, ...] = ()     # the states the missing command may answer: k - j_beta .. k


# The plant's conditions reported when they start (WARN) and end (OK), in this order: the attribute of
# PlantSupervisor holding it, start event, its message from (the set or flag, the tensions), end event,
# its message.
_PLANT_CONDITIONS: tuple[tuple[str, Event, Callable[[Any, Any], str], Event, str], ...] = (
    ('stops', Event.DRUM_END_STOP,
     lambda s, _: f'winches {list(s)} at their end stop (cable length_min or length_max): held there',
     Event.DRUMS_OFF_END_STOPS, 'every drum off its end stops'),
    ('on_floor', Event.FLOOR_CONTACT, lambda s, _: 'the platform rests on the floor (workspace.floor_z)',
     Event.OFF_THE_FLOOR, 'the platform left the floor'),
    ('slack', Event.CABLE_SLACK, lambda s, _: f'cables {list(s)} slack',
     Event.CABLES_TAUT, 'every cable carries tension again'),
    ('over', Event.TENSION_LIMIT,
     lambda s, t: f'cables {list(s)} above tension_max: {[round(float(t[i]), 3) for i in s]} N',
     Event.TENSIONS_WITHIN_LIMIT, 'every tension within tension_max again'),
)


class PlantSupervisor:
    """Which torque the actuators hold each tick: commands, late and old commands, safe stops, brakes, e-stop.

    Lockstep: tick k advances only once the command of tick k - j_beta has arrived (:meth:`tick` gives
    None until then); no wall-clock rule brakes. Free-run: :meth:`tick` is called every dt_a of the wall
    clock; a late command is not waited for (the newest older one is held, the tick is counted late),
    a command more than ``command_timeout`` late is dropped, and with no regular command for
    ``command_timeout`` the brakes engage until one comes. In both modes a watchdog's safe torque is
    held until regular commands return, and the operator's e-stop brakes every tick until reset.
    """

    def __init__(self, settings: PlantSettings, zeta0: np.ndarray, now: float) -> None:
        """Start before the first tick.

        Args:
            settings: the parameters.
            zeta0: torque held before the first delayed command (the start pose at rest), N m.
            now: wall time, s.
        """
        self.s = settings
        self.zeta0 = np.asarray(zeta0, dtype=float).copy()
        self.k = 0
        self.started = False
        self.commands: dict[int, np.ndarray] = {}
        self.held = self.zeta0.copy()           # free-run: the command held while newer ones are late
        self.override: np.ndarray | None = None
        self.braked = False                     # free-run brakes after command_timeout
        self.estopped = False
        self.line_braked = False          # ros2_control: the brake line asks for the brakes
        self.last_command = now
        self.last_progress = now                # last advance or republish
        self.waiting_since = now
        self.wait_reported = False
        self.late = 0
        self.too_old = 0
        self.foreign = 0                        # commands dropped for coming from another source
        self.foreign_sources: set[str] = set()
        self.saturated_ticks = 0                # winch-ticks clamped at torque_max
        self.saturated = np.zeros(settings.n, dtype=bool)
        self._none_saturated = np.zeros(settings.n, dtype=bool)   # every tick without a clamp: shared
        self._none_saturated.flags.writeable = False
        self.any_saturated = False              # self.saturated.any(), kept (asked every tick)
        self.slack: tuple[int, ...] = ()
        self.over: tuple[int, ...] = ()         # cables above tension_max
        self.stops: tuple[int, ...] = ()        # drums at an end stop
        self.on_floor = False
        self.slack_ticks = 0                    # ticks with a slack cable
        self.min_tension = math.inf             # N, the lowest cable tension since the last diagnostics
        self.rate = TickRate()

    @property
    def has_command(self) -> bool:
        """A command has arrived (time may start)."""
        return bool(self.commands)

    def start(self, now: float) -> None:
        """Time starts now: the command timeout and the wait are counted from here."""
        self.started = True
        self.last_command = self.last_progress = self.waiting_since = now

    def on_command(
        self, tick: int | None, torque: Sequence[float], safe_stop: bool, now: float, source: str | None = ''
    ) -> list[Report]:
        """A torque command arrived.

        Args:
            tick: the tick of the state it answers; None: a command without one (ros2_control), applied
                from the next tick on, the newest such command winning.
            torque: N m per winch.
            safe_stop: a controller watchdog's safe torque (held from the next tick on, whatever its tick).
            now: wall time, s.
            source: the sending node's fully qualified name, as the command says; None: it names none.

        Returns:
            The reports (foreign source, rejected, too old, safe stop, resumed, brakes released).
        """
        s = self.s
        newest = tick is None
        if tick is None:
            tick = max(0, applied_command_tick(self.k, s.delay))
        if s.controller and source is not None and source != s.controller:
            return self._foreign(source, tick)
        if len(torque) != s.n or not all(map(math.isfinite, torque)):
            return [
                Report(
                    Event.COMMAND_REJECTED,
                    Level.ERROR,
                    f'tick {tick}: torque must be {s.n} finite numbers',
                    tick,
                )
            ]
        reports: list[Report] = []
        value = np.array(torque, dtype=float)
        if safe_stop:
            if s.mode is Mode.FREE_RUN:
                if self.override is None:
                    reports.append(
                        Report(
                            Event.SAFE_STOP,
                            Level.WARN,
                            f'controller watchdog: holding {value.tolist()} N m',
                            self.k,
                        )
                    )
                self.override = value
            else:
                # lockstep: a safe torque for a tick is that tick's command (time waits for it like any other)
                self.commands.setdefault(int(tick), value)
            return reports
        if (
            s.mode is Mode.FREE_RUN
            and self.started
            and (applied_command_tick(self.k, s.delay) - tick) * s.dt > s.command_timeout
        ):
            # From a controller that was held up: far too late to apply, and no sign that it is back in time.
            self.too_old += 1
            reports.append(
                Report(
                    Event.COMMAND_TOO_OLD,
                    Level.WARN,
                    f'command for tick {tick} at tick {self.k}, more '
                    f'than command_timeout late: dropped ({self.too_old} so far)',
                    self.k,
                )
            )
            return reports
        if self.override is not None:
            self.override = None
            reports.append(
                Report(Event.RESUMED, Level.OK, f'regular commands again from tick {tick}', self.k)
            )
        self.last_command = now
        if self.braked:
            self.braked = False
            if not self.estopped:
                reports.append(
                    Report(Event.BRAKES_RELEASED, Level.OK, f'commands again from tick {tick}', self.k)
                )
        if newest:
            self.commands[int(tick)] = value
        else:
            # The first command for a tick wins (the controller may answer a repeated state twice).
            self.commands.setdefault(int(tick), value)
        return reports

    def _foreign(self, source: str, tick: int) -> list[Report]:
        self.foreign += 1
        reports = []
        if source not in self.foreign_sources:
            self.foreign_sources.add(source)
            act = (
                'brakes engaged until estop_reset'
                if self.s.foreign_commands is ForeignCommands.BRAKE
                else 'ignored'
            )
            reports.append(
                Report(
                    Event.MULTIPLE_COMMAND_PUBLISHERS,
                    Level.WARN,
                    f'commands from {source or "an unnamed source"} (tick {tick}), not from the controller '
                    f'{self.s.controller}: {act} ({self.foreign} so far)',
                    self.k,
                )
            )
        if self.s.foreign_commands is ForeignCommands.BRAKE:
            reports += self.estop(0.0)
        return reports

    def check_publishers(self, names: Sequence[str]) -> list[Report]:
        """The command topic's publishers: a report for each one besides the controller not seen before."""
        others = sorted(set(names) - {self.s.controller} - self.foreign_sources)
        if not self.s.controller or not others:
            return []
        self.foreign_sources.update(others)
        if not self.s.named_commands:
            # Unnamed commands from two publishers cannot be told apart: none is safe to drop.
            act = ('brakes engaged until estop_reset' if self.s.foreign_commands is ForeignCommands.BRAKE
                   else 'set foreign_commands to brake to stop on this')
            reports = [Report(Event.MULTIPLE_COMMAND_PUBLISHERS, Level.ERROR,
                              f'{", ".join(others)} also publish on the command topic of the controller '
                              f'{self.s.controller}, and these commands name no source: all are applied; '
                              f'{act}', self.k)]
            if self.s.foreign_commands is ForeignCommands.BRAKE:
                reports += self.estop(0.0)
            return reports
        return [
            Report(
                Event.MULTIPLE_COMMAND_PUBLISHERS,
                Level.WARN,
                f'{", ".join(others)} also publish on the command '
                f'topic of the controller {self.s.controller}: their commands are not applied',
                self.k,
            )
        ]

    def tick(self, now: float) -> PlantStep | None:
        """Decide the interval [k, k + 1] and count it; None in lockstep while its command is missing."""
        s = self.s
        src = applied_command_tick(self.k, s.delay)
        reports: list[Report] = []
        torque: np.ndarray | None
        if s.mode is Mode.LOCKSTEP:
            if src < 0:
                torque = self.zeta0
            elif src in self.commands:
                torque = self.commands.pop(src)
            else:
                return None
            for t in [t for t in self.commands if t < src]:   # answers to repeated states, never needed
                del self.commands[t]
        else:
            if now - self.last_command > s.command_timeout and not self.braked:
                # No controller: holding a dynamic torque would run the platform away, so the brakes lock the
                # winches.
                self.braked = True
                reports.append(Report(Event.COMMAND_TIMEOUT, Level.WARN,
                                      f'no command for {s.command_timeout} s: winch brakes engaged', self.k))
            if src >= 0:
                if src in self.commands:
                    self.held = self.commands.pop(src)
                else:
                    older = [t for t in self.commands if t < src]
                    if older:
                        self.held = self.commands[max(older)]
                    self.late += 1
                for t in [t for t in self.commands if t < src]:
                    del self.commands[t]
            torque = None if self.braked else self.override if self.override is not None else \
                self.zeta0 if src < 0 else self.held
        if self.estopped or self.line_braked:
            torque = None
        saturated = self._none_saturated
        any_saturated = False
        if torque is not None:
            # the actuators' physics, whoever commands them: a motor delivers at most its peak torque
            # (element by element: numpy's abs, compare and any on 3-8 values cost six times more)
            tmax = s.torque_max
            any_saturated = any(abs(t) > tmax for t in torque.tolist())
            if any_saturated:
                saturated = np.abs(torque) > tmax
                requested = torque
                torque = np.clip(torque, -tmax, tmax)
                self.saturated_ticks += int(saturated.sum())
                if not self.any_saturated:
                    reports.append(
                        Report(
                            Event.COMMAND_SATURATED,
                            Level.WARN,
                            f'winches {np.flatnonzero(saturated).tolist()}'
                            f' asked for {requested.tolist()} N m: clamped at torque_max {s.torque_max} N m',
                            self.k,
                        )
                    )
        if self.any_saturated and not any_saturated:
            reports.append(Report(Event.COMMAND_UNSATURATED, Level.OK, f'commands within torque_max again '
                                  f'({self.saturated_ticks} winch-ticks clamped so far)', self.k))
        self.saturated, self.any_saturated = saturated, any_saturated
        step = PlantStep(self.k, torque, reports, saturated)
        self.k += 1
        self.last_progress = self.waiting_since = now
        self.wait_reported = False
        return step

    def check_wait(self, now: float) -> WaitCheck:
        """Before time starts, and in lockstep between ticks: what to publish again, what to report.

        Either mode publishes again every ``wait_period``; lockstep reports a wait once after ``wait_report``.
        """
        s = self.s
        if self.started and s.mode is not Mode.LOCKSTEP:
            return WaitCheck(False, [])
        reports = []
        if self.started and not self.wait_reported and now - self.waiting_since >= s.wait_report:
            self.wait_reported = True
            src = applied_command_tick(self.k, s.delay)
            reports.append(
                Report(
                    Event.WAITING_FOR_COMMAND,
                    Level.WARN,
                    f'tick {self.k}: waiting {now - self.waiting_since:.1f} s for the command of tick {src} '
                    '(the controller has not answered that state, or has no reference for it); '
                    'publishing /clock and the states again',
                    self.k,
                )
            )
        if now - self.last_progress < s.wait_period:
            return WaitCheck(False, reports)
        self.last_progress = now
        return WaitCheck(
            True, reports, tuple(range(max(0, applied_command_tick(self.k, s.delay)), self.k + 1))
        )

    def estop(self, now: float) -> list[Report]:
        """The operator's e-stop: the brakes hold the drums from the next tick on, in either mode."""
        if self.estopped:
            return []
        self.estopped = True
        return [
            Report(
                Event.ESTOP,
                Level.WARN,
                f'e-stop at tick {self.k}: winch brakes engaged until estop_reset',
                self.k,
            )
        ]

    def on_brake_line(self, values: Sequence[float]) -> list[Report]:
        """ros2_control: a brake request, one value per joint (>= 0.5 engage): the plant as hardware.

        Its brakes hold all drums together: any joint's request engages them, all released releases them.
        """
        if len(values) != self.s.n or not all(map(math.isfinite, values)):
            return [Report(Event.COMMAND_REJECTED, Level.ERROR, f'brake request must be {self.s.n} finite '
                           f'numbers (1.0 engage, 0.0 release), got {list(values)}: not applied', self.k)]
        engage = any(v >= 0.5 for v in values)
        if engage == self.line_braked:
            return []
        self.line_braked = engage
        if engage:
            return [Report(Event.BRAKE_LINE_ENGAGED, Level.WARN,
                           f'brake request {list(values)} at tick {self.k}: winch brakes engaged', self.k)]
        return [Report(Event.BRAKE_LINE_RELEASED, Level.OK, f'brake request released at tick {self.k}',
                       self.k)]

    def estop_reset(self, now: float) -> list[Report]:
        """Release the e-stop: commands drive the winches again (the controller rejoins from the drums)."""
        if not self.estopped:
            return []
        self.estopped = False
        self.last_command = now                  # the controller gets a full command_timeout to answer
        return [Report(Event.ESTOP_RESET, Level.OK, f'e-stop released at tick {self.k}', self.k)]

    def diagnostic_values(self, now: float) -> dict[str, object]:
        """The plant's key values for ``/diagnostics`` at wall time ``now`` (s); restarts the minimum."""
        values: dict[str, object] = {
            'mode': self.s.mode.value, 'tick': self.k, 'tick rate (1/s)': self.rate.update(self.k, now),
            'running': self.started, 'braked': self.braking, 'estop': self.estopped,
            'late commands': self.late, 'commands too old': self.too_old, 'foreign commands': self.foreign,
            'saturated winch-ticks': self.saturated_ticks, 'slack ticks': self.slack_ticks,
            'slack cables': list(self.slack), 'minimum tension (N)': self.min_tension,
            'on floor': self.on_floor,
        }
        self.min_tension = math.inf
        return values

    @property
    def braking(self) -> bool:
        """The brakes hold the drums over the next interval (free-run timeout or e-stop)."""
        return self.braked or self.estopped

    def observe(
        self,
        tick: int,
        slack: Sequence[bool] | np.ndarray,
        tensions: Sequence[float] | np.ndarray = (),
        end_stop: Sequence[bool] | np.ndarray = (),
        on_floor: bool = False,
    ) -> list[Report]:
        """The plant at ``tick``: reports when a set of cables or drums changes or the platform lands.

        The sets are the slack cables, the cables above ``tension_max`` and the drums at an end stop; the
        platform lands on the floor or leaves it.
        """
        limit = self.s.tension_max
        # as lists: element by element, numpy arrays of 3-8 values cost several times more
        tensions, slack, end_stop = _as_list(tensions), _as_list(slack), _as_list(end_stop)
        if tensions:
            self.min_tension = min(self.min_tension, min(tensions))
        # each set built only when not empty: on a usual tick every one is (any() stops at the first)
        now = {
            'stops': tuple(compress(range(len(end_stop)), end_stop)) if any(end_stop) else (),
            'on_floor': on_floor,
            'slack': tuple(compress(range(len(slack)), slack)) if any(slack) else (),
            'over': tuple(i for i, t in enumerate(tensions) if t > limit[i])
            if limit and any(map(operator.gt, tensions, limit)) else (),
        }
        if now['slack']:
            self.slack_ticks += 1
        reports = []
        for attr, started, start_text, ended, end_text in _PLANT_CONDITIONS:
            if now[attr] != getattr(self, attr):
                setattr(self, attr, now[attr])
                if now[attr]:
                    reports.append(Report(started, Level.WARN, start_text(now[attr], tensions), tick))
                else:
                    reports.append(Report(ended, Level.OK, end_text, tick))
        return reports


# ----------------------------------------------------------------------------------------- controller


@dataclass(frozen=True)
class ControllerSettings:
    """The controller supervisor's parameters (the ``pid_controller`` node's)."""

    mode: Mode
    watchdog: bool = True               # free-run only: in lockstep time belongs to the plant
    state_timeout: float = 0.25         # s
    reference_timeout: float = 0.5      # s
    max_error: float = 2.0              # rad
    rejoin_speed: float = 2.0           # rad/s
    rejoin_tolerance: float = 1e-3      # rad
    rejoin_deceleration: float = 5.0    # rad/s^2
    safe_behaviour: SafeBehaviour = SafeBehaviour.HOLD
    report_period: float = 1.0          # s of ticks: states_skipped at most this often, counts summed


class Command(NamedTuple):
    """A torque command for the plant (a tuple: one is built a tick)."""

    tick: int                   # the state's tick it answers (a safe stop: the last answered one)
    torque: np.ndarray          # N m
    saturated: np.ndarray       # bool per winch
    saturation_count: int
    safe_stop: bool = False
    stamp: Any = None           # the answered state's stamp (None: a safe stop, stamped when sent)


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


@dataclass
class Outcome:
    """Commands to publish and events to report."""

    commands: list[Command] = field(default_factory=list)
    reports: list[Report] = field(default_factory=list)


MAX_REFERENCES_AHEAD = 100_000   # feed-forward samples the controller stores ahead of the next it needs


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
    """

    def __init__(
        self, settings: ControllerSettings, gains: PidGains, n: int, delay: int, ratio: int = 1
    ) -> None:
        """Start before the first state.

        Args:
            settings: the parameters.
            gains: PID gains and limits (dt = Delta t_a).
            n: winches.
            delay: j_beta, ticks.
            ratio: Delta t_a / Delta t_b (state tick k reads reference tick k ratio).
        """
        self.s = settings
        self.gains = gains
        self.n = n
        self.delay = delay
        self.ratio = ratio
        # States this far past the last command mean this process was held up for longer than a
        # stale state would be tolerated: the plant may have braked meanwhile.
        self.gap_ticks = math.ceil(settings.state_timeout / gains.dt)
        self.pid: PidState | None = None
        self.ramp: RejoinRamp | None = None
        self.refs: dict[int, _Reference] = {}
        self.pending: dict[int, _State] = {}
        self.pending_since: float | None = None
        self.newest_state = -1
        self.last: Command | None = None
        self.commanded: np.ndarray | None = None    # N m, the torque of the newest command (safe ones too)
        self.recent: deque[Command] = deque(maxlen=delay + 1)   # sent again for a repeated state
        self.last_state_time: float | None = None
        self.stale: Event | None = None  # STATE_STALE, REFERENCE_STALE or TRACKING_ERROR while not tracking
        self.was_braked = False
        self.estopped = False            # ros2_control: this controller's own e-stop (the brake line's)
        self.hold_torque = np.zeros(n)
        self.state_publishers: tuple[str, ...] = ()
        self.report_ticks = max(1, round(settings.report_period / gains.dt))
        self.skipped = 0                     # states skipped since the last states_skipped report
        self.skipped_first = 0               # the first of them
        self.skipped_last = 0                # the newest of them
        self.skip_reported: int | None = None   # tick of the last states_skipped report
        self.pacer = RequestPacer()
        self.ref_floor = 0                   # references before this tick were used or are too old
        self.rate = TickRate()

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
            given = {k: v for k, v in arrays.items() if v is not None}
            if len(given) < len(arrays) - (effort is None):
                bad: Report | None = Report(Event.INPUT_REJECTED, Level.ERROR,
                                            f'actuator state tick {tick}: no position or velocity', tick)
            else:
                bad = check_arrays('actuator state', tick, given, self.n)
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
            old = valid[:-keep]
            if self.skipped == 0:
                self.skipped_first = old[0].tick
            self.skipped += len(old)
            self.skipped_last = old[-1].tick
        if valid:
            self._report_skipped(valid[-1].tick, out)
        for st in valid[-keep:]:
            self._handle_state(st, now, out)
        return out

    def _report_skipped(self, tick: int, out: Outcome) -> None:
        # The first skip after a quiet period at once, later ones summed once per report_period: a
        # loaded controller skips states every few ticks, and a report each time flooded status.
        if self.skipped == 0:
            return
        if self.skip_reported is not None and tick - self.skip_reported < self.report_ticks:
            return
        out.reports.append(
            Report(
                Event.STATES_SKIPPED,
                Level.WARN,
                f'{self.skipped} queued actuator states (ticks {self.skipped_first}..{self.skipped_last}) '
                'skipped: commands from them would come too late',
                tick,
            )
        )
        self.skipped = 0
        self.skip_reported = tick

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
        """ros2_control: the operator's e-stop, served by the controller (there is no plant node).

        The brake line engages (:class:`cdpr_model.control.brake_line.BrakeLine`), and each state is
        answered with the torque applied, as while the plant's brakes hold the drums.
        """
        if self.estopped:
            return []
        self.estopped = True
        tick = self.newest_state if self.newest_state >= 0 else 0
        return [Report(Event.ESTOP, Level.WARN,
                       f'e-stop at tick {tick}: brake line engaged until estop_reset', tick)]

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
            'tracking': self.pid is not None and self.stale is None and self.ramp is None,
            'outage': self.stale.value if self.stale is not None else '', 'rejoining': self.ramp is not None,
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
        if self.stale is not event:
            self.stale = event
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
        if self.ramp is not None:
            worst = float(np.max(np.abs(self.ramp.offset)))
            out.reports.append(
                Report(
                    Event.REJOINING,
                    Level.WARN,
                    f'engaging at tick {st.tick} {worst:.4f} rad from the '
                    f'reference: joining it over {self.ramp.ticks * self.gains.dt:.3f} s',
                    st.tick,
                )
            )

    def _compute(self, st: _State, ref: _Reference, now: float, out: Outcome) -> None:
        g = self.gains
        gap = (self.stale is None and self.pid is not None and self.last is not None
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
            self.was_braked = True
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
        if (
            self.pid is None
            or gap
            or self.was_braked
            or self.stale in (Event.STATE_STALE, Event.REFERENCE_STALE)
        ):
            again = self.pid is not None                 # not the first engagement of this process
            self.was_braked = False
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
                out.reports.append(
                    Report(
                        Event.REJOINED,
                        Level.OK,
                        f'tracking the feed-forward reference from tick {st.tick}',
                        st.tick,
                    )
                )
        # in Python: numpy's subtract, abs and max on 3-8 values cost three times more
        err = max(map(abs, map(operator.sub, q_ref.tolist(), st.q.tolist())))
        if err > self.s.max_error:
            # e.g. a blocked platform: pulling harder would only load the cables more
            if self.stale is not Event.TRACKING_ERROR:
                self.hold_torque = zeta_rg
            self._safe(
                Event.TRACKING_ERROR,
                f'joint error {err:.3f} rad > max_error {self.s.max_error} rad',
                st.tick,
                out,
            )
            return
        if self.stale is not None:
            out.reports.append(
                Report(Event.RESUMED, Level.OK, f'fresh data at tick {st.tick}: PID law again', st.tick)
            )
            self.stale = None
        self.pending_since = now if self.pending else None
        self.hold_torque = zeta_rg
        assert self.pid is not None
        zeta, sat = pid_torque(g, self.pid, st.q, st.qd, q_ref, qd_ref, qdd_rg, zeta_rg, zeta_f)
        self._send(Command(st.tick, zeta, sat, self.pid.saturations, stamp=st.stamp), out)
        # the samples of this tick and of every older one (skipped in free-run) are never needed again
        base = st.tick * self.ratio
        for k in range(min(self.ref_floor, base), base + self.ratio):
            self.refs.pop(k, None)
        self.ref_floor = base + self.ratio
