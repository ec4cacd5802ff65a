"""The node set at 1 kHz beside the middleware's floor: real-time factor, latency, CPU per node.

Measured side by side in one run, medians: the bare lockstep floor (``bench_dds_floor.py``), the
lockstep loop with separate processes and composed in one process (run alternately), the free-run loop
with the recorder on (and how many ticks its bag lacks) alternating with the bare free-run floor;
``--all`` adds the other executors. The plant
measures its own wall time from the first command to the last tick and the latency from publishing
state k to receiving command k (its run_complete status). Issue 15's targets are printed as met or
missed (a miss does not fail ``make bench``). ``--json`` prints one object keyed ``lockstep``,
``composed``, ``free_run``, ``lockstep_floor``, ``free_run_floor``, each with ``ticks``, ``wall_s``,
``real_time_factor``, ``late_ticks``, ``latency_p50_us``, ``latency_p99_us`` and ``cpu_s``.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

os.environ.setdefault('ROS_DOMAIN_ID', str(1 + os.getpid() % 100))
os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')

from cdpr_bringup_scripts.bag_io import read_messages  # noqa: E402
from cdpr_bringup_scripts.ros_backend import RunFailed, run_model_ros, run_timing  # noqa: E402
from cdpr_model.mechanics.robot import load_robot  # noqa: E402
from cdpr_model.reference.scenario import Scenario, SimSettings, build_scenario  # noqa: E402
from cdpr_ros.convert import reference_ticks  # noqa: E402
from cdpr_ros.ticks import TICKED, message_ticks  # noqa: E402


def _both(**params: object) -> dict[str, dict[str, object]]:
    return {'elastic_plant': dict(params), 'pid_controller': dict(params)}


# The shipped defaults first, then without real-time scheduling, then on stock rclpy too (transport:
# rclpy, cdpr_ros.transport); last the four nodes composed in one process (defaults).
# Name -> (parameter overrides, composed).
EXECUTORS: dict[str, tuple[dict[str, dict[str, object]], bool]] = {
    'hot_path+fifo': ({}, False),
    'hot_path': (_both(realtime_priority=0), False),
    'rclpy': (_both(realtime_priority=0, transport='rclpy'), False),
    'composed+fifo': ({}, True),
}


def floor(priority: int, lockstep: bool, ticks: int = 8000) -> dict[str, Any]:
    """bench_dds_floor.py's figures (JSON), measured now."""
    script = Path(__file__).with_name('bench_dds_floor.py')
    out = subprocess.run(
        [sys.executable, str(script), str(ticks), str(priority), '--json', *(['--lockstep'] * lockstep)],
        capture_output=True, text=True, timeout=300, check=True,
    ).stdout.strip()
    return dict(json.loads(out.splitlines()[-1]))


def measure(sc: Scenario, mode: str, executor: str, repeats: int, record: bool = False) -> dict[str, Any]:
    """Median figures of ``repeats`` runs of the rigid model (run_timing's keys, plus runs and failed)."""
    runs = [one_run(sc, mode, executor, k, record) for k in range(repeats)]
    return summary(runs, record)


def one_run(sc: Scenario, mode: str, executor: str, k: int, record: bool = False) -> dict[str, Any] | str:
    """run_timing's figures of one run (with ``bag_missing`` if recorded), or why it failed."""
    ns = f'/bench_{executor.replace("+", "_")}_{mode}_{k}{"_rec" if record else ""}'
    with tempfile.TemporaryDirectory() as tmp:
        try:
            _, data = run_model_ros(
                sc, 'rigid', namespace=ns, mode=mode, timeout=120, overrides=EXECUTORS[executor][0],
                composed=EXECUTORS[executor][1], record=Path(tmp) / 'bag' if record else None,
            )
        except RunFailed as exc:             # a stalled run is a result too: count it, show why, go on
            return str(exc)[:2000]
        row = run_timing(data)
        if record:
            row['bag_missing'] = _missing(sc, Path(tmp) / 'bag', row['ticks'])
        return row


def summary(runs: list[dict[str, Any] | str], record: bool = False) -> dict[str, Any]:
    """Medians of the runs that completed; the failed ones' reasons."""
    rows = [r for r in runs if isinstance(r, dict)]
    failed = [r for r in runs if isinstance(r, str)]
    out: dict[str, Any] = {'runs': len(rows), 'failed': failed}
    if record and rows:
        out['bag_missing'] = rows[-1]['bag_missing']
    if rows:
        for key in ('ticks', 'wall_s', 'real_time_factor', 'late_ticks', 'latency_p50_us', 'latency_p99_us'):
            out[key] = statistics.median(r[key] for r in rows)
        names = sorted({n for r in rows for n in r['cpu_s']})
        out['cpu_s'] = {n: statistics.median(r['cpu_s'][n] for r in rows if n in r['cpu_s']) for n in names}
    return out


