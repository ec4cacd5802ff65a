"""The elastic catenary: a cable under its own weight (Irvine, *Cable Structures*, 1981, Sec. 2.2).

A cable of unstrained length L0, axial rigidity EA and weight w per unstrained length (N/m, linear
mass times g) hangs in the vertical plane through its two ends. The plane's axes: x horizontal from the
platform end (s = 0) to the exit end (s = L0), z up. The exit end pulls on the cable with (H, V); the
cable's tension at unstrained arc length s is T(s) = (H, V - w (L0 - s)), and the exit end lies at
x = int H / T (1 + e(T)) ds, z = int T_z / T (1 + e(T)) ds over s in [0, L0], e(T) the element strain.

- law ``linear`` (Hooke on each unstrained element, Irvine's model): e = T / EA, which integrates to
  x(L0) = H L0 / EA + (H / w) [asinh(V / H) - asinh(V_a / H)]                      (Irvine Eq. 2.32)
  z(L0) = L0 (V + V_a) / (2 EA) + (1 / w) [sqrt(H^2 + V^2) - sqrt(H^2 + V_a^2)]  (Irvine Eq. 2.33)
  with V_a = V - w L0, the vertical tension at the platform end;
- law ``eq13`` (Eq. 13 on each element: T = EA (ds - ds0) / ds): 1 + e = EA / (EA - T), so that the
  stretch terms above become int H / (EA - T(s)) ds and int T_z(s) / (EA - T(s)) ds, integrated by
  16-point Gauss-Legendre (the integrand is smooth and nearly constant: T << EA).

The weight's terms are evaluated in forms that do not cancel as w goes to 0, where both laws become
the straight elastic cable's. The cable's own dynamics are neglected: its ends move slowly against its
own transverse modes. The scalar kernels are compiled (numba): the plant solves every catenary cable at
every evaluation of its right-hand side.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from cdpr_model.mechanics.choices import parse_choice
from cdpr_model.mechanics.elastic import CableLaw

__all__ = ['CableSolution', 'catenary_end', 'catenary_end_jacobian', 'catenary_states', 'law_code',
           'plane_of', 'sag', 'shape', 'solve_cable', 'solve_plane', 'tangent_stiffness']

NEWTON_TOL = 1e-13            # relative end-point mismatch after which one more Newton step is taken
NEWTON_ITERATIONS = 60
EQ13, LINEAR = 0, 1           # the laws as the kernels take them (the plant's codes)
_NODES, _WEIGHTS = np.polynomial.legendre.leggauss(16)
GL_S = np.ascontiguousarray(0.5 * (_NODES + 1.0))      # Gauss-Legendre nodes on [0, 1]
GL_W = np.ascontiguousarray(0.5 * _WEIGHTS)


def law_code(law: str | CableLaw) -> int:
    """The kernels' code of a cable law name (``eq13`` 0, ``linear`` 1)."""
    return LINEAR if parse_choice(CableLaw, str(law), 'cable law') is CableLaw.LINEAR else EQ13


@numba.njit(cache=True)
def _asinhc(u):  # type: ignore[no-untyped-def]  # numba types it
    """asinh(u) / u, 1 at 0."""
    return math.asinh(u) / u if abs(u) > 1e-8 else 1.0 - u * u / 6.0


@numba.njit(cache=True)
def _terms(h, v, l0, w):  # type: ignore[no-untyped-def]  # numba types it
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


@numba.njit(cache=True)
def _end(h, v, l0, ea, w, law):  # type: ignore[no-untyped-def]  # numba types it
    """(x, z, dx/dH, dx/dV, dz/dV) of the exit end relative to the platform end (dz/dH = dx/dV).

    NaN where an element's tension reaches EA under ``eq13`` (no element stretches that far).
    """
    x_geo, z_geo, a, b, g = _terms(h, v, l0, w)
    big_a, big_b = math.sqrt(1.0 + a * a), math.sqrt(1.0 + b * b)
    # (1 / w)(1 / A - 1 / B) = -(l0 / H)(a + b) / (A B (A + B)): d x_geo / dV = d z_geo / dH
    cross = -(l0 / h) * (a + b) / (big_a * big_b * (big_a + big_b))
    # (1 / w)(a / A - b / B) = (l0 / H) g / (A B): d z_geo / dV, and x_geo / H minus it is d x_geo / dH
    slope = (l0 / h) * g / (big_a * big_b)
    if law == LINEAR:
        c = l0 / ea
        return h * c + x_geo, 0.5 * c * h * (a + b) + z_geo, c + x_geo / h - slope, cross, c + slope
    ex, ez, exh, exv, ezv = 0.0, 0.0, 0.0, 0.0, 0.0
    for k in range(GL_S.size):
        tz = v - w * l0 * (1.0 - GL_S[k])
        t = math.sqrt(h * h + tz * tz)
        if t >= ea:
            return math.nan, math.nan, math.nan, math.nan, math.nan
        r = l0 * GL_W[k] / (ea - t)
        q = r / ((ea - t) * t)                         # d r / dT / T
        ex += h * r
        ez += tz * r
        exh += r + h * h * q
        exv += h * tz * q
        ezv += r + tz * tz * q
    return x_geo + ex, z_geo + ez, x_geo / h - slope + exh, cross + exv, slope + ezv


