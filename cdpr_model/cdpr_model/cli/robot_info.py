"""``cdpr-robot-info ROBOT --pose X Y Z [PHI THETA PSI] [--law L] [--json]``: statics at one pose."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from typing import Any

import numpy as np

from cdpr_model.mechanics.elastic import natural_frequencies, static_equilibrium, unstrained_lengths_for
from cdpr_model.mechanics.kinematics import cable_geometry
from cdpr_model.mechanics.robot import RobotFileError, load_robot
from cdpr_model.mechanics.sagging import sagging_modes, sagging_rest
from cdpr_model.mechanics.statics import rest_tensions, static_deflection

EXIT_BAD_POSE = 2


def analyse(robot_name: str, pose: Sequence[float], law: str = 'eq13') -> dict[str, Any]:
    """Statics of a robot at rest at ``pose``.

    Args:
        robot_name: shipped robot name or robot file path.
        pose: pose, m (and rad).
        law: the cable law of the unstrained lengths (element by element in an elastic catenary).

    Returns:
        The report with the keys documented in cdpr_model/README.md.

    Raises:
        RobotFileError: bad robot.
        ValueError: wrong pose size, or infeasible tensions at the pose (outside the workspace).
    """
    robot = load_robot(robot_name)
    x = np.asarray(pose, dtype=float)
    if x.shape != (robot.dof,):
        raise ValueError(
            f'robot {robot.name!r} has {robot.dof} DOF: --pose needs {robot.dof} numbers, got {x.size}'
        )
    geom = cable_geometry(robot, x)
    methods = ['direct'] if robot.n_cables == robot.dof else ['closed_form', 'qp']
    models = [c.cable_model for c in robot.cables]
    sagging = 'elastic_catenary' in models
    if sagging:
        rests = {m: sagging_rest(robot, x, m, law) for m in methods}
        feasible = {m: r.feasible for m, r in rests.items()}
        message = rests[methods[0]].message
        per_end = {m: (r.tensions, r.tensions_exit, r.unstrained_lengths, r.sag_m) for m, r in rests.items()}
    else:
        results = {m: rest_tensions(robot, x, m) for m in methods}
        feasible = {m: r.feasible for m, r in results.items()}
        message = results[methods[0]].message
        per_end = {m: (r.tensions, r.tensions, unstrained_lengths_for(robot, x, r.tensions, law),
                       np.zeros(robot.n_cables)) for m, r in results.items()}
    if not any(feasible.values()):
        raise ValueError(f'pose {x.tolist()} is outside the static workspace of {robot.name!r}: {message}')
    report: dict[str, Any] = {
        'robot': robot.name,
        'pose': x.tolist(),
        'law': law,
        'cable_model': models,
        'lengths': geom.lengths.tolist(),
        'wrench_matrix': geom.wrench_matrix.tolist(),
        'tensions': {m: v[0].tolist() for m, v in per_end.items()},
        'tensions_exit': {m: v[1].tolist() for m, v in per_end.items()},
        'unstrained_lengths': {m: v[2].tolist() for m, v in per_end.items()},
        'sag_m': {m: v[3].tolist() for m, v in per_end.items()},
        'feasible': {m: bool(f) for m, f in feasible.items()},
    }
    if sagging:
        rest = next(r for r in rests.values() if r.feasible)
        report['natural_frequencies_hz'] = sagging_modes(robot, x, rest, law).frequencies_hz.tolist()
        # where the platform settles on catenaries whose unstrained lengths are the chords (rigid), the
        # straight cables' elasto-static ones, or the catenary's own (sag and stretch compensated)
        straight = rest_tensions(robot, x, methods[0])
        settle = {'rigid': geom.lengths,
                  'elasto_static': unstrained_lengths_for(robot, x, straight.tensions, law),
                  'elasto_static_catenary': rest.unstrained_lengths}
        report['static_deflection_m'] = {k: (static_equilibrium(robot, l0, x, law).pose - x).tolist()
                                         for k, l0 in settle.items()}
        return report
    tau = next(r.tensions for r in results.values() if r.feasible)
    modes = natural_frequencies(robot, x, unstrained_lengths_for(robot, x, tau, law), law)
    deflection = static_deflection(robot, x, tau, law)
    report['natural_frequencies_hz'] = modes.frequencies_hz.tolist()
    report['static_deflection_m'] = {'rigid': deflection.rigid.tolist(),
                                     'elasto_static': deflection.elasto_static.tolist()}
    return report


def _print_table(report: dict[str, Any]) -> None:
    np.set_printoptions(precision=6, suppress=True)
    print(f"robot {report['robot']} at pose {report['pose']}")
    print(f"  lengths (m):                {np.array(report['lengths'])}")
    for m, t in report['tensions'].items():
        print(f"  tensions {m:<12} (N):   {np.array(t)}  feasible={report['feasible'][m]}")
    for m, t in report['tensions_exit'].items():
        print(f"  exit tensions {m:<7} (N):   {np.array(t)}")
    for m, t in report['unstrained_lengths'].items():
        print(f"  unstrained lengths {m:<3} (m): {np.array(t)}  ({report['law']})")
    for m, t in report['sag_m'].items():
        print(f"  sag {m:<17} (m):   {np.array(t)}")
    print(f"  natural frequencies (Hz):   {np.array(report['natural_frequencies_hz'])}")
    d = report['static_deflection_m']
    if 'elasto_static_catenary' in d:
        print(f"  static deflection elasto_static_catenary (m): {np.array(d['elasto_static_catenary'])}")
    print(
        f"  static deflection rigid (m):         {np.array(d['rigid'])}  "
        f"|p|={np.linalg.norm(d['rigid'][:3]):.6f}"
    )
    print(f"  static deflection elasto_static (m): {np.array(d['elasto_static'])}")
    print('  wrench matrix W:')
    for row in report['wrench_matrix']:
        print(f'    {np.array(row)}')


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``cdpr-robot-info``."""
    parser = argparse.ArgumentParser(prog='cdpr-robot-info', description=__doc__)
    parser.add_argument('robot', help='shipped robot name (e.g. creator) or path to a robot YAML file')
    parser.add_argument(
        '--pose', type=float, nargs='+', required=True, help='X Y Z [PHI THETA PSI], m and rad'
    )
    parser.add_argument('--law', choices=('eq13', 'linear'), default='eq13',
                        help='cable law of the unstrained lengths (element by element in a catenary)')
    parser.add_argument('--json', action='store_true', help='print JSON instead of a table')
    args = parser.parse_args(argv)
    try:
        report = analyse(args.robot, args.pose, args.law)
    except (RobotFileError, ValueError) as exc:
        print(f'cdpr-robot-info: error: {exc}', file=sys.stderr)
        return EXIT_BAD_POSE
    if args.json:
        json.dump(report, sys.stdout, indent=2)
        print()
    else:
        _print_table(report)
    return 0


if __name__ == '__main__':
    sys.exit(main())
