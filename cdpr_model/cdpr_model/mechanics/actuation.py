"""Actuator models: winding ratio (Eq. 2), inertia (Eq. 7), friction (Eq. 9), PID tuning (Eq. 15-17).

Sign convention used throughout cdpr_model: q_i = l_i / chi_i (Eq. 2), so q grows when cable is paid
out, and every winch torque (zeta_m, zeta_rg, zeta_f) is positive in that same pay-out direction.
The actuator equation is then I q'' = zeta_m + chi tau - zeta_friction(q'): a taut cable pulls the
drum towards paying out, and a motor holding it pushes back with a negative torque, so the paper's
torque set-point reads zeta_rg = -chi tau_rg in this frame. Eq. (6) and (8) hold as printed.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    'actuator_inertia',
    'braking_pulse',
    'friction_torque',
    'pid_gains',
    'pid_gains_from_motor',
    'winding_ratio',
]


def winding_ratio(drum_radius: float, pitch: float) -> float:
    """Winding ratio chi of a helical drum, Eq. (2): cable length per drum radian.

    Args:
        drum_radius: r, m.
        pitch: helix pitch, m per turn.

    Returns:
        chi = sqrt(r^2 + (pitch / 2 pi)^2), m/rad.
    """
    return math.hypot(drum_radius, pitch / (2.0 * math.pi))


def actuator_inertia(motor_inertia: float, reducer_inertia: float, gear_ratio: float) -> float:
    """Total actuator inertia seen at the drum, Eq. (7): I = r^2 (I_motor + I_reducer).

    Args:
        motor_inertia: kg m^2, motor with brake.
        reducer_inertia: kg m^2, reducer input side.
        gear_ratio: r, reducer ratio.

    Returns:
        I, kg m^2.
    """
    return gear_ratio**2 * (motor_inertia + reducer_inertia)


def friction_torque(
    qd: np.ndarray | float,
    dry: float,
    viscous: float,
    velocity_scale: float = 1.0,
) -> np.ndarray:
    """Friction torque of Eq. (9): zeta_d tanh(q' / eps) + zeta_v q'.

    The paper writes tanh(q') with q' in rad/s (``velocity_scale = 1``). A small ``velocity_scale``
    (eps, rad/s) makes the same law a near-dry (Coulomb) friction.

    Args:
        qd: joint velocity, rad/s.
        dry: zeta_d, N m.
        viscous: zeta_v, N m s/rad.
        velocity_scale: eps, rad/s (> 0).

    Returns:
        Friction torque opposing the motion, N m (same shape as ``qd``).
    """
    qd = np.asarray(qd, dtype=float)
    return dry * np.tanh(qd / velocity_scale) + viscous * qd


def pid_gains(upsilon_n: float, upsilon: float = 1.0) -> tuple[float, float, float]:
    """PID gains placing the tracking-error poles of Eq. (15) as in Eq. (16).

    Args:
        upsilon_n: pole frequency, rad/s.
        upsilon: damping of the second-order factor (1 gives Eq. 17's triple real pole).

    Returns:
        (Kp, Kd, Ki) = ((2v+1) U^2, (2v+1) U, U^3), in 1/s^2, 1/s, 1/s^3.
    """
    k = 2.0 * upsilon + 1.0
    return k * upsilon_n**2, k * upsilon_n, upsilon_n**3


def braking_pulse(
    torque_constant: float, back_emf_constant: float, resistance: float, inertia: float
) -> float:
    """Braking pulse of the motors, Sec. 3.3: Upsilon_c = k_t k_e / (varpi I).

    Args:
        torque_constant: k_t, N m/A.
        back_emf_constant: k_e, V s/rad.
        resistance: varpi, armature resistance, Ohm.
        inertia: I, kg m^2 (Eq. 7).

    Returns:
        Upsilon_c, rad/s.
    """
    return torque_constant * back_emf_constant / (resistance * inertia)


def pid_gains_from_motor(
    torque_constant: float, back_emf_constant: float, resistance: float, inertia: float
) -> tuple[float, float, float]:
    """Eq. (17) gains with Upsilon_n = 2 Upsilon_c (Sec. 3.3).

    Args:
        torque_constant: k_t, N m/A.
        back_emf_constant: k_e, V s/rad.
        resistance: varpi, Ohm.
        inertia: I, kg m^2.

    Returns:
        (Kp, Kd, Ki).
    """
    upsilon_n = 2.0 * braking_pulse(torque_constant, back_emf_constant, resistance, inertia)
    return pid_gains(upsilon_n)
