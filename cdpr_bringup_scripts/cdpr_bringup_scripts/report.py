"""Tables, results.json and figures of an experiment (shared by the offline and ROS backends)."""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from cdpr_model.study.experiment import PAPER, ModelRun

JSON_KEYS = ('error_at_tf_mm', 'max_error_mm', 'p2p_first_mm', 'p2p_fifth_mm', 'p2p_dz_first_mm',
             'decrement', 'min_tension_n', 'max_torque_nm')


def _finite_or_none(v: Any) -> Any:
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def results_dict(robot: str, f1_hz: float, runs: Sequence[ModelRun], settings: dict[str, Any],
                 monte_carlo: dict[str, Any] | None = None) -> dict[str, Any]:
    """The results.json content (keys documented in docs/experiment.md).

    Args:
        robot: robot name.
        f1_hz: first natural frequency at the start pose, Hz.
        runs: model runs.
        settings: the simulation settings used.
        monte_carlo: optional Monte Carlo summary.

    Returns:
        A JSON-serialisable dict (NaN becomes null).
    """
    out: dict[str, Any] = {
        'robot': robot,
        'f1_hz': f1_hz,
        'settings': settings,
        'models': {r.model: {k: _finite_or_none(v) for k, v in r.metrics.items()} for r in runs},
        'paper': PAPER,
    }
    if monte_carlo is not None:
        out['monte_carlo'] = monte_carlo
    return out


def format_table(results: dict[str, Any]) -> str:
    """Plain-text comparison table with the paper's numerical values beside ours."""
    paper = PAPER['numerical']['error_at_tf_mm']
    models = results['models']
    rigid = models.get('rigid', {})
    lines = [
        f"robot {results['robot']}: f1 = {results['f1_hz']:.3f} Hz (paper, CREATOR: {PAPER['f1_hz']} Hz); "
        f"plant friction {results['settings'].get('friction')}",
        f"{'model':<24} {'|dp|(tf) mm':>12} {'paper mm':>9} {'vs rigid':>9} {'max mm':>8} "
        f"{'p2p1 mm':>8} {'p2p5 mm':>8} {'decr':>6} {'p2p1 dz':>8} {'min tau N':>9} {'max zeta':>8}",
    ]

    def fmt(v: Any, spec: str) -> str:
        if v is None or (isinstance(v, float) and not math.isfinite(v)):
            return 'n/a'.rjust(int(spec.split('.')[0]))
        return format(v, spec)

    for name, m in models.items():
        rel = None
        if rigid.get('error_at_tf_mm'):
            rel = 1.0 - m['error_at_tf_mm'] / rigid['error_at_tf_mm']
        lines.append(
            f"{name:<24} {fmt(m['error_at_tf_mm'], '12.4f')} {fmt(paper.get(name), '9.2f')} "
            f"{fmt(None if rel is None else 100 * rel, '8.1f')}% {fmt(m['max_error_mm'], '8.4f')} "
            f"{fmt(m['p2p_first_mm'], '8.4f')} {fmt(m['p2p_fifth_mm'], '8.4f')} "
            f"{fmt(m['decrement'], '6.2f')} "
            f"{fmt(m['p2p_dz_first_mm'], '8.4f')} {fmt(m['min_tension_n'], '9.3f')} "
            f"{fmt(m['max_torque_nm'], '8.4f')}"
        )
    lines.append('paper (numerical, Sec. 5): |dp|(t_f) 13.14 / 2.18 / 0.58 mm (rigid / elasto-static / '
                 'elasto-dynamic); elasto-dynamic vs rigid: first p2p -35 %, fifth p2p -26 %')
    if 'monte_carlo' in results:
        lines.append('Monte Carlo (plant ES, mass, friction perturbed; median [5 %, 95 %]):')
        for name, per in results['monte_carlo']['models'].items():
            e = per['error_at_tf_mm']
            p = per['p2p_first_mm']
            lines.append(f"  {name:<22} |dp|(tf) {e['median']:.4f} [{e['p05']:.4f}, {e['p95']:.4f}] mm   "
                         f"p2p1 {p['median']:.4f} [{p['p05']:.4f}, {p['p95']:.4f}] mm")
    return '\n'.join(lines)


