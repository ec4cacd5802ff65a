"""The plant node's parameters: one declaration each (type, default, unit, range, description).

``docs/parameters.md`` is generated from them (``make docs``).
"""

from __future__ import annotations

import numpy as np

from cdpr_model.control.events import Mode
from cdpr_model.control.plant_supervisor import ForeignCommands
from cdpr_model.mechanics.elastic import CableLaw
from cdpr_model.mechanics.robot import Robot
from cdpr_model.simulation.plant import Friction
from cdpr_model.simulation.sensors import SensorSettings
from cdpr_ros.params import FRAME_ID, INTERFACE_PARAMS, MANAGED, MODE, ROBOT, TRANSPORT, Param, ParameterError
from cdpr_ros.realtime import REALTIME_PRIORITY

PARAMS = [
    MANAGED,
    ROBOT,
    TRANSPORT,
    REALTIME_PRIORITY,
    MODE,
    *INTERFACE_PARAMS,
    Param('friction', 'literal', 'plant friction: Eq. (9) as printed or near-dry', choices=tuple(Friction)),
    Param('law', 'eq13', 'cable law', choices=tuple(CableLaw)),
    Param('substeps', 0, "RK4 sub-steps per tick (0: the robot file's control.substeps)", low=0, high=1000),
    Param('encoder_counts', 0, 'encoder counts per drum turn: the published drum angles are rounded to a '
          'count (0: exact)', 'counts/turn', low=0, high=1 << 40),
    Param('torque_noise', 0.0, 'standard deviation of the white noise on the published applied torque '
          '(the drives\' torque measurement; 0: exact)', 'N m', low=0.0, high=1e3),
    Param('noise_seed', 0, 'seed of the torque noise', low=0, high=1 << 31),
    Param('initial_pose', [0.0], "start pose, m (and rad); [0.0]: the robot file's trajectory start"),
    Param('end_time', 0.0, 'stop stepping at this sim time (0: never)', 's', low=0.0, high=1e9),
    Param(
        'clock_every',
        10,
        'publish /clock every this many ticks (nodes act on message ticks, not on the clock)',
        'ticks',
        low=1,
        high=100000,
    ),
    Param(
        'truth_chunk',
        100,
        'ticks of ground truth a plant_state_chunk message holds (the last one of a run: what is left)',
        'ticks',
        low=1,
        high=1000,
    ),
    Param('marker_period', 0.05, 'period of the visualisation markers', 's', low=0.001, high=10.0),
    Param('pose_rate', 100.0, 'rate of platform_pose, platform_twist and /tf in sim time (0: none)', 'Hz',
          low=0.0, high=1000.0),
    FRAME_ID,
    Param('platform_frame_id', 'cdpr_platform', "the platform's frame on /tf (child of frame_id; both "
          "prefixed by the namespace there: robot_a/cdpr_base)"),
    Param(
        'command_timeout',
        0.5,
        'free-run: with no regular command for this long the winch brakes engage; a command '
        'more than this late is dropped',
        's',
        low=0.001,
        high=60.0,
        modes=(Mode.FREE_RUN,),
    ),
    Param(
        'brake_deceleration',
        20.0,
        'engaged brakes (free-run command timeout, e-stop) stop each drum at this angular deceleration, '
        'then hold it '
        '(locking a moving drum at once jolts the platform and slackens cables)',
        'rad/s^2',
        low=0.01,
        high=1e7,
    ),
    Param(
        'wait_period',
        0.1,
        'waiting this long for a command (lockstep, or the first one), /clock and the state are published '
        'again '
        '(a reader that matched late or missed one catches up)',
        's',
        low=0.001,
        high=60.0,
    ),
    Param(
        'wait_report',
        1.0,
        'lockstep: waiting this long for a command is reported (waiting_for_command), once per '
        'wait; the plant waits on',
        's',
        low=0.001,
        high=3600.0,
        modes=(Mode.LOCKSTEP,),
    ),
    Param(
        'controller',
        'pid_controller',
        'the node whose commands are applied (relative to the namespace, or '
        "absolute); others are dropped and reported (multiple_command_publishers); '' accepts any source",
    ),
    Param(
        'foreign_commands',
        ForeignCommands.IGNORE.value,
        'commands from another source: ignore, or brake (as the e-stop, until estop_reset)',
        choices=tuple(f.value for f in ForeignCommands),
    ),
    Param(
        'autostart',
        True,
        "unmanaged: activate at start, time starting on the first command; false: the 'start' service "
        'activates (so a recorder can subscribe first); managed: the lifecycle activate',
    ),
]


def sensor_settings(p: dict) -> SensorSettings:
    """The drives' measurement model from ``encoder_counts``, ``torque_noise`` and ``noise_seed``."""
    return SensorSettings(int(p['encoder_counts']), float(p['torque_noise']), int(p['noise_seed']))


def start_pose(p: dict, r: Robot) -> np.ndarray:
    """``initial_pose`` checked, or the robot file's trajectory start."""
    pose = np.array(p['initial_pose'], dtype=float)
    if pose.size == 1:
        if r.trajectory is None:
            raise ParameterError(
                f"parameter 'initial_pose' is required: robot {r.name!r} has no trajectory section")
        pose = r.trajectory.start
    if pose.shape != (r.dof,) or not np.all(np.isfinite(pose)):
        raise ParameterError(f"parameter 'initial_pose' must be {r.dof} finite numbers, got {pose.tolist()}")
    return pose
