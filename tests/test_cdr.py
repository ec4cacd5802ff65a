"""The CDR decoder of the per-tick messages (cdpr_ros.cdr) against rclpy's own serialisation."""

import array
import math
import random

import pytest
from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseStamped, PoseWithCovariance
from rclpy.serialization import deserialize_message, serialize_message
from std_msgs.msg import Byte, Char, Float64MultiArray, Header, UInt8
from trajectory_msgs.msg import JointTrajectoryPoint

from cdpr_msgs.msg import (
    ActuatorState,
    FeedforwardReference,
    PlantState,
    TorqueCommand,
    TorqueCommandChunk,
)
from cdpr_ros import cdr

PER_TICK = [ActuatorState, TorqueCommand, FeedforwardReference, TorqueCommandChunk, PlantState]


def _random_message(msg_type, rng: random.Random):
    """A message of ``msg_type`` with every field random: sizes 0-9, strings of 0-13 characters."""
    values = {}
    for name, kind in msg_type.get_fields_and_field_types().items():
        size = rng.randrange(10)
        if kind == 'std_msgs/Header':
            frame = ''.join(rng.choice('abcxyz_/') for _ in range(rng.randrange(14)))
            values[name] = Header(stamp=Time(sec=rng.randrange(2**31), nanosec=rng.randrange(10**9)),
                                  frame_id=frame)
        elif kind == 'uint64':
            values[name] = rng.randrange(2**64)
        elif kind == 'boolean':
            values[name] = rng.random() < 0.5
        elif kind == 'string':
            values[name] = ''.join(rng.choice('abc/é_') for _ in range(rng.randrange(14)))
        elif kind == 'sequence<double>':
            values[name] = [rng.uniform(-1e6, 1e6) for _ in range(size)]
        elif kind == 'sequence<boolean>':
            values[name] = [rng.random() < 0.5 for _ in range(size)]
        elif kind == 'sequence<uint64>':
            values[name] = [rng.randrange(2**64) for _ in range(size)]
        else:
            raise AssertionError(f'no generator for {kind}')
    return msg_type(**values)


@pytest.mark.parametrize('msg_type', PER_TICK, ids=lambda t: t.__name__)
def test_decoding_what_rclpy_serialised_gives_the_message_back_field_for_field(msg_type):
    rng = random.Random(msg_type.__name__)
    decode = cdr.decoder(msg_type)
    assert decode is not None
    for _ in range(200):
        msg = _random_message(msg_type, rng)
        got = decode(serialize_message(msg))
        assert type(got) is msg_type
        assert got == msg == deserialize_message(serialize_message(msg), msg_type)
        for name, kind in msg_type.get_fields_and_field_types().items():
            if kind.startswith('sequence<double'):       # the array type rclpy gives too
                assert isinstance(getattr(got, name), array.array)
                assert getattr(got, name).typecode == 'd'
        assert serialize_message(got) == serialize_message(msg) or \
            deserialize_message(serialize_message(got), msg_type) == msg   # padding bytes are not set


def test_a_decoded_message_is_an_ordinary_message_that_can_be_changed_and_published_again():
    msg = ActuatorState(tick=3, position=[1.0, 2.0, 3.0], saturated=[True, False, True])
    got = cdr.decode(serialize_message(msg), ActuatorState)
    got.tick = 4
    got.position[1] = math.nan
    got.header.stamp.sec = 9
    again = deserialize_message(serialize_message(got), ActuatorState)
    assert again.tick == 4 and math.isnan(again.position[1]) and again.header.stamp.sec == 9
    assert list(again.saturated) == [True, False, True]


def test_nan_and_infinities_come_through_bit_for_bit():
    values = [math.nan, math.inf, -math.inf, -0.0, 5e-324]
    got = cdr.decode(serialize_message(TorqueCommand(torque=values)), TorqueCommand)
    assert [v.hex() for v in got.torque] == [v.hex() for v in values]


def test_layouts_it_does_not_read_go_to_rclpy_and_are_still_decoded():
    # a sequence of messages; a fixed-size array; an octet (bytes in Python)
    for msg in (Float64MultiArray(data=[1.0, 2.0]), PoseWithCovariance(covariance=[0.5] * 36),
                Byte(data=b'\x07')):
        assert cdr.decoder(type(msg)) is None
        assert cdr.decode(serialize_message(msg), type(msg)) == msg


def test_other_flat_layouts_are_read_too():
    pose = PoseStamped()
    pose.header.frame_id, pose.pose.position.y, pose.pose.orientation.w = 'world', -2.5, 1.0
    point = JointTrajectoryPoint(positions=[0.5, 1.5], effort=[3.0])
    point.time_from_start.nanosec = 7
    for msg in (pose, point, Char(data=65), UInt8(data=200)):
        assert cdr.decoder(type(msg)) is not None
        assert cdr.decode(serialize_message(msg), type(msg)) == msg


def test_a_truncated_message_is_an_error_naming_the_type_never_a_wrong_message():
    msg = ActuatorState(position=[1.0, 2.0, 3.0], saturated=[True] * 3)
    raw = serialize_message(msg)
    decode = cdr.decoder(ActuatorState)
    refused = 0
    for cut in range(len(raw)):
        try:
            got = decode(raw[:cut])
        except ValueError as exc:
            assert 'ActuatorState' in str(exc)
            refused += 1
        else:
            assert got == msg, cut       # only bytes past the message's end (DDS pads a payload) were cut
    # the message ends with its 3 booleans at byte 79 (4 of encapsulation, sizes and alignment of XCDR1)
    assert refused == 79 < len(raw)
