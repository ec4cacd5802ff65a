"""Cable tension distribution, Eq. (5): find tau with W tau + w_ex = 0 and tau_min <= tau <= tau_max.

Three methods:

* ``direct`` (n = m): tau = -W^{-1} w_ex. A singular W or a tension out of bounds is reported.
* ``closed_form`` (n >= m, compiled with numba for the 1 kHz feed-forward): Pott's improved closed-form
  method: tau = tau_m - W^+ (w_ex + W tau_m) with tau_m the middle of the bounds; a cable that leaves
  its bounds is fixed at the violated bound and the rest redistributed, until all fit or fewer than
  m cables are left (infeasible).
* ``qp`` (n >= m): min ||tau - tau_m||^2 s.t. W tau = -w_ex, tau_min <= tau <= tau_max, through
  qpsolvers. Same objective as the closed form, so both agree whenever no bound is active.

Nothing is ever clipped: an infeasible result keeps the unclipped tensions, ``feasible = False`` and
a message naming the cable and the bound.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum

import numba
import numpy as np

from cdpr_model.mechanics.choices import parse_choice

__all__ = [
    'TensionBatch',
    'TensionDistribution',
    'TensionMethod',
    'TensionResult',
    'available_qp_solvers',
]


class TensionMethod(StrEnum):
    """Tension distribution methods (module docstring); ``auto`` picks ``direct`` or ``closed_form``."""

    AUTO = 'auto'
    DIRECT = 'direct'
    CLOSED_FORM = 'closed_form'
    QP = 'qp'


_SINGULAR_COND = 1e10
_BOUND_TOL = 1e-9


@dataclass(frozen=True)
class TensionResult:
    """Outcome of one tension distribution."""

    tensions: np.ndarray        # tau, N (unclipped, even when infeasible)
    feasible: bool              # within [tau_min, tau_max] and W tau + w_ex = 0
    residual: float             # ||W tau + w_ex||, N
    method: str                 # 'direct', 'closed_form' or 'qp[:solver]'
    message: str = ''           # why it is infeasible ('' when feasible)


@dataclass(frozen=True)
class TensionBatch:
    """Tension distribution along a trajectory (N samples)."""

    tensions: np.ndarray        # (N, n), N
    feasible: np.ndarray        # (N,) bool
    residual: np.ndarray        # (N,), N
    method: str
    messages: tuple[str, ...]   # per sample, '' when feasible

    @property
    def all_feasible(self) -> bool:
        """True if every sample is feasible."""
        return bool(np.all(self.feasible))

    def first_failure(self) -> tuple[int, str] | None:
        """Index and reason of the first infeasible sample, or None."""
        bad = np.flatnonzero(~self.feasible)
        return None if bad.size == 0 else (int(bad[0]), self.messages[int(bad[0])])


def available_qp_solvers() -> list[str]:
    """QP backends that qpsolvers found installed (dense solvers first)."""
    import qpsolvers  # here: a node that never solves a QP does not pay its import

    return list(qpsolvers.available_solvers)


def _bound_message(tau: np.ndarray, tmin: np.ndarray, tmax: np.ndarray) -> str:
    low = tau < tmin - _BOUND_TOL
    high = tau > tmax + _BOUND_TOL
    parts = [f'cable {i}: {tau[i]:.6g} N < tension_min {tmin[i]:.6g} N' for i in np.flatnonzero(low)]
    parts += [f'cable {i}: {tau[i]:.6g} N > tension_max {tmax[i]:.6g} N' for i in np.flatnonzero(high)]
    return '; '.join(parts)


def _check_inputs(w: np.ndarray, w_ex: np.ndarray, tmin: np.ndarray, tmax: np.ndarray) -> None:
    if (
        w.ndim != 2
        or w_ex.shape != (w.shape[0],)
        or tmin.shape != (w.shape[1],)
        or tmax.shape != (w.shape[1],)
    ):
        raise ValueError(
            f'inconsistent sizes: W {w.shape}, w_ex {w_ex.shape}, tau_min {tmin.shape}, tau_max {tmax.shape}'
        )
    # One finiteness test on a sum keeps the per-solve overhead low; name the culprit only on failure.
    if not np.isfinite(w.sum() + w_ex.sum() + tmin.sum() + tmax.sum()):
        for name, arr in (('W', w), ('w_ex', w_ex), ('tau_min', tmin), ('tau_max', tmax)):
            if not np.all(np.isfinite(arr)):
                raise ValueError(f'{name} must be finite')


def _direct(w: np.ndarray, w_ex: np.ndarray, tmin: np.ndarray, tmax: np.ndarray) -> TensionResult:
    # |det W| over the product of its column norms is the volume spanned by the unit columns: a cheap
    # singularity measure (cond() costs an SVD per solve).
    volume = abs(np.linalg.det(w)) / np.prod(np.linalg.norm(w, axis=0))
    if not volume > 1.0 / _SINGULAR_COND:
        nan = np.full(w.shape[1], np.nan)
        return TensionResult(
            nan, False, float('inf'), 'direct', f'singular wrench matrix (normalised det {volume:.3g})'
        )
    tau = np.linalg.solve(w, -w_ex)
    res = float(np.linalg.norm(w @ tau + w_ex))
    msg = _bound_message(tau, tmin, tmax)
    return TensionResult(tau, not msg, res, 'direct', msg)


@numba.njit(cache=True)
def _closed_form_kernel(w, w_ex, tmin, tmax, tol):  # type: ignore[no-untyped-def]  # pragma: no cover (compiled)
    """Pott's improved closed form; returns (tau, status, residual): 0 ok, 1 singular, 2 out of bounds."""
    m, n = w.shape
    tau = 0.5 * (tmin + tmax)
    free = np.ones(n, dtype=np.bool_)
    nfree = n
    while True:
        idx = np.flatnonzero(free)
        wf = w[:, idx]
        rhs = w_ex + w @ tau                       # remaining wrench with free cables at tau_m
        gram = wf @ wf.T
        scale = 1.0
        for i in range(m):
            scale *= gram[i, i]
        if scale <= 0.0 or abs(np.linalg.det(gram)) <= 1e-14 * scale:
            return tau, 1, np.inf
        lam = np.linalg.solve(gram, rhs)
        tau_f = tau[idx] - wf.T @ lam
        worst = -1
        worst_v = tol
        low_side = False
        for j in range(nfree):
            lo = tmin[idx[j]] - tau_f[j]
            hi = tau_f[j] - tmax[idx[j]]
            if lo > worst_v or hi > worst_v:
                worst = j
                worst_v = max(lo, hi)
                low_side = lo > hi
        out = tau.copy()
        out[idx] = tau_f
        if worst < 0:
            r = w @ out + w_ex
            return out, 0, np.sqrt(np.sum(r * r))
        if nfree - 1 < m:
            r = w @ out + w_ex
            return out, 2, np.sqrt(np.sum(r * r))
        k = idx[worst]
        tau[k] = tmin[k] if low_side else tmax[k]
        free[k] = False
        nfree -= 1