def medians(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """The median of each number of ``rows`` (bench_dds_floor.py's figures), nested dicts too.

    Anything else is taken from the first row.
    """
    out: dict[str, Any] = {'runs': len(rows)}
    for key, value in rows[0].items():
        if isinstance(value, dict):
            out[key] = medians([row[key] for row in rows])
            del out[key]['runs']
        elif isinstance(value, (int, float)) and not isinstance(value, bool):
            out[key] = statistics.median(row[key] for row in rows)
        else:
            out[key] = value
    return out


def _missing(sc: Scenario, bag: Path, ticks: int) -> dict[str, int]:
    """Distinct ticks of a run missing from its bag: ground truth, references, commands.

    Ground truth from ``plant_state_chunk`` (and ``plant_state`` if recorded per tick), commands likewise
    from ``torque_command_chunk``: ``unanswered`` counts the ticks with no command in the bag, which in
    free-run includes the states the controller skipped (``states_skipped`` in ``status``: it sends no
    command for those).
    """
    n = sc.robot.n_cables
    expected = {'ground_truth': set(range(ticks + 1)), 'unanswered': set(range(ticks + 1)),
                'feedforward_reference': set(range(len(sc.trajectory)))}
    seen: dict[str, set[int]] = {k: set() for k in expected}
    kinds = {'plant_state': 'ground_truth', 'plant_state_chunk': 'ground_truth',
             'torque_command': 'unanswered', 'torque_command_chunk': 'unanswered'}
    for topic, msgtype, _, msg in read_messages(bag):
        name = topic.rsplit('/', 1)[1]
        if name == 'feedforward_reference':
            seen[name].update(reference_ticks(msg, n))
        elif name in kinds and msgtype in TICKED:
            seen[kinds[name]].update(message_ticks(msgtype, msg))
    return {k: len(want - seen[k]) for k, want in expected.items()}


def line(label: str, f: dict[str, Any], floor_rtf: float | None = None) -> str:
    """One row of the table."""
    if not f.get('runs', 1):
        return f'  {label:<26}: every run failed: {f["failed"]}'
    ratio = f' = {f["real_time_factor"] / floor_rtf:.2f} x the floor' if floor_rtf else ''
    cpu = ', '.join(f'{k} {v:.2f}' for k, v in sorted(f['cpu_s'].items()))
    failed = f', {len(f["failed"])} failed: {f["failed"]}' if f.get('failed') else ''
    if 'bag_missing' in f:
        failed += f'; ticks missing from the bag {f["bag_missing"]}'
    return (f'  {label:<26}: {int(f["ticks"])} ticks in {f["wall_s"]:.2f} s, real-time factor '
            f'{f["real_time_factor"]:.2f}{ratio}, late {int(f["late_ticks"])}, latency p50 '
            f'{f["latency_p50_us"]:.0f} us, p99 {f["latency_p99_us"]:.0f} us; CPU s {cpu}{failed}')


def targets(r: dict[str, dict[str, Any]]) -> list[str]:
    """Issue 15's targets against the figures of this run (printed; a miss does not fail the bench)."""
    def rtf(key: str) -> float:
        return float(r[key].get('real_time_factor', 0.0))
    # (name, figure, bound, the figure must be at least the bound)
    checks = [
        ('lockstep / its floor', rtf('lockstep') / rtf('lockstep_floor'), 0.8, True),
        ('lockstep real-time factor', rtf('lockstep'), 1.0, True),
        ('composed / lockstep', rtf('composed') / max(rtf('lockstep'), 1e-9), 2.0, True),
        ('composed real-time factor', rtf('composed'), 3.0, True),
        ('free-run late ticks, recorder on', float(r['free_run'].get('late_ticks', 1e9)),
         1.5 * float(r['free_run_floor']['late_ticks']), False),
    ]
    return [f'  target {name} {">=" if at_least else "<="} {bound:g}: {value:.2f} -> '
            f'{"met" if (value >= bound if at_least else value <= bound) else "MISSED"}'
            for name, value, bound, at_least in checks]


def main() -> None:
    """Run the benchmark and print its table (or, with --json, one JSON object)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--json', action='store_true', help='print only one JSON object of the figures')
    parser.add_argument('--all', action='store_true', help='every executor, not only the defaults')
    args = parser.parse_args()
    sc = build_scenario(load_robot('creator'), SimSettings())
    say = (lambda text: print(text, file=sys.stderr)) if args.json else print
    say(f'ROS node set, CREATOR, 1 kHz, rigid model, 4 nodes + the experiment monitor on {os.cpu_count()} '
        'cores; medians; figures side by side in one run')
    r: dict[str, dict[str, Any]] = {'lockstep_floor': floor(50, True)}
    say(line('lockstep floor (bare)', r['lockstep_floor']))
    # separate and composed alternate, so that both see the same moments of a noisy machine
    pairs = [(one_run(sc, 'lockstep', 'hot_path+fifo', k), one_run(sc, 'lockstep', 'composed+fifo', k))
             for k in range(3)]
    r['lockstep'] = summary([p[0] for p in pairs])
    say(line('lockstep', r['lockstep'], r['lockstep_floor']['real_time_factor']))
    r['composed'] = summary([p[1] for p in pairs])
    say(line('lockstep composed', r['composed'], r['lockstep_floor']['real_time_factor']))
    # the free-run floor and the loop alternate too: late ticks follow the machine's moment most of all
    floors: list[dict[str, Any]] = []
    runs: list[dict[str, Any] | str] = []
    for k in range(3):
        floors.append(floor(50, False))
        runs.append(one_run(sc, 'free_run', 'hot_path+fifo', k, True))
    r['free_run_floor'] = medians(floors)
    say(line('free-run floor (bare)', r['free_run_floor']))
    r['free_run'] = summary(runs, record=True)
    say(line('free-run, recorder on', r['free_run']))
    if args.all:
        for executor in ('hot_path', 'rclpy'):
            for mode in ('lockstep', 'free_run'):
                say(line(f'{mode} {executor}', measure(sc, mode, executor, 2)))
    for text in targets(r):
        say(text)
    if args.json:
        print(json.dumps(r, indent=1))


if __name__ == '__main__':
    main()