@numba.njit(cache=True)
def _solve(span, rise, l0, ea, w, law):  # type: ignore[no-untyped-def]  # numba types it
    """(H, V, status) that put the exit end at (span, rise): Newton on :func:`_end`.

    status 0: solved; 1: slack (a weightless cable no longer than its chord: H = V = 0); 2: no
    convergence. The start is the straight cable's tension at the chord (at least the weight's).
    """
    chord = math.sqrt(span * span + rise * rise)
    if w == 0.0 and l0 >= chord:
        return 0.0, 0.0, 1
    over = chord if law == EQ13 else l0
    t0 = max(ea * (chord - l0) / over, w * l0, 1e-6 * ea)
    return _newton(span, rise, l0, ea, w, law, t0 * span / chord, t0 * rise / chord + 0.5 * w * l0)


@numba.njit(cache=True)
def _newton(span, rise, l0, ea, w, law, h, v):  # type: ignore[no-untyped-def]  # numba types it
    """:func:`_solve`'s Newton iteration from (h, v), N (h > 0).

    A step is halved while it would make H non-positive or leave the law (an ``eq13`` element at EA).
    """
    chord = math.sqrt(span * span + rise * rise)
    x, z, jxh, jxv, jzv = _end(h, v, l0, ea, w, law)
    if not (math.isfinite(x) and math.isfinite(z)):
        return h, v, 2
    done = False
    for _ in range(NEWTON_ITERATIONS):
        ex, ez = x - span, z - rise
        if done:
            return h, v, 0
        done = abs(ex) + abs(ez) <= NEWTON_TOL * chord     # then one more step: full precision
        det = jxh * jzv - jxv * jxv
        dh, dv = (jzv * ex - jxv * ez) / det, (jxh * ez - jxv * ex) / det
        scale = 1.0
        while True:
            hn, vn = h - scale * dh, v - scale * dv
            if hn > 0.0:
                xn, zn, a, b, c = _end(hn, vn, l0, ea, w, law)
                if math.isfinite(xn) and math.isfinite(zn):
                    break
            scale *= 0.5
            if scale < 1e-12:
                return h, v, 2
        h, v, x, z, jxh, jxv, jzv = hn, vn, xn, zn, a, b, c
    return h, v, 2


@numba.njit(cache=True)
def _in_plane(platform, exit_point):  # type: ignore[no-untyped-def]  # numba types it
    """(e_x, e_y, span, rise): the horizontal unit vector platform -> exit, the exit end in the plane (m)."""
    dx, dy = exit_point[0] - platform[0], exit_point[1] - platform[1]
    span = math.sqrt(dx * dx + dy * dy)
    return dx / span, dy / span, span, exit_point[2] - platform[2]


