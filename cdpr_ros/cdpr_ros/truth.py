"""Ground truth: the plant's ``PlantState`` and ``PlantStateChunk`` builders and what readers get back."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from builtin_interfaces.msg import Time
from std_msgs.msg import Header

from cdpr_model.simulation.plant import PlantOutputs
from cdpr_msgs.msg import ActuatorState, PlantState, PlantStateChunk
from cdpr_ros.builders import builder
from cdpr_ros.convert import float64_array

# per-tick messages, built without rosidl's __init__ (cdpr_ros.builders)
_PLANT_STATE, _HEADER = builder(PlantState), builder(Header)

# Per-cable / per-winch float fields and per-pose ones, in the message's order.
_PER_WINCH = ('joint_position', 'joint_velocity', 'tensions', 'elongations', 'unstrained_lengths',
              'applied_torque')
_PER_POSE = ('pose', 'twist')
_MEASURED = ('measured_position', 'measured_torque')     # the drives' reports (ActuatorState), per winch


def plant_state(s: ActuatorState, out: PlantOutputs, applied: np.ndarray, braked: bool, frame_id: str
                ) -> PlantState:
    """The ground truth of the tick whose actuator state is ``s`` (its stamp, tick and saturation flags).

    The joints and the torque are the true ones (``out``, ``applied``, N m), not ``s``'s measurement.
    """
    return _PLANT_STATE(
        header=_HEADER(stamp=s.header.stamp, frame_id=frame_id), tick=s.tick, joint_position=out.q.tolist(),
        joint_velocity=out.qd.tolist(), pose=out.pose.tolist(), twist=out.twist.tolist(),
        tensions=out.tensions.tolist(), elongations=out.elongations.tolist(),
        unstrained_lengths=out.unstrained.tolist(), applied_torque=applied.tolist(),
        slack=out.slack.tolist(), saturated=s.saturated, braked=braked)


@dataclass(frozen=True)
class TruthSample:
    """One tick of ground truth, with the attribute names of ``PlantState``."""

    tick: int
    joint_position: np.ndarray      # rad
    joint_velocity: np.ndarray      # rad/s
    pose: np.ndarray                # m and rad
    twist: np.ndarray               # m/s and rad/s
    tensions: np.ndarray            # N
    elongations: np.ndarray         # m
    unstrained_lengths: np.ndarray  # m
    applied_torque: np.ndarray      # N m
    slack: np.ndarray               # bool per cable
    saturated: np.ndarray           # bool per winch
    braked: bool
    measured_position: np.ndarray   # rad, what the encoders reported
    measured_torque: np.ndarray     # N m, what the drives reported


class TruthChunks:
    """Collects a plant's ticks and builds a ``PlantStateChunk`` of up to ``size`` consecutive ones.

    Args:
        n: cables (= winches).
        dof: pose entries.
        size: samples a chunk (>= 1).
        frame_id: the base frame.
    """

    def __init__(self, n: int, dof: int, size: int, frame_id: str) -> None:
        if size < 1:
            raise ValueError(f'a chunk holds at least one sample, got {size}')
        self.n, self.dof, self.size, self.frame_id = n, dof, size, frame_id
        self._floats = {f: np.empty((size, n)) for f in (*_PER_WINCH, *_MEASURED)}
        self._floats.update({f: np.empty((size, dof)) for f in _PER_POSE})
        self._slack = np.empty((size, n), dtype=bool)
        self._saturated = np.empty((size, n), dtype=bool)
        self._braked = np.empty(size, dtype=bool)
        self._first = 0
        self._stamp = Time()
        self.count = 0                      # samples held

    def add(self, s: ActuatorState, out: PlantOutputs, applied: np.ndarray, braked: bool
            ) -> PlantStateChunk | None:
        """Hold the tick the drives reported in ``s``, with its truth; a full chunk is returned (and emptied).

        ``s`` gives the tick, the stamp, the measurement and the saturation flags.

        Raises:
            ValueError: ``tick`` does not follow the held ones.
        """
        j, tick = self.count, int(s.tick)
        if j == 0:
            self._first, self._stamp = tick, s.header.stamp
        elif tick != self._first + j:
            raise ValueError(f'tick {tick} does not follow tick {self._first + j - 1} of the chunk')
        f = self._floats
        f['joint_position'][j] = out.q
        f['joint_velocity'][j] = out.qd
        f['tensions'][j] = out.tensions
        f['elongations'][j] = out.elongations
        f['unstrained_lengths'][j] = out.unstrained
        f['applied_torque'][j] = applied
        f['pose'][j] = out.pose
        f['twist'][j] = out.twist
        f['measured_position'][j] = s.position
        f['measured_torque'][j] = s.applied_torque
        self._slack[j] = out.slack
        self._saturated[j] = s.saturated
        self._braked[j] = braked
        self.count = j + 1
        return self.flush() if self.count == self.size else None

    def flush(self) -> PlantStateChunk | None:
        """The held samples as one message (None if none), and an empty buffer."""
        k = self.count
        if k == 0:
            return None
        msg = PlantStateChunk(tick=self._first)
        msg.header.stamp = self._stamp
        msg.header.frame_id = self.frame_id
        for name, buf in self._floats.items():
            setattr(msg, name, float64_array(buf[:k]))
        msg.slack = self._slack[:k].ravel().tolist()
        msg.saturated = self._saturated[:k].ravel().tolist()
        msg.braked = self._braked[:k].tolist()
        self.count = 0
        return msg

    def clear(self) -> None:
        """Drop the held samples."""
        self.count = 0


def chunk_samples(msg: PlantStateChunk, n: int, dof: int) -> list[TruthSample]:
    """The ticks of a ``PlantStateChunk`` of a robot of ``n`` winches and ``dof`` pose entries.

    Raises:
        ValueError: array sizes that are not the same whole number of samples.
    """
    k = len(msg.braked)
    sizes = {name: len(getattr(msg, name)) for name in (*_PER_WINCH, *_MEASURED, 'slack', 'saturated')}
    sizes.update({name: len(getattr(msg, name)) for name in _PER_POSE})
    want = {name: k * (dof if name in _PER_POSE else n) for name in sizes}
    if sizes != want:
        bad = sorted(name for name in sizes if sizes[name] != want[name])
        raise ValueError(f'plant_state_chunk at tick {msg.tick}: {k} samples (braked), but {bad} hold '
                         f'{[sizes[b] for b in bad]} values (want {[want[b] for b in bad]})')
    arrays = {name: np.asarray(getattr(msg, name), dtype=float).reshape(k, -1)
              for name in (*_PER_WINCH, *_PER_POSE, *_MEASURED)}
    slack = np.asarray(msg.slack, dtype=bool).reshape(k, n)
    saturated = np.asarray(msg.saturated, dtype=bool).reshape(k, n)
    return [TruthSample(int(msg.tick) + j, **{name: a[j] for name, a in arrays.items()},
                        slack=slack[j], saturated=saturated[j], braked=bool(msg.braked[j]))
            for j in range(k)]

