"""The node set at 1 kHz: real-time factor, latency and CPU per node, lockstep and free-run.

Lockstep real-time factor (process start excluded), state-to-command
latency percentiles in lockstep and free-run, CPU seconds per node (start-up included, about 1 s
each), for the plant and controller on their hot path (cdpr_ros.hot_path) and on the
SingleThreadedExecutor alone. Medians over repeated runs, all in one process, one after the other.

The plant measures its own wall time from the first command to the last tick and the latency from
publishing state k to receiving command k; both come back in its run_complete status. Before the
loop runs, ``bench_dds_floor.py --lockstep`` measures the middleware's lockstep floor (two bare
processes exchanging the loop's per-tick messages back to back); every lockstep real-time factor is
also given as a ratio to that floor, measured in the same run.
"""

from __future__ import annotations

import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault('ROS_DOMAIN_ID', str(1 + os.getpid() % 100))
os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')

from cdpr_bringup_scripts.bag_io import mcap_file, read_messages  # noqa: E402
from cdpr_bringup_scripts.ros_backend import RunFailed, run_model_ros, run_timing  # noqa: E402
from cdpr_model.mechanics.robot import load_robot  # noqa: E402
from cdpr_model.study.scenario import SimSettings, build_scenario  # noqa: E402


def _both(**params: object) -> dict[str, dict[str, object]]:
    return {'elastic_plant': dict(params), 'pid_controller': dict(params)}


# The shipped defaults first, then without real-time scheduling, then without the hot path either;
# last the four nodes composed in one process (defaults). Name -> (parameter overrides, composed).
EXECUTORS: dict[str, tuple[dict[str, dict[str, object]], bool]] = {
    'hot_path+fifo': ({}, False),
    'hot_path': (_both(realtime_priority=0), False),
    'single_threaded': (_both(realtime_priority=0, hot_path=False), False),
    'composed+fifo': ({}, True),
}


FLOOR = re.compile(r'real-time factor ([\d.]+)')


def lockstep_floor(priority: int, ticks: int = 8000) -> tuple[float, str]:
    """The lockstep floor's real-time factor, with bench_dds_floor.py's line."""
    script = Path(__file__).with_name('bench_dds_floor.py')
    out = subprocess.run([sys.executable, str(script), str(ticks), str(priority), '--lockstep'],
                         capture_output=True, text=True, timeout=300, check=True).stdout.strip()
    m = FLOOR.search(out)
    assert m is not None, out
    return float(m.group(1)), out


def main() -> None:
    """Run the benchmark and print its table."""
    sc = build_scenario(load_robot('creator'), SimSettings())
    print(
        f'ROS node set, CREATOR, 1 kHz, rigid model, 4 nodes + the experiment monitor on {os.cpu_count()} '
        'cores'
    )
    floors = {}
    for priority in (50, 0):
        floors[priority], line = lockstep_floor(priority)
        print(f'  floor: {line}')
    for mode, repeats, executor in [
        (m, r, e) for m, r in (('lockstep', 3), ('free_run', 2)) for e in EXECUTORS
    ]:
        rows = []
        cpu: dict[str, list[float]] = {}
        failed = 0
        for k in range(repeats):
            try:
                _, data = run_model_ros(
                    sc,
                    'rigid',
                    namespace=f'/bench_{executor.replace("+", "_")}_{mode}_{k}',
                    mode=mode,
                    timeout=120,
                    overrides=EXECUTORS[executor][0],
                    composed=EXECUTORS[executor][1],
                )
            except RunFailed as exc:         # a stalled run is a result too: count it, show why, go on
                failed += 1
                print(f'  {mode:<9} {executor:<15}: run {k} FAILED: {str(exc)[:2000]}')
                continue
            t = run_timing(data)
            rows.append([t['ticks'], t['wall_s'], t['real_time_factor'], t['late_ticks'], t['latency_p50_us'],
                         t['latency_p99_us']])
            for label, sec in (data.cpu_seconds or {}).items():
                cpu.setdefault(label.rsplit('/', 1)[1], []).append(sec)
        if not rows:
            continue
        med = [statistics.median(r[i] for r in rows) for i in range(6)]
        sim_s = med[0] * sc.robot.control.dt_feedback
        floor = floors[50 if executor.endswith('fifo') else 0]
        ratio = f' = {med[2] / floor:.2f} x the floor' if mode == 'lockstep' else ''
        print(
            f'  {mode:<9} {executor:<15}: {int(med[0])} ticks ({sim_s:.1f} s sim) in {med[1]:.2f} s wall, '
            f'real-time factor {med[2]:.2f}{ratio}, late {int(med[3])}, latency p50 {med[4]:.0f} us, '
            f'p99 {med[5]:.0f} us (median of {len(rows)}' + (f', {failed} failed)' if failed else ')')
        )
        print(
            '             CPU s per node: '
            + ', '.join(f'{k} {statistics.median(v):.2f}' for k, v in sorted(cpu.items()))
        )

    with tempfile.TemporaryDirectory() as tmp:
        bag = Path(tmp) / 'bench_bag'
        t0 = time.monotonic()
        _, data = run_model_ros(sc, 'rigid', namespace='/bench_rec', record=bag, timeout=300)
        t = run_timing(data)
        ticks, wall = t['ticks'], t['wall_s']
        counts: dict[str, set[int]] = {}
        total = 0
        for topic, _, _, msg in read_messages(bag):
            total += 1
            if hasattr(msg, 'tick'):
                counts.setdefault(topic.rsplit('/', 1)[1], set()).add(int(msg.tick))
        size = mcap_file(bag).stat().st_size
        sim_s = ticks * sc.robot.control.dt_feedback
        expected = {'plant_state': ticks + 1, 'actuator_state': ticks + 1, 'torque_command': ticks + 1,
                    'feedforward_reference': len(sc.trajectory)}
        drops = {k: len(set(range(expected[k])) - counts.get(k, set())) for k in expected}
        print(
            f'  recording: real-time factor {t["real_time_factor"]:.2f} with the recorder; distinct ticks '
            'missing per '
            f'topic {drops}; {total} messages, {size / 1e6:.2f} MB for {sim_s:.1f} s of run '
            f'({size / sim_s / 1e3:.0f} kB per second of run); {total / wall:.0f} messages/s written '
            f'(whole run {time.monotonic() - t0:.1f} s with start-up)'
        )


if __name__ == '__main__':
    main()
