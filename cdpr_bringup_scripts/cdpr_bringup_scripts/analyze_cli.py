"""``cdpr-analyze BAG [--json] [--plot DIR] [--csv DIR]``: the experiment's metrics from a bag alone.

The bag's custom data names the robot file, the reference model and the simulation settings; the
desired trajectory, the plant ground truth and the torque commands come from the recorded topics. The
metrics are computed by the same functions as ``cdpr-experiment`` (same JSON keys), so they equal what
the live run printed.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from cdpr_bringup_scripts.bag_io import custom_data, read_messages
from cdpr_bringup_scripts.report import format_table, results_dict, write_figures
from cdpr_bringup_scripts.ros_backend import Collected, RunFailed, evaluate_messages
from cdpr_model.mechanics.robot import RobotFileError, load_robot
from cdpr_model.reference.scenario import SimSettings, build_scenario
from cdpr_model.study.experiment import ModelRun, first_natural_frequency
from cdpr_ros.command_chunks import chunk_commands
from cdpr_ros.convert import trajectory_from_msg
from cdpr_ros.ticks import CHUNKED_BY
from cdpr_ros.truth import chunk_samples

SETTINGS_KEYS = ('friction', 'model_friction', 'law', 'substeps', 'tension_method')


def analyse_bag(bag: Path) -> tuple[dict[str, Any], ModelRun, Any]:
    """Metrics of the run recorded in ``bag``.

    Returns:
        (results dict as cdpr-experiment writes it, the run, the scenario).

    Raises:
        ValueError: the bag lacks the run settings or a needed topic.
    """
    info = custom_data(bag)
    missing = [k for k in ('robot', 'model', 'namespace', *SETTINGS_KEYS) if k not in info]
    if missing:
        raise ValueError(
            f'bag {bag} has no run settings {missing} in its custom data (not recorded by cdpr-experiment?)'
        )
    ns = info['namespace'].rstrip('/')
    robot = load_robot(info['robot'])
    traj_msg = None
    data = Collected({}, {}, [])
    # ground truth and commands a tick a message (plant_state, torque_command) or in chunks
    # (plant_state_chunk, torque_command_chunk): the same samples
    for topic, _, _, msg in read_messages(
        bag,
        {f'{ns}/desired_trajectory', f'{ns}/plant_state', f'{ns}/plant_state_chunk', f'{ns}/torque_command',
         f'{ns}/torque_command_chunk'},
    ):
        if topic.endswith('/desired_trajectory'):
            traj_msg = msg
        elif topic.endswith('/plant_state'):
            data.truth[int(msg.tick)] = msg
        elif topic.endswith('/plant_state_chunk'):
            data.truth.update((s.tick, s) for s in chunk_samples(msg, robot.n_cables, robot.dof))
        elif topic.endswith('/torque_command_chunk'):
            data.commands.update((c.tick, c) for c in chunk_commands(msg, robot.n_cables))
        else:
            data.commands[int(msg.tick)] = msg
    if traj_msg is None:
        raise ValueError(f'bag {bag} has no {ns}/desired_trajectory message')
    settings = SimSettings(friction=info['friction'], model_friction=info['model_friction'], law=info['law'],
                           substeps=int(info['substeps']), tension_method=info['tension_method'])
    # bags from before the plant robot was recorded: the plant simulated the controller's robot
    mismatch = info.get('plant_robot', info['robot']) != info['robot']
    plant_robot = load_robot(info['plant_robot']) if mismatch else None
    sc = build_scenario(robot, settings, trajectory_from_msg(traj_msg), plant_robot=plant_robot)
    run = evaluate_messages(sc, info['model'], data)
    results = results_dict(robot.name, first_natural_frequency(sc), [run],
                           {**dataclasses.asdict(settings), 'backend': 'bag', 'bag': str(bag)})
    return results, run, sc


def _flatten(msg: Any, prefix: str = '') -> dict[str, Any]:
    out: dict[str, Any] = {}
    for f in dataclasses.fields(msg):
        if f.name == '__msgtype__':
            continue
        v = getattr(msg, f.name)
        key = f'{prefix}{f.name}'
        if dataclasses.is_dataclass(v):
            out.update(_flatten(v, key + '.'))
        elif isinstance(v, np.ndarray):
            out.update({f'{key}[{i}]': x for i, x in enumerate(v.tolist())})
        elif isinstance(v, (list, tuple)):
            out.update(
                {f'{key}[{i}]': x for i, x in enumerate(v)}
                if v and not dataclasses.is_dataclass(v[0])
                else {key: len(v)}
            )
        else:
            out[key] = v
    return out


CHUNK_TYPES = frozenset(CHUNKED_BY.values())


def _samples(msgtype: str, msg: Any) -> list[Any]:
    """A chunk message's samples, one a tick (the attribute names of PlantState / TorqueCommand)."""
    if msgtype == 'cdpr_msgs/msg/PlantStateChunk':
        k = len(msg.braked)
        return chunk_samples(msg, len(msg.joint_position) // k, len(msg.pose) // k) if k else []
    return chunk_commands(msg, len(msg.torque) // len(msg.tick)) if len(msg.tick) else []


def export_csv(bag: Path, out_dir: Path) -> list[Path]:
    """One CSV per topic: log time (ns) then every field, arrays expanded to name[i] columns.

    A chunk topic (``plant_state_chunk``, ``torque_command_chunk``) gets a row per tick of its samples,
    with the log time of the chunk that held it.
    """
    out_dir.mkdir(parents=True, exist_ok=True)
    rows: dict[str, list[dict[str, Any]]] = {}
    for topic, msgtype, t, msg in read_messages(bag):
        if msgtype in CHUNK_TYPES:
            rows.setdefault(topic, []).extend({'log_time_ns': t, **_flatten(sample)}
                                              for sample in _samples(msgtype, msg))
        else:
            rows.setdefault(topic, []).append({'log_time_ns': t, **_flatten(msg)})
    files = []
    for topic, items in rows.items():
        path = out_dir / (topic.strip('/').replace('/', '__') + '.csv')
        columns = list(dict.fromkeys(k for row in items for k in row))
        with path.open('w', newline='', encoding='utf-8') as f:
            w = csv.DictWriter(f, fieldnames=columns)
            w.writeheader()
            w.writerows(items)
        files.append(path)
    return files


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point."""
    parser = argparse.ArgumentParser(prog='cdpr-analyze', description=__doc__)
    parser.add_argument('bag', type=Path, help='bag directory recorded by cdpr-experiment --record')
    parser.add_argument('--json', action='store_true', help='print the results JSON')
    parser.add_argument('--plot', type=Path, help='write the PNG figures to this folder')
    parser.add_argument('--csv', type=Path, help='export every topic as a CSV table to this folder')
    args = parser.parse_args(argv)
    try:
        results, run, sc = analyse_bag(args.bag)
    except (ValueError, FileNotFoundError, RobotFileError, RunFailed) as exc:
        print(f'cdpr-analyze: error: {exc}', file=sys.stderr)
        return 2
    if args.plot:
        write_figures(args.plot, [run], sc.trajectory.motion_end)
    if args.csv:
        export_csv(args.bag, args.csv)
    if args.json:
        json.dump(results, sys.stdout, indent=2)
        print()
    else:
        print(format_table(results))
    return 0


if __name__ == '__main__':
    sys.exit(main())
