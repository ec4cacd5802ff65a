"""What programs read from a status: its figures, the same as its text says, read back exactly."""

import math

from cdpr_bringup_scripts.progress import RecordingProgress, bag_complete
from cdpr_model.control.latency import LatencyHistogram, StateLatency
from cdpr_model.control.run_summary import RunEvent, RunSummary


def test_the_run_summary_reads_back_from_its_figures_and_says_the_same_in_words():
    latencies = LatencyHistogram()
    for us in (80, 90, 100, 110, 5000):
        latencies.add(us * 1e-6)
    summary = RunSummary.of(8000, 2.5, 0.001, 7, latencies)
    report = summary.report()
    assert report.event is RunEvent.RUN_COMPLETE and report.tick == 8000
    assert RunSummary.from_figures(report.figures()) == summary
    assert report.figures()['real_time_factor'] == 8000 * 0.001 / 2.5
    assert report.message.startswith('8000 ticks in 2.500 s wall (real-time factor 3.20), 7 late commands')
    assert f'p50 {summary.latency_p50_s * 1e6:.0f} us' in report.message


def test_a_run_without_latencies_says_nan_in_both():
    report = RunSummary.of(10, 1.0, 0.001, 0, LatencyHistogram()).report()
    assert math.isnan(report.figures()['latency_p50_s']) and 'p50 nan us' in report.message


def test_the_recording_progress_reads_back_from_its_figures():
    progress = RecordingProgress({'/r/plant_state_chunk': 81, '/r/status': 9}, {'/r/plant_state_chunk': 7999})
    back = RecordingProgress.from_figures(progress.values())
    assert back == progress and back.recorded_through('/r/', 'plant_state') == 7999
    assert back.recorded_through('/r', 'torque_command') == -1
    assert progress.text() == '90 messages on 2 topics'
    assert not bag_complete([back, back], '/r', 8000)              # no trajectory in it yet


def test_the_state_latency_keeps_at_most_its_window_of_unanswered_states():
    latency = StateLatency(kept=100)
    for k in range(10_000):
        latency.sent(k, k * 1e-3)
        if k % 2 == 0:
            latency.answered(k, k * 1e-3 + 2e-4)                    # every other command comes
    assert len(latency) == 50 and latency.histogram.count == 5000
    latency.answered(9_999, 10.0, count=False)                      # before time starts: not counted
    assert len(latency) == 49 and latency.histogram.count == 5000
    assert abs(latency.histogram.quantile(0.5) - 2e-4) < 0.07 * 2e-4