@numba.njit(cache=True)
def catenary_states(platform, exits, l0, ea, w, law, start):  # type: ignore[no-untyped-def]  # numba types it
    """Catenary cables of given unstrained lengths, samples at once, with their tension curves' slopes.

    Paying out dl0 at the exit end with the exit end's force held adds an element at the platform end:
    d(x, z)/dl0 = (H, V_a) / T_a (1 + e(T_a)), e the element strain (T / EA, or T / (EA - T) for
    ``eq13``); the end's Jacobian turns that into d(H, V)/dl0, and V_a = V - w l0.

    Args:
        platform: (K, n, 3) platform ends, m (base frame, z up).
        exits: (n, 3) exit points, m.
        l0: (K, n) unstrained lengths, m.
        ea: (n,) axial rigidity, N.
        w: (n,) weight per unstrained length, N/m; a cable with 0 is skipped (its rows are zeros).
        law: the kernels' law code.
        start: (K, n, 2) the exit end's (H, V) to start Newton from (H <= 0: a cold start), N; each
            solution is written back, the start of the next call at nearby lengths.

    Returns:
        (f (K, n, 3) forces on the platform N, platform-end tensions (K, n) N, exit-end tensions (K, n) N,
        df/dT_a (K, n, 3) the force's change per newton of platform-end tension, dT_a/dl0 (K, n) N/m,
        status (K, n): :func:`_solve`'s).
    """
    k_count, n = l0.shape
    forces = np.zeros((k_count, n, 3))
    slopes = np.zeros((k_count, n, 3))
    t_a = np.zeros((k_count, n))
    t_b = np.zeros((k_count, n))
    dtdl = np.zeros((k_count, n))
    status = np.zeros((k_count, n), dtype=np.int64)
    for k in range(k_count):
        for i in range(n):
            if w[i] <= 0.0:
                continue
            ex, ey, span, rise = _in_plane(platform[k, i], exits[i])
            h, v, st = 0.0, 0.0, 2
            if start[k, i, 0] > 0.0:
                h, v, st = _newton(span, rise, l0[k, i], ea[i], w[i], law, start[k, i, 0], start[k, i, 1])
            if st != 0:
                h, v, st = _solve(span, rise, l0[k, i], ea[i], w[i], law)
            status[k, i] = st
            if st != 0:
                continue
            start[k, i, 0], start[k, i, 1] = h, v
            va = v - w[i] * l0[k, i]
            ta = math.sqrt(h * h + va * va)
            stretch = 1.0 + (ta / ea[i] if law == LINEAR else ta / (ea[i] - ta))
            gx, gz = h / ta * stretch, va / ta * stretch               # d(x, z)/dl0 at fixed (H, V)
            _, _, jxh, jxv, jzv = _end(h, v, l0[k, i], ea[i], w[i], law)
            det = jxh * jzv - jxv * jxv
            dh, dv = -(jzv * gx - jxv * gz) / det, -(jxh * gz - jxv * gx) / det
            dva = dv - w[i]
            dt = (h * dh + va * dva) / ta
            forces[k, i, 0], forces[k, i, 1], forces[k, i, 2] = h * ex, h * ey, va
            slopes[k, i, 0], slopes[k, i, 1], slopes[k, i, 2] = dh * ex / dt, dh * ey / dt, dva / dt
            t_a[k, i], t_b[k, i], dtdl[k, i] = ta, math.sqrt(h * h + v * v), dt
    return forces, t_a, t_b, slopes, dtdl, status


def catenary_end(h: float, v: float, l0: float, ea: float, w: float, law: str = 'linear'
                 ) -> tuple[float, float]:
    """The exit end (x, z) relative to the platform end, m: Irvine's Eq. (2.32)-(2.33) for ``linear``.

    Args:
        h: horizontal tension, N (> 0).
        v: vertical tension at the exit end, N (up).
        l0: unstrained length, m.
        ea: axial rigidity, N.
        w: weight per unstrained length, N/m (>= 0).
        law: the element law, ``linear`` or ``eq13``.
    """
    x, z, _, _, _ = _end(h, v, l0, ea, w, law_code(law))
    return x, z


def catenary_end_jacobian(h: float, v: float, l0: float, ea: float, w: float, law: str = 'linear'
                          ) -> np.ndarray:
    """d(x, z) / d(H, V) of :func:`catenary_end`, m/N (2 x 2, symmetric)."""
    _, _, jxh, jxv, jzv = _end(h, v, l0, ea, w, law_code(law))
    return np.array([[jxh, jxv], [jxv, jzv]])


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


def solve_plane(span: float, rise: float, l0: float, ea: float, w: float, law: str = 'linear'
                ) -> CableSolution:
    """(H, V) that put the exit end at (span, rise) from the platform end (Newton on Eq. 2.32-2.33).

    Raises:
        ValueError: a vertical cable (span under 1e-9 m: no plane), or no taut solution (H > 0).
    """
    if span < 1e-9:
        raise ValueError(f'a vertical cable (horizontal span {span} m) has no catenary plane')
    if not (l0 > 0.0 and ea > 0.0 and w >= 0.0):
        raise ValueError(f'a catenary needs l0 > 0, EA > 0, w >= 0; got {l0}, {ea}, {w}')
    h, v, status = _solve(float(span), float(rise), float(l0), float(ea), float(w), law_code(law))
    if status != 0:
        raise ValueError(f'no taut elastic catenary of l0 {l0} m spans ({span}, {rise}) m'
                         + (' (slack)' if status == 1 else ': Newton did not converge'))
    return CableSolution(h, v, v - w * l0, span, rise)


