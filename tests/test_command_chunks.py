"""Commands in chunks (cdpr_ros.command_chunks): a TorqueCommandChunk carries what TorqueCommands did."""

import numpy as np
import pytest
from builtin_interfaces.msg import Time

from cdpr_model.control.controller_io import Command
from cdpr_ros.command_chunks import CommandChunks, chunk_commands

N = 3


def _commands():
    """Seven commands as a controller sends them: a state answered twice, a gap, a safe stop."""
    ticks = [0, 0, 1, 2, 4, 5, 5]
    return [Command(t, np.array([-0.2, 0.1, 0.3]) * (1.0 + 0.1 * j), np.arange(N) == j % N, j,
                    safe_stop=j == 6)
            for j, t in enumerate(ticks)]


def test_chunks_give_back_every_command_exactly_in_the_order_sent():
    sent = _commands()
    chunks = CommandChunks(N, 3, '/ns/pid_controller')
    msgs = [m for j, c in enumerate(sent) if (m := chunks.add(c, Time(sec=j))) is not None]
    assert chunks.count == 1
    msgs.append(chunks.flush())                                  # what is left at the periodic call
    assert chunks.flush() is None and chunks.count == 0
    assert [list(m.tick) for m in msgs] == [[0, 0, 1], [2, 4, 5], [5]]
    assert [m.header.stamp.sec for m in msgs] == [0, 3, 6] and msgs[0].source == '/ns/pid_controller'
    got = [c for m in msgs for c in chunk_commands(m, N)]
    assert len(got) == len(sent)
    for g, c in zip(got, sent, strict=True):
        assert g.tick == c.tick and np.array_equal(g.torque, c.torque)
        assert np.array_equal(g.saturated, c.saturated)
        assert g.saturation_count == c.saturation_count and g.safe_stop == c.safe_stop
    with pytest.raises(ValueError, match='at least one command'):
        CommandChunks(N, 0, '')


def test_a_chunk_whose_arrays_are_not_the_same_number_of_commands_is_an_error_naming_them():
    chunks = CommandChunks(N, 5, '/ns/pid_controller')
    for c in _commands()[:2]:
        chunks.add(c, Time())
    msg = chunks.flush()
    msg.torque = list(msg.torque)[:-1]
    msg.safe_stop = [False]
    with pytest.raises(ValueError, match=r"from /ns/pid_controller: 2 commands \(tick\), but "
                                         r"\['safe_stop', 'torque'\] hold \[1, 5\] values \(want \[2, 6\]\)"):
        chunk_commands(msg, N)
