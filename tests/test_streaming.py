"""The feed-forward's stream follows the controller's requests: lost ones, stalls and restarts heal."""

import numpy as np
import pytest
from test_supervision import DT, INPUTS, N, controller, events, ref, run, state

from cdpr_model.control.events import Event, Mode
from cdpr_model.control.streaming import (
    LOOKAHEAD,
    MAX_SAMPLES,
    REQUEST_EVERY,
    REQUEST_PERIOD,
    ReferenceRequest,
    ReferenceStream,
    RequestPacer,
    sample_chunks,
)
from cdpr_model.control.validation import REFERENCE_ARRAYS
from cdpr_model.simulation.closed_loop import reference_arrays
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


# ------------------------------------------------------------------- references in messages of samples

def _motion_arrays():
    other = np.full_like(INPUTS.q_ref, 4.0)
    values = reference_arrays(INPUTS, other, other, other)
    assert tuple(values) == REFERENCE_ARRAYS                  # every field of a FeedforwardReference
    return values


def test_ticks_travel_in_runs_of_at_most_max_samples_and_past_the_end_the_last_sample_is_held():
    values = _motion_arrays()
    last = len(INPUTS.q_ref) - 1
    chunks = list(sample_chunks(values, range(last - 150, last + 100)))
    assert [(first, len(a['q_ref']) // N) for first, a in chunks] == [
        (last - 150, MAX_SAMPLES), (last - 50, MAX_SAMPLES), (last + 50, 50)]
    flat = np.concatenate([a['q_ref'] for _, a in chunks]).reshape(-1, N)
    assert np.array_equal(flat[:151], INPUTS.q_ref[last - 150:])      # sample j of winch i at j n + i
    assert np.array_equal(flat[151:], np.repeat(INPUTS.q_ref[-1:], 99, axis=0))
    assert list(sample_chunks(values, range(5, 5))) == []
    with pytest.raises(ValueError, match='at least 1'):
        next(sample_chunks(values, range(0, 10), size=0))


@pytest.mark.parametrize('mode', list(Mode))
def test_a_message_of_k_samples_commands_exactly_what_k_messages_of_one_do(mode):
    values = _motion_arrays()
    one, many = controller(mode), controller(mode)
    for k in range(250):
        one.on_reference(k, {f: v[k].tolist() for f, v in values.items()}, 0.0)
    for first, arrays in sample_chunks(values, range(0, 250)):
        many.on_reference(first, arrays, 0.0)
    answers = []
    for c in (one, many):
        states = [state(k, q=INPUTS.q_ref[k, 0]) for k in range(200)]
        answers.append([cmd for st in states for cmd in c.on_states([st], 0.0).commands])
    assert len(answers[0]) == 200
    assert all(a.tick == b.tick and np.array_equal(a.torque, b.torque) for a, b in zip(*answers, strict=True))


def test_a_message_whose_arrays_hold_no_whole_samples_or_a_bad_value_is_rejected_whole():
    c = controller(Mode.LOCKSTEP)
    good = {f: ref()[f] * 4 for f in REFERENCE_ARRAYS}                 # 4 samples
    for bad, named in [
        ({**good, 'qd_ref': good['qd_ref'][:-N]}, 'every array must hold the same k'),   # 3 samples in one
        ({f: v[:-1] for f, v in good.items()}, 'every array must hold the same k'),    # not whole samples
        ({f: [] for f in good}, 'every array must hold the same k'),                   # none
        ({**good, 'zeta_f': good['zeta_f'][:2 * N] + [np.nan] + good['zeta_f'][2 * N + 1:]},
         'zeta_f must be 4 x 3 finite numbers'),
    ]:
        out = c.on_reference(10, bad, 0.0)
        assert events(out.reports) == [Event.INPUT_REJECTED] and named in out.reports[0].message, out.reports
        assert c.refs == {}                                            # nothing of it is kept
    assert 'for tick 12' in c.on_reference(10, bad, 0.0).reports[0].message   # the sample with the NaN
    assert c.on_reference(10, good, 0.0).reports == [] and sorted(c.refs) == [10, 11, 12, 13]
