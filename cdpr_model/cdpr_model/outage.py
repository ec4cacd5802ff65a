"""Offline: the feedback loop loses its controller mid-motion, the brakes catch it, a new one rejoins.

Not in the paper. This is the free-run fault the node set handles (``cdpr_sim`` brakes on
``command_timeout``, ``cdpr_controller`` rejoins on engagement) replayed with the same library
functions and no middleware, so that its physics can be checked tick by tick: the plant holds the
last command while it waits, then brakes (:func:`cdpr_model.plant.brake_advance`); the restarted
controller engages on the braked winches and blends into the reference
(:mod:`cdpr_model.rejoin`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cdpr_model.closed_loop import LoopInputs, initial_controller_state
from cdpr_model.controller import PidState, applied_command_tick, pid_torque
from cdpr_model.plant import PlantModel, brake_advance, plant_advance, plant_outputs
from cdpr_model.rejoin import RejoinRamp, engage, rejoin_inputs
from cdpr_model.scenario import Scenario

__all__ = ['OutageSettings', 'OutageLog', 'simulate_outage']


@dataclass(frozen=True)
class OutageSettings:
    """When the controller is lost and back, and how plant and controller react (node parameters)."""

    lost_tick: int              # first tick without a command computed
    back_tick: int              # tick of the first state the new controller answers
    command_timeout: float = 0.5      # s, plant: no command for this long engages the brakes
    brake_deceleration: float = 20.0  # rad/s^2, plant
    rejoin_speed: float = 2.0         # rad/s, controller
    rejoin_tolerance: float = 1e-3    # rad, controller
    rejoin_deceleration: float = 5.0  # rad/s^2, controller: the hold brings moving winches to rest at this rate
    ticks: int = 0              # ticks to simulate (0: to the end of the inputs and 2 s past the rejoin)


@dataclass(frozen=True)
class OutageLog:
    """What happened, one row per tick."""

    states: np.ndarray          # (K, size), plant state at tick k
    tensions: np.ndarray        # (K, n), N
    braked: np.ndarray          # (K,), bool: brakes engaged over [k, k+1]
    ramp_ticks: int             # K of the rejoin ramp (0: none needed)

    @property
    def slack_ticks(self) -> np.ndarray:
        """Ticks at which some cable carried no tension."""
        return np.flatnonzero(np.any(self.tensions <= 0.0, axis=1))


def simulate_outage(sc: Scenario, plant: PlantModel, inputs: LoopInputs, y0: np.ndarray, zeta0: np.ndarray,
                    settings: OutageSettings) -> OutageLog:
    """Run the loop of :func:`cdpr_model.closed_loop.simulate_closed_loop` through a controller outage.

    Args:
        sc: the scenario (gains, delay).
        plant: the plant.
        inputs: per-tick references (held at their last sample past the end).
        y0: plant state at tick 0.
        zeta0: torque held before the first delayed command, N m.
        settings: the outage.

    Returns:
        The log.

    Raises:
        ValueError: ``back_tick`` not after ``lost_tick``.
    """
    s = settings
    if not 0 < s.lost_tick < s.back_tick:
        raise ValueError(f'outage: need 0 < lost_tick < back_tick, got {s.lost_tick} and {s.back_tick}')
    gains, dt = sc.gains, sc.gains.dt
    delay = sc.robot.control.delay_ticks
    timeout = int(round(s.command_timeout / dt))
    last = len(inputs.time) - 1
    settle = int(round(2.0 / dt))
    total = s.ticks or max(last + 1, s.back_tick + settle)     # extended by the ramp once it is planned
    y = np.asarray(y0, dtype=float).copy()
    applied = np.asarray(zeta0, dtype=float).copy()
    state = PidState(initial_controller_state(applied, inputs.zeta_rg[0], inputs.zeta_f[0], gains))
    ramp: RejoinRamp | None = None
    ramp_ticks = 0
    commands: dict[int, np.ndarray] = {}
    last_command = 0
    states: list[np.ndarray] = []
    tensions: list[np.ndarray] = []
    braked: list[bool] = []
    k = 0
    while k < total:
        i = min(k, last)
        states.append(y)
        tensions.append(plant_outputs(plant, y).tensions)
        if k < s.lost_tick or k >= s.back_tick:
            q, qd = y[:plant.n], y[plant.n:2 * plant.n]
            q_ref, qd_ref, qdd_rg, zeta_rg, zeta_f = (inputs.q_ref[i], inputs.qd_ref[i], inputs.qdd_rg[i],
                                                      inputs.zeta_rg[i], inputs.zeta_f[i])
            if k == s.back_tick:         # the new controller: what cdpr_controller does on engagement
                ramp, integral = engage(q, q_ref, applied, zeta_rg, zeta_f, gains, s.rejoin_speed, s.rejoin_tolerance, k,
                                        qd, s.rejoin_deceleration)
                state = PidState(integral)
                ramp_ticks = ramp.ticks if ramp is not None else 0
                if not s.ticks:
                    total = max(total, k + ramp_ticks + settle)
            if ramp is not None:
                b = rejoin_inputs(ramp, k, q_ref, qd_ref, qdd_rg, zeta_rg, zeta_f, dt)
                q_ref, qd_ref, qdd_rg, zeta_rg, zeta_f = b.q_ref, b.qd_ref, b.qdd_rg, b.zeta_rg, b.zeta_f
                if ramp.finished(k):
                    ramp = None
            commands[k], _ = pid_torque(gains, state, q, qd, q_ref, qd_ref, qdd_rg, zeta_rg, zeta_f)
        src = applied_command_tick(k, delay)
        brake = False
        if src in commands:              # what cdpr_sim does in free-run
            applied = commands.pop(src)
            last_command = k
        elif src >= 0 and k - last_command > timeout:
            brake = True
        braked.append(brake)
        if brake:
            step = brake_advance(plant, y, s.brake_deceleration, dt)
            y, applied = step.y, step.torque
        else:
            y = plant_advance(plant, y, applied, dt)
        k += 1
    return OutageLog(np.array(states), np.array(tensions), np.array(braked), ramp_ticks)
