"""``cdpr-urdf ROBOT``: write the robot's URDF, ``<ros2_control>`` block included, and controllers YAML."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from cdpr_model.mechanics.description import HARDWARE_PLUGIN, controllers_yaml, urdf
from cdpr_model.mechanics.robot import RobotFileError, load_robot


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point."""
    parser = argparse.ArgumentParser(prog='cdpr-urdf', description=__doc__)
    parser.add_argument('robot', help='a shipped robot name (creator, suspended4, spatial8) or a robot file')
    parser.add_argument('--out-dir', type=Path, default=Path('.'),
                        help='where ROBOT.urdf and ROBOT_controllers.yaml go (default: here)')
    parser.add_argument('--plugin', default=HARDWARE_PLUGIN,
                        help=f'the hardware plugin of the <ros2_control> block (default: {HARDWARE_PLUGIN})')
    args = parser.parse_args(argv)
    try:
        robot = load_robot(args.robot)
    except RobotFileError as exc:
        print(f'cdpr-urdf: error: {exc}', file=sys.stderr)
        return 2
    args.out_dir.mkdir(parents=True, exist_ok=True)
    description = args.out_dir / f'{robot.name}.urdf'
    controllers = args.out_dir / f'{robot.name}_controllers.yaml'
    description.write_text(urdf(robot, args.plugin))
    controllers.write_text(controllers_yaml(robot))
    print(f'{description}\n{controllers}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
