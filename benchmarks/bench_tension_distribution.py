"""Microseconds per tension-distribution solve: n = 3, 4, 8; closed form and each QP backend.

Single pose and vectorised over a trajectory. Prints medians of repeated timings.
"""

from __future__ import annotations

import statistics
import time
from functools import partial

import numpy as np

from cdpr_model.mechanics.dynamics import gravity_wrench
from cdpr_model.mechanics.kinematics import cable_geometry
from cdpr_model.mechanics.robot import load_robot
from cdpr_model.mechanics.tension_distribution import TensionDistribution, available_qp_solvers

QP_BACKENDS = [s for s in ('quadprog', 'daqp', 'proxqp', 'clarabel', 'osqp') if s in available_qp_solvers()]


def _median_us(fn, repeats: int = 7, number: int = 200) -> float:
    runs = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        runs.append((time.perf_counter() - t0) / number * 1e6)
    return statistics.median(runs)


def main() -> None:
    """Run the benchmark and print its table."""
    print('tension distribution, median us per solve (7 repeats)')
    print(f"{'robot':<12} {'n':>2} {'method':<18} {'single':>9} {'per sample, batch of 1000':>26}")
    for name in ('creator', 'suspended4', 'spatial8'):
        robot = load_robot(name)
        assert robot.trajectory is not None            # the shipped robots all have one
        x = robot.trajectory.start
        g = cable_geometry(robot, x)
        w, wex = g.wrench_matrix, gravity_wrench(robot)
        tmin, tmax = robot.tension_min, robot.tension_max
        wb = np.tile(w, (1000, 1, 1))
        wexb = np.tile(wex, (1000, 1))
        methods = (
            ['direct'] if robot.n_cables == robot.dof else ['closed_form'] + [f'qp:{s}' for s in QP_BACKENDS]
        )
        for m in methods:
            method, _, solver = m.partition(':')
            distribution = TensionDistribution(tmin, tmax, method, solver or None)
            single = _median_us(partial(distribution.solve, w, wex))
            if method == 'qp':
                batch = float('nan')
            else:
                batch = _median_us(partial(distribution.solve_batch, wb, wexb), repeats=5, number=3) / 1000
            print(f'{name:<12} {robot.n_cables:>2} {m:<18} {single:9.1f} {batch:26.2f}')


if __name__ == '__main__':
    main()
