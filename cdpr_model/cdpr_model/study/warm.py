"""Compile every cached numba kernel once, so that the processes started after it load them from disk.

Each kernel is compiled on its first call in a process and written to numba's cache beside the module.
On an empty cache (a fresh install) every node and test process that starts before the cache is written
compiles the same kernels at once, several seconds of CPU each: a node started that way misses its first
ticks. :func:`warm` runs each kernel once on a short motion of each shipped robot, with the types the
nodes and the offline loop use.
"""

from __future__ import annotations

import subprocess
import sys
import time

import numpy as np

from cdpr_model.control.controller import PidState, pid_torque
from cdpr_model.control.feedforward import ReferenceModel
from cdpr_model.mechanics.robot import load_robot
from cdpr_model.mechanics.statics import rest_tensions
from cdpr_model.mechanics.trajectory import point_to_point
from cdpr_model.reference.models import reference_trajectory
from cdpr_model.reference.scenario import Scenario, SimSettings, build_scenario
from cdpr_model.simulation.closed_loop import simulate_closed_loop
from cdpr_model.simulation.plant import PlantStepper

__all__ = ['PARTS', 'ROBOTS', 'warm', 'warm_in_processes']

ROBOTS = ('creator', 'suspended4', 'spatial8')   # 3 and 6 dof; 3, 4 and 8 cables: every method's types
PARTS = ('loop', 'plant')    # two halves of the kernels, for two processes at once


def _scenario(name: str) -> Scenario:
    """The robot with a 1 mm motion (0.1 s after 0.02 s of settling): every kernel's types, few ticks."""
    robot = load_robot(name)
    start = robot.trajectory.start if robot.trajectory is not None else np.zeros(robot.dof)
    goal = start + np.r_[0.0, 0.0, 0.001, np.zeros(robot.dof - 3)]
    motion = point_to_point(start, goal, 0.1, 0.0, robot.control.dt_feedforward, 0.02)
    return build_scenario(robot, SimSettings(), motion)


def warm(parts: tuple[str, ...] = PARTS, robots: tuple[str, ...] = ROBOTS) -> float:
    """Call each cached kernel of ``parts`` once for each of ``robots``; the wall time it took, s.

    ``loop``: the tension distribution, the reference models (prescribed runs) and the offline loop;
    ``plant``: the plant node's stepper (braked and not) and the PID law.
    """
    unknown = set(parts) - set(PARTS)
    if unknown:
        raise ValueError(f'unknown parts {sorted(unknown)}: the parts are {", ".join(PARTS)}')
    t0 = time.perf_counter()
    for name in robots:
        sc = _scenario(name)
        if 'loop' in parts:
            rest_tensions(sc.robot, sc.trajectory.pose[0])      # one pose: the compiled closed form
            for model in ReferenceModel:
                reference_trajectory(sc, model.value)
            log = simulate_closed_loop(sc.plant, sc.gains, sc.loop_inputs(sc.rigid.q_rg), sc.y0, sc.zeta0, 1)
            log.tensions(sc.plant)
        if 'plant' in parts:
            dt = sc.robot.control.dt_feedback
            stepper = PlantStepper(sc.true_plant(), sc.y0)
            stepper.actuate(np.asarray(sc.zeta0, dtype=float), 20.0, dt)
            stepper.actuate(None, 20.0, dt)
            q = np.zeros(sc.plant.n)
            pid_torque(sc.gains, PidState(q.copy(), 0), q, q, q, q, q, sc.zeta0, q)
    return time.perf_counter() - t0


def warm_in_processes(timeout: float = 600.0) -> float:
    """:func:`warm` of each part in a process of its own, side by side; the wall time it took, s.

    Raises:
        RuntimeError: a part failed (its output is in the message).
    """
    t0 = time.perf_counter()
    procs = [subprocess.Popen([sys.executable, '-m', 'cdpr_model.study.warm', part], stdout=subprocess.PIPE,
                              stderr=subprocess.STDOUT, text=True) for part in PARTS]
    for proc in procs:
        out, _ = proc.communicate(timeout=timeout)
        if proc.returncode != 0:
            raise RuntimeError(f'the numba warm-up failed:\n{out}')
    return time.perf_counter() - t0


if __name__ == '__main__':
    if sys.argv[1:]:
        print(f'numba kernels of {", ".join(sys.argv[1:])} ready in {warm(tuple(sys.argv[1:])):.1f} s')
    else:
        print(f'numba kernels ready in {warm_in_processes():.1f} s (both parts side by side)')
