"""Goals of a running feed-forward: each computed off the caller's thread, then switched to or deferred.

Not in the paper, whose motion is given once. A goal (a pose, a path, a trajectory) replaces the motion
in force from a switch sample ahead of what the controller will have consumed by the time its references
are ready (:class:`cdpr_model.control.goal_timing.SwitchPlanner`). Its references are computed in a worker
thread by :meth:`cdpr_model.reference.generator.ReferenceGenerator.plan`; what happens is told in reports
that name the goal by its stamp, in their text and in their figures.
"""

from __future__ import annotations

from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass

from cdpr_model.control.events import Code, Level, Report
from cdpr_model.control.feedforward import InfeasibleTrajectoryError
from cdpr_model.control.goal_timing import SwitchPlanner
from cdpr_model.mechanics.trajectory import SampledTrajectory
from cdpr_model.reference.generator import Motion, ReferenceGenerator

__all__ = ['GoalDesk', 'GoalEvent', 'GoalName', 'Make', 'describe']

Make = Callable[[SampledTrajectory, int], SampledTrajectory]   # the motion re-aimed from a switch sample


class GoalEvent(Code):
    """What the goal desk reports about each goal."""

    GOAL_ACCEPTED = 'goal_accepted'
    GOAL_REJECTED = 'goal_rejected'
    GOAL_PREEMPTED = 'goal_preempted'
    GOAL_REACHED = 'goal_reached'
    GOAL_DEFERRED = 'goal_deferred'         # its references were not ready in time: a later switch


@dataclass(frozen=True)
class GoalName:
    """A goal as its reports name it."""

    kind: str               # goal, path or trajectory
    sec: int                # its header stamp
    nanosec: int

    def __str__(self) -> str:
        return f'{self.kind} stamped {self.sec}.{self.nanosec:09d} s: '

    @property
    def figures(self) -> tuple[tuple[str, float], ...]:
        """``goal_stamp_sec`` and ``goal_stamp_nanosec``: its stamp, exactly, for a program to match on."""
        return (('goal_stamp_sec', float(self.sec)), ('goal_stamp_nanosec', float(self.nanosec)))

    def report(self, event: GoalEvent, level: Level, text: str, tick: int = 0) -> Report:
        """A report about this goal."""
        return Report(event, level, f'{self}{text}', tick, self.figures)


@dataclass
class _Pending:
    """A goal being computed."""

    name: GoalName
    make: Make
    switch: int             # the sample it takes over from
    old_end: int            # the last sample of the motion it replaces
    future: Future[Motion]
    started: float          # wall time, s
    deferrals: int = 0


def describe(motion: Motion) -> str:
    """A motion's model, its lowest tension and what the model says about itself."""
    info = ', '.join(f'{k} {v}' for k, v in motion.info.items())
    return f'model {motion.model}, min tension {motion.min_tension:.4g} N' + (f', {info}' if info else '')


