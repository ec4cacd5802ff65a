"""Ticks of per-tick and chunk messages, and how far a recorded stream of them is complete."""

import random

import pytest

from cdpr_msgs.msg import ActuatorState, PlantStateChunk, Status, TorqueCommandChunk
from cdpr_ros.ticks import TickCoverage, message_ticks


def test_a_message_names_the_ticks_it_holds_samples_of():
    chunk = PlantStateChunk(tick=101, braked=[False] * 100)
    assert list(message_ticks('cdpr_msgs/msg/PlantStateChunk', chunk)) == list(range(101, 201))
    commands = TorqueCommandChunk(tick=[5, 6, 9])
    assert list(message_ticks('cdpr_msgs/msg/TorqueCommandChunk', commands)) == [5, 6, 9]
    assert list(message_ticks('cdpr_msgs/msg/ActuatorState', ActuatorState(tick=7))) == [7]
    with pytest.raises(KeyError, match='cdpr_msgs/msg/Status carries no feedback ticks'):
        message_ticks('cdpr_msgs/msg/Status', Status())


def test_coverage_is_the_newest_tick_with_every_tick_before_it_whatever_the_order_and_repeats():
    rng = random.Random(3)
    ticks = list(range(500)) * 2
    rng.shuffle(ticks)
    coverage = TickCoverage()
    seen = set()
    for t in ticks:
        coverage.add([t])
        seen.add(t)
        expected = next(k for k in range(501) if k not in seen) - 1
        assert coverage.through == expected


def test_coverage_stops_at_a_gap_and_bounds_what_waits_behind_it():
    coverage = TickCoverage(max_waiting=100)
    coverage.add(range(10))
    coverage.add(range(11, 1000))            # tick 10 never comes: a free-run controller's skipped state
    assert coverage.through == 9
    assert len(coverage._waiting) <= 100
    coverage.add([10])                        # late after all: what was forgotten is not claimed
    assert 10 <= coverage.through < 999
    coverage.add(range(1000))
    assert coverage.through == 999
