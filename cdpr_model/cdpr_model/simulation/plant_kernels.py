"""The plant's compiled kernels: Eq. (4), (7), (9) and (13) on one state, RK4 over a control period.

numba, because the 1 kHz simulator node and the offline experiment both need them far faster than
numpy's per-call overhead on 3-vectors allows. :mod:`cdpr_model.simulation.plant` wraps them; its
:func:`~cdpr_model.simulation.plant.plant_derivative_numpy` is the plain numpy reference they are
tested against.
"""

from __future__ import annotations

from typing import NamedTuple

import numba
import numpy as np

from cdpr_model.mechanics.catenary import _solve
from cdpr_model.mechanics.kinematics import euler_rotation


class KernelParams(NamedTuple):
    """The plant's parameters as the compiled kernels take them (one argument instead of nineteen)."""

    n: int
    dof: int
    b: np.ndarray           # exit points, (n, 3), m
    a: np.ndarray           # anchor points, (n, 3), m, platform frame
    es: np.ndarray          # (n,), N
    chi: float              # m/rad
    iact: float             # kg m^2; <= 0: the winches follow a prescribed acceleration
    dry: float              # N m
    visc: float             # N m s/rad
    eps: float              # rad/s
    mass: float             # kg
    iinv: np.ndarray        # (3, 3), 1/(kg m^2)
    ip: np.ndarray          # (3, 3), kg m^2
    g: np.ndarray           # (3,), m/s^2
    law: int                # 0: Eq. (13), 1: Hooke
    substeps: int
    qmin: np.ndarray        # (n,), rad
    qmax: np.ndarray        # (n,), rad
    floor: float            # m
    damp: np.ndarray        # (n,), N s: force per unit strain rate (zeros: the elastic cable alone)
    wl: np.ndarray          # (n,), N/m: an elastic catenary's weight per unstrained length (0: straight)


@numba.njit(cache=True, inline='always')
def _cables(y, p, lengths, units, anchors_b, tau, tau_exit):  # type: ignore[no-untyped-def]  # numba types it
    """Fill cable lengths, unit vectors, rotated anchors and tensions (Eq. 1, 3, 13).

    ``units`` and ``tau`` are the pull on the platform (its direction, and the platform-end tension),
    ``tau_exit`` the tension at the exit end, which the drum feels. A straight cable pulls along its
    chord with one tension. A damped cable adds ``damp * d(dl)/dt`` to ``es * dl`` over the law's length
    (Kelvin-Voigt: the strain rate's force), in tension only: a taut cable's damper cannot push. An
    elastic catenary (``wl`` > 0, quasi-static) pulls along its end tangent (H e_h + V_a e_z) with
    :func:`~cdpr_model.mechanics.catenary._solve`'s tensions, the exit end's sqrt(H^2 + V^2).
    """
    n, dof, b, a, es, chi, law, damp, wl = p.n, p.dof, p.b, p.a, p.es, p.chi, p.law, p.damp, p.wl
    off = 2 * n
    if dof == 6:
        r = euler_rotation(y[off + 3], y[off + 4], y[off + 5])
    for i in range(n):
        if dof == 6:
            for k in range(3):
                anchors_b[i, k] = r[k, 0] * a[i, 0] + r[k, 1] * a[i, 1] + r[k, 2] * a[i, 2]
        else:
            for k in range(3):
                anchors_b[i, k] = 0.0
        v0 = b[i, 0] - y[off] - anchors_b[i, 0]
        v1 = b[i, 1] - y[off + 1] - anchors_b[i, 1]
        v2 = b[i, 2] - y[off + 2] - anchors_b[i, 2]
        length = np.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
        lengths[i] = length
        units[i, 0] = v0 / length
        units[i, 1] = v1 / length
        units[i, 2] = v2 / length
        l0 = chi * y[i]
        dl = length - l0
        span = np.sqrt(v0 * v0 + v1 * v1) if wl[i] > 0.0 else 0.0     # straight cables skip the plane
        if span > 1e-9 * length:
            h, v, status = _solve(span, v2, l0, es[i], wl[i], law)
            if status != 0:
                raise ValueError('an elastic catenary of the plant has no equilibrium (Newton failed)')
            va = v - wl[i] * l0
            tp = np.sqrt(h * h + va * va)
            units[i, 0] = h * v0 / (span * tp)
            units[i, 1] = h * v1 / (span * tp)
            units[i, 2] = va / tp
            tau[i] = tp
            tau_exit[i] = np.sqrt(h * h + v * v)
            continue
        if dl > 0.0 and damp[i] != 0.0:
            tau[i] = max(0.0, (es[i] * dl + damp[i] * _stretch_rate(y, p, i, units, anchors_b))
                         / (length if law == 0 else l0))
        elif dl > 0.0:
            tau[i] = es[i] * dl / (length if law == 0 else l0)
        else:
            tau[i] = 0.0
        tau_exit[i] = tau[i] + wl[i] * l0 if wl[i] > 0.0 else tau[i]    # a vertical catenary: its weight


