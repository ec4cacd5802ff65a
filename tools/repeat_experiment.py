"""Lockstep runs of ``cdpr-experiment --backend ros`` in a row, each timed and compared with offline.

    python tools/repeat_experiment.py --runs 50 [--models rigid] [--limit 60]

A run passes when it exits 0 within ``--limit`` s of wall time and its metrics equal the offline
backend's to 1e-3 mm (1e-6 m). Prints one line per run, then the median and worst wall time; exits 1
if any run failed.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time

KEYS = ('error_at_tf_mm', 'max_error_mm', 'p2p_first_mm')


def experiment(backend: str, models: str, out: str, timeout: float) -> tuple[dict, float]:
    """One cdpr-experiment run; returns (results.json, wall seconds)."""
    t0 = time.monotonic()
    proc = subprocess.run(
        [
            'cdpr-experiment',
            '--backend',
            backend,
            '--models',
            models,
            '--json',
            '--no-plots',
            '--out',
            out,
            '--namespace',
            f'/repeat_{int(t0 * 1000) % 100000}',
        ],
        capture_output=True,
        text=True,
        timeout=timeout,
    )
    wall = time.monotonic() - t0
    if proc.returncode != 0:
        raise RuntimeError(f'exit {proc.returncode}: {proc.stderr[-2000:]}')
    return json.loads(proc.stdout), wall


def metrics(results: dict) -> dict[str, dict[str, float]]:
    """{model: {key: value}} of a results.json."""
    return {model: {k: row[k] for k in KEYS} for model, row in results['models'].items()}


def main(argv: list[str] | None = None) -> int:
    """Entry point."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--runs', type=int, default=50)
    parser.add_argument('--models', default='rigid')
    parser.add_argument('--limit', type=float, default=60.0, help='s of wall time per run')
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as out:
        offline = metrics(experiment('offline', args.models, out, 600.0)[0])
        walls, failed = [], 0
        for i in range(args.runs):
            try:
                results, wall = experiment('ros', args.models, out, args.limit + 60.0)
                diff = max(
                    abs(v - offline[m][k]) for m, row in metrics(results).items() for k, v in row.items()
                )
                ok = wall <= args.limit and diff <= 1e-3
                what = f'{wall:.1f} s, largest metric difference to offline {diff:.2e} mm'
            except (RuntimeError, subprocess.TimeoutExpired) as exc:
                ok, wall, what = False, float('nan'), str(exc)
            walls.append(wall)
            failed += not ok
            print(f'run {i + 1}/{args.runs}: {"ok" if ok else "FAILED"}: {what}', flush=True)
    good = [w for w in walls if w == w]
    if good:
        print(f'wall time per run: median {statistics.median(good):.1f} s, worst {max(good):.1f} s')
    print(f'{args.runs - failed} of {args.runs} runs within {args.limit:.0f} s and equal to offline')
    return 1 if failed else 0


if __name__ == '__main__':
    sys.exit(main())
