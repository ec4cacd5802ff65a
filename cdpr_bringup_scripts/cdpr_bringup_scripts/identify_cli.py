"""``cdpr-identify``: calibrating a robot file from a recording; ``excitation``: the motion to record."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from cdpr_model.control.controller import PidGains
from cdpr_model.mechanics.robot import Robot, RobotFileError, load_robot
from cdpr_model.mechanics.robot_edit import Change, edit_robot_text
from cdpr_model.study.excitation import design_excitation, first_mode_hz
from cdpr_model.study.identify import UNITS, Identification, identify, nominal_values

EXIT_USAGE = 2


def _excitation(args: argparse.Namespace) -> int:
    try:
        robot = load_robot(args.robot)
        motion = design_excitation(robot)
    except (RobotFileError, ValueError) as exc:
        print(f'cdpr-identify: error: {exc}', file=sys.stderr)
        return EXIT_USAGE
    if args.out.exists() and not args.force:
        print(f'cdpr-identify: error: {args.out} exists (--force overwrites it)', file=sys.stderr)
        return EXIT_USAGE
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(motion.to_yaml(robot.name), encoding='utf-8')
    for part in motion.parts:
        print(f'{part.name}: {len(part.segments)} segments, {part.duration:.1f} s: {part.why}')
    print(f'wrote {args.out}: {motion.duration:.1f} s after {motion.settle:g} s at rest')
    return 0


def identified_text(robot: Robot, fit: Identification, bag: Path) -> str:
    """``robot``'s file with the determined values and the delay, each commented with its standard error.

    Raises:
        ValueError: the file's text cannot take a value (``edit_robot_text``).
    """
    source = Path(robot.source)
    changes = {name: Change(p.value, f'{UNITS[name]}, fitted from {bag.name}: stderr {p.stderr:.3g}, '
                                     f'file {p.nominal:.6g}')
               for name, p in fit.parameters.items() if p.determined}
    changes['delay_ticks'] = Change(fit.delay_ticks, f'ticks, fitted from {bag.name}')
    return edit_robot_text(source.read_text(encoding='utf-8'), changes)


def _fit(args: argparse.Namespace) -> int:
    from cdpr_bringup_scripts.identify_bag import read_recording
    try:
        robot = load_robot(args.robot)
        got = read_recording(args.bag, robot, args.namespace, args.angle_noise, args.torque_noise,
                             args.encoder_counts)
    except (RobotFileError, ValueError, FileNotFoundError) as exc:
        print(f'cdpr-identify: error: {exc}', file=sys.stderr)
        return EXIT_USAGE
    if args.out.exists() and not args.force:
        print(f'cdpr-identify: error: {args.out} exists (--force overwrites it)', file=sys.stderr)
        return EXIT_USAGE
    friction = args.friction or got.info.get('friction', 'literal')
    law = args.law or got.info.get('law', 'eq13')
    fit = identify(robot, got.recording, PidGains.of_robot(robot), law, friction)
    try:
        text = identified_text(robot, fit, args.bag)
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(text, encoding='utf-8')
        back = nominal_values(load_robot(str(args.out)))
    except (RobotFileError, ValueError) as exc:
        print(f'cdpr-identify: error: the identified robot file: {exc}', file=sys.stderr)
        return EXIT_USAGE
    wrong = {k: v for k, v in back.items() if fit.parameters[k].determined and v != fit.parameters[k].value}
    if wrong:
        print(f'cdpr-identify: error: {args.out} loads back other values: {wrong}', file=sys.stderr)
        return 1
    report: dict[str, Any] = {
        'bag': str(args.bag), 'robot': robot.source or robot.name, 'out': str(args.out), 'ticks': got.ticks,
        'sources': got.sources, 'friction': friction, 'law': law,
        'parameters': {k: {'value': p.value, 'stderr': p.stderr, 'nominal': p.nominal,
                           'determined': p.determined, 'unit': UNITS[k]} for k, p in fit.parameters.items()},
        'delay_ticks': {'value': fit.delay_ticks, 'nominal': robot.control.delay_ticks},
        'residual': {'q_rad': fit.residual_q, 'torque_nm': fit.residual_torque, 'cost': fit.cost},
        'f1_hz': {'before': first_mode_hz(robot), 'after': first_mode_hz(fit.robot)},
        'undetermined': [k for k, p in fit.parameters.items() if not p.determined],
        'seconds': fit.seconds}
    if args.json:
        print(json.dumps(report, indent=2))
        return 0
    print(f'{got.ticks} ticks from {args.bag} ({", ".join(sorted(set(got.sources.values())))}); '
          f'fit in {fit.seconds:.1f} s')
    print(f'{"parameter":18} {"nominal":>12} {"fitted":>12} {"stderr":>10}  unit')
    for k, p in fit.parameters.items():
        mark = '' if p.determined else '  not determined: left at the nominal value'
        print(f'{k:18} {p.nominal:12.6g} {p.value:12.6g} {p.stderr:10.3g}  {UNITS[k]}{mark}')
    print(f'{"delay_ticks":18} {robot.control.delay_ticks:12d} {fit.delay_ticks:12d}')
    f1 = report['f1_hz']
    print(f'residual: {fit.residual_q:.3g} rad, {fit.residual_torque:.3g} N m; '
          f'f1 {f1["before"]:.3f} -> {f1["after"]:.3f} Hz; wrote {args.out}')
    return 0


# The bench's truth, relative to the robot file (the for CREATOR): factors, or absolute values for
# a nominal value of zero (viscous friction, N m s/rad)
TRUTHS = {'creator': {'axial_rigidity': 0.8, 'inertia': 1.15, 'dry_friction': 1.4, 'mass': 1.05},
          'other': {'axial_rigidity': 0.85, 'inertia': 1.1, 'dry_friction': 1.3, 'mass': 1.08}}
VISCOUS = {'creator': 0.003, 'other': 0.002}


def _demo(args: argparse.Namespace) -> int:
    import tempfile

    from cdpr_model.mechanics.trajectory_file import load_trajectory_file
    from cdpr_model.reference.scenario import SimSettings, build_scenario
    from cdpr_model.study.experiment import run_model
    from cdpr_model.study.identify import recording_of_run, with_parameters
    try:
        robot = load_robot(args.robot)
    except (RobotFileError, ValueError) as exc:
        print(f'cdpr-identify: error: {exc}', file=sys.stderr)
        return EXIT_USAGE
    key = robot.name if robot.name in TRUTHS else 'other'
    nominal = nominal_values(robot)
    truth_values = {k: f * nominal[k] for k, f in TRUTHS[key].items()}
    truth_values['viscous_friction'] = nominal['viscous_friction'] + VISCOUS[key]
    truth = with_parameters(robot, truth_values)
    with tempfile.TemporaryDirectory(prefix='cdpr_identify_') as tmp:
        motion = Path(tmp) / 'excitation.yaml'
        motion.write_text(design_excitation(robot).to_yaml(robot.name), encoding='utf-8')
        settings = SimSettings(encoder_counts=4096, torque_noise=0.01, noise_seed=1)
        traj = load_trajectory_file(motion, robot.control.dt_feedforward)
        sc = build_scenario(robot, settings, traj, plant_robot=truth)
        print(f'{robot.name}: the excitation ({traj.time[-1] - traj.time[0]:.1f} s) on a plant with '
              f'{", ".join(f"{k} {v:.4g}" for k, v in truth_values.items())}; 4096 counts, 0.01 N m '
              f'({args.backend})', flush=True)
        if args.backend == 'ros':
            from cdpr_bringup_scripts.identify_bag import read_recording
            from cdpr_bringup_scripts.ros_backend import run_model_ros
            truth_file = Path(tmp) / 'true.yaml'
            changes = {k: Change(v, 'the bench') for k, v in truth_values.items()}
            truth_file.write_text(edit_robot_text(Path(robot.source).read_text(encoding='utf-8'), changes),
                                  encoding='utf-8')
            sc = build_scenario(robot, settings, traj, plant_robot=load_robot(str(truth_file)))
            run_model_ros(sc, 'elasto_static_consistent', namespace='/identify_demo',
                          trajectory_file=str(motion), record=Path(tmp) / 'bag')
            recording = read_recording(Path(tmp) / 'bag', robot).recording
        else:
            recording = recording_of_run(sc, run_model(sc, 'elasto_static_consistent'))
    fit = identify(robot, recording, PidGains.of_robot(robot))
    true = nominal_values(truth)
    print(f'fit of {recording.q.shape[0]} ticks in {fit.seconds:.1f} s')
    print(f'{"parameter":18} {"file":>11} {"truth":>11} {"fitted":>11} {"error":>9} {"stderr":>9} {"z":>6}')
    for k, p in fit.parameters.items():
        err = f'{100 * (p.value / true[k] - 1):+8.3f}%' if true[k] else f'{p.value - true[k]:+9.3g}'
        z = (p.value - true[k]) / p.stderr if p.stderr > 0 else float('nan')
        mark = '' if p.determined else '  (not determined)'
        print(f'{k:18} {p.nominal:11.5g} {true[k]:11.5g} {p.value:11.5g} {err} {p.stderr:9.2g} {z:+6.2f}'
              f'{mark}')
    print(f'{"delay_ticks":18} {robot.control.delay_ticks:11d} {truth.control.delay_ticks:11d} '
          f'{fit.delay_ticks:11d}')
    print('the robot file\'s motion on the true plant, elasto_static_consistent, max error (mm):')
    for friction in ('literal', 'near_dry'):
        s = SimSettings(friction=friction, model_friction=friction)
        before = run_model(build_scenario(robot, s, plant_robot=truth), 'elasto_static_consistent')
        after = run_model(build_scenario(fit.robot, s, plant_robot=truth), 'elasto_static_consistent')
        b, a = before.metrics['max_error_mm'], after.metrics['max_error_mm']
        print(f'  {friction:9} nominal file {b:.4f}, identified {a:.4f}: {b / a:.0f}x')
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The command-line interface."""
    parser = argparse.ArgumentParser(prog='cdpr-identify', description=__doc__)
    commands = parser.add_subparsers(dest='command', required=True)
    exc = commands.add_parser(
        'excitation', help='write the excitation motion of a robot as a trajectory file',
        description='Speed sweeps (friction, inertia), holds at four poses (mass) and ringing moves (axial '
        'rigidity, cable damping, delay), each checked for positive tensions and torques, under 60 s '
        '(docs/identification.md).')
    exc.add_argument('robot', help='a shipped robot name (creator, suspended4, spatial8) or a robot file')
    exc.add_argument('--out', type=Path, required=True, help='the trajectory file to write (YAML)')
    exc.add_argument('--force', action='store_true', help='overwrite --out')
    exc.set_defaults(run=_excitation)
    fit = commands.add_parser(
        'fit', help='fit a robot file to a recording of the robot',
        description='Output-error fit of the closed loop to the drives\' recorded angles and the commanded '
        'torques: axial rigidity, cable damping, drum inertia, dry and viscous friction, platform mass and '
        'the feedback delay (docs/identification.md). The ground truth of a simulated run is never read.')
    fit.add_argument('bag', type=Path, help='the bag directory (cdpr-experiment --record, ros2 bag record)')
    fit.add_argument('--robot', required=True, help='the robot file the controller used (the fit\'s start)')
    fit.add_argument('--out', type=Path, required=True, help='the identified robot file to write (YAML)')
    fit.add_argument('--json', action='store_true', help='print the result as JSON on standard output')
    fit.add_argument('--force', action='store_true', help='overwrite --out')
    fit.add_argument('--namespace', default='', help='the robot\'s namespace (default: the bag\'s)')
    fit.add_argument('--encoder-counts', type=int, default=-1,
                     help='counts per drum turn of the encoders (default: the run\'s; 0: exact angles): '
                     'the fit corrects the bias their rounding causes')
    fit.add_argument('--angle-noise', type=float, default=0.0,
                     help='rad, the encoders\' standard deviation (default: a count / sqrt 12 of the run\'s '
                     'encoder_counts)')
    fit.add_argument('--torque-noise', type=float, default=0.0,
                     help='N m, the torque residual\'s weight (default: the run\'s torque_noise)')
    fit.add_argument('--friction', choices=('literal', 'near_dry'), default='',
                     help='friction law of the model (default: the run\'s, else literal)')
    fit.add_argument('--law', choices=('eq13', 'linear'), default='', help='cable law (default: the run\'s)')
    fit.set_defaults(run=_fit)
    demo = commands.add_parser(
        'demo', help='the identification bench: a perturbed plant, its excitation, the fit, the table',
        description='Runs the excitation on a plant whose robot differs from ROBOT (for CREATOR: axial '
        'rigidity -20 %%, inertia +15 %%, dry friction +40 %%, viscous 0.003 N m s/rad, mass +5 %%), '
        'with 4096-count encoders and 0.01 N m of torque noise, fits it, and prints the fitted values '
        'against the truth and the identified file\'s tracking against the nominal one\'s.')
    demo.add_argument('--robot', default='creator', help='a shipped robot name or a robot file')
    demo.add_argument('--backend', choices=('offline', 'ros'), default='offline',
                      help='the offline loop, or the nodes with a bag recorded and read back')
    demo.set_defaults(run=_demo)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point."""
    args = build_parser().parse_args(argv)
    code: int = args.run(args)
    return code


if __name__ == '__main__':
    sys.exit(main())
