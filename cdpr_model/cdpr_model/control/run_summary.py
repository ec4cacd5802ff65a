"""The plant's run summary: ticks, wall time, late commands and latency, as text and as figures."""

from __future__ import annotations

from dataclasses import dataclass

from cdpr_model.control.events import Code, Level, Report
from cdpr_model.control.latency import LatencyHistogram

__all__ = ['RunEvent', 'RunSummary']


class RunEvent(Code):
    """The plant's report at the end of a run."""

    RUN_COMPLETE = 'run_complete'


@dataclass(frozen=True)
class RunSummary:
    """What a finished run reports (``run_complete``); programs read :meth:`report`'s figures."""

    ticks: int                  # ticks stepped
    wall_s: float               # wall time from the first tick to the last, s
    dt: float                   # s, one tick
    late_commands: int          # free-run: ticks that held an older command
    latency_p50_s: float        # state published -> its command received, median, s (NaN: none measured)
    latency_p99_s: float        # the same, 99th percentile, s

    @classmethod
    def of(cls, ticks: int, wall_s: float, dt: float, late: int, latencies: LatencyHistogram) -> RunSummary:
        """The summary of a run whose latencies are in ``latencies``."""
        return cls(ticks, wall_s, dt, late, latencies.quantile(0.5), latencies.quantile(0.99))

    @property
    def real_time_factor(self) -> float:
        """Simulated time over wall time."""
        return self.ticks * self.dt / self.wall_s if self.wall_s > 0.0 else float('inf')

    def report(self) -> Report:
        """The ``run_complete`` report: a sentence and the same figures by key (units in the keys)."""
        text = (f'{self.ticks} ticks in {self.wall_s:.3f} s wall (real-time factor '
                f'{self.real_time_factor:.2f}), {self.late_commands} late commands, state-to-command '
                f'latency p50 {self.latency_p50_s * 1e6:.0f} us p99 {self.latency_p99_s * 1e6:.0f} us')
        values = (('ticks', float(self.ticks)), ('wall_s', self.wall_s), ('dt_s', self.dt),
                  ('real_time_factor', self.real_time_factor), ('late_commands', float(self.late_commands)),
                  ('latency_p50_s', self.latency_p50_s), ('latency_p99_s', self.latency_p99_s))
        return Report(RunEvent.RUN_COMPLETE, Level.OK, text, self.ticks, values)

    @classmethod
    def from_figures(cls, figures: dict[str, float]) -> RunSummary:
        """Read back from a ``run_complete`` report's figures.

        Raises:
            KeyError: a figure is missing (not a run_complete report of this version).
        """
        return cls(int(figures['ticks']), figures['wall_s'], figures['dt_s'], int(figures['late_commands']),
                   figures['latency_p50_s'], figures['latency_p99_s'])
