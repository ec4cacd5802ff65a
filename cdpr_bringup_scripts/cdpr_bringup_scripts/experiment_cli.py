"""``cdpr-experiment``: the paper's numerical study on any robot, and ``cdpr-demo`` (CREATOR)."""

from __future__ import annotations

import argparse
import dataclasses
import json
import multiprocessing
import os
import sys
import time
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

from cdpr_bringup_scripts.report import format_table, results_dict, write_figures, write_results
from cdpr_model.control.events import Mode
from cdpr_model.control.feedforward import InfeasibleTrajectoryError, ReferenceModel
from cdpr_model.mechanics.elastic import CableLaw
from cdpr_model.mechanics.robot import RobotFileError, load_robot
from cdpr_model.mechanics.trajectory_file import load_trajectory_file
from cdpr_model.reference.scenario import SimSettings, build_scenario
from cdpr_model.simulation.plant import Friction
from cdpr_model.study.experiment import first_natural_frequency, monte_carlo, run_model

EXIT_USAGE = 2


class _Progress:
    """A one-line progress bar on stderr, shown only once the run has lasted a second."""

    def __init__(self, total: int, label: str) -> None:
        self.total, self.label, self.start, self.done = total, label, time.perf_counter(), 0

    def step(self, what: str) -> None:
        elapsed = time.perf_counter() - self.start
        if elapsed > 1.0:
            bar = '#' * int(20 * self.done / max(self.total, 1))
            print(f'\r{self.label} [{bar:<20}] {self.done}/{self.total} {what:<26} {elapsed:6.1f} s',
                  end='', file=sys.stderr, flush=True)
        self.done += 1

    def close(self) -> None:
        if time.perf_counter() - self.start > 1.0:
            print(file=sys.stderr)


def build_parser(prog: str = 'cdpr-experiment') -> argparse.ArgumentParser:
    """The command-line interface."""
    p = argparse.ArgumentParser(prog=prog, description=__doc__)
    p.add_argument(
        '--robot', default='creator', help='shipped robot name or robot file path (default creator)'
    )
    p.add_argument(
        '--plant-robot', help='robot file the plant simulates, if not --robot (a model mismatch on purpose: '
        'the controller and the feed-forward keep --robot; the same joints and periods)',
    )
    p.add_argument(
        '--models',
        default=','.join(ReferenceModel),
        help=f'comma-separated reference models, from: {", ".join(ReferenceModel)}',
    )
    p.add_argument(
        '--out', type=Path, default=Path('out/experiment'), help='output folder for results.json and PNGs'
    )
    p.add_argument('--json', action='store_true', help='print results.json to stdout instead of the table')
    p.add_argument('--backend', choices=('offline', 'ros'), default='offline')
    p.add_argument('--friction', choices=tuple(Friction), default='literal',
                   help="plant friction: Eq. (9) as printed ('literal') or near-dry tanh(q'/0.01)")
    p.add_argument('--model-friction', choices=tuple(Friction), default='literal',
                   help="the controller's friction model (zeta_f and the reference models), as --friction")
    p.add_argument('--law', choices=tuple(CableLaw), default='eq13', help='cable law of plant and model')
    p.add_argument('--substeps', type=int, default=0,
                   help="RK4 sub-steps per control tick (default 0: the robot file's control.substeps)")
    p.add_argument('--encoder-counts', type=int, default=0,
                   help="the plant's encoders, counts per drum turn: the controller reads angles rounded to "
                   'a count (0: exact)')
    p.add_argument('--torque-noise', type=float, default=0.0,
                   help="standard deviation of the noise on the plant's published torque, N m (0: exact)")
    p.add_argument('--noise-seed', type=int, default=0, help='seed of the torque noise')
    p.add_argument('--trajectory', type=Path, help='motion YAML file (default: the robot file\'s motion)')
    p.add_argument(
        '--uncertainty',
        type=float,
        default=0.0,
        help='Monte Carlo half-width on plant ES, mass, friction, %%',
    )
    p.add_argument('--samples', type=int, default=20, help='Monte Carlo samples (with --uncertainty)')
    p.add_argument('--seed', type=int, default=0, help='Monte Carlo seed')
    p.add_argument('--jobs', type=int, default=0,
                   help='Monte Carlo processes (default 0: one per CPU; the results do not depend on it)')
    p.add_argument('--ros-jobs', type=int, default=1,
                   help='--backend ros: models run this many at a time, each in a ROS domain of its own '
                   '(ROS_DOMAIN_ID + 1, + 2, ...; /clock is global); lockstep results do not depend on it')
    p.add_argument('--namespace', default='/cdpr', help='ROS namespace of the robot (--backend ros)')
    p.add_argument(
        '--mode',
        choices=tuple(Mode),
        default=Mode.LOCKSTEP.value,
        help='plant time stepping (--backend ros)',
    )
    p.add_argument('--record', type=Path, help='record each model run to the bag DIR/<model> (--backend ros)')
    p.add_argument('--composed', action='store_true',
                   help='the four nodes in one process, one executor (--backend ros; ROS composition)')
    p.add_argument('--transport', choices=('fast', 'rclpy'), default='fast',
                   help="the plant's and the controller's per-tick data path (--backend ros)")
    p.add_argument('--no-plots', action='store_true', help='skip the PNG figures')
    return p


