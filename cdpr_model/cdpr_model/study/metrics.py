"""Performance metrics of Sec. 5-6.

Error norm at a time, peak-to-peak amplitudes of the residual vibration, decrement (first / fifth
peak-to-peak), static deflection.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ['Vibration', 'error_at', 'peak_to_peak', 'residual_vibration']


def error_at(time: np.ndarray, signal: np.ndarray, t: float) -> float:
    """Value of a sampled signal at time t (linear interpolation).

    Args:
        time: (N,) increasing sample times, s.
        signal: (N,) values.
        t: query time, s (inside the sampled range).

    Returns:
        The interpolated value.

    Raises:
        ValueError: t outside the sampled range.
    """
    if not time[0] - 1e-12 <= t <= time[-1] + 1e-12:
        raise ValueError(f'time {t} outside the sampled range [{time[0]}, {time[-1]}]')
    return float(np.interp(t, time, signal))


def peak_to_peak(signal: np.ndarray, floor: float = 0.0) -> np.ndarray:
    """Peak-to-peak amplitudes of an oscillation: each local maximum minus the next local minimum.

    Extrema whose swing to the next extremum is at most ``floor`` are taken as noise and skipped.

    Args:
        signal: (N,) samples of the residual vibration.
        floor: smallest swing counted, in the signal's unit.

    Returns:
        (K,) amplitudes in time order (empty if the signal does not oscillate).
    """
    x = np.asarray(signal, dtype=float)
    if x.size < 3:
        return np.zeros(0)
    dx = np.diff(x)
    # Indices where the slope changes sign (plateaus merged onto their first sample).
    nz = np.flatnonzero(dx != 0.0)
    if nz.size < 2:
        return np.zeros(0)
    s = np.sign(dx[nz])
    turn = nz[1:][s[1:] != s[:-1]]
    kinds = s[1:][s[1:] != s[:-1]]            # +1: a minimum before a rise, -1: a maximum
    values = x[turn]
    amps = []
    k = 0
    while k < values.size - 1:
        if kinds[k] < 0 and kinds[k + 1] > 0:
            swing = values[k] - values[k + 1]
            if swing > floor:
                amps.append(swing)
            k += 2
        else:
            k += 1
    return np.asarray(amps)


@dataclass(frozen=True)
class Vibration:
    """Residual vibration after the motion ends."""

    amplitudes: np.ndarray      # every peak-to-peak amplitude, in time order
    first: float                # 1st peak-to-peak (NaN if none)
    fifth: float                # 5th peak-to-peak (NaN if fewer than five)
    decrement: float            # first / fifth (Sec. 6.3.2; NaN if undefined)


def residual_vibration(
    time: np.ndarray, signal: np.ndarray, t_start: float, floor: float = 1e-9
) -> Vibration:
    """Peak-to-peak amplitudes and decrement of ``signal`` after ``t_start`` (the pause).

    Args:
        time: (N,) sample times, s.
        signal: (N,) samples, e.g. ||delta p|| in m.
        t_start: start of the steady-state phase (t_f), s.
        floor: smallest swing counted.

    Returns:
        The residual vibration figures.
    """
    amps = peak_to_peak(np.asarray(signal)[np.asarray(time) >= t_start], floor)
    first = float(amps[0]) if amps.size >= 1 else float('nan')
    fifth = float(amps[4]) if amps.size >= 5 else float('nan')
    dec = first / fifth if amps.size >= 5 and fifth > 0 else float('nan')
    return Vibration(amps, first, fifth, dec)
