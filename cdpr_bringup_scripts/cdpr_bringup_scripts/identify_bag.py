"""What ``cdpr-identify fit`` reads from a bag: the drives' measurements, the commands and the references.

Only what a real robot knows is read: the drum angles and torques the drives report (``actuator_state``,
or ``plant_state_chunk``'s ``measured_*`` fields), the controller's commands (``torque_command`` or its
chunks), the feed-forward references (``feedforward_reference``) and the desired trajectory's start pose.
The plant's ground truth (tensions, stretches, its true angles, the pose) is never read.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cdpr_bringup_scripts.bag_io import custom_data, read_messages
from cdpr_model.mechanics.robot import Robot
from cdpr_model.simulation.closed_loop import LoopInputs
from cdpr_model.simulation.sensors import encoder_quantum
from cdpr_model.study.identify import Recording
from cdpr_ros.command_chunks import chunk_commands
from cdpr_ros.convert import trajectory_from_msg

__all__ = ['BagRecording', 'read_recording']

REFERENCE_FIELDS = ('q_ref', 'qd_ref', 'qdd_rg', 'zeta_rg', 'zeta_f')
EXACT_ANGLE = 1e-6          # rad: the weight's noise level of an exact encoder (the fit needs one > 0)
EXACT_TORQUE = 1e-3         # N m: the same for the commanded torques of a noise-free recording


@dataclass(frozen=True)
class BagRecording:
    """A bag's :class:`Recording` and where its parts came from."""

    recording: Recording
    namespace: str
    ticks: int                  # feedback ticks read (from tick 0 on, each with all its parts)
    sources: dict[str, str]     # part -> topic
    info: dict[str, str]        # the bag's run settings (empty for a bag not recorded by cdpr-experiment)


def _namespace(bag: Path, info: dict[str, str]) -> str:
    if 'namespace' in info:
        return info['namespace'].rstrip('/')
    found = {topic.rsplit('/', 1)[0] for topic, *_ in read_messages(bag, None)
             if topic.endswith('/feedforward_reference')}
    if len(found) != 1:
        raise ValueError(f'bag {bag}: {len(found)} namespaces have a feedforward_reference '
                         f'({sorted(found)}); name the robot\'s with --namespace')
    return found.pop()


def read_recording(bag: Path, robot: Robot, namespace: str = '', angle_noise: float = 0.0,
                   torque_noise: float = 0.0, encoder_counts: int = -1) -> BagRecording:
    """The recording of ``bag`` for :func:`cdpr_model.study.identify.identify`.

    Args:
        bag: the bag directory.
        robot: the controller's robot file (its winches and periods).
        namespace: the robot's namespace ('' = the bag's run settings, or its only one).
        angle_noise: rad, the angles' measurement standard deviation (0 = from the run settings'
            ``encoder_counts``: a count / sqrt 12).
        torque_noise: N m, the weight of the torque residual (0 = the run settings' ``torque_noise``).
        encoder_counts: counts per drum turn of the robot's encoders (-1 = the run settings', 0 = exact).

    Raises:
        ValueError: a part missing (naming its topics), or tick 0 not recorded.
    """
    info = custom_data(bag)
    ns = namespace.rstrip('/') or _namespace(bag, info)
    n, ratio = robot.n_cables, int(round(robot.control.dt_feedback / robot.control.dt_feedforward))
    refs: dict[int, np.ndarray] = {}                 # feed-forward tick -> (5, n)
    measured: dict[int, tuple[np.ndarray, np.ndarray]] = {}
    commands: dict[int, np.ndarray] = {}
    sources: dict[str, str] = {}
    start_pose = None
    topics = {f'{ns}/{t}' for t in ('feedforward_reference', 'actuator_state', 'plant_state_chunk',
                                    'torque_command', 'torque_command_chunk', 'desired_trajectory')}
    for topic, _, _, msg in read_messages(bag, topics):
        name = topic.rsplit('/', 1)[1]
        if name == 'feedforward_reference':
            arrays = np.stack([np.asarray(getattr(msg, f), dtype=float).reshape(-1, n)
                               for f in REFERENCE_FIELDS], axis=1)
            refs.update((int(msg.tick) + j, a) for j, a in enumerate(arrays))
        elif name == 'actuator_state':
            measured[int(msg.tick)] = (np.asarray(msg.position, float), np.asarray(msg.applied_torque, float))
        elif name == 'plant_state_chunk':                  # the same reports as actuator_state's
            k = len(msg.braked)
            if len(msg.measured_position) != k * n or len(msg.measured_torque) != k * n:
                raise ValueError(f'{topic} at tick {msg.tick} has no drives\' measurement '
                                 '(measured_position, measured_torque): a bag from before they were recorded')
            qs = np.asarray(msg.measured_position, float).reshape(k, n)
            ts = np.asarray(msg.measured_torque, float).reshape(k, n)
            measured.update((int(msg.tick) + j, (qs[j], ts[j])) for j in range(k))
        elif name == 'torque_command_chunk':
            commands.update((c.tick, c.torque) for c in chunk_commands(msg, n))
        elif name == 'torque_command':
            commands[int(msg.tick)] = np.asarray(msg.torque, float)
        elif start_pose is None:
            start_pose = trajectory_from_msg(msg).pose[0]
        part = {'feedforward_reference': 'references', 'actuator_state': 'measurement',
                'plant_state_chunk': 'measurement', 'torque_command': 'commands',
                'torque_command_chunk': 'commands', 'desired_trajectory': 'start pose'}[name]
        sources.setdefault(part, topic)
    missing = [f'{p} ({t})' for p, t in (('references', 'feedforward_reference'),
                                         ('measurement', 'actuator_state or plant_state_chunk'),
                                         ('commands', 'torque_command or torque_command_chunk'),
                                         ('start pose', 'desired_trajectory')) if p not in sources]
    if missing or start_pose is None:
        raise ValueError(f'bag {bag} has no {"; no ".join(missing)} under {ns}/ (what to record: '
                         'docs/identification.md)')
    ticks = 0
    while ticks in measured and ticks in commands and ticks * ratio in refs:
        ticks += 1
    if ticks < 2:
        raise ValueError(f'bag {bag}: the fit needs every tick from 0 on with its measurement, command and '
                         f'reference; tick {ticks} lacks one')
    ref = np.stack([refs[k * ratio] for k in range(ticks)])                    # (K, 5, n)
    inputs = LoopInputs(np.arange(ticks) * robot.control.dt_feedback,
                        *(np.ascontiguousarray(ref[:, i]) for i in range(len(REFERENCE_FIELDS))))
    q = np.stack([measured[k][0] for k in range(ticks)])
    counts = encoder_counts if encoder_counts >= 0 else int(info.get('encoder_counts', '0') or 0)
    quantum = encoder_quantum(counts)
    q_noise = angle_noise or (quantum / math.sqrt(12.0) if counts else EXACT_ANGLE)
    t_noise = torque_noise or float(info.get('torque_noise', '0') or 0) or EXACT_TORQUE
    recording = Recording(inputs, q, np.stack([commands[k] for k in range(ticks)]), measured[0][1],
                          np.asarray(start_pose, float), q_noise, t_noise,
                          quantum)
    return BagRecording(recording, ns, ticks, sources, info)
