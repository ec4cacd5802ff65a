"""Metrics on signals with known answers; trajectories against Eq. (18)-(19)."""

import numpy as np
import pytest

from cdpr_model.mechanics.trajectory import Segment, point_to_point, quintic_profile, sample_segments
from cdpr_model.study.metrics import error_at, peak_to_peak, residual_vibration


def test_peak_to_peak_of_a_decaying_sine():
    t = np.arange(0, 5, 1e-4)
    f, delta = 3.0, 0.4
    x = 2.0 + np.exp(-delta * t) * np.sin(2 * np.pi * f * t)
    vib = residual_vibration(t, x, 0.0)
    # consecutive cycles shrink by exp(-delta / f); p2p of cycle k ~ A(k) (1 + exp(-delta / 2f))
    ratio = vib.amplitudes[1:6] / vib.amplitudes[:5]
    assert np.allclose(ratio, np.exp(-delta / f), rtol=1e-3)
    assert vib.decrement == pytest.approx(np.exp(4 * delta / f), rel=1e-3)
    assert len(vib.amplitudes) == pytest.approx(5 * f, abs=1)


def test_peak_to_peak_of_constant_and_monotonic_signals_is_empty():
    assert peak_to_peak(np.ones(100)).size == 0
    assert peak_to_peak(np.linspace(0, 1, 100)).size == 0
    vib = residual_vibration(np.arange(10.0), np.ones(10), 0.0)
    assert np.isnan(vib.first) and np.isnan(vib.decrement)


def test_error_at_interpolates_and_refuses_outside():
    t = np.array([0.0, 1.0, 2.0])
    assert error_at(t, np.array([0.0, 2.0, 4.0]), 1.5) == pytest.approx(3.0)
    with pytest.raises(ValueError):
        error_at(t, np.zeros(3), 3.0)


def test_quintic_profile_boundary_conditions_and_derivatives():
    tf = 3.0
    t = np.linspace(0, tf, 3001)
    a, ad, add = quintic_profile(t, tf)
    assert a[0] == 0.0 and a[-1] == pytest.approx(1.0)
    assert ad[0] == 0.0 and ad[-1] == 0.0 and add[0] == 0.0
    assert np.allclose(np.gradient(a, t)[1:-1], ad[1:-1], atol=1e-5)
    assert np.allclose(np.gradient(ad, t)[1:-1], add[1:-1], atol=1e-4)
    assert np.max(ad) == pytest.approx(15 / (8 * tf))       # peak velocity of Eq. (19)


def test_point_to_point_pause_and_settle():
    traj = point_to_point(np.zeros(3), np.array([0, 0, 1.0]), 3.0, 3.0, 1e-3, t_before=2.0)
    assert traj.time[0] == pytest.approx(-2.0) and traj.time[-1] == pytest.approx(6.0)
    assert np.all(traj.pose[traj.time <= 0] == 0.0)
    assert np.allclose(traj.pose[traj.time >= 3.0], [0, 0, 1.0])
    assert traj.motion_end == 3.0


def test_via_points_and_rigid_body_twist():
    traj = sample_segments(np.zeros(6), [Segment(np.array([0.1, 0, 0, 0.2, 0.1, 0.3]), 1.0, 0.5),
                                         Segment(np.array([0.0, 0, 0.1, 0.0, 0.0, 0.0]), 1.0)], 1e-3)
    assert np.allclose(traj.pose[np.isclose(traj.time, 1.2)], [0.1, 0, 0, 0.2, 0.1, 0.3])
    assert np.allclose(traj.pose[-1], [0.0, 0, 0.1, 0, 0, 0])
    assert np.allclose(
        np.gradient(traj.twist[:, 3:], traj.dt, axis=0)[5:-5], traj.acceleration[5:-5, 3:], atol=1e-2
    )  # O(dt) at the jerk steps
    with pytest.raises(ValueError, match='finite'):
        sample_segments(np.zeros(3), [Segment(np.array([np.nan, 0, 0]), 1.0)], 1e-3)
