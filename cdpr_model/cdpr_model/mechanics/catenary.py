"""The elastic catenary: a cable under its own weight (Irvine, *Cable Structures*, 1981, Sec. 2.2).

A cable of unstrained length L0, axial rigidity EA and weight w per unstrained length (N/m, linear
mass times g) hangs in the vertical plane through its two ends. The plane's axes: x horizontal from the
platform end (s = 0) to the exit end (s = L0), z up. The exit end pulls on the cable with (H, V); the
cable's tension at unstrained arc length s is T(s) = (H, V - w (L0 - s)). Each element stretches by
Hooke's law on its unstrained length (the cable law ``linear``), so that

- x(L0) = H L0 / EA + (H / w) [asinh(V / H) - asinh(V_a / H)]                          (Irvine Eq. 2.32)
- z(L0) = L0 (V + V_a) / (2 EA) + (1 / w) [sqrt(H^2 + V^2) - sqrt(H^2 + V_a^2)]      (Irvine Eq. 2.33)

with V_a = V - w L0, the vertical tension at the platform end. The differences are evaluated in forms
that do not cancel as w goes to 0, where they become the straight elastic cable's. The cable's own
dynamics are neglected: its ends move slowly against its own transverse modes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ['CableSolution', 'catenary_end', 'catenary_end_jacobian', 'plane_of', 'sag', 'shape',
           'solve_cable', 'solve_plane', 'tangent_stiffness']

NEWTON_TOL = 1e-13            # relative end-point mismatch at which the solution is taken
NEWTON_ITERATIONS = 60


def _asinhc(u: float) -> float:
    """asinh(u) / u, 1 at 0."""
    return math.asinh(u) / u if abs(u) > 1e-8 else 1.0 - u * u / 6.0


def _terms(h: float, v: float, l0: float, w: float) -> tuple[float, float, float, float, float]:
    """(x_geo, z_geo, a, b, g): the weight's parts of Eq. (2.32)-(2.33) without the stretch.

    x_geo = (H / w) (asinh a - asinh b), z_geo = (1 / w) (sqrt(H^2 + V^2) - sqrt(H^2 + V_a^2)), with
    a = V / H, b = V_a / H; g = (a B - b A) / (a - b) (A = sqrt(1 + a^2), B = sqrt(1 + b^2)).
    """
    a, delta = v / h, w * l0 / h                       # delta = a - b, exactly
    b = a - delta
    big_a, big_b = math.sqrt(1.0 + a * a), math.sqrt(1.0 + b * b)
    if w == 0.0:
        return l0 / big_a, l0 * a / big_a, a, b, 1.0 / big_a
    if a * b > 0.0:                                    # a B - b A cancels: (a^2 - b^2) / (a B + b A)
        g = (a + b) / (a * big_b + b * big_a)
    else:
        g = (a * big_b - b * big_a) / delta
    u = delta * g                                      # asinh a - asinh b = asinh(u)
    x_geo = l0 * g * _asinhc(u)
    z_geo = l0 * (a + b) / (big_a + big_b)
    return x_geo, z_geo, a, b, g


def catenary_end(h: float, v: float, l0: float, ea: float, w: float) -> tuple[float, float]:
    """The exit end (x, z) relative to the platform end, m: Irvine's Eq. (2.32)-(2.33).

    Args:
        h: horizontal tension, N (> 0).
        v: vertical tension at the exit end, N (up).
        l0: unstrained length, m.
        ea: axial rigidity, N.
        w: weight per unstrained length, N/m (>= 0).
    """
    x_geo, z_geo, a, b, _ = _terms(h, v, l0, w)
    return h * l0 / ea + x_geo, l0 * h * (a + b) / (2.0 * ea) + z_geo


def catenary_end_jacobian(h: float, v: float, l0: float, ea: float, w: float) -> np.ndarray:
    """d(x, z) / d(H, V) of :func:`catenary_end`, m/N (2 x 2, symmetric)."""
    x_geo, _, a, b, g = _terms(h, v, l0, w)
    big_a, big_b = math.sqrt(1.0 + a * a), math.sqrt(1.0 + b * b)
    # (1 / w)(1 / A - 1 / B) = -(l0 / H)(a + b) / (A B (A + B)): d x_geo / dV = d z_geo / dH
    cross = -(l0 / h) * (a + b) / (big_a * big_b * (big_a + big_b))
    # (1 / w)(a / A - b / B) = (l0 / H) g / (A B): d z_geo / dV, and x_geo / H minus it is d x_geo / dH
    slope = (l0 / h) * g / (big_a * big_b)
    return np.array([[l0 / ea + x_geo / h - slope, cross], [cross, l0 / ea + slope]])


@dataclass(frozen=True)
class CableSolution:
    """One cable's equilibrium in its vertical plane."""

    h: float                    # N, horizontal tension
    v: float                    # N, vertical tension at the exit end (up)
    v_platform: float           # N, vertical tension at the platform end, V - w L0
    span: float                 # m, horizontal distance platform end -> exit end
    rise: float                 # m, height of the exit end over the platform end

    @property
    def tension_exit(self) -> float:
        """N, the tension at the exit end."""
        return math.hypot(self.h, self.v)


