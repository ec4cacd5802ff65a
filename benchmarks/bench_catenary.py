"""What sagging cables cost: a motion's feed-forward and a plant tick, catenary against straight ropes.

``large_suspended`` as shipped (elastic catenaries) and the same file with ``cable_model: straight``,
timed side by side in one run; medians of repeated timings and their ratio.
"""

from __future__ import annotations

import statistics
import tempfile
import time
from importlib.resources import files
from pathlib import Path

import numpy as np

from cdpr_model.mechanics.robot import Robot, load_robot
from cdpr_model.reference.scenario import build_scenario
from cdpr_model.simulation.plant import PlantStepper


def _median(fn, repeats: int) -> float:
    runs = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        runs.append(time.perf_counter() - t0)
    return statistics.median(runs)


def _tick_us(robot: Robot, ticks: int = 2000) -> float:
    sc = build_scenario(robot)
    stepper = PlantStepper(sc.plant, sc.y0)
    torque = np.ascontiguousarray(sc.zeta0, dtype=float)

    def run() -> None:
        for _ in range(ticks):
            stepper.actuate(torque, 1.0, robot.control.dt_feedback)
    run()                                            # compiled and warm
    return _median(run, 5) / ticks * 1e6


def main() -> None:
    """Run the benchmark and print its table."""
    text = (files('cdpr_model') / 'robots' / 'large_suspended.yaml').read_text()
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / 'large_straight.yaml'
        path.write_text(text.replace('cable_model: elastic_catenary', 'cable_model: straight'))
        robots = {'catenary': load_robot('large_suspended'), 'straight': load_robot(str(path))}
        rows = {}
        for name, robot in robots.items():
            build_scenario(robot)
            samples = len(build_scenario(robot).trajectory)
            rows[name] = (_median(lambda r=robot: build_scenario(r), 5), _tick_us(robot))
    print(f'large_suspended, {samples} samples of feed-forward (build_scenario), medians of 5')
    print(f"{'ropes':<10} {'feed-forward s':>15} {'plant tick us':>14}")
    for name, (ff, tick) in rows.items():
        print(f'{name:<10} {ff:15.3f} {tick:14.1f}')
    (ff_c, tick_c), (ff_s, tick_s) = rows['catenary'], rows['straight']
    print(f"{'ratio':<10} {ff_c / ff_s:15.1f} {tick_c / tick_s:14.1f}")


if __name__ == '__main__':
    main()
