"""controller_state's samples: the newest PID tick and the worst error of each window, in fixed memory."""

import numpy as np
import pytest
from test_supervision import N, controller, ref, state

from cdpr_model.control.events import Mode
from cdpr_model.control.tracking_monitor import TrackingMonitor


def test_a_sample_per_window_of_observed_ticks_with_its_worst_error():
    m = TrackingMonitor(3)
    q_ref = np.zeros(2)
    samples = []
    for k, e in enumerate([0.1, 0.5, 0.2, 0.05, 0.0, 0.3, 0.9]):
        m.observe(k, q_ref, q_ref - e, e)
        samples.append(m.take())
    taken = [s for s in samples if s is not None]
    assert [s.tick for s in taken] == [2, 5] and [s.max_abs_error for s in taken] == [0.5, 0.3]
    assert samples[-1] is None and np.array_equal(taken[1].q, q_ref - 0.3)
    with pytest.raises(ValueError):
        TrackingMonitor(0)


def test_the_supervisor_samples_the_ticks_its_pid_law_runs_on_and_not_braked_ones():
    # every 2 ticks of 1 ms; engaging again within rejoin_tolerance: no ramp (its blend starts at q)
    c = controller(Mode.LOCKSTEP, state_period=0.002, rejoin_tolerance=1.0)
    taken = []
    for k, (q, braked) in enumerate([(40.0, False), (39.99, False), (39.98, True), (39.98, True),
                                     (39.97, False), (39.96, False)]):
        c.on_reference(k, ref(), 0.001 * k)
        c.on_states([state(k, q=q, braked=braked)], 0.001 * k)
        taken.append(c.monitor.take())
    got = [(s.tick, round(s.max_abs_error, 12)) for s in taken if s is not None]
    assert got == [(1, 0.01), (5, 0.04)]                             # ticks 2 and 3 braked: not the PID law's
    assert len(taken[5].q_ref) == N
