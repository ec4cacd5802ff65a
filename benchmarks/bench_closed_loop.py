"""Closed-loop speed: a 6 s CREATOR run, the plant step, and a numpy baseline, in one run.

The run is 6,000 ticks at 1 kHz, with the robot file's RK4 sub-steps per tick (CREATOR: 2, its poses
within 0.01 nm of 40 sub-steps) and with 5 and 10 (the defaults before) side by side; the baseline steps
the same plant tick by tick. The simulator node's tick (a step and its outputs) is timed both ways, as
two calls (``plant_advance`` + ``plant_outputs``) and as ``PlantStepper.actuate``, alternating.
"""

from __future__ import annotations

import dataclasses
import statistics
import time

from cdpr_model.mechanics.robot import load_robot
from cdpr_model.reference.scenario import SimSettings, build_scenario, default_trajectory
from cdpr_model.simulation.closed_loop import simulate_closed_loop
from cdpr_model.simulation.plant import PlantStepper, plant_advance, plant_derivative_numpy, plant_outputs


def _numpy_tick(robot, model, y, zeta, dt):
    h = dt / model.substeps
    for _ in range(model.substeps):
        k1 = plant_derivative_numpy(robot, model, y, zeta)
        k2 = plant_derivative_numpy(robot, model, y + 0.5 * h * k1, zeta)
        k3 = plant_derivative_numpy(robot, model, y + 0.5 * h * k2, zeta)
        k4 = plant_derivative_numpy(robot, model, y + h * k3, zeta)
        y = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return y


def main() -> None:
    """Run the benchmark and print its table."""
    robot = load_robot('creator')
    assert robot.trajectory is not None
    robot = dataclasses.replace(robot, trajectory=dataclasses.replace(robot.trajectory, settle=0.0))
    own = robot.control.substeps
    run_ms = {}
    for substeps in (own, 5, 10):
        sc = build_scenario(robot, SimSettings(substeps=substeps), trajectory=default_trajectory(robot))
        inputs = sc.loop_inputs(sc.rigid.q_rg)
        ticks = inputs.time.size
        simulate_closed_loop(sc.plant, sc.gains, inputs, sc.y0, sc.zeta0, 1)        # compile / load cache
        runs = []
        for _ in range(7):
            t0 = time.perf_counter()
            simulate_closed_loop(sc.plant, sc.gains, inputs, sc.y0, sc.zeta0, 1)
            runs.append(time.perf_counter() - t0)
        run_ms[substeps] = statistics.median(runs) * 1e3
    sim_s = inputs.time[-1] - inputs.time[0]
    sc = build_scenario(robot, trajectory=default_trajectory(robot))       # the default sub-steps

    zeta = sc.zeta0
    y = sc.y0
    plant_advance(sc.plant, y, zeta, 1e-3)
    step_runs = []
    for _ in range(7):
        t0 = time.perf_counter()
        for _ in range(1000):
            y = plant_advance(sc.plant, y, zeta, 1e-3)
        step_runs.append((time.perf_counter() - t0) / 1000 * 1e6)
    step_us = statistics.median(step_runs)

    # the simulator's tick: the step and the outputs it publishes, two calls against one, alternating
    stepper = PlantStepper(sc.plant, sc.y0)
    stepper.actuate(zeta, 20.0, 1e-3)
    plant_outputs(sc.plant, sc.y0)
    two_runs, one_runs = [], []
    for _ in range(7):
        y = sc.y0
        t0 = time.perf_counter()
        for _ in range(1000):
            y = plant_advance(sc.plant, y, zeta, 1e-3)
            plant_outputs(sc.plant, y)
        two_runs.append((time.perf_counter() - t0) / 1000 * 1e6)
        stepper = PlantStepper(sc.plant, sc.y0)
        t0 = time.perf_counter()
        for _ in range(1000):
            stepper.actuate(zeta, 20.0, 1e-3)
        one_runs.append((time.perf_counter() - t0) / 1000 * 1e6)
    two_us, one_us = statistics.median(two_runs), statistics.median(one_runs)

    base_runs = []
    y = sc.y0
    for _ in range(3):
        t0 = time.perf_counter()
        for _ in range(50):
            y = _numpy_tick(sc.robot, sc.plant, y, zeta, 1e-3)
        base_runs.append((time.perf_counter() - t0) / 50 * 1e6)
    base_us = statistics.median(base_runs)

    print(f"closed loop, CREATOR, 1 kHz control, {own} RK4 sub-steps per tick (the robot file's) unless said "
          '(medians)')
    for substeps, ms in run_ms.items():
        print(f'  one {sim_s:.1f} s run ({ticks} ticks), {substeps} sub-steps: {ms:.1f} ms  -> '
              f'{sim_s / ms * 1e3:.0f}x real time')
    print(f'  ratio 5 / {own} sub-steps: {run_ms[5] / run_ms[own]:.2f}')
    print(f'  plant step per 1 ms tick (compiled, called from Python): {step_us:.1f} us')
    print(f'  plant step per 1 ms tick (numpy step-by-step baseline):  {base_us:.0f} us')
    print(f'  simulator tick, step + outputs: plant_advance + plant_outputs {two_us:.1f} us, '
          f'PlantStepper.actuate {one_us:.1f} us (ratio {two_us / one_us:.1f})')
    print(f'  ratio baseline / compiled step: {base_us / step_us:.0f}x; baseline run would take '
          f'{base_us * ticks / 1e6:.1f} s ({base_us * ticks / run_ms[own] / 1e3:.0f}x the compiled '
          'loop)')


if __name__ == '__main__':
    main()