def write_figures(out_dir: Path, runs: Sequence[ModelRun], t_f: float) -> list[Path]:
    """PNG figures: dz(t) and |dp|(t) (Fig. 9), torque set-points (Fig. 11), p2p bars (Fig. 13/15), split.

    Args:
        out_dir: output folder.
        runs: model runs.
        t_f: end of the motion, s.

    Returns:
        The written files.
    """
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    out_dir.mkdir(parents=True, exist_ok=True)
    files = []
    # the third on a log scale (floored at 1e-7 mm): the models other than rigid lie 10-1000 times lower
    fig, ax = plt.subplots(3, 1, figsize=(9, 9.5), sharex=True)
    for r in runs:
        t = r.series['time']
        keep = t >= 0.0
        ax[0].plot(t[keep], 1e3 * r.series['dp'][keep, 2], label=r.model)
        ax[1].plot(t[keep], 1e3 * r.series['dp_norm'][keep], label=r.model)
        ax[2].semilogy(t[keep], np.maximum(1e3 * r.series['dp_norm'][keep], 1e-7), label=r.model)
    ax[0].set_ylabel('dz (mm)')
    ax[1].set_ylabel('|dp| (mm)')
    ax[2].set_ylabel('|dp| (mm, log)')
    ax[2].set_xlabel('time (s)')
    for a in ax:
        a.axvline(t_f, color='k', lw=0.5)
        a.grid(True, alpha=0.3)
    ax[0].legend(fontsize=8)
    fig.suptitle('End-effector tracking error (cf. paper Fig. 9)')
    files.append(out_dir / 'tracking_error.png')
    fig.savefig(files[-1], dpi=110)
    plt.close(fig)

    n = runs[0].series['torque'].shape[1]
    fig, axes = plt.subplots(n, 1, figsize=(9, 2.2 * n), sharex=True)
    ax = np.atleast_1d(axes)  # type: ignore[call-overload]  # one Axes when n == 1
    for r in runs:
        t = r.series['time']
        for i in range(n):
            ax[i].plot(t, r.series['torque'][:, i], label=r.model, lw=0.8)
    for i in range(n):
        ax[i].set_ylabel(f'zeta_m{i + 1} (N m)')
        ax[i].grid(True, alpha=0.3)
    ax[-1].set_xlabel('time (s)')
    ax[0].legend(fontsize=7)
    fig.suptitle('Motor torque set-points (cf. paper Fig. 11)')
    files.append(out_dir / 'torques.png')
    fig.savefig(files[-1], dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(8, 4))
    names = [r.model for r in runs]
    x = np.arange(len(names))
    ax.bar(x - 0.2, [r.metrics['p2p_first_mm'] for r in runs], 0.4, label='first p2p')
    ax.bar(x + 0.2, [r.metrics['p2p_fifth_mm'] for r in runs], 0.4, label='fifth p2p')
    ax.set_xticks(x, names, rotation=20, fontsize=8)
    ax.set_ylabel('|dp| peak-to-peak (mm)')
    ax.legend()
    fig.suptitle('Residual vibration during the pause (cf. paper Fig. 13/15)')
    fig.tight_layout()
    files.append(out_dir / 'peak_to_peak.png')
    fig.savefig(files[-1], dpi=110)
    plt.close(fig)

    split = [r for r in runs if 'dp_tracking' in r.series]
    if split:
        fig, ax = plt.subplots(2, 1, figsize=(9, 7), sharex=True)
        for r in split:
            t = r.series['time']
            keep = t >= 0.0
            for a, key in zip(ax, ('dp_tracking', 'dp_cable'), strict=True):
                part = 1e3 * np.linalg.norm(r.series[key][keep], axis=1)
                a.plot(t[keep], np.maximum(part, 1e-6), label=r.model)
        ax[0].set_ylabel("|actuators' tracking part| (mm)")
        ax[1].set_ylabel("|cables' part| (mm)")
        ax[1].set_xlabel('time (s)')
        for a in ax:
            a.axvline(t_f, color='k', lw=0.5)
            a.set_yscale('log')
            a.set_ylim(bottom=1e-5)
            a.grid(True, alpha=0.3)
        ax[0].legend(fontsize=8)
        fig.suptitle('Where the end-effector error comes from (cdpr_model.study.error_split)')
        files.append(out_dir / 'error_split.png')
        fig.savefig(files[-1], dpi=110)
        plt.close(fig)
    return files


def write_results(out_dir: Path, results: dict[str, Any]) -> Path:
    """Write results.json."""
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / 'results.json'
    path.write_text(json.dumps(results, indent=2, allow_nan=False) + '\n', encoding='utf-8')
    return path
