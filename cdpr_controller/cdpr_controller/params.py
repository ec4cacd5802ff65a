"""The controller node's parameters: one declaration each (type, default, unit, range, description).

``docs/parameters.md`` is generated from them (``make docs``).
"""

from __future__ import annotations

from typing import Any

from cdpr_model.control.controller_io import SafeBehaviour
from cdpr_model.control.events import Mode
from cdpr_model.control.tuning import GainSet
from cdpr_model.mechanics.robot import Robot
from cdpr_ros.params import INTERFACE_PARAMS, MANAGED, MODE, ROBOT, TRANSPORT, Param
from cdpr_ros.realtime import REALTIME_PRIORITY

PARAMS = [
    MANAGED,
    ROBOT,
    MODE,
    TRANSPORT,
    REALTIME_PRIORITY,
    *INTERFACE_PARAMS,
    Param(
        'command_chunk',
        100,
        'commands a torque_command_chunk message holds at most (the held ones also go at each periodic '
        'call: every 50 ms in lockstep, every watchdog_period in free-run)',
        'commands',
        low=1,
        high=1000,
    ),
    Param(
        'max_state_age',
        0.1,
        'ros2_control: a joint state stamped more than this before (or after) this node\'s clock is ignored',
        's',
        low=1e-4,
        high=60.0,
        modes=(Mode.FREE_RUN,),
    ),
    Param(
        'watchdog',
        True,
        'free-run: enable the wall-clock watchdog on stale data (lockstep never uses it: there '
        'time belongs to the plant)',
        modes=(Mode.FREE_RUN,),
    ),
    Param(
        'state_timeout',
        0.25,
        'free-run: no actuator state for this long (wall clock) triggers the safe behaviour; '
        'a state this much sim time past the last command engages afresh (state_gap)',
        's',
        low=0.001,
        high=60.0,
        modes=(Mode.FREE_RUN,),
    ),
    Param(
        'reference_timeout',
        0.5,
        'free-run: a state waiting this long (wall clock) for its reference triggers it too',
        's',
        low=0.001,
        high=60.0,
        modes=(Mode.FREE_RUN,),
    ),
    Param(
        'watchdog_period',
        0.02,
        'how often the watchdog looks',
        's',
        low=0.001,
        high=10.0,
        modes=(Mode.FREE_RUN,),
    ),
    Param(
        'max_error',
        2.0,
        'a joint error |q_ref - q| above this stops tracking (safe behaviour) until it is back under',
        'rad',
        low=1e-6,
        high=1e6,
        dynamic=True,
    ),
    *(Param(f'gains.{name}', 0.0, f'{text} of Eq. (8), every joint (0: the robot file\'s); at run time '
            'taken at a tick, bumpless, if Eq. (15) stays stable (Kd, Ki > 0, Kd Kp > Ki)', unit,
            low=0.0, high=1e9, dynamic=True)
      for name, text, unit in (('kp', 'proportional gain Kp', '1/s^2'), ('kd', 'derivative gain Kd', '1/s'),
                               ('ki', 'integral gain Ki', '1/s^3'))),
    Param(
        'rejoin_speed',
        1.0,
        'engaging away from the reference: peak joint speed at which the offset is removed',
        'rad/s',
        low=1e-6,
        high=1e4,
    ),
    Param(
        'rejoin_tolerance',
        1e-3,
        'engaging closer than this to the reference: no rejoin ramp',
        'rad',
        low=0.0,
        high=1e3,
    ),
    Param(
        'rejoin_deceleration',
        5.0,
        'engaging on moving winches: the rate their motion is brought to rest at while '
        'the reference is blended in',
        'rad/s^2',
        low=1e-3,
        high=1e6,
    ),
    Param(
        'state_period',
        0.02,
        'controller_state: one message per this many seconds of ticks (the newest tick, the worst error)',
        's',
        low=1e-4,
        high=10.0,
    ),
    Param(
        'safe_behaviour',
        SafeBehaviour.HOLD.value,
        'torque while it cannot track: hold = balance the last static tensions, zero = none',
        choices=tuple(b.value for b in SafeBehaviour),
    ),
]


def gains_of(values: dict[str, Any], robot: Robot) -> GainSet:
    """The gains the ``gains.*`` values give: each one set (> 0), else the robot file's."""
    c = robot.control
    return GainSet(*(float(values[f'gains.{k}']) or float(getattr(c, k)) for k in ('kp', 'kd', 'ki')))
