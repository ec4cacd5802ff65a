"""The per-tick messages' decoder (cdpr_ros.cdr) and builders (cdpr_ros.builders) against rclpy's own."""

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
from cdpr_ros.builders import builder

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
        elif kind == 'builtin_interfaces/Time':
            values[name] = Time(sec=rng.randrange(2**31), nanosec=rng.randrange(10**9))
        elif kind == 'uint64':
            values[name] = rng.randrange(2**64)
        elif kind in ('int32', 'uint32'):
            values[name] = rng.randrange(2**31)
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
        assert deserialize_message(serialize_message(got), msg_type) == msg   # it serialises as well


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


@pytest.mark.parametrize('msg_type', [*PER_TICK, Header, Time], ids=lambda t: t.__name__)
def test_a_builder_gives_the_message_the_constructor_gives(msg_type):
    rng = random.Random('build' + msg_type.__name__)
    build = builder(msg_type)
    for _ in range(50):
        msg = _random_message(msg_type, rng)
        fields = {name: getattr(msg, name) for name in msg_type.get_fields_and_field_types()}
        fields = {k: list(v) if isinstance(v, array.array) else v for k, v in fields.items()}
        got = build(**fields)
        assert type(got) is msg_type and got == msg_type(**fields) == msg
        assert deserialize_message(serialize_message(got), msg_type) == msg


def test_a_built_message_owns_its_sequences():
    position, saturated = [1.0, 2.0, 3.0], [True, False, True]
    msg = builder(ActuatorState)(header=Header(), tick=1, position=position, velocity=[], applied_torque=[],
                                 braked=False, saturated=saturated)
    position[0], saturated[0] = 9.0, False
    assert list(msg.position) == [1.0, 2.0, 3.0] and msg.saturated == [True, False, True]
    assert isinstance(msg.position, array.array) and msg.position.typecode == 'd'


def test_a_missing_unknown_or_wrongly_typed_field_is_a_type_error():
    build = builder(TorqueCommand)
    good = dict(header=Header(), tick=1, torque=[0.5], saturated=[False], saturation_count=0,
                safe_stop=False, brake=False, source='x')
    assert build(**good) == TorqueCommand(**good)
    bad = [{k: v for k, v in good.items() if k != 'tick'}, {**good, 'speed': 1.0},
           {**good, 'torque': ['a']}, {**good, 'saturated': [1]}, {**good, 'header': Time()},
           {**good, 'tick': 1.5}, {**good, 'safe_stop': 1}, {**good, 'source': 3}]
    for fields in bad:
        with pytest.raises(TypeError):
            build(**fields)