def solve_plane(span: float, rise: float, l0: float, ea: float, w: float) -> CableSolution:
    """(H, V) that put the exit end at (span, rise) from the platform end (Newton on Eq. 2.32-2.33).

    Raises:
        ValueError: a vertical cable (span under 1e-9 m: no plane), or no taut solution (H > 0).
    """
    if span < 1e-9:
        raise ValueError(f'a vertical cable (horizontal span {span} m) has no catenary plane')
    if not (l0 > 0.0 and ea > 0.0 and w >= 0.0):
        raise ValueError(f'a catenary needs l0 > 0, EA > 0, w >= 0; got {l0}, {ea}, {w}')
    chord = math.hypot(span, rise)
    # start: the straight cable's tension at the chord (at least the weight's), then the weight shared
    t0 = max(ea * (chord - l0) / l0, w * l0, 1e-6 * ea)
    h, v = t0 * span / chord, t0 * rise / chord + 0.5 * w * l0
    for _ in range(NEWTON_ITERATIONS):
        x, z = catenary_end(h, v, l0, ea, w)
        err = np.array([x - span, z - rise])
        if abs(err[0]) + abs(err[1]) <= NEWTON_TOL * chord:
            return CableSolution(h, v, v - w * l0, span, rise)
        step = np.linalg.solve(catenary_end_jacobian(h, v, l0, ea, w), err)
        scale = 1.0
        while h - scale * step[0] <= 0.0:             # H stays positive: halve the step
            scale *= 0.5
        h, v = h - scale * step[0], v - scale * step[1]
    raise ValueError(f'no elastic catenary of l0 {l0} m spans ({span}, {rise}) m: Newton did not converge')


def plane_of(platform: np.ndarray, exit_point: np.ndarray) -> tuple[np.ndarray, float, float]:
    """(e_h, span, rise): the horizontal unit vector platform -> exit, and the exit end in that plane, m.

    The base frame's z is up (gravity along -z).
    """
    d = np.asarray(exit_point, float) - np.asarray(platform, float)
    span = math.hypot(d[0], d[1])
    e_h = np.array([d[0], d[1], 0.0]) / span if span > 0.0 else np.array([1.0, 0.0, 0.0])
    return e_h, span, float(d[2])


def solve_cable(platform: np.ndarray, exit_point: np.ndarray, l0: float, ea: float, w: float
                ) -> tuple[CableSolution, np.ndarray, np.ndarray]:
    """The cable between ``platform`` and ``exit_point`` (base frame, m): (solution, f_platform, f_exit).

    f_platform, f_exit (N, base frame) are the forces the cable applies on the platform and on the exit
    point: along the cable's end tangents, (H, V_a) and -(H, V) in the plane.
    """
    e_h, span, rise = plane_of(platform, exit_point)
    sol = solve_plane(span, rise, l0, ea, w)
    ez = np.array([0.0, 0.0, 1.0])
    return sol, sol.h * e_h + sol.v_platform * ez, -(sol.h * e_h + sol.v * ez)


def tangent_stiffness(platform: np.ndarray, exit_point: np.ndarray, l0: float, ea: float, w: float
                      ) -> np.ndarray:
    """The cable's tangent stiffness seen by the platform, d f_platform / d platform (N/m, 3 x 3).

    In the plane, (H, V) follow the exit end's position relative to the platform by the inverse of
    :func:`catenary_end_jacobian`; out of the plane, the plane turns with the horizontal direction
    (f_h = H e_h, d e_h = (I - e_h e_h') d(horizontal) / span).
    """
    e_h, span, rise = plane_of(platform, exit_point)
    sol = solve_plane(span, rise, l0, ea, w)
    flex = np.linalg.inv(catenary_end_jacobian(sol.h, sol.v, l0, ea, w))    # d(H, V) / d(span, rise)
    ez = np.array([0.0, 0.0, 1.0])
    # d(span, rise) / d platform = -(e_h, ez); f_platform = H e_h + (V - w l0) ez
    d_hv = -flex @ np.stack([e_h, ez])                                       # (2, 3)
    horizontal = np.diag([1.0, 1.0, 0.0])
    turn = -(sol.h / span) * (horizontal - np.outer(e_h, e_h))
    k: np.ndarray = np.outer(e_h, d_hv[0]) + np.outer(ez, d_hv[1]) + turn
    return k


def shape(sol: CableSolution, l0: float, ea: float, w: float, samples: int = 21) -> np.ndarray:
    """(samples, 2) points (x, z) of the cable from the platform end to the exit end, m."""
    out = []
    for s in np.linspace(0.0, l0, samples):
        # the cable from 0 to s is itself a catenary of length s whose far end pulls with T(s)
        tz = sol.v - w * (l0 - s)
        out.append(catenary_end(sol.h, tz, s, ea, w) if s > 0.0 else (0.0, 0.0))
    return np.array(out)


def sag(sol: CableSolution, l0: float, ea: float, w: float, samples: int = 201) -> float:
    """m, the cable's largest distance from its chord (sampled, then refined by a parabola)."""
    pts = shape(sol, l0, ea, w, samples)
    chord = np.array([sol.span, sol.rise]) / math.hypot(sol.span, sol.rise)
    dist = np.abs(pts[:, 0] * chord[1] - pts[:, 1] * chord[0])
    j = int(np.argmax(dist))
    if 0 < j < samples - 1:
        d0, d1, d2 = dist[j - 1], dist[j], dist[j + 1]
        den = d0 - 2.0 * d1 + d2
        if den < 0.0:
            return float(d1 - 0.125 * (d2 - d0) ** 2 / den)
    return float(dist[j])