def run(args: argparse.Namespace) -> int:
    """Run the experiment described by parsed arguments; returns the exit code."""
    models = [m.strip() for m in args.models.split(',') if m.strip()]
    unknown = [m for m in models if m not in tuple(ReferenceModel)]
    if unknown or not models:
        print(
            f'error: unknown reference model(s) {unknown}; known: {", ".join(ReferenceModel)}',
            file=sys.stderr,
        )
        return EXIT_USAGE
    if args.record and args.backend != 'ros':
        print('error: --record needs --backend ros', file=sys.stderr)
        return EXIT_USAGE
    if args.record and args.record.exists():
        print(f'error: --record {args.record} exists already: bags are never overwritten', file=sys.stderr)
        return EXIT_USAGE
    if args.plant_robot and args.uncertainty > 0:
        print('error: --uncertainty perturbs the nominal robot: it does not combine with --plant-robot',
              file=sys.stderr)
        return EXIT_USAGE
    if args.backend == 'ros' and args.uncertainty > 0:
        print('error: --uncertainty runs offline only (use --backend offline)', file=sys.stderr)
        return EXIT_USAGE
    if args.substeps < 0 or args.samples < 1 or args.uncertainty < 0 or args.jobs < 0 or \
            not 1 <= args.ros_jobs <= 101:
        print('error: --samples must be >= 1, --ros-jobs 1..101 (domains), --substeps, --uncertainty and '
              '--jobs >= 0', file=sys.stderr)
        return EXIT_USAGE
    try:
        robot = load_robot(args.robot)
        settings = SimSettings(
            friction=args.friction, model_friction=args.model_friction, law=args.law, substeps=args.substeps,
            encoder_counts=args.encoder_counts, torque_noise=args.torque_noise, noise_seed=args.noise_seed,
        )
        traj = (
            load_trajectory_file(args.trajectory, robot.control.dt_feedforward) if args.trajectory else None
        )
        plant_robot = load_robot(args.plant_robot) if args.plant_robot else None
        sc = build_scenario(robot, settings, traj, plant_robot=plant_robot)
    except (RobotFileError, InfeasibleTrajectoryError, ValueError) as exc:
        print(f'error: {exc}', file=sys.stderr)
        return EXIT_USAGE
    steps = len(models) + (args.samples if args.uncertainty > 0 else 0)
    bar = _Progress(steps, f'{robot.name}')
    runs = []
    timing = {}
    if args.backend == 'ros':
        from concurrent.futures.process import BrokenProcessPool

        from cdpr_bringup_scripts.ros_backend import RunFailed
        transport = {'transport': args.transport}
        ros = {'namespace': args.namespace, 'mode': args.mode, 'trajectory_file': str(args.trajectory or ''),
               'composed': args.composed,
               'overrides': {'elastic_plant': transport, 'pid_controller': transport}}
        jobs = min(args.ros_jobs, len(models))
        try:
            if jobs == 1:
                for m in models:
                    bar.step(m)
                    run, timing[m] = _ros_run(sc, m, ros, args.record)
                    runs.append(run)
            else:
                base = int(os.environ.get('ROS_DOMAIN_ID', '0') or 0)
                context = multiprocessing.get_context('spawn')     # no rclpy state is inherited
                domains = context.Queue()
                for k in range(jobs):        # the next ones after this process's, within Linux's safe 0-101
                    domains.put((base + 1 + k) % 102)
                with ProcessPoolExecutor(jobs, context, _ros_domain, (domains,)) as pool:
                    futures = [pool.submit(_ros_run, sc, m, ros, args.record) for m in models]
                    for m, future in zip(models, futures, strict=True):
                        run, timing[m] = future.result()
                        bar.step(m)
                        runs.append(run)
        except (RunFailed, BrokenProcessPool) as exc:
            bar.close()
            print(f'error: {exc}', file=sys.stderr)
            return 1
    else:
        for m in models:
            bar.step(m)
            runs.append(run_model(sc, m))
    mc = None
    if args.uncertainty > 0:
        mc = {'percent': args.uncertainty, 'samples': args.samples, 'seed': args.seed,
              'models': monte_carlo(sc, models, args.uncertainty, args.samples, args.seed,
                                    progress=lambda k: bar.step(f'monte carlo {k + 1}'), workers=args.jobs)}
    bar.close()
    results = results_dict(
        robot.name,
        first_natural_frequency(sc),
        runs,
        {
            **dataclasses.asdict(settings),
            'backend': args.backend,
            'mode': args.mode if args.backend == 'ros' else 'offline',
            'robot_source': robot.source,
            'plant_robot_source': sc.plant_robot.source,
        },
        mc,
    )
    if timing:
        results['timing'] = timing          # per model: the plant's speed figures, CPU s per process
    write_results(args.out, results)
    if not args.no_plots:
        write_figures(args.out, runs, sc.trajectory.motion_end)
    if args.json:
        json.dump(results, sys.stdout, indent=2)
        print()
    else:
        print(format_table(results))
        print(f'wrote {args.out / "results.json"}' + ('' if args.no_plots else ' and figures'))
    return 0


