"""The plant's fault handling: what the simulated robot's actuators hold each tick (no middleware).

Not in the paper, whose loop never loses a message or a process. :class:`PlantSupervisor` decides,
tick by tick, what the actuators hold: a command, a controller watchdog's safe torque, or the brakes
(command timeout, e-stop, brake line, foreign commands). The ``cdpr_sim`` node only converts messages,
calls it and publishes; :mod:`cdpr_model.study.outage` drives it in simulated time.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from enum import StrEnum

import numpy as np

from cdpr_model.control.controller import applied_command_tick
from cdpr_model.control.events import Event, Level, Mode, Report
from cdpr_model.control.plant_conditions import observe
from cdpr_model.control.tick_rate import TickRate


class ForeignCommands(StrEnum):
    """What the plant does with commands from another source than its controller."""

    IGNORE = 'ignore'           # drop them (counted, reported)
    BRAKE = 'brake'             # drop them and engage the brakes until ``estop_reset``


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
        self.brake_asked = False          # the controller's last command asked for the brakes (inactive)
        self.inactive = False             # this plant is not active (lifecycle): braked; lockstep time waits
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
        self, tick: int | None, torque: Sequence[float], safe_stop: bool, now: float, source: str | None = '',
        brake: bool = False,
    ) -> list[Report]:
        """A torque command arrived.

        Args:
            tick: the tick of the state it answers; None: a command without one (ros2_control), applied
                from the next tick on, the newest such command winning.
            torque: N m per winch.
            safe_stop: a controller watchdog's safe torque (held from the next tick on, whatever its tick).
            now: wall time, s.
            source: the sending node's fully qualified name, as the command says; None: it names none.
            brake: the controller's last command before it goes inactive: the brakes hold the drums from
                the next tick on, until a regular command arrives (either mode).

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
        if brake:
            return self._brakes_asked(tick)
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
        if self.brake_asked:
            self.brake_asked = False
            reports.append(Report(Event.BRAKES_RELEASED, Level.OK, f'the controller commands again from tick '
                                  f'{tick}: brakes released', self.k))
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

    def _brakes_asked(self, tick: int) -> list[Report]:
        if self.brake_asked:
            return []
        self.brake_asked = True
        return [Report(Event.BRAKES_ASKED, Level.WARN, f'tick {tick}: the controller asked for the brakes '
                       '(it is inactive): winch brakes engaged until it commands again', self.k)]

    def set_active(self, active: bool, now: float) -> list[Report]:
        """The plant's lifecycle: inactive, the brakes hold the drums (in lockstep time waits too)."""
        if active != self.inactive:
            return []
        self.inactive = not active
        if active:
            self.last_command = self.waiting_since = now     # the controller gets a command_timeout to answer
            return [Report(Event.BRAKES_RELEASED, Level.OK, f'plant active at tick {self.k}: brakes released',
                           self.k)]
        waits = ', time waits for activate' if self.s.mode is Mode.LOCKSTEP else ''
        return [Report(Event.PLANT_INACTIVE, Level.WARN, f'plant inactive at tick {self.k}: winch brakes '
                       f'engaged{waits}', self.k)]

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
            if self.inactive:
                return None
            if src < 0:
                torque = self.zeta0
            elif src in self.commands:
                torque = self.commands.pop(src)
            else:
                return None
            for t in [t for t in self.commands if t < src]:   # answers to repeated states, never needed
                del self.commands[t]
        else:
            if now - self.last_command > s.command_timeout and not (self.braked or self.brake_asked):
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
        if self.estopped or self.line_braked or self.brake_asked or self.inactive:
            torque = None
        saturated = self._none_saturated
        any_saturated = False
        if torque is not None:
            # the actuators' physics, whoever commands them: a motor delivers at most its peak torque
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
            why = ('this plant is inactive: braked until activate' if self.inactive else
                   'the controller asked for the brakes: braked until it is active again' if self.brake_asked
                   else 'the controller has not answered that state, or has no reference for it')
            reports.append(Report(Event.WAITING_FOR_COMMAND, Level.WARN, f'tick {self.k}: waiting '
                                  f'{now - self.waiting_since:.1f} s for the command of tick {src} ({why}); '
                                  'publishing /clock and the states again', self.k))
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
            'active': not self.inactive,
            'late commands': self.late, 'commands too old': self.too_old, 'foreign commands': self.foreign,
            'saturated winch-ticks': self.saturated_ticks, 'slack ticks': self.slack_ticks,
            'slack cables': list(self.slack), 'minimum tension (N)': self.min_tension,
            'on floor': self.on_floor,
        }
        self.min_tension = math.inf
        return values

    @property
    def braking(self) -> bool:
        """The brakes hold the drums over the next interval (timeout, e-stop, asked, inactive)."""
        return self.braked or self.estopped or self.brake_asked or self.inactive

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
        platform lands on the floor or leaves it (:func:`cdpr_model.control.plant_conditions.observe`).
        """
        return observe(self, self.s.tension_max, tick, slack, tensions, end_stop, on_floor)
