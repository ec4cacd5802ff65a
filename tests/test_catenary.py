"""The elastic catenary (cdpr_model.mechanics.catenary) against independent integrations and limits."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import fsolve

from cdpr_model.mechanics.catenary import sag, shape, solve_cable, solve_plane, tangent_stiffness

STEEL = 1.2e6          # N, EA of a steel rope of about 10 mm
W = 0.3 * 9.81         # N/m, 0.3 kg/m


def _integrated_end(h, va, l0, ea, w, law='linear'):
    """The exit end of a cable by integrating its equilibrium element by element (not Irvine's form)."""
    def rhs(s, y):
        tz = va + w * s
        t = math.hypot(h, tz)
        # Hooke's law on the unstrained element, or Eq. (13) on it: T = EA (ds - ds0) / ds
        stretch = 1.0 + t / ea if law == 'linear' else ea / (ea - t)
        return [stretch * h / t, stretch * tz / t]
    sol = solve_ivp(rhs, (0.0, l0), [0.0, 0.0], method='DOP853', rtol=1e-13, atol=1e-14)
    return sol.y[:, -1]


@pytest.mark.parametrize('law', ['linear', 'eq13'])
@pytest.mark.parametrize(('span', 'rise', 'extra'), [(12.0, 6.0, -0.02), (15.0, -3.0, 0.05), (8.0, 0.5, 0.2),
                                                   (10.0, 1.0, -0.1)])   # the last stretched by 11 %
def test_the_end_forces_agree_with_an_integration_of_the_cable_element_by_element(span, rise, extra, law):
    l0 = math.hypot(span, rise) * (1.0 + extra)      # taut (shorter than the chord) to sagging (longer)
    sol = solve_plane(span, rise, l0, STEEL, W, law)
    end = _integrated_end(sol.h, sol.v_platform, l0, STEEL, W, law)
    assert end == pytest.approx([span, rise], rel=1e-10, abs=1e-10)
    # and shooting the integration for the forces, from a start 20 % off, finds the same ones
    shot = fsolve(lambda hv: _integrated_end(hv[0], hv[1] - W * l0, l0, STEEL, W, law) - [span, rise],
                  [1.2 * sol.h, 0.8 * sol.v], xtol=1e-13)
    assert shot == pytest.approx([sol.h, sol.v], rel=1e-9)


@pytest.mark.parametrize('w', [1e-9, 1e-12, 0.0])
def test_a_weightless_cable_is_the_straight_spring(w):
    platform, exit_point = np.array([0.3, -0.2, 0.6]), np.array([1.5, 0.4, 2.35])
    chord = float(np.linalg.norm(exit_point - platform))
    l0 = chord / (1.0 + 3.0 / 1700.0)                # 3 N in CREATOR's cable
    _, f_platform, f_exit = solve_cable(platform, exit_point, l0, 1700.0, w)
    u = (exit_point - platform) / chord
    tension = 1700.0 * (chord - l0) / l0
    assert f_platform == pytest.approx(tension * u, rel=1e-9, abs=1e-9 * tension)
    assert f_exit == pytest.approx(-tension * u, rel=1e-9, abs=1e-9 * tension)
    k = tangent_stiffness(platform, exit_point, l0, 1700.0, w)
    straight = -(1700.0 / l0 * np.outer(u, u) + tension / chord * (np.eye(3) - np.outer(u, u)))
    assert k == pytest.approx(straight, rel=1e-9, abs=1e-9 * 1700.0 / l0)


def test_the_tangent_stiffness_is_the_derivative_of_the_platform_force():
    platform, exit_point = np.array([2.0, 1.0, 3.0]), np.array([-6.0, 7.0, 14.0])
    l0 = float(np.linalg.norm(exit_point - platform)) * 1.001
    k = tangent_stiffness(platform, exit_point, l0, STEEL, W)
    step = 1e-6
    fd = np.stack([(solve_cable(platform + step * e, exit_point, l0, STEEL, W)[1]
                    - solve_cable(platform - step * e, exit_point, l0, STEEL, W)[1]) / (2 * step)
                   for e in np.eye(3)], axis=1)
    assert k == pytest.approx(fd, rel=1e-5, abs=1e-6 * np.abs(k).max())


def test_a_level_span_sags_as_the_inextensible_catenary():
    span, h = 15.0, 400.0                              # m, N
    length = 2.0 * h / W * math.sinh(W * span / (2.0 * h))
    expected = h / W * (math.cosh(W * span / (2.0 * h)) - 1.0)
    sol = solve_plane(span, 0.0, length, 1e15, W)      # a rope that does not stretch
    assert sol.h == pytest.approx(h, rel=1e-9)
    assert sol.v == pytest.approx(W * length / 2.0, rel=1e-9)          # each end carries half the weight
    assert sag(sol, length, 1e15, W, samples=201) == pytest.approx(expected, rel=1e-6)
    pts = shape(sol, length, 1e15, W, samples=5)
    assert pts[0] == pytest.approx([0.0, 0.0]) and pts[-1] == pytest.approx([span, 0.0], abs=1e-9)
    assert pts[2] == pytest.approx([span / 2.0, -expected], rel=1e-9)


def test_a_vertical_cable_or_bad_numbers_are_refused():
    with pytest.raises(ValueError, match='vertical cable'):
        solve_plane(0.0, 3.0, 3.0, STEEL, W)
    with pytest.raises(ValueError, match='l0 > 0'):
        solve_plane(3.0, 3.0, -1.0, STEEL, W)
