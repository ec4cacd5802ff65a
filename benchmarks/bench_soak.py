"""Hours of service: the node set takes a goal every PERIOD s for DURATION s: what a goal costs, memory.

The four nodes run as ``cdpr-launch`` starts them (separate processes, the shipped parameters of
``config/creator.yaml``, run for ever). A small rclpy node here publishes a ``geometry_msgs/PoseStamped``
on ``goal_pose`` every PERIOD s, alternating between the ends of the robot file's motion, and reports,
per goal: the time to ``goal_accepted`` and to the first plant tick under the new motion (wall time from
the goal's publication), and whether the platform came within 2 mm of it before the next; the statuses by
code; and each node's resident memory from ``/proc`` over time (MB at the first minute, at the end, and
the slope of a least-squares line after the first minute, MB per hour).

    python benchmarks/bench_soak.py [--model elasto_dynamic] [--period 6] [--duration 600]
                                    [--mode free_run] [--robot creator] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

os.environ.setdefault('ROS_DOMAIN_ID', str(150 + os.getpid() % 80))        # a graph of its own
os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')

import rclpy  # noqa: E402
from ament_index_python.packages import get_package_share_directory  # noqa: E402
from geometry_msgs.msg import PoseStamped  # noqa: E402
from rclpy.qos import QoSProfile, ReliabilityPolicy  # noqa: E402

from cdpr_bringup_scripts.processes import NodeGroup, ros_args  # noqa: E402
from cdpr_model.mechanics.robot import load_robot  # noqa: E402
from cdpr_msgs.msg import Status  # noqa: E402
from cdpr_ros.qos import GOAL, STATUS_MONITOR  # noqa: E402
from cdpr_ros.status import figures  # noqa: E402

NS = '/soak'
WATCHDOG = ('reference_stale', 'safe_stop', 'command_timeout', 'state_gap', 'rejoining', 'cable_slack',
            'state_stale', 'goal_deferred', 'goal_rejected')
NODES = [('cdpr_sim', 'elastic_plant'), ('cdpr_controller', 'pid_controller'),
         ('cdpr_feedforward', 'feedforward'), ('cdpr_feedforward', 'trajectory_publisher')]


def _rss_mb(pid: int) -> float:
    for line in Path(f'/proc/{pid}/status').read_text().splitlines():
        if line.startswith('VmRSS:'):
            return int(line.split()[1]) / 1024.0
    return float('nan')


def soak(model: str, period: float, duration: float, mode: str, robot_name: str) -> dict[str, Any]:
    """Run the scenario; the figures as a dict."""
    robot = load_robot(robot_name)
    spec = robot.trajectory
    if spec is None:
        raise SystemExit(f'robot {robot_name!r} has no trajectory section to take the goals from')
    ends = [np.asarray(spec.start, dtype=float), np.asarray(spec.goal, dtype=float)]
    params = str(Path(get_package_share_directory('cdpr_bringup_scripts')) / 'config' / 'creator.yaml')
    overrides = {'robot': robot_name, 'mode': mode}
    per_node: dict[str, dict[str, Any]] = {
        'elastic_plant': {**overrides, 'end_time': 0.0}, 'pid_controller': overrides,
                'feedforward': {'robot': robot_name, 'reference_model': model}, 'trajectory_publisher':
                {'robot': robot_name}}
    rclpy.init()
    watch = rclpy.create_node('cdpr_soak_watch')
    seen: list[tuple[float, Status]] = []
    poses: list[tuple[float, float, np.ndarray]] = []       # (wall, sim time, position)
    watch.create_subscription(Status, f'{NS}/status', lambda m: seen.append((time.monotonic(), m)),
                              STATUS_MONITOR)

    def on_pose(m: PoseStamped) -> None:
        poses.append((time.monotonic(), m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec,
                      np.array([m.pose.position.x, m.pose.position.y, m.pose.position.z])))

    watch.create_subscription(PoseStamped, f'{NS}/platform_pose', on_pose,
                              QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE))
    goal_pub = watch.create_publisher(PoseStamped, f'{NS}/goal_pose', GOAL)
    goals: list[dict[str, Any]] = []
    memory: dict[str, list[tuple[float, float]]] = {name: [] for _, name in NODES}
    dt = robot.control.dt_feedforward

    def spin_for(seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            rclpy.spin_once(watch, timeout_sec=min(0.02, max(0.0, end - time.monotonic())))

    with NodeGroup() as group:
        procs = {name: group.start(pkg, name, ['--ros-args', '-r', f'__ns:={NS}', '--params-file', params]
                                   + ros_args('', per_node[name])[1:]) for pkg, name in NODES}
        start = time.monotonic()
        while not any(s.code == 'trajectory_finished' for _, s in seen):      # the shipped motion first
            spin_for(0.1)
            if time.monotonic() - start > 120 or group.dead() is not None:
                raise SystemExit(f'the node set did not finish its first motion: {group.dead()}')
        t0 = time.monotonic()
        next_sample = t0
        i = 0
        while time.monotonic() - t0 < duration:
            target = ends[i % 2]
            msg = PoseStamped()
            msg.header.frame_id = 'cdpr_base'
            msg.header.stamp = watch.get_clock().now().to_msg()
            msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = (float(v) for v in target)
            msg.pose.orientation.w = 1.0
            stamp = {'goal_stamp_sec': float(msg.header.stamp.sec),
                     'goal_stamp_nanosec': float(msg.header.stamp.nanosec)}
            sent = time.monotonic()
            first_status = len(seen)
            goal_pub.publish(msg)
            while time.monotonic() - sent < period:
                spin_for(0.05)
                if time.monotonic() >= next_sample:
                    next_sample += 10.0
                    for name, proc in procs.items():
                        memory[name].append((time.monotonic() - t0, _rss_mb(proc.proc.pid)))
            mine = [(t, s) for t, s in seen[first_status:]
                    if {k: v for k, v in figures(s).items() if k in stamp} == stamp]
            accepted = next(((t, s) for t, s in mine if s.code == 'goal_accepted'), None)
            record: dict[str, Any] = {'goal': i, 'target': target.tolist(),
                                      'outcome': [s.code for _, s in mine]}
            if accepted is not None:
                switch_time = accepted[1].tick * dt
                under = next((t for t, ts, _ in poses if t >= sent and ts >= switch_time), None)
                window = [p for t, _, p in poses if t >= sent]
                error = float(np.linalg.norm(window[-1] - target)) if window else float('nan')
                record.update(accepted_s=accepted[0] - sent, switch_sample=int(accepted[1].tick),
                              first_tick_s=None if under is None else under - sent, error_mm=1e3 * error,
                              reached=error < 2e-3)
            goals.append(record)
            poses[:] = poses[-1:]
            i += 1
        dead = group.dead()
    watch.destroy_node()
    rclpy.try_shutdown()
    codes: dict[str, int] = {}
    for _, s in seen:
        codes[s.code] = codes.get(s.code, 0) + 1
    accepted_s = [g['accepted_s'] for g in goals if 'accepted_s' in g]
    mem_report = {}
    for name, series in memory.items():
        after = [(t, m) for t, m in series if t >= 60.0]
        slope = float(np.polyfit([t for t, _ in after], [m for _, m in after], 1)[0] * 3600.0) \
            if len(after) >= 3 else float('nan')
        first = after[0][1] if after else float('nan')
        mem_report[name] = {'mb_after_1_min': first, 'mb_at_end': series[-1][1] if series else float('nan'),
                            'mb_max_over_1_min': max((m for _, m in after), default=float('nan')) - first,
                            'mb_per_hour': slope}
    return {
        'model': model, 'period_s': period, 'duration_s': duration, 'mode': mode, 'robot': robot_name,
        'goals': len(goals), 'reached': sum(bool(g.get('reached')) for g in goals),
        'error_at_next_goal_mm_max': max((g.get('error_mm', float('nan')) for g in goals),
                                         default=float('nan')),
        'accepted_median_s': statistics.median(accepted_s) if accepted_s else float('nan'),
        'accepted_worst_s': max(accepted_s) if accepted_s else float('nan'),
        'first_tick_median_s': statistics.median([g['first_tick_s'] for g in goals
                                                  if g.get('first_tick_s') is not None] or [float('nan')]),
        'watchdog_statuses': {c: n for c, n in codes.items() if c in WATCHDOG},
        'statuses': codes, 'memory': mem_report, 'node_died': None if dead is None else dead.label,
        'per_goal': goals,
    }


def main(argv: list[str] | None = None) -> int:
    """Entry point."""
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--model', default='elasto_dynamic')
    ap.add_argument('--period', type=float, default=6.0, help='s between goals')
    ap.add_argument('--duration', type=float, default=120.0, help='s of goals (600 for the 10-minute soak)')
    ap.add_argument('--mode', default='free_run', choices=('free_run', 'lockstep'))
    ap.add_argument('--robot', default='creator')
    ap.add_argument('--json', action='store_true', help='the whole report as JSON on standard output')
    opts = ap.parse_args(argv)
    out = soak(opts.model, opts.period, opts.duration, opts.mode, opts.robot)
    if opts.json:
        json.dump(out, sys.stdout, indent=1)
        print()
        return 0
    print(f"{out['model']} {out['mode']}, a goal every {out['period_s']:g} s for {out['duration_s']:g} s: "
          f"{out['reached']} of {out['goals']} within 2 mm "
          f"(worst {out['error_at_next_goal_mm_max']:.2f} mm); "
          f"goal_accepted median {out['accepted_median_s']:.3f} s, worst {out['accepted_worst_s']:.3f} s; "
          f"first tick under it "
          f"median {out['first_tick_median_s']:.3f} s")
    print(f"watchdog and goal faults: {out['watchdog_statuses'] or 'none'}; died: {out['node_died']}")
    for name, m in out['memory'].items():
        print(f"  {name:22s} {m['mb_after_1_min']:7.1f} MB after 1 min, {m['mb_at_end']:7.1f} at the end, "
              f"max +{m['mb_max_over_1_min']:.1f}, {m['mb_per_hour']:+.1f} MB/h")
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
