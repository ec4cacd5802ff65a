"""Run-time settings of the controller: Eq. (15)'s stability rule and a bumpless change of gains."""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field, replace

import numpy as np

from cdpr_model.control.controller import PidGains, PidState
from cdpr_model.control.controller_io import ControllerSettings
from cdpr_model.control.events import Event, Level, Report

__all__ = ['GainSet', 'RunTimeChanges', 'instability', 'retuned']


@dataclass(frozen=True)
class GainSet:
    """The three gains of Eq. (8), one value for every joint."""

    kp: float                   # 1/s^2
    kd: float                   # 1/s
    ki: float                   # 1/s^3

    @classmethod
    def of(cls, gains: PidGains) -> GainSet:
        """The gains in force in ``gains``."""
        return cls(gains.kp, gains.kd, gains.ki)


def instability(g: GainSet) -> str | None:
    """Why ``g`` does not give a stable tracking error by Eq. (15), or None.

    Eq. (15): e(s) (s^3 + Kd s^2 + Kp s + Ki) = 0. By the Routh-Hurwitz criterion its three roots have
    negative real parts if and only if Kd > 0, Ki > 0 and Kd Kp > Ki (then Kp > 0 too). Eq. (17)'s triple
    pole at -Y_n meets it (Kd Kp = 9 Y_n^3 > Y_n^3 = Ki). This is the continuous-time rule: sampling at
    dt_a and the delay j_beta take some margin away, so gains near the bound are unsafe too.
    """
    values = {'gains.kp': g.kp, 'gains.kd': g.kd, 'gains.ki': g.ki}
    for name, value in values.items():
        if not math.isfinite(value):
            return f'{name} must be finite, got {value}'
    if g.kd <= 0.0 or g.ki <= 0.0:
        return (f'Kd = {g.kd:g} and Ki = {g.ki:g} must both be positive: Eq. (15) is unstable otherwise '
                '(Routh-Hurwitz)')
    if g.kd * g.kp <= g.ki:
        return (f'Kd Kp = {g.kd * g.kp:g} must exceed Ki = {g.ki:g}: Eq. (15) is unstable otherwise '
                '(Routh-Hurwitz)')
    return None


def retuned(gains: PidGains, new: GainSet, integral: np.ndarray, e: np.ndarray, e_dot: np.ndarray,
            ) -> tuple[PidGains, np.ndarray]:
    """The gains ``new`` from this tick on, bumpless: the integrator that keeps this tick's torque.

    Eq. (8) at this tick, with the integrator I updated first by e dt (as :func:`pid_torque` does):
    h = q''_rg + Kp e + Kd e' + Ki (I + e dt). The returned I' gives the same h with the new gains,
    I' = (Kp e + Kd e' + Ki (I + e dt) - Kp' e - Kd' e') / Ki' - e dt, so the torque does not jump; from
    the next tick on the new gains act on the error as it evolves.

    Args:
        gains: the gains in force.
        new: the gains to use (their :func:`instability` must be None).
        integral: the integrator before this tick's update, rad s.
        e: this tick's error q_ref - q, rad.
        e_dot: this tick's error rate, rad/s.

    Returns:
        (the new gains, the integrator to use for this tick).

    Raises:
        ValueError: ``new`` is unstable.
    """
    why = instability(new)
    if why:
        raise ValueError(why)
    dt = gains.dt
    h_old = gains.kp * e + gains.kd * e_dot + gains.ki * (integral + e * dt)
    integral_new: np.ndarray = (h_old - new.kp * e - new.kd * e_dot) / new.ki - e * dt
    return replace(gains, kp=new.kp, kd=new.kd, ki=new.ki), integral_new


@dataclass
class RunTimeChanges:
    """Changes asked for at run time (from any thread: deques append and pop atomically), taken at a tick.

    A new ``max_error`` is taken at the next state handled; new gains at the next tick the PID law runs
    (:func:`retuned`: bumpless). Each is reported once, at the tick it is taken, with its values.
    """

    _gains: deque[GainSet] = field(default_factory=deque)
    _max_error: deque[float] = field(default_factory=deque)

    def ask(self, gains: GainSet | None = None, max_error: float | None = None) -> None:
        """Ask for new gains (checked: :func:`instability` is None) and/or a new max_error (rad, > 0).

        Raises:
            ValueError: unstable gains, or a max_error that is not a positive number.
        """
        if gains is not None:
            why = instability(gains)
            if why:
                raise ValueError(why)
            self._gains.append(gains)
        if max_error is not None:
            if not (math.isfinite(max_error) and max_error > 0.0):
                raise ValueError(f'max_error must be a positive number of rad, got {max_error}')
            self._max_error.append(max_error)

    def settings(self, s: ControllerSettings, tick: int, reports: list[Report]) -> ControllerSettings:
        """``s`` with the newest max_error asked for since the last call."""
        if not self._max_error:
            return s
        value = s.max_error
        while self._max_error:
            value = self._max_error.popleft()
        reports.append(Report(Event.SETTING_CHANGED, Level.OK, f'max_error {value:g} rad from tick {tick}',
                              tick, (('max_error_rad', value),)))
        return replace(s, max_error=value)

    def gains(self, g: PidGains, pid: PidState, e: np.ndarray, e_dot: np.ndarray, tick: int,
              reports: list[Report]) -> PidGains:
        """``g`` with the newest gains asked for since the last call, ``pid``'s integrator made bumpless."""
        if not self._gains:
            return g
        new = GainSet.of(g)
        while self._gains:
            new = self._gains.popleft()
        out, pid.integral[:] = retuned(g, new, pid.integral, e, e_dot)
        text = f'Kp {new.kp:g}, Kd {new.kd:g}, Ki {new.ki:g} from tick {tick} (bumpless)'
        reports.append(Report(Event.GAINS_CHANGED, Level.OK, text, tick,
                              (('kp_per_s2', new.kp), ('kd_per_s', new.kd), ('ki_per_s3', new.ki))))
        return out