def _closed_form(w: np.ndarray, w_ex: np.ndarray, tmin: np.ndarray, tmax: np.ndarray) -> TensionResult:
    tau, status, res = _closed_form_kernel(w, w_ex, tmin, tmax, _BOUND_TOL)
    if status == 1:
        return TensionResult(tau, False, float('inf'), 'closed_form', 'singular wrench matrix')
    if status == 2:
        return TensionResult(
            tau,
            False,
            float(res),
            'closed_form',
            _bound_message(tau, tmin, tmax) or 'no feasible redistribution',
        )
    if res > 1e-6 * max(1.0, float(np.abs(w_ex).max())):
        return TensionResult(tau, False, float(res), 'closed_form', f'wrench residual {res:.3g} N')
    return TensionResult(tau, True, float(res), 'closed_form', '')


def _qp(
    w: np.ndarray, w_ex: np.ndarray, tmin: np.ndarray, tmax: np.ndarray, solver: str | None
) -> TensionResult:
    import qpsolvers

    n = w.shape[1]
    solver = solver or _default_qp_solver()
    tm = 0.5 * (tmin + tmax)
    tau = qpsolvers.solve_qp(np.eye(n), -tm, A=w, b=-w_ex, lb=tmin, ub=tmax, solver=solver)
    method = f'qp:{solver}'
    if tau is None or not np.all(np.isfinite(tau)):
        return TensionResult(
            np.full(n, np.nan),
            False,
            float('inf'),
            method,
            'QP infeasible: no tensions within bounds balance the wrench',
        )
    tau = np.asarray(tau, dtype=float)
    res = float(np.linalg.norm(w @ tau + w_ex))
    msg = _bound_message(tau, tmin, tmax)
    if res > 1e-6 * max(1.0, float(np.linalg.norm(w_ex))):
        msg = (msg + '; ' if msg else '') + f'wrench residual {res:.3g} N'
    return TensionResult(tau, not msg, res, method, msg)


def _default_qp_solver() -> str:
    import qpsolvers

    for name in ('daqp', 'quadprog', 'proxqp', 'clarabel', 'osqp'):
        if name in qpsolvers.available_solvers:
            return name
    raise RuntimeError('no QP backend installed for qpsolvers (install quadprog)')


def _resolve_method(method: str, m: int, n: int) -> str:
    """Validate a method name for an (m, n) problem and resolve 'auto'."""
    if n < m:
        raise ValueError(f'{n} cables cannot balance a {m}-DOF wrench')
    if method == 'auto':
        return 'direct' if n == m else 'closed_form'
    if method == 'direct' and n != m:
        raise ValueError(f'direct method needs n = m, got n = {n}, m = {m}')
    return method


