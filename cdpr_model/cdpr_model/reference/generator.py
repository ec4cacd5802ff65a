"""The running feed-forward: a motion's references, re-aimed goal after goal at a cost that does not grow.

Not in the paper, whose feed-forward is computed once for one motion (Sec. 3.2). A node that takes goals
for hours keeps only a window of the motion in force (:class:`Motion`): the samples from a little before
the controller's present tick on, their references, and the reference model's memory at an anchor
sample (:class:`~cdpr_model.reference.models.Memory`). A goal (:meth:`ReferenceGenerator.plan`)
recomputes the references from :data:`PAD` samples before its switch (the iterated model from
:data:`ITERATED_LEAD_IN` s before), with the memory carried there; :meth:`ReferenceGenerator.advance` moves
the window on as the controller consumes it. Both cost what the samples they touch cost, whatever the uptime.

Equal to the whole-history computation (the motion from its first sample, as a study runs it):
- rigid and elasto-static models: per sample, apart from finite differences; the window starts PAD samples
  early so those are the whole motion's.
- ``elasto_dynamic`` and ``elasto_dynamic_ee``: their simulation state is carried, so the window continues
  the whole-history simulation tick by tick.
- ``elasto_dynamic_iterated``: its low-pass is zero-phase (non-causal) and its rounds re-simulate the
  motion, so the window, ITERATED_LEAD_IN s long, starts every round from the carried state of the
  q_es-driven loop instead of each round's own; the difference decays with the loop's memory.
``tests/test_generator.py`` states the tolerances.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from cdpr_model.control.feedforward import ReferenceModel
from cdpr_model.control.streaming import sample_chunks
from cdpr_model.mechanics.choices import parse_choice
from cdpr_model.mechanics.goals import end_sample
from cdpr_model.mechanics.robot import Robot
from cdpr_model.mechanics.trajectory import SampledTrajectory
from cdpr_model.reference.models import (
    IterationSettings,
    Memory,
    advance_memory,
    held_rows,
    window_reference,
)
from cdpr_model.reference.scenario import Scenario, SimSettings, build_scenario
from cdpr_model.simulation.closed_loop import reference_arrays

__all__ = ['GOAL_TAIL', 'ITERATED_LEAD_IN', 'KEEP', 'PAD', 'Motion', 'ReferenceGenerator', 'slice_trajectory']

PAD = 8                 # samples before a window's base: the finite differences there are the whole motion's
ITERATED_LEAD_IN = 2.0  # s of window before a goal's switch for elasto_dynamic_iterated (its filter's reach)
KEEP = 2.5              # s of samples kept before the controller's present tick (> ITERATED_LEAD_IN)
GOAL_TAIL = 2.0         # s of rest after a goal motion's end, over which the model's references settle


@dataclass(frozen=True)
class Motion:
    """The motion in force: a window of its samples, their references and the model's memory.

    Sample numbers are absolute: sample 0 is the first of the first motion.
    """

    model: str
    origin: float               # s: time of sample 0
    first: int                  # sample of the window's first row (the scenario's trajectory)
    anchor: int                 # sample of ``memory`` (first + the pad)
    base: int                   # first sample with references (<= anchor: the motion before a goal's window)
    sc: Scenario                # over the window
    arrays: dict[str, np.ndarray]   # (K, n) per FeedforwardReference array, from ``base``
    memory: Memory              # the reference model's at ``anchor``
    end: int                    # sample at which the motion reaches its (last) goal
    min_tension: float          # N, lowest along the part computed last
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def stop(self) -> int:
        """One past the last sample with its own references; the last is held after it."""
        return self.base + len(self.arrays['q_ref'])

    @property
    def trajectory(self) -> SampledTrajectory:
        """The window of the desired motion (from sample ``first``)."""
        return self.sc.trajectory

    def chunks(self, ticks: range) -> Iterator[tuple[int, dict[str, np.ndarray]]]:
        """``ticks`` from ``base`` on (earlier ones are gone) as :func:`~.streaming.sample_chunks` runs."""
        start = max(ticks.start, self.base)
        for first, arrays in sample_chunks(self.arrays, range(start - self.base, ticks.stop - self.base)):
            yield first + self.base, arrays

    @property
    def retained_samples(self) -> int:
        """Rows this motion keeps (its memory bound: samples kept before the present plus what is ahead)."""
        return len(self.sc.trajectory) + len(self.arrays['q_ref'])


def slice_trajectory(traj: SampledTrajectory, start: int, rest_until: int = 0) -> SampledTrajectory:
    """``traj`` from sample ``start`` on, at rest at its last sample up to sample ``rest_until`` (exclusive).

    Raises:
        ValueError: a start outside the trajectory (beyond its resting extension).
    """
    last = len(traj) - 1
    stop = max(len(traj), rest_until)
    if not 0 <= start < stop:
        raise ValueError(f'window start {start} outside the trajectory (0..{stop - 1})')
    idx = np.arange(start, stop)
    rows = np.minimum(idx, last)
    moving = (idx <= last)[:, None]
    time = traj.time[rows] + np.maximum(idx - last, 0) * traj.dt
    return SampledTrajectory(
        np.ascontiguousarray(time), np.ascontiguousarray(traj.pose[rows]),
        np.where(moving, traj.twist[rows], 0.0), np.where(moving, traj.acceleration[rows], 0.0),
        traj.dt, traj.motion_end,
    )


class ReferenceGenerator:
    """Computes motions for one robot, model and settings; holds no motion itself (each call is pure)."""

    def __init__(self, robot: Robot, settings: SimSettings, model: str,
                 iteration: IterationSettings | None = None) -> None:
        """For ``robot`` and reference ``model`` (a :class:`ReferenceModel` name).

        Raises:
            ValueError: an unknown model.
        """
        self.robot = robot
        self.settings = settings
        self.model = parse_choice(ReferenceModel, model, 'reference model').value
        self.iteration = iteration
        ctl = robot.control
        self.ratio = int(round(ctl.dt_feedback / ctl.dt_feedforward))
        self.dt = ctl.dt_feedforward
        self.pad = self._ticks(PAD)
        lead = ITERATED_LEAD_IN if self.model == ReferenceModel.ELASTO_DYNAMIC_ITERATED else 0.0
        self.lead_in = self._ticks(int(round(lead / self.dt))) + self.pad
        self.keep = self._ticks(int(round(KEEP / self.dt)))
        self.tail = int(round(GOAL_TAIL / self.dt))

    def _ticks(self, samples: int) -> int:
        """``samples`` rounded up to whole feedback ticks."""
        return -(-samples // self.ratio) * self.ratio

    def start(self, traj: SampledTrajectory) -> Motion:
        """A whole motion from rest (a new trajectory): exactly the study's :func:`reference_trajectory`.

        Raises:
            InfeasibleTrajectoryError: tensions or torques out of bounds along it.
            ValueError: a malformed trajectory.
        """
        sc = build_scenario(self.robot, self.settings, traj)
        return self._motion(sc, float(traj.time[0]), 0, 0, None, end_sample(traj))

    def plan(self, motion: Motion, switch: int,
             make: Callable[[SampledTrajectory, int], SampledTrajectory]) -> Motion:
        """The motion re-aimed from sample ``switch`` on (samples before it stay as they are).

        Args:
            motion: the motion in force.
            switch: the first sample that changes, at or after ``motion.base`` plus the lead-in.
            make: the new desired motion from (the window, the switch's row in it), e.g.
                :func:`~cdpr_model.mechanics.goals.retarget` with its goal.

        Returns:
            The new motion, GOAL_TAIL s of rest after its end.

        Raises:
            InfeasibleTrajectoryError: tensions or torques out of bounds along the new part.
            ValueError: a switch the window no longer covers, or what ``make`` raises.
        """
        if switch < motion.anchor:
            raise ValueError(f'switch sample {switch} is before the motion kept (from {motion.anchor})')
        anchor = max(motion.anchor, (switch - self.lead_in) // self.ratio * self.ratio)
        memory = advance_memory(motion.sc, motion.memory, anchor - motion.anchor)
        pad = min(self.pad, anchor - motion.first)
        new = make(motion.trajectory, switch - motion.first)
        end = motion.first + end_sample(new)
        window = slice_trajectory(new, anchor - pad - motion.first, end + self.tail + 1 - motion.first)
        sc = build_scenario(self.robot, self.settings, window, at_rest=False)
        out = self._motion(sc, motion.origin, anchor - pad, pad, memory, end)
        # the samples before the window stay the motion in force's: the stream may not have sent them yet
        kept = anchor - motion.base
        arrays = {k: np.concatenate([held_rows(motion.arrays[k], 0, kept), v])
                  for k, v in out.arrays.items()}
        return replace(out, base=motion.base, arrays=arrays)

    def advance(self, motion: Motion, present: int) -> Motion:
        """The motion with what lies more than KEEP s before the controller's ``present`` sample dropped.

        Past the motion's last sample the window rests there (its references held), so that the memory
        follows the robot's rest for any time.
        """
        base = (present - self.keep) // self.ratio * self.ratio
        if base <= motion.base:
            return motion
        rows = base - motion.base
        arrays = {k: held_rows(v, rows, max(len(v), rows + 1)) for k, v in motion.arrays.items()}
        if base <= motion.anchor:
            return replace(motion, base=base, arrays=arrays)
        memory = advance_memory(motion.sc, motion.memory, base - motion.anchor)
        pad = min(self.pad, base - motion.first)
        cut = base - pad - motion.first
        # a window resting past its motion keeps rows for a goal's finite differences
        stop = max(len(motion.trajectory), cut + self.pad + 4)
        window = slice_trajectory(motion.trajectory, cut, stop)
        sc = replace(motion.sc, rigid=replace(_rigid_rows(motion.sc, cut, stop), trajectory=window))
        return replace(motion, first=base - pad, anchor=base, base=base, sc=sc, arrays=arrays, memory=memory)

    def _motion(self, sc: Scenario, origin: float, first: int, pad: int, memory: Memory | None,
                end: int) -> Motion:
        ref = window_reference(sc, self.model, origin, memory, pad, self.iteration)
        r = sc.rigid
        arrays = reference_arrays(sc.reference_samples(ref.q_ref, ref.setpoints), r.q_rg, r.qd_rg, r.tensions)
        arrays = {k: np.ascontiguousarray(v[pad:]) for k, v in arrays.items()}
        info = {k: v for k, v in ref.info.items() if isinstance(v, (int, float))}
        return Motion(self.model, origin, first, first + pad, first + pad, sc, arrays, ref.memory, end,
                      float(np.min(r.tensions[pad:])), info)


def _rigid_rows(sc: Scenario, start: int, stop: int) -> Any:
    """The scenario's rigid feed-forward rows start..stop - 1, held (at rest) past its end."""
    r = sc.rigid
    fields = ('lengths', 'q_rg', 'qd_rg', 'qdd_rg', 'tensions', 'zeta_rg', 'zeta_f')
    held = {f: held_rows(getattr(r, f), start, stop) for f in fields}
    if stop > len(r.q_rg):                   # at rest: no speed, no acceleration
        moving = (np.arange(start, stop) < len(r.q_rg))[:, None]
        for f in ('qd_rg', 'qdd_rg'):
            held[f] = np.where(moving, held[f], 0.0)
    return replace(r, **held)  # type: ignore[arg-type]  # every key is an ndarray field