@numba.njit(cache=True, inline='always')
def _stretch_rate(y, p, i, units, anchors_b):  # type: ignore[no-untyped-def]  # numba types it
    """d(l - chi q)/dt of cable i, m/s: the length's rate -d_i . (p' + w x R a_i), less chi q'_i."""
    n, dof = p.n, p.dof
    off = 2 * n
    t = off + dof
    vx, vy, vz = y[t], y[t + 1], y[t + 2]
    if dof == 6:
        wx, wy, wz = y[t + 3], y[t + 4], y[t + 5]
        ax, ay, az = anchors_b[i, 0], anchors_b[i, 1], anchors_b[i, 2]
        vx += wy * az - wz * ay
        vy += wz * ax - wx * az
        vz += wx * ay - wy * ax
    rate = -(units[i, 0] * vx + units[i, 1] * vy + units[i, 2] * vz)
    return rate - p.chi * y[n + i]


@numba.njit(cache=True, inline='always')
def _derivative(y, zeta, p, out, lengths, units, anchors_b, tau, tau_exit):  # type: ignore[no-untyped-def]
    """The plant's right-hand side y' at y under the held torque zeta, into out.

    ``lengths``, ``tau``, ``tau_exit`` (n,), ``units`` and ``anchors_b`` (n, 3) are scratch arrays it fills
    (allocated once per tick by the caller, not once per evaluation).
    """
    n, dof, chi, iact, dry, visc, eps = p.n, p.dof, p.chi, p.iact, p.dry, p.visc, p.eps
    mass, iinv, ip, g = p.mass, p.iinv, p.ip, p.g
    _cables(y, p, lengths, units, anchors_b, tau, tau_exit)
    for i in range(n):
        qd = y[n + i]
        out[i] = qd
        if iact > 0.0:
            out[n + i] = (zeta[i] + chi * tau_exit[i] - dry * np.tanh(qd / eps) - visc * qd) / iact
        else:
            out[n + i] = zeta[i]               # prescribed winch acceleration (end-effector-only model)
    off = 2 * n
    fx = mass * g[0]
    fy = mass * g[1]
    fz = mass * g[2]
    for i in range(n):
        fx += tau[i] * units[i, 0]
        fy += tau[i] * units[i, 1]
        fz += tau[i] * units[i, 2]
    out[off] = y[off + dof]
    out[off + 1] = y[off + dof + 1]
    out[off + 2] = y[off + dof + 2]
    out[off + dof] = fx / mass
    out[off + dof + 1] = fy / mass
    out[off + dof + 2] = fz / mass
    if dof == 6:
        phi, theta = y[off + 3], y[off + 4]
        wx, wy, wz = y[off + 9], y[off + 10], y[off + 11]
        mx = 0.0
        my = 0.0
        mz = 0.0
        for i in range(n):
            # moment of tau_i d_i about P: (R a_i) x d_i, Eq. (3)
            mx += tau[i] * (anchors_b[i, 1] * units[i, 2] - anchors_b[i, 2] * units[i, 1])
            my += tau[i] * (anchors_b[i, 2] * units[i, 0] - anchors_b[i, 0] * units[i, 2])
            mz += tau[i] * (anchors_b[i, 0] * units[i, 1] - anchors_b[i, 1] * units[i, 0])
        r = euler_rotation(phi, theta, y[off + 5])
        ib = r @ ip @ r.T
        ibinv = r @ iinv @ r.T
        hx = ib[0, 0] * wx + ib[0, 1] * wy + ib[0, 2] * wz
        hy = ib[1, 0] * wx + ib[1, 1] * wy + ib[1, 2] * wz
        hz = ib[2, 0] * wx + ib[2, 1] * wy + ib[2, 2] * wz
        # Euler's equation in the base frame: I_b w' = moment - w x (I_b w)
        ex = mx - (wy * hz - wz * hy)
        ey = my - (wz * hx - wx * hz)
        ez = mz - (wx * hy - wy * hx)
        out[off + 9] = ibinv[0, 0] * ex + ibinv[0, 1] * ey + ibinv[0, 2] * ez
        out[off + 10] = ibinv[1, 0] * ex + ibinv[1, 1] * ey + ibinv[1, 2] * ez
        out[off + 11] = ibinv[2, 0] * ex + ibinv[2, 1] * ey + ibinv[2, 2] * ez
        c1, s1 = np.cos(phi), np.sin(phi)
        c2, s2 = np.cos(theta), np.sin(theta)
        psid = (c1 * wz - s1 * wy) / c2        # inverse of omega = E(o) o'
        out[off + 3] = wx - s2 * psid
        out[off + 4] = c1 * wy + s1 * wz
        out[off + 5] = psid


