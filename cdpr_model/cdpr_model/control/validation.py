"""Input validation: the arrays of a state, a reference or a command, checked before anything uses them."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from cdpr_model.control.events import Event, Level, Report

# Every array of a reference is checked, the ones the PID law does not read too: a NaN anywhere
# means the sender is broken, and its other numbers cannot be trusted either.
REFERENCE_ARRAYS = ('q_ref', 'qd_ref', 'q_rg', 'qd_rg', 'qdd_rg', 'zeta_rg', 'zeta_f', 'tensions')
STATE_ARRAYS = ('position', 'velocity', 'applied_torque')


# Beyond any CDPR's drum angles (rad), speeds (rad/s), tensions (N) or torques (N m): a sender this far
# off is broken, and arithmetic on such numbers overflows (a state at 1e300 rad crashed the rejoin).
MAX_MAGNITUDE = 1e9
_WITHIN = float(MAX_MAGNITUDE)          # a float: its __ge__ compares with any float (NaN: False)


def _as_list(values: Sequence[Any] | np.ndarray) -> list[Any]:
    """Values as a list of Python scalars."""
    return values.tolist() if isinstance(values, np.ndarray) else list(values)


def check_arrays(
    kind: str, tick: int, arrays: Mapping[str, Sequence[float] | np.ndarray], n: int
) -> Report | None:
    """None if every array has ``n`` finite numbers within ``MAX_MAGNITUDE``, else ``input_rejected``."""
    for name, values in arrays.items():
        if len(values) != n or not all(map(_WITHIN.__ge__, map(abs, values))):    # NaN fails too
            return Report(Event.INPUT_REJECTED, Level.ERROR,
                          f'{kind} tick {tick}: {name} must be {n} finite numbers within '
                          f'+-{MAX_MAGNITUDE:g}, got {list(values)}', tick)
    return None


def check_samples(
    kind: str, tick: int, arrays: Mapping[str, Sequence[float] | np.ndarray], n: int
) -> tuple[int, Report | None]:
    """Samples of consecutive ticks, ``n`` values each, sample by sample (``k n`` values per array).

    Returns:
        (k, None) if every array holds the same k >= 1 samples of finite numbers within
        ``MAX_MAGNITUDE``, else (0, ``input_rejected``).
    """
    sizes = {name: len(values) for name, values in arrays.items()}
    size = next(iter(sizes.values()), 0)
    if size == n:
        bad = check_arrays(kind, tick, arrays, n)
        return (0, bad) if bad is not None else (1, None)
    k = size // n
    if k == 0 or size % n or len(set(sizes.values())) != 1:
        return 0, Report(Event.INPUT_REJECTED, Level.ERROR,
                         f'{kind} tick {tick}: every array must hold the same k >= 1 samples of {n} '
                         f'numbers (k x {n} values), got sizes {sizes}', tick)
    for name, values in arrays.items():
        a = np.asarray(values, dtype=float)
        if not np.all(np.abs(a) <= MAX_MAGNITUDE):                                # NaN fails too
            bad_at = int(np.flatnonzero(~(np.abs(a) <= MAX_MAGNITUDE))[0]) // n
            return 0, Report(Event.INPUT_REJECTED, Level.ERROR,
                             f'{kind} tick {tick}: {name} must be {k} x {n} finite numbers within '
                             f'+-{MAX_MAGNITUDE:g}, got {a[bad_at * n:(bad_at + 1) * n].tolist()} '
                             f'for tick {tick + bad_at}', tick)
    return k, None
