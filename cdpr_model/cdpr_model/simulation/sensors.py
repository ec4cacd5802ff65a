"""What the drives measure: the encoder's quantised drum angle and a noisy torque (each off by default).

The plant's ground truth (pose, tensions, the true angles) is never touched; only what a real robot's
drives report is. The speed is left as the plant's: a drive reports a filtered speed estimate whose
filter is the drive maker's, and the one chosen here is none.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ['SensorSettings', 'Sensors', 'encoder_quantum', 'quantise']


@dataclass(frozen=True)
class SensorSettings:
    """The drives' measurement model."""

    encoder_counts: int = 0      # counts per drum turn; 0: the exact angle
    torque_noise: float = 0.0    # N m, standard deviation of the measured torque's white noise; 0: exact
    seed: int = 0                # of the torque noise (the same seed, the same noise tick by tick)

    def __post_init__(self) -> None:
        if self.encoder_counts < 0:
            raise ValueError(f'encoder_counts must be >= 0 (0: exact angles), got {self.encoder_counts}')
        if not (math.isfinite(self.torque_noise) and self.torque_noise >= 0.0):
            raise ValueError(f'torque_noise must be a finite standard deviation >= 0 N m, got '
                             f'{self.torque_noise}')


def encoder_quantum(counts: int) -> float:
    """One encoder count in rad (0.0 for an exact encoder, ``counts`` = 0)."""
    return 2.0 * math.pi / counts if counts > 0 else 0.0


def quantise(q: np.ndarray, quantum: float) -> np.ndarray:
    """Angles rounded to the nearest count, ``quantum * floor(q / quantum + 0.5)``, rad (q itself for 0).

    The compiled closed loop (:mod:`cdpr_model.simulation.closed_loop`) computes the same expression, so
    the offline loop and the simulator node measure the same angles bit for bit.
    """
    if quantum == 0.0:
        return q
    out: np.ndarray = quantum * np.floor(q / quantum + 0.5)
    return out


class Sensors:
    """The measurement applied to each published actuator state.

    The torque noise is drawn once per tick, in tick order from the seed: a tick published again (a
    lockstep wait, tick 0 before time starts) carries the same noise, so tick k's noise is the seed's
    k-th draw however often a tick was repeated.
    """

    def __init__(self, settings: SensorSettings, n: int) -> None:
        """Args: settings: the measurement model. n: number of winches."""
        self.settings = settings
        self.quantum = encoder_quantum(settings.encoder_counts)
        self._rng = np.random.default_rng(settings.seed)
        self._n = n
        self._tick = -1
        self._noise = np.zeros(n)

    def measure(self, q: np.ndarray, applied: np.ndarray, tick: int) -> tuple[list[float], list[float]]:
        """The message fields of tick ``tick``'s actuator state: :meth:`position` and :meth:`torque`."""
        return self.position(q).tolist(), self.torque(applied, tick).tolist()

    def position(self, q: np.ndarray) -> np.ndarray:
        """The encoders' angles, rad."""
        return quantise(q, self.quantum)

    def torque(self, applied: np.ndarray, tick: int) -> np.ndarray:
        """The measured torque of tick ``tick``: ``applied`` plus that tick's white noise, N m.

        Raises:
            ValueError: ``tick`` is older than the newest one measured (the draws go forward only).
        """
        if self.settings.torque_noise == 0.0:
            return applied
        if tick < self._tick:
            raise ValueError(f'tick {tick} measured after tick {self._tick}: the noise is drawn in tick '
                             'order')
        while self._tick < tick:
            self._noise = self._rng.normal(0.0, self.settings.torque_noise, self._n)
            self._tick += 1
        noisy: np.ndarray = applied + self._noise
        return noisy