@numba.njit(cache=True, inline='always')
def _limits(out, p):  # type: ignore[no-untyped-def]  # numba types it
    """Hard stops after a sub-step: a drum at its end stop stays there, P rests on the floor."""
    n, dof, qmin, qmax, floor = p.n, p.dof, p.qmin, p.qmax, p.floor
    for i in range(n):
        if out[i] > qmax[i]:
            out[i] = qmax[i]
            if out[n + i] > 0.0:
                out[n + i] = 0.0
        elif out[i] < qmin[i]:
            out[i] = qmin[i]
            if out[n + i] < 0.0:
                out[n + i] = 0.0
    off = 2 * n
    if out[off + 2] < floor:
        out[off + 2] = floor
        for k in range(3):             # an inelastic landing, held by friction
            out[off + dof + k] = 0.0


@numba.njit(cache=True)
def _workspace(size, n):  # type: ignore[no-untyped-def]  # numba types it
    """Scratch of _step: RK4 stages (5, size), lengths and both ends' tensions (3, n), units and anchors."""
    return np.empty((5, size)), np.empty((3, n)), np.empty((2, n, 3))


@numba.njit(cache=True, inline='always')
def _step(out, zeta, dt, p, stages, per_cable, vectors):  # type: ignore[no-untyped-def]  # numba types it
    """One control period dt under the held torque zeta, in place on ``out``.

    RK4 sub-steps, each followed by the hard stops; the scratch comes from :func:`_workspace`, so a loop
    allocates nothing per tick.
    """
    substeps = p.substeps
    size = out.size
    h = dt / substeps
    k1, k2, k3, k4, tmp = stages[0], stages[1], stages[2], stages[3], stages[4]
    lengths, tau, tau_exit = per_cable[0], per_cable[1], per_cable[2]
    units, anchors_b = vectors[0], vectors[1]
    for _ in range(substeps):
        _derivative(out, zeta, p, k1, lengths, units, anchors_b, tau, tau_exit)
        for j in range(size):
            tmp[j] = out[j] + 0.5 * h * k1[j]
        _derivative(tmp, zeta, p, k2, lengths, units, anchors_b, tau, tau_exit)
        for j in range(size):
            tmp[j] = out[j] + 0.5 * h * k2[j]
        _derivative(tmp, zeta, p, k3, lengths, units, anchors_b, tau, tau_exit)
        for j in range(size):
            tmp[j] = out[j] + h * k3[j]
        _derivative(tmp, zeta, p, k4, lengths, units, anchors_b, tau, tau_exit)
        for j in range(size):
            out[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])
        _limits(out, p)


@numba.njit(cache=True)
def _advance(y, zeta, dt, p):  # type: ignore[no-untyped-def]  # numba types it
    """One control period dt under the held torque zeta (:func:`_step` on a copy of y)."""
    stages, per_cable, vectors = _workspace(y.size, p.n)
    out = y.copy()
    _step(out, zeta, dt, p, stages, per_cable, vectors)
    return out


@numba.njit(cache=True, inline='always')
def _fill_outputs(y, p, per_cable, vectors, values, flags):  # type: ignore[no-untyped-def]  # numba types it
    """The values of :func:`plant_outputs` (Eq. 1, Eq. 13) into ``values`` (8, w) and ``flags`` (3, w).

    Rows q, q', pose, twist, tau, l - chi q, chi q, the exit end's tension (their first n or dof
    entries), and flags slack and end stop (per cable), on the floor ([2, 0]); the other entries are
    left as they are.
    """
    n, dof = p.n, p.dof
    lengths, tau, tau_exit = per_cable[0], per_cable[1], per_cable[2]
    _cables(y, p, lengths, vectors[0], vectors[1], tau, tau_exit)
    for i in range(n):
        l0 = p.chi * y[i]
        values[0, i] = y[i]
        values[1, i] = y[n + i]
        values[4, i] = tau[i]
        values[5, i] = lengths[i] - l0
        values[6, i] = l0
        values[7, i] = tau_exit[i]
        flags[0, i] = tau[i] <= 0.0
        flags[1, i] = y[i] >= p.qmax[i] or y[i] <= p.qmin[i]
    for j in range(dof):
        values[2, j] = y[2 * n + j]
        values[3, j] = y[2 * n + dof + j]
    flags[2, 0] = y[2 * n + 2] <= p.floor


@numba.njit(cache=True)
def _outputs(y, p):  # type: ignore[no-untyped-def]  # numba types it
    """The values of :func:`plant_outputs`, in fresh arrays (:func:`_fill_outputs`)."""
    width = max(p.n, p.dof)
    values = np.zeros((8, width))
    flags = np.zeros((3, width), dtype=np.bool_)
    _fill_outputs(y, p, np.empty((3, p.n)), np.empty((2, p.n, 3)), values, flags)
    return values, flags


@numba.njit(cache=True)
def _tick(y, zeta, dt, fields, stages, per_cable, vectors, values, flags):  # type: ignore[no-untyped-def]  # numba
    """One control period in place on y (:func:`_step`), then its outputs (:func:`_fill_outputs`).

    ``fields``: those of :class:`KernelParams` as a plain tuple, which numba's dispatch types in 1.1 us
    against 2.5 for the named one (a tick of the simulator node calls this once).
    """
    p = KernelParams(*fields)
    _step(y, zeta, dt, p, stages, per_cable, vectors)
    _fill_outputs(y, p, per_cable, vectors, values, flags)
