"""``cdpr-identify``: calibrating a robot file from a recording; ``excitation``: the motion to record."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from cdpr_model.mechanics.robot import RobotFileError, load_robot
from cdpr_model.study.excitation import design_excitation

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
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point."""
    args = build_parser().parse_args(argv)
    code: int = args.run(args)
    return code


if __name__ == '__main__':
    sys.exit(main())