@dataclass(frozen=True)
class TensionDistribution:
    """Eq. (5) with its bounds and method, for one pose (:meth:`solve`) or N at once (:meth:`solve_batch`).

    ``method``: 'auto' (direct if n = m, else closed form), 'direct', 'closed_form' or 'qp'; ``solver``:
    the qpsolvers backend for 'qp' (default: daqp, measured fastest here, see benchmarks/).
    """

    tension_min: np.ndarray         # (n,), N
    tension_max: np.ndarray         # (n,), N
    method: str = TensionMethod.AUTO
    solver: str | None = None

    def __post_init__(self) -> None:
        """Check the method and take the bounds as float arrays."""
        parse_choice(TensionMethod, self.method, 'tension distribution method')
        object.__setattr__(self, 'tension_min', np.asarray(self.tension_min, dtype=float))
        object.__setattr__(self, 'tension_max', np.asarray(self.tension_max, dtype=float))

    def solve(self, w: np.ndarray, w_ex: np.ndarray) -> TensionResult:
        """Solve Eq. (5) for one pose.

        Args:
            w: wrench matrix W, (m, n).
            w_ex: external wrench, (m,).

        Returns:
            The tensions with their feasibility, residual and method.

        Raises:
            ValueError: inconsistent sizes, non-finite input, or a method the sizes do not allow.
        """
        w = np.asarray(w, dtype=float)
        w_ex = np.asarray(w_ex, dtype=float)
        tmin, tmax = self.tension_min, self.tension_max
        _check_inputs(w, w_ex, tmin, tmax)
        method = _resolve_method(self.method, *w.shape)
        if method == 'direct':
            return _direct(w, w_ex, tmin, tmax)
        if method == 'closed_form':
            return _closed_form(w, w_ex, tmin, tmax)
        return _qp(w, w_ex, tmin, tmax, self.solver)

    def solve_batch(self, w: np.ndarray, w_ex: np.ndarray) -> TensionBatch:
        """Solve Eq. (5) for N samples at once.

        The direct and closed-form methods are vectorised (one batched linear solve); samples where the
        closed form hits a bound fall back to the per-sample iteration. The QP runs per sample.

        Args:
            w: (N, m, n) wrench matrices.
            w_ex: (N, m) external wrenches.

        Returns:
            The batch result.

        Raises:
            ValueError: as :meth:`solve`.
        """
        w = np.asarray(w, dtype=float)
        w_ex = np.asarray(w_ex, dtype=float)
        tmin, tmax = self.tension_min, self.tension_max
        if w.ndim != 3 or w_ex.shape != w.shape[:2] or not tmin.shape == tmax.shape == w.shape[2:]:
            raise ValueError(f'inconsistent batch sizes: W {w.shape}, w_ex {w_ex.shape}, '
                             f'tension_min {tmin.shape}, tension_max {tmax.shape}')
        if not (np.all(np.isfinite(w)) and np.all(np.isfinite(w_ex))):
            raise ValueError('W and w_ex must be finite')
        count, m, n = w.shape
        method = _resolve_method(self.method, m, n)
        if method == 'qp' or count == 0:
            results = [_qp(w[k], w_ex[k], tmin, tmax, self.solver) for k in range(count)]
            return _stack(results, method if not results else results[0].method, n)
        if method == 'direct':
            cond = np.linalg.cond(w)
            good = np.isfinite(cond) & (cond < _SINGULAR_COND)
            tau = np.full((count, n), np.nan)
            if np.any(good):
                tau[good] = np.linalg.solve(w[good], -w_ex[good][..., None])[..., 0]
        else:
            tm = 0.5 * (tmin + tmax)
            rhs = w_ex + w @ tm
            gram = w @ np.swapaxes(w, 1, 2)
            lam = np.linalg.solve(gram, rhs[..., None])
            tau = tm - (np.swapaxes(w, 1, 2) @ lam)[..., 0]
            good = np.ones(count, dtype=bool)
        inside = good & np.all(tau >= tmin - _BOUND_TOL, axis=1) & np.all(tau <= tmax + _BOUND_TOL, axis=1)
        residual = np.linalg.norm(np.einsum('kij,kj->ki', w, np.nan_to_num(tau)) + w_ex, axis=1)
        residual[~good] = np.inf
        feasible = inside.copy()
        messages = [''] * count
        tau = tau.copy()
        for k in np.flatnonzero(~inside):
            if method == 'closed_form':
                r = _closed_form(w[k], w_ex[k], tmin, tmax)
                tau[k], feasible[k], residual[k], messages[k] = r.tensions, r.feasible, r.residual, r.message
            elif not good[k]:
                messages[k] = f'singular wrench matrix (cond {np.linalg.cond(w[k]):.3g})'
            else:
                messages[k] = _bound_message(tau[k], tmin, tmax)
        return TensionBatch(tau, feasible, residual, method, tuple(messages))


def _stack(results: list[TensionResult], method: str, n: int) -> TensionBatch:
    if not results:
        return TensionBatch(np.zeros((0, n)), np.zeros(0, bool), np.zeros(0), method, ())
    return TensionBatch(
        np.array([r.tensions for r in results]),
        np.array([r.feasible for r in results]),
        np.array([r.residual for r in results]),
        method,
        tuple(r.message for r in results),
    )
