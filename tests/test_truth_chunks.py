"""Ground truth in chunks (cdpr_ros.truth): what a PlantStateChunk carries is what per-tick messages did."""

import numpy as np
import pytest
from builtin_interfaces.msg import Time

from cdpr_model.mechanics.robot import load_robot
from cdpr_model.reference.scenario import rest_at
from cdpr_model.simulation.plant import make_plant_model, plant_advance, plant_outputs
from cdpr_model.simulation.sensors import Sensors, SensorSettings
from cdpr_msgs.msg import ActuatorState
from cdpr_ros.truth import TruthChunks, chunk_samples

ROBOT = load_robot('creator')
MODEL = make_plant_model(ROBOT, 'literal', 'eq13', 0)
N, DOF = ROBOT.n_cables, ROBOT.dof


def _ticks(count):
    """(drives' report, outputs, applied, braked) of a plant falling from rest under a weak torque.

    The encoders have 1024 counts and the torque 0.05 N m of noise: the report is not the truth.
    """
    y, zeta = rest_at(ROBOT, MODEL, ROBOT.trajectory.start)
    sensors = Sensors(SensorSettings(1024, 0.05, 3), N)
    out = []
    for k in range(count):
        applied = zeta * (1.0 - 0.01 * k)
        o = plant_outputs(MODEL, y)
        q, torque = sensors.measure(o.q, applied, k)
        s = ActuatorState(tick=k, position=q, velocity=o.qd.tolist(), applied_torque=torque,
                          braked=k % 4 == 3, saturated=(np.arange(N) == k % N).tolist())
        s.header.stamp = Time(sec=k)
        out.append((s, o, applied, k % 4 == 3))
        y = plant_advance(MODEL, y, applied, ROBOT.control.dt_feedback)
    return out


def test_chunks_hold_consecutive_ticks_and_give_back_every_value_exactly():
    ticks = _ticks(7)
    chunks = TruthChunks(N, DOF, 3, 'cdpr_base')
    msgs = [m for s, out, applied, braked in ticks if (m := chunks.add(s, out, applied, braked)) is not None]
    msgs.append(chunks.flush())                                  # what is left when the run ends
    assert chunks.flush() is None
    assert [m.tick for m in msgs] == [0, 3, 6] and [len(m.braked) for m in msgs] == [3, 3, 1]
    assert [m.header.stamp.sec for m in msgs] == [0, 3, 6] and msgs[0].header.frame_id == 'cdpr_base'
    samples = [s for m in msgs for s in chunk_samples(m, N, DOF)]
    assert [s.tick for s in samples] == list(range(7))
    for s, (report, out, applied, braked) in zip(samples, ticks, strict=True):
        assert np.array_equal(s.joint_position, out.q) and np.array_equal(s.joint_velocity, out.qd)
        assert np.array_equal(s.pose, out.pose) and np.array_equal(s.twist, out.twist)
        assert np.array_equal(s.tensions, out.tensions) and np.array_equal(s.elongations, out.elongations)
        assert np.array_equal(s.unstrained_lengths, out.unstrained)
        assert np.array_equal(s.applied_torque, applied) and np.array_equal(s.saturated, report.saturated)
        assert np.array_equal(s.slack, out.slack) and s.braked == braked
        # the drives' report beside the truth, and not equal to it
        assert np.array_equal(s.measured_position, report.position)
        assert np.array_equal(s.measured_torque, report.applied_torque)
        assert not np.array_equal(s.measured_position, out.q)
        assert not np.array_equal(s.measured_torque, applied)


def test_a_tick_that_does_not_follow_the_chunk_or_a_chunk_of_no_sample_is_refused():
    (s, out, applied, braked), *_ = _ticks(1)
    chunks = TruthChunks(N, DOF, 10, '')
    s.tick = 5
    chunks.add(s, out, applied, braked)
    s.tick = 7
    with pytest.raises(ValueError, match='tick 7 does not follow tick 5'):
        chunks.add(s, out, applied, braked)
    with pytest.raises(ValueError, match='at least one sample'):
        TruthChunks(N, DOF, 0, '')


def test_a_chunk_whose_arrays_are_not_the_same_number_of_samples_is_an_error_naming_them():
    (s, out, applied, braked), *_ = _ticks(1)
    chunks = TruthChunks(N, DOF, 2, '')
    s.tick = 4
    chunks.add(s, out, applied, braked)
    msg = chunks.flush()
    msg.pose = list(msg.pose)[:-1]
    with pytest.raises(ValueError, match=r"tick 4: 1 samples \(braked\), but \['pose'\] hold \[2\] values"):
        chunk_samples(msg, N, DOF)