def _ros_domain(domains: Any) -> None:
    """A ROS run worker's initializer: a domain of its own, before rclpy is imported."""
    os.environ['ROS_DOMAIN_ID'] = str(domains.get())


def _ros_run(sc: Any, model: str, ros: dict[str, Any], record: Path | None) -> tuple[Any, dict[str, Any]]:
    """One model through the nodes: (run, timing); RunFailed names the model."""
    from cdpr_bringup_scripts.ros_backend import RunFailed, run_model_ros, run_timing
    try:
        run, data = run_model_ros(sc, model, record=record / model if record else None, **ros)
    except RunFailed as exc:
        raise RunFailed(f'model {model}: {exc}') from None
    return run, run_timing(data)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``cdpr-experiment``."""
    return run(build_parser().parse_args(argv))


def demo(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``cdpr-demo`` (``make demo``).

    CREATOR through the ROS nodes (lockstep, composed in one process: a third faster to start, the same
    nodes and topics; three models at a time, each in a ROS domain of its own, faster than two on 2 cores:
    docs/performance.md), every reference model, each recorded to a bag, then the same study offline with
    the near-dry plant friction.
    """
    args = list(argv if argv is not None else sys.argv[1:])
    bags = Path('out/demo/bags') / time.strftime('%Y%m%d-%H%M%S')
    print('=== CREATOR through the ROS 2 nodes (lockstep, composed, 3 at a time), plant friction literal ===',
          flush=True)
    code = main(
        [
            '--robot',
            'creator',
            '--backend',
            'ros',
            '--out',
            'out/demo/ros_literal',
            '--record',
            str(bags),
            '--composed',
            '--ros-jobs',
            '3',
            *args,
        ]
    )
    if code == 0:
        print(f'bags in {bags}/<model>: try  cdpr-analyze {bags}/elasto_dynamic', flush=True)
    print('=== CREATOR offline, plant friction near_dry ===', flush=True)
    code |= main(
        ['--robot', 'creator', '--friction', 'near_dry', '--out', 'out/demo/offline_near_dry', *args]
    )
    return code


if __name__ == '__main__':
    sys.exit(main())
