"""The plant's watched conditions: slack cables, tensions over their limit, drums at end stops, the floor."""

from __future__ import annotations

import operator
from collections.abc import Callable, Sequence
from itertools import compress
from typing import Any

import numpy as np

from cdpr_model.control.events import Event, Level, Report
from cdpr_model.control.validation import _as_list

# The plant's conditions reported when they start (WARN) and end (OK), in this order: the attribute of
# PlantSupervisor holding it, start event, its message from (the set or flag, the tensions), end event,
# its message.
PLANT_CONDITIONS: tuple[tuple[str, Event, Callable[[Any, Any], str], Event, str], ...] = (
    ('stops', Event.DRUM_END_STOP,
     lambda s, _: f'winches {list(s)} at their end stop (cable length_min or length_max): held there',
     Event.DRUMS_OFF_END_STOPS, 'every drum off its end stops'),
    ('on_floor', Event.FLOOR_CONTACT, lambda s, _: 'the platform rests on the floor (workspace.floor_z)',
     Event.OFF_THE_FLOOR, 'the platform left the floor'),
    ('slack', Event.CABLE_SLACK, lambda s, _: f'cables {list(s)} slack',
     Event.CABLES_TAUT, 'every cable carries tension again'),
    ('over', Event.TENSION_LIMIT,
     lambda s, t: f'cables {list(s)} above tension_max: {[round(float(t[i]), 3) for i in s]} N',
     Event.TENSIONS_WITHIN_LIMIT, 'every tension within tension_max again'),
)


def observe(
    self: Any,
    limit: tuple[float, ...],
    tick: int,
    slack: Sequence[bool] | np.ndarray,
    tensions: Sequence[float] | np.ndarray = (),
    end_stop: Sequence[bool] | np.ndarray = (),
    on_floor: bool = False,
) -> list[Report]:
    """Update the conditions held on ``self`` (a plant supervisor) at ``tick``: a report for each change.

    ``limit`` is ``tension_max`` per cable (empty: none). ``self`` holds the attributes of
    :data:`PLANT_CONDITIONS`, ``min_tension`` and ``slack_ticks``.
    """
    tensions, slack, end_stop = _as_list(tensions), _as_list(slack), _as_list(end_stop)
    if tensions:
        self.min_tension = min(self.min_tension, min(tensions))
    # each set built only when not empty: on a usual tick every one is (any() stops at the first)
    now = {
        'stops': tuple(compress(range(len(end_stop)), end_stop)) if any(end_stop) else (),
        'on_floor': on_floor,
        'slack': tuple(compress(range(len(slack)), slack)) if any(slack) else (),
        'over': tuple(i for i, t in enumerate(tensions) if t > limit[i])
        if limit and any(map(operator.gt, tensions, limit)) else (),
    }
    if now['slack']:
        self.slack_ticks += 1
    reports = []
    for attr, started, start_text, ended, end_text in PLANT_CONDITIONS:
        if now[attr] != getattr(self, attr):
            setattr(self, attr, now[attr])
            if now[attr]:
                reports.append(Report(started, Level.WARN, start_text(now[attr], tensions), tick))
            else:
                reports.append(Report(ended, Level.OK, end_text, tick))
    return reports
