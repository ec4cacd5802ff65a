"""An excitation motion for identifying a robot from its drives: speed sweeps, holds and ringing moves.

Each segment goes from rest to rest, so that each is checked alone: positive tensions inside the robot's
bounds (the rigid tension distribution) and a rigid feed-forward torque within a margin of
``torque_max``. A segment that fails is slowed down until it passes; each part ends at the start pose.
The whole motion is a trajectory file (:mod:`cdpr_model.mechanics.trajectory_file`) that
``--trajectory`` and the trajectory publisher read.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cdpr_model.control.feedforward import InfeasibleTrajectoryError, rigid_feedforward
from cdpr_model.mechanics.robot import Robot
from cdpr_model.mechanics.trajectory import SampledTrajectory, Segment, sample_segments
from cdpr_model.reference.scenario import build_scenario
from cdpr_model.study.experiment import first_natural_frequency

__all__ = ['Excitation', 'ExcitationPart', 'design_excitation', 'first_mode_hz']

TORQUE_MARGIN = 0.8         # of torque_max: the feedback keeps the rest for itself
SLOWER = 1.25               # each try of a part that fails stretches its durations by this
TRIES = 12
SETTLE = 2.0                # s at rest before t = 0 (the loop's static compensation)
MAX_DURATION = 60.0         # s, the whole motion with the settle time
RING_PERIODS = 0.8          # a ringing move lasts this many periods of the first mode


@dataclass(frozen=True)
class ExcitationPart:
    """Segments with one purpose, from the start pose back to it."""

    name: str
    why: str
    segments: tuple[Segment, ...]

    @property
    def duration(self) -> float:
        """s, motion and pauses."""
        return sum(s.duration + s.pause for s in self.segments)


@dataclass(frozen=True)
class Excitation:
    """The whole motion: the parts in order, from ``start`` at rest."""

    start: np.ndarray           # pose, m (and rad)
    parts: tuple[ExcitationPart, ...]
    settle: float = SETTLE      # s

    @property
    def duration(self) -> float:
        """s, from t = 0 to the end (the settle time before t = 0 not counted)."""
        return sum(p.duration for p in self.parts)

    def segments(self) -> list[Segment]:
        """Every segment in order."""
        return [s for p in self.parts for s in p.segments]

    def sampled(self, dt: float) -> SampledTrajectory:
        """The motion sampled at ``dt`` (s) with the settle time before t = 0."""
        return sample_segments(self.start, self.segments(), dt, self.settle)

    def to_yaml(self, robot_name: str) -> str:
        """The trajectory file, each part introduced by a comment that says why it is there."""
        def vec(v: np.ndarray) -> str:
            return '[' + ', '.join(f'{x:.6g}' for x in v) + ']'
        lines = [f'# Excitation motion for {robot_name} (cdpr-identify excitation): {self.duration:.1f} s '
                 'after',
                 f'# {self.settle:g} s at rest. Units: m (and rad), s. Each part starts and ends at start.',
                 f'start: {vec(self.start)}', f'settle: {self.settle:g}', 'segments:']
        for p in self.parts:
            lines.append(f'  # {p.name} ({p.duration:.1f} s): {p.why}')
            lines += [f'  - {{goal: {vec(s.goal)}, duration: {s.duration:.6g}, pause: {s.pause:.6g}}}'
                      for s in p.segments]
        return '\n'.join(lines) + '\n'


def _feasible(robot: Robot, start: np.ndarray, segment: Segment) -> str:
    """'' if one segment from ``start`` can be followed (tensions, torques); else why not."""
    traj = sample_segments(start, [segment], robot.control.dt_feedforward, 0.0)
    try:
        rigid = rigid_feedforward(robot, traj, 'auto')
    except InfeasibleTrajectoryError as exc:
        return str(exc)
    torque = rigid.zeta_rg + robot.actuator.inertia * rigid.qdd_rg + rigid.zeta_f
    peak = float(np.max(np.abs(torque)))
    limit = TORQUE_MARGIN * robot.actuator.torque_max
    return '' if peak <= limit else f'feed-forward torque {peak:.3g} N m over {limit:.3g} N m'


def _slowed(robot: Robot, start: np.ndarray, part: ExcitationPart) -> ExcitationPart:
    """``part``, each segment that is not feasible stretched until it is (rest to rest: each alone)."""
    segments = []
    here = start
    for i, segment in enumerate(part.segments):
        why = ''
        for _ in range(TRIES):
            why = _feasible(robot, here, segment)
            if not why:
                break
            segment = Segment(segment.goal, segment.duration * SLOWER, segment.pause)
        if why:
            raise ValueError(f'excitation part {part.name!r} of robot {robot.name!r}: segment {i} stays '
                             f'infeasible after slowing it {SLOWER ** TRIES:.0f} times: {why}')
        segments.append(segment)
        here = segment.goal
    return ExcitationPart(part.name, part.why, tuple(segments))


def first_mode_hz(robot: Robot) -> float:
    """f1 at the start of the robot's motion, Hz (the experiment's: rigid tensions, ref. [38] method)."""
    return first_natural_frequency(build_scenario(robot))


def _directions(d: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The unit vector along d and two unit vectors square to it and to each other (base frame)."""
    e0 = d / np.linalg.norm(d)
    axes = sorted(np.eye(3), key=lambda a: abs(float(a @ e0)))
    e1 = axes[0] - (axes[0] @ e0) * e0
    e1 /= np.linalg.norm(e1)
    return e0, e1, np.cross(e0, e1)


