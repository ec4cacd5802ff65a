"""The feedback loop of Sec. 3.1.2: PID torque law of Eq. (6)-(8) at Delta t_a, with saturation.

zeta_m = I h + zeta_f + zeta_rg,  h = q''_rg + Kp e + Kd e' + Ki int e,  e = q_ref - q   (Eq. 6, 8)

The command computed from the measurement at tick beta is applied over
[(beta + j_beta) dt_a, (beta + j_beta + 1) dt_a] (zero-order hold); :func:`applied_command_tick`
states that rule once for the offline loop and the simulator node.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from cdpr_model.mechanics.robot import Robot

__all__ = ['PidGains', 'PidState', 'applied_command_tick', 'initial_controller_state', 'pid_torque']


@dataclass(frozen=True)
class PidGains:
    """Gains and limits of the feedback loop."""

    kp: float                   # 1/s^2
    kd: float                   # 1/s
    ki: float                   # 1/s^3
    inertia: float              # I, kg m^2 (Eq. 7)
    torque_max: float           # N m
    dt: float                   # Delta t_a, s

    @classmethod
    def of_robot(cls, robot: Robot) -> PidGains:
        """The gains of a robot file's ``control`` section, with its actuator's inertia and limit."""
        c = robot.control
        return cls(c.kp, c.kd, c.ki, robot.actuator.inertia, robot.actuator.torque_max, c.dt_feedback)


@dataclass
class PidState:
    """Integrator and saturation counter of the feedback loop (mutable, one per controller)."""

    integral: np.ndarray        # int e dt, rad s
    saturations: int = 0        # winch-ticks clamped so far


@numba.njit(cache=True, inline='always')
def _pid(q, qd, q_ref, qd_ref, qdd_rg, zeta_rg, zeta_f, integral,  # type: ignore[no-untyped-def]  # numba types it
         kp, kd, ki, inertia, tmax, dt, out, saturated):
    count = 0
    for i in range(q.size):
        e = q_ref[i] - q[i]
        integral[i] += e * dt
        h = qdd_rg[i] + kp * e + kd * (qd_ref[i] - qd[i]) + ki * integral[i]       # Eq. (8)
        z = inertia * h + zeta_f[i] + zeta_rg[i]                                   # Eq. (6)
        if z > tmax:
            z = tmax
            saturated[i] = True
            count += 1
        elif z < -tmax:
            z = -tmax
            saturated[i] = True
            count += 1
        else:
            saturated[i] = False
        out[i] = z
    return count


def pid_torque(
    gains: PidGains,
    state: PidState,
    q: np.ndarray,
    qd: np.ndarray,
    q_ref: np.ndarray,
    qd_ref: np.ndarray,
    qdd_rg: np.ndarray,
    zeta_rg: np.ndarray,
    zeta_f: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """One tick of the feedback loop, Eq. (6)-(8); updates the integrator in ``state``.

    Args:
        gains: gains and limits.
        state: integrator and saturation counter (updated in place).
        q: measured winch angles, rad.
        qd: measured winch velocities, rad/s.
        q_ref: reference angles, rad.
        qd_ref: reference velocities, rad/s (for e').
        qdd_rg: rigid reference accelerations, rad/s^2.
        zeta_rg: tension torque set-point, N m.
        zeta_f: friction compensation, N m.

    Returns:
        (zeta_m, saturated): torques after saturation (N m) and the per-winch saturation flags.
    """
    out = np.empty(q.size)
    saturated = np.zeros(q.size, dtype=np.bool_)
    state.saturations += _pid(
        q, qd, q_ref, qd_ref, qdd_rg, zeta_rg, zeta_f, state.integral,
        gains.kp, gains.kd, gains.ki, gains.inertia, gains.torque_max, gains.dt, out, saturated,
    )
    return out, saturated


def initial_controller_state(
    zeta_hold: np.ndarray, zeta_rg0: np.ndarray, zeta_f0: np.ndarray, gains: PidGains
) -> np.ndarray:
    """Integrator value that makes the first PID output equal the holding torque (bumpless start).

    Args:
        zeta_hold: torque that holds the plant at rest, N m.
        zeta_rg0: first torque set-point, N m.
        zeta_f0: first friction compensation, N m.
        gains: PID gains.

    Returns:
        The initial int e dt, rad s.
    """
    if gains.ki == 0.0:
        return np.zeros_like(zeta_hold)
    integral: np.ndarray = (zeta_hold - zeta_rg0 - zeta_f0) / (gains.inertia * gains.ki)
    return integral


def applied_command_tick(tick: int, delay_ticks: int) -> int:
    """Tick of the measurement whose command the actuators hold over [tick, tick + 1].

    Args:
        tick: current actuator tick.
        delay_ticks: j_beta.

    Returns:
        tick - j_beta (negative: no command yet, the actuators hold the initial torque).
    """
    return tick - delay_ticks
