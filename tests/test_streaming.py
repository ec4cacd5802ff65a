"""The feed-forward's stream follows the controller's requests: lost ones, stalls and restarts heal."""

import numpy as np
import pytest
from test_supervision import DT, controller, ref, run, state

from cdpr_model.control.streaming import (
    LOOKAHEAD,
    REQUEST_EVERY,
    REQUEST_PERIOD,
    ReferenceRequest,
    ReferenceStream,
    RequestPacer,
)
from cdpr_model.control.supervision import Event, Mode
from cdpr_model.study.outage import Faults


def test_the_feed_forward_sends_what_the_controller_lacks_up_to_the_lookahead_and_nothing_twice():
    s = ReferenceStream(200, resend_after=0.2)
    assert s.on_request(ReferenceRequest(0, 0), 0.0) == range(0, 200)              # a fresh controller
    # asked again before the first batch arrived: it is on its way, only the new end is sent
    assert s.on_request(ReferenceRequest(0, 0), 0.05) == range(200, 200)
    assert s.on_request(ReferenceRequest(40, 200), 0.06) == range(200, 240)         # holds 40..199
    assert len(s.on_request(ReferenceRequest(40, 240), 0.07)) == 0                  # holds enough
    # 150..199 went missing: asked for still 0.2 s after they were sent, they are sent again
    assert s.on_request(ReferenceRequest(60, 150), 0.1) == range(240, 260)
    assert s.on_request(ReferenceRequest(80, 150), 0.25) == range(150, 280)
    assert s.on_request(ReferenceRequest(5000, 0), 0.3) == range(5000, 5200)        # restarted mid-motion
    s.restart()                                                  # a new trajectory: all it holds is old
    assert s.on_request(ReferenceRequest(5020, 5200), 0.31) == range(5020, 5220)


def test_the_controller_asks_every_few_ticks_of_progress_and_again_while_nothing_moves():
    pacer = RequestPacer()
    assert pacer.due(0, 0.0)                                   # the first call asks
    assert not pacer.due(REQUEST_EVERY - 1, 0.01)
    assert pacer.due(REQUEST_EVERY, 0.02)
    assert not pacer.due(REQUEST_EVERY, 0.02 + REQUEST_PERIOD / 2)
    assert pacer.due(REQUEST_EVERY, 0.02 + REQUEST_PERIOD)       # no progress: asked again
    assert pacer.due(0, 0.02 + REQUEST_PERIOD + 0.001)           # a plant that started over


@pytest.mark.parametrize('mode', list(Mode))
def test_a_request_names_the_present_tick_and_the_first_reference_not_held(mode):
    c = controller(mode)
    assert c.reference_request(0.0) is None                    # no state yet: no present tick
    c.on_states([state(0)], 0.0)
    assert c.reference_request(0.0) == ReferenceRequest(0, 0)
    answers = [c.on_reference(k, ref(), 0.0).commands for k in range(5)]
    assert [len(a) for a in answers] == [1, 0, 0, 0, 0] and answers[0][0].tick == 0   # ref 0 answers state 0
    assert c.reference_request(0.01) is None                   # not due yet
    req = c.reference_request(0.0 + REQUEST_PERIOD)
    assert req == ReferenceRequest(1, 5)
    c.on_reference(7, ref(), 0.2)                              # 5 and 6 missing: the first gap counts
    assert c.reference_request(0.2 + REQUEST_PERIOD) == ReferenceRequest(1, 5)


def test_lockstep_is_the_same_run_through_lost_references_lost_requests_and_a_stalled_feed_forward():
    clean = run(Mode.LOCKSTEP)
    faults = Faults(
        lost_references=frozenset({0, 1, 199, 200, 3000, 3001, 3002, 7999}),
        lost_requests=frozenset({0, 1, 2, 50, 51}),
        feedforward_stall=(2.0, 1.0),
    )
    log = run(Mode.LOCKSTEP, faults)
    assert np.array_equal(log.states, clean.states)            # only later
    assert log.time[-1] > clean.time[-1] + 0.5
    assert not log.braked.any() and not log.events(Event.COMMAND_TIMEOUT)


def test_free_run_a_feed_forward_stall_shorter_than_the_lookahead_goes_unnoticed():
    stall = 0.8 * (LOOKAHEAD - REQUEST_EVERY) * DT
    clean = run(Mode.FREE_RUN)
    log = run(Mode.FREE_RUN, Faults(feedforward_stall=(2.0, stall), lost_requests=frozenset({3, 4})))
    assert [r for _, r in log.reports] == []
    assert np.array_equal(log.states, clean.states)


def test_free_run_a_longer_feed_forward_stall_is_reference_stale_then_the_law_resumes():
    log = run(Mode.FREE_RUN, Faults(feedforward_stall=(2.0, 1.0)))
    stale = log.events(Event.REFERENCE_STALE)
    assert len(stale) == 1 and 2.0 + LOOKAHEAD * DT < stale[0].tick * DT < 3.0
    resumed = log.events(Event.RESUMED) + log.events(Event.REJOINING)
    assert resumed and resumed[0].tick * DT >= 3.0
    assert log.slack_ticks.size == 0


def test_references_of_skipped_free_run_ticks_are_dropped_with_the_answered_ones():
    c = controller(Mode.FREE_RUN)
    for k in range(1000):
        c.on_reference(k, ref(), 0.0)
    for k in range(0, 1000, 7):                                # most states never arrive
        c.on_states([state(k)], 0.0)
        assert min(c.refs) == k + 1                            # nothing older is kept
    assert len(c.refs) == 1000 - 995
