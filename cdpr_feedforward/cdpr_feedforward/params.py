"""The feed-forward node's parameters: one declaration each (type, default, unit, range, description).

``docs/parameters.md`` is generated from them (``make docs``).
"""

from __future__ import annotations

from cdpr_model.control.feedforward import ReferenceModel
from cdpr_model.control.streaming import LOOKAHEAD
from cdpr_ros.params import FRAME_ID, MANAGED, ROBOT, Param
from cdpr_ros.settings import MODEL_PARAMS

PARAMS = [
    MANAGED,
    ROBOT,
    Param(
        'reference_model',
        'elasto_static_consistent',
        'reference model giving q_ref (Sec. 3.2); the default: the best here at a millisecond a motion '
        '(docs/reference-models.md), elasto_static is the paper\'s',
        choices=tuple(ReferenceModel),
    ),
    Param('wait_for', ['pid_controller'], 'node names that must subscribe before references are sent'),
    Param(
        'lookahead',
        LOOKAHEAD,
        "references sent ahead of the controller's present tick",
        'samples',
        low=1,
        high=100000,
    ),
    Param('max_speed', 0.5, 'goal_pose and untimed goal_path / goal_trajectory: peak speed of the motion '
          'to a goal (rad/s for angles)', 'm/s', low=1e-6, high=100.0, dynamic=True),
    Param('max_acceleration', 1.0, 'goal_pose and untimed goal_path / goal_trajectory: peak acceleration '
          'of the motion to a goal', 'm/s^2', low=1e-6, high=1000.0, dynamic=True),
    Param('goal_duration', 0.0, 'goal_pose: duration of the motion to a goal (0: from the limits)', 's',
          low=0.0, high=600.0, dynamic=True),
    FRAME_ID,
    *MODEL_PARAMS,
]