class GoalDesk:
    """The goal being computed (at most one) and the goal being reached."""

    def __init__(self, switches: SwitchPlanner | None = None) -> None:
        """No goal yet; one worker thread."""
        self.switches = switches or SwitchPlanner()
        self.worker = ThreadPoolExecutor(max_workers=1, thread_name_prefix='goal')
        self.pending: _Pending | None = None
        self.target: tuple[int, GoalName] | None = None      # (sample where it is reached, its name)

    @property
    def limit(self) -> int | None:
        """The sample the motion in force is streamed up to while a goal is computed (None: no limit)."""
        return None if self.pending is None else self.pending.switch

    def offer(self, name: GoalName, parse: Callable[[], Make], motion: Motion | None,
              generator: ReferenceGenerator | None, until: int, now: float) -> list[Report]:
        """A new goal, computed from ``now`` (s) for a switch past ``until`` (the first sample not sent).

        ``parse`` gives its motion rule or raises ValueError (the goal is rejected, and nothing changes).
        A goal still being computed is superseded.
        """
        if motion is None or generator is None:
            return [name.report(GoalEvent.GOAL_REJECTED, Level.ERROR, 'no present motion to start from')]
        try:
            make = parse()
        except ValueError as exc:
            return [name.report(GoalEvent.GOAL_REJECTED, Level.ERROR, str(exc))]
        reports = self.cancel(f'superseded by the {str(name).rstrip(": ")}')
        switch = self.switches.switch(until, now)
        self.pending = _Pending(name, make, switch, motion.end, self.worker.submit(generator.plan, motion,
                                                                                   switch, make), now)
        return reports

    def cancel(self, why: str) -> list[Report]:
        """The goal being computed is dropped (its result, when it comes, is not used)."""
        goal, self.pending = self.pending, None
        if goal is None:
            return []
        goal.future.cancel()
        return [goal.name.report(GoalEvent.GOAL_REJECTED, Level.WARN, f'{why} before it was ready')]

    def poll(self, generator: ReferenceGenerator | None, motion: Motion | None, until: int,
             now: float) -> tuple[Motion | None, list[Report]]:
        """The motion to switch to if the goal is computed; a goal late for its switch is deferred."""
        goal = self.pending
        if goal is None:
            return None, []
        if goal.future.done():
            self.pending = None
            return self._switch(goal, now)
        if self.switches.late(goal.switch) and generator is not None and motion is not None:
            return None, self._defer(goal, generator, motion, until, now)
        return None, []

    def reached(self, ticks: range) -> list[Report]:
        """``goal_reached`` once the references sent (``ticks``) pass the goal's last sample."""
        if self.target is None or ticks.stop <= self.target[0]:
            return []
        (end, name), self.target = self.target, None
        at = max(ticks.start, end)
        return [name.report(GoalEvent.GOAL_REACHED, Level.OK,
                            f'the references are at the goal from tick {at}', at)]

    def close(self) -> None:
        """Stop the worker thread (a goal being computed is dropped)."""
        self.worker.shutdown(wait=False, cancel_futures=True)

    def _switch(self, goal: _Pending, now: float) -> tuple[Motion | None, list[Report]]:
        try:
            motion = goal.future.result()
        except (InfeasibleTrajectoryError, ValueError) as exc:
            return None, [goal.name.report(GoalEvent.GOAL_REJECTED, Level.ERROR, str(exc))]
        self.switches.measured(now - goal.started)
        self.target = (motion.end, goal.name)
        reports = [goal.name.report(GoalEvent.GOAL_ACCEPTED, Level.OK, f'from sample {goal.switch} (computed '
                                    f'in {now - goal.started:.3f} s), {describe(motion)}', goal.switch)]
        if goal.switch < goal.old_end:
            text = f'the motion before it ends at sample {goal.switch} instead of {goal.old_end}'
            reports.append(goal.name.report(GoalEvent.GOAL_PREEMPTED, Level.OK, text, goal.switch))
        return motion, reports

    def _defer(self, goal: _Pending, generator: ReferenceGenerator, motion: Motion, until: int,
               now: float) -> list[Report]:
        """Not ready before the controller needs the switch sample: a later one, or refused."""
        goal.future.cancel()
        switch = self.switches.defer(goal.deferrals, now - goal.started, until, now)
        if switch is None:
            self.pending = None
            return [goal.name.report(
                GoalEvent.GOAL_REJECTED, Level.ERROR,
                f'not computed in time after {goal.deferrals} deferrals '
                f'(planned {self.switches.cost():.3f} s a goal)')]
        self.pending = _Pending(goal.name, goal.make, switch, goal.old_end,
                                self.worker.submit(generator.plan, motion, switch, goal.make), now,
                                goal.deferrals + 1)
        text = f'not ready {now - goal.started:.3f} s after it came: switches at sample {switch} ' \
               f'instead of {goal.switch}'
        return [goal.name.report(GoalEvent.GOAL_DEFERRED, Level.WARN, text, switch)]
