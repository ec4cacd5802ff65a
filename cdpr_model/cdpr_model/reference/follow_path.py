"""The follow_path action's rules: which feed-forward reports end a goal, and how (no middleware)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from enum import IntEnum

from cdpr_model.control.events import Level, Report
from cdpr_model.reference.goal_desk import GoalEvent, GoalName

__all__ = ['FAULT_PHASES', 'FollowCode', 'FollowedGoal', 'progress']

FAULT_PHASES = frozenset({'safe', 'braked'})       # controller phases that end a goal (e-stop, a watchdog)


class FollowCode(IntEnum):
    """The result's ``error_code`` (``cdpr_msgs/action/FollowPath``)."""

    SUCCESS = 0
    INVALID_FRAME = 1
    INVALID_PATH = 2
    INFEASIBLE = 3
    PREEMPTED = 4
    CANCELED = 5
    CONTROLLER_FAULT = 6
    GOAL_TOLERANCE_VIOLATED = 7


@dataclass
class FollowedGoal:
    """One accepted action goal, from the feed-forward's reports about it to its outcome.

    Its reports are those naming it (``GoalName.figures``: the stamp the server gave it), and those naming
    the smooth stop a cancel asked for. Another goal switched in after it preempts it.
    """

    name: GoalName
    tolerance: float                    # m: largest final position error (0: not judged)
    dt: float                           # s, the feed-forward's sample period (sample k is at k dt)
    settle: float = 0.5                 # s from the time of the sample at the goal to judging the error
    stop: GoalName | None = None        # the smooth stop of a cancel, once asked for
    started: bool = False               # its goal_accepted heard: it is the motion in force
    switch: int = 0                     # the sample it took over from
    reached_at: float | None = None     # s: the time of the sample at which it (or its stop) is at the end
    outcome: tuple[FollowCode, str] | None = None
    target: tuple[float, ...] = ()      # m: the goal's position (its path's last pose)
    max_error: float = 0.0              # rad: the largest joint tracking error while it was in force

    def _names(self, r: Report) -> tuple[bool, bool]:
        figures = dict(r.values)
        def named(n: GoalName | None) -> bool:
            return n is not None and figures.get('goal_stamp_sec') == n.sec and \
                figures.get('goal_stamp_nanosec') == n.nanosec
        return named(self.name), named(self.stop)

    def on_report(self, r: Report) -> None:
        """A feed-forward report (about any goal)."""
        if self.outcome is not None or not isinstance(r.event, GoalEvent):
            return
        mine, stop = self._names(r)
        if r.event is GoalEvent.GOAL_REJECTED and (mine or stop):
            # ERROR: its motion could not be computed (tensions, torques, reach); WARN: a new trajectory
            # replaced it before it was ready
            code = FollowCode.INFEASIBLE if r.level is Level.ERROR else FollowCode.PREEMPTED
            self.outcome = (code, r.message)
        elif r.event is GoalEvent.GOAL_ACCEPTED:
            if mine:
                self.started, self.switch = True, r.tick
            elif not stop and self.started:
                self.outcome = (FollowCode.PREEMPTED, f'another goal replaced it: {r.message}')
        elif r.event is GoalEvent.GOAL_REACHED and (stop if self.stop is not None else mine):
            self.reached_at = r.tick * self.dt     # goal_reached's tick: the sample at the goal

    def on_phase(self, phase: str, max_abs_error: float = 0.0) -> None:
        """The controller's phase and joint error (``controller_state``): safe or braked ends a goal."""
        if self.outcome is None and self.started:
            self.max_error = max(self.max_error, max_abs_error)
        if self.outcome is None and self.started and phase in FAULT_PHASES:
            self.outcome = (FollowCode.CONTROLLER_FAULT, f'the controller is {phase}: it stopped tracking')

    def final_error(self, position: Sequence[float] | None) -> float:
        """m: the platform's distance from this goal's position (NaN: no position measured)."""
        if position is None or not self.target:
            return math.nan
        return math.dist(position, self.target)

    def judge(self, now: float, final_error: float) -> None:
        """Once ``settle`` s past the end: CANCELED after a stop, else SUCCESS or GOAL_TOLERANCE_VIOLATED.

        ``now``: s, the node's clock (sim time in simulation, as the samples' times).
        ``final_error``: m, the platform's distance from the goal (NaN: no pose measured, not judged).
        """
        if self.outcome is not None or self.reached_at is None or now < self.reached_at + self.settle:
            return
        if self.stop is not None:
            self.outcome = (FollowCode.CANCELED, 'stopped smoothly at the cancel')
        elif self.tolerance > 0.0 and math.isfinite(final_error) and final_error > self.tolerance:
            text = f'{final_error * 1e3:.3f} mm from the goal > goal_tolerance {self.tolerance * 1e3:.3f} mm'
            self.outcome = (FollowCode.GOAL_TOLERANCE_VIOLATED, text)
        else:
            self.outcome = (FollowCode.SUCCESS, 'at the goal')


def progress(switch: int, end: int, present: int, dt: float) -> tuple[float, float]:
    """A goal's feedback figures: the fraction done (0-1) and the time remaining (s).

    Its motion runs from sample ``switch`` to sample ``end``; the controller asks from ``present`` on;
    ``dt`` is the sample period (s).
    """
    span = max(1, end - switch)
    return min(max((present - switch) / span, 0.0), 1.0), max(0.0, (end - present) * dt)