def design_excitation(robot: Robot) -> Excitation:
    """The excitation motion of ``robot`` around its experiment motion (its ``trajectory`` section).

    The sizes follow the robot's own motion, start to goal (length L, peak speed v = 15 L / (8 t_f)
    for the quintic):

    1. **Speed sweeps** along that motion over L/2, there and back at v/4, v/2 and v: the drum speed
       sweeps from rest to each peak both ways, so that dry friction (a step at zero speed, its sign the
       direction's) and viscous friction (growing with speed) part, and inertia shows in the ramps.
    2. **Holds** at four poses L/4 off the line, 1.5 s each: the static drum torques there are the
       tensions of the platform's weight, spread by the statics at each pose, which give the mass apart
       from the cables' stiffness.
    3. **Ringing moves** of L/50 in 0.8 / f1 along three square directions, each followed by 1.5 s at
       rest: they ring the first modes, whose frequency gives the axial rigidity (f1 from the drum
       signals' spectrum), whose decay gives the cable damping, and whose phase against the commands
       gives the feedback delay.

    Args:
        robot: the robot (its ``trajectory`` section gives the start pose and the scale).

    Returns:
        The motion, each part slowed until it is feasible.

    Raises:
        ValueError: no trajectory section, a part that stays infeasible, or a motion over 60 s.
    """
    spec = robot.trajectory
    if spec is None:
        raise ValueError(f'robot {robot.name!r} has no trajectory section: the excitation is sized on it')
    start = np.asarray(spec.start, dtype=float)
    span = np.asarray(spec.goal, dtype=float)[:3] - start[:3]
    length = float(np.linalg.norm(span))
    if length == 0.0:
        raise ValueError(f'robot {robot.name!r}: its trajectory does not move the point P')
    along, side, up = _directions(span)
    v = 15.0 * length / (8.0 * spec.duration)

    def at(offset: np.ndarray) -> np.ndarray:
        pose = start.copy()
        pose[:3] += offset
        return pose

    sweep = []
    for scale in (0.25, 0.5, 1.0):
        duration = 15.0 * (length / 2) / (8.0 * scale * v)
        sweep += [Segment(at(along * length / 2), duration, 0.5), Segment(start, duration, 0.5)]
    holds = [Segment(at(direction * length / 4), 1.0, 1.5) for direction in (side, -side, up, -up)]
    holds = [s for pair in zip(holds, [Segment(start, 1.0, 0.0)] * 4, strict=True) for s in pair]
    sharp = RING_PERIODS / first_mode_hz(robot)           # s: shorter than the first mode's period
    ring = []
    for direction in (along, side, up):
        ring += [Segment(at(direction * length / 50), sharp, 1.5), Segment(start, sharp, 1.5)]
    parts = (
        ExcitationPart('speed sweeps', 'friction (dry: the step at zero speed; viscous: the growth with '
                       'speed) and drum inertia (the ramps)', tuple(sweep)),
        ExcitationPart('holds', 'the platform mass (the static drum torques at four poses)', tuple(holds)),
        ExcitationPart('ringing moves', 'axial rigidity (the first modes\' frequency), cable damping (their '
                       'decay) and the feedback delay (their phase)', tuple(ring)),
    )
    motion = Excitation(start, tuple(_slowed(robot, start, p) for p in parts))
    if motion.duration + motion.settle > MAX_DURATION:
        total = motion.duration + motion.settle
        raise ValueError(f'the excitation of robot {robot.name!r} takes {total:.1f} s once slowed to be '
                         f'feasible, over {MAX_DURATION:g} s')
    return motion