def plane_of(platform: np.ndarray, exit_point: np.ndarray) -> tuple[np.ndarray, float, float]:
    """(e_h, span, rise): the horizontal unit vector platform -> exit, and the exit end in that plane, m.

    The base frame's z is up (gravity along -z).
    """
    d = np.asarray(exit_point, float) - np.asarray(platform, float)
    span = math.hypot(d[0], d[1])
    e_h = np.array([d[0], d[1], 0.0]) / span if span > 0.0 else np.array([1.0, 0.0, 0.0])
    return e_h, span, float(d[2])


def solve_cable(platform: np.ndarray, exit_point: np.ndarray, l0: float, ea: float, w: float,
                law: str = 'linear') -> tuple[CableSolution, np.ndarray, np.ndarray]:
    """The cable between ``platform`` and ``exit_point`` (base frame, m): (solution, f_platform, f_exit).

    f_platform, f_exit (N, base frame) are the forces the cable applies on the platform and on the exit
    point: along the cable's end tangents, (H, V_a) and -(H, V) in the plane.
    """
    e_h, span, rise = plane_of(platform, exit_point)
    sol = solve_plane(span, rise, l0, ea, w, law)
    ez = np.array([0.0, 0.0, 1.0])
    return sol, sol.h * e_h + sol.v_platform * ez, -(sol.h * e_h + sol.v * ez)


def tangent_stiffness(platform: np.ndarray, exit_point: np.ndarray, l0: float, ea: float, w: float,
                      law: str = 'linear') -> np.ndarray:
    """The cable's tangent stiffness seen by the platform, d f_platform / d platform (N/m, 3 x 3).

    In the plane, (H, V) follow the exit end's position relative to the platform by the inverse of
    :func:`catenary_end_jacobian`; out of the plane, the plane turns with the horizontal direction
    (f_h = H e_h, d e_h = (I - e_h e_h') d(horizontal) / span).
    """
    e_h, span, rise = plane_of(platform, exit_point)
    sol = solve_plane(span, rise, l0, ea, w, law)
    flex = np.linalg.inv(catenary_end_jacobian(sol.h, sol.v, l0, ea, w, law))    # d(H, V) / d(span, rise)
    ez = np.array([0.0, 0.0, 1.0])
    # d(span, rise) / d platform = -(e_h, ez); f_platform = H e_h + (V - w l0) ez
    d_hv = -flex @ np.stack([e_h, ez])                                       # (2, 3)
    horizontal = np.diag([1.0, 1.0, 0.0])
    turn = -(sol.h / span) * (horizontal - np.outer(e_h, e_h))
    k: np.ndarray = np.outer(e_h, d_hv[0]) + np.outer(ez, d_hv[1]) + turn
    return k


def shape(sol: CableSolution, l0: float, ea: float, w: float, samples: int = 21, law: str = 'linear'
          ) -> np.ndarray:
    """(samples, 2) points (x, z) of the cable from the platform end to the exit end, m."""
    out = []
    for s in np.linspace(0.0, l0, samples):
        # the cable from 0 to s is itself a catenary of length s whose far end pulls with T(s)
        tz = sol.v - w * (l0 - s)
        out.append(catenary_end(sol.h, tz, s, ea, w, law) if s > 0.0 else (0.0, 0.0))
    return np.array(out)


def sag(sol: CableSolution, l0: float, ea: float, w: float, samples: int = 201, law: str = 'linear') -> float:
    """m, the cable's largest distance from its chord (sampled, then refined by a parabola)."""
    pts = shape(sol, l0, ea, w, samples, law)
    chord = np.array([sol.span, sol.rise]) / math.hypot(sol.span, sol.rise)
    dist = np.abs(pts[:, 0] * chord[1] - pts[:, 1] * chord[0])
    j = int(np.argmax(dist))
    if 0 < j < samples - 1:
        d0, d1, d2 = dist[j - 1], dist[j], dist[j + 1]
        den = d0 - 2.0 * d1 + d2
        if den < 0.0:
            return float(d1 - 0.125 * (d2 - d0) ** 2 / den)
    return float(dist[j])
