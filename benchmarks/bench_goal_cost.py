"""What one goal costs to compute after 10 s, 10 min, 1 h and 10 h of uptime, for every reference model.

Offline, no ROS: :class:`cdpr_model.reference.generator.ReferenceGenerator` as the feed-forward node
drives it. The first 10 min are goals every 6 s between the ends of CREATOR's motion (each planned,
the window trimmed as the controller would consume it); from there the robot rests at a goal and the
window is carried on to 1 h and 10 h (the memory simulated through the rest, as the node does every
0.5 s). At each point a goal is planned 5 times; CPU seconds of this thread, median. Beside it, the
whole-history recomputation (the node's way before 2026-12-19) at 10 s and 10 min.

    python benchmarks/bench_goal_cost.py [--models rigid,elasto_dynamic] [--json]
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from typing import Any

import numpy as np

from cdpr_model.control.feedforward import ReferenceModel
from cdpr_model.mechanics.goals import GoalLimits, end_sample, retarget
from cdpr_model.mechanics.robot import load_robot
from cdpr_model.reference.generator import Motion, ReferenceGenerator, slice_trajectory
from cdpr_model.reference.models import reference_trajectory
from cdpr_model.reference.scenario import SimSettings, build_scenario, default_trajectory

ROBOT = load_robot('creator')
ENDS = [np.array([0.299, -0.047, 1.623]), np.array([0.299, -0.047, 0.623])]
LIMITS = GoalLimits()
PERIOD = 6000                  # samples between goals (6 s)


def _plan_cost(gen: ReferenceGenerator, motion: Motion, switch: int, goal: np.ndarray) -> float:
    times = []
    for _ in range(5):
        t0 = time.thread_time()
        gen.plan(motion, switch, lambda traj, k: retarget(traj, k, goal, LIMITS))
        times.append(time.thread_time() - t0)
    return statistics.median(times)


def _whole_cost(model: str, history: Any, switch: int, goal: np.ndarray) -> float:
    t0 = time.thread_time()
    new = retarget(history, switch, goal, LIMITS)
    reference_trajectory(build_scenario(ROBOT, SimSettings(), new), model)
    return time.thread_time() - t0


def bench(model: str) -> dict[str, Any]:
    """Costs of one goal for ``model``, s."""
    gen = ReferenceGenerator(ROBOT, SimSettings(), model)
    whole = default_trajectory(ROBOT)
    motion = gen.start(whole)
    out: dict[str, Any] = {'model': model}
    _plan_cost(gen, gen.advance(motion, 9_000), 10_000, ENDS[1])          # compiled kernels loaded
    out['10 s'] = _plan_cost(gen, gen.advance(motion, 9_700), 10_000, ENDS[1])
    out['whole history 10 s'] = _whole_cost(model, whole, 10_000, ENDS[1])
    switches = range(10_000, 600_000, PERIOD)                           # a goal every 6 s for 10 min
    for i, k in enumerate(switches):
        for present in range(k - PERIOD + 500, k - 300, 500):
            motion = gen.advance(motion, present)
        goal = ENDS[(i + 1) % 2]                  # the first goes back to the start: 1 m

        def make(traj: Any, s: int, g: np.ndarray = goal) -> Any:
            return retarget(traj, s, g, LIMITS)

        motion = gen.plan(motion, k, make)
        new = retarget(whole, k, goal, LIMITS)
        whole = slice_trajectory(new, 0, end_sample(new) + gen.tail + 1)
    last = switches[-1] + 4_000
    motion = gen.advance(motion, last)
    away = ENDS[(len(switches) + 1) % 2]          # 1 m from where the last goal left the robot
    out['10 min'] = _plan_cost(gen, motion, last + 300, away)
    out['whole history 10 min'] = _whole_cost(model, whole, last + 300, away)
    for label, sample in (('1 h', 3_600_000), ('10 h', 36_000_000)):
        t0 = time.thread_time()
        motion = gen.advance(motion, sample)
        out[f'carry to {label} (s of CPU)'] = time.thread_time() - t0
        out[label] = _plan_cost(gen, motion, sample + 300, away)
    out['10 h / 10 s'] = out['10 h'] / out['10 s']
    out['samples kept at 10 h'] = motion.retained_samples
    return out


def main(argv: list[str] | None = None) -> int:
    """Entry point."""
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--models', default=','.join(ReferenceModel))
    ap.add_argument('--json', action='store_true')
    opts = ap.parse_args(argv)
    rows = [bench(m) for m in opts.models.split(',')]
    if opts.json:
        print(json.dumps(rows, indent=1))
        return 0
    print('one goal, CPU ms (median of 5); whole history = recomputed from the first sample')
    print(f'{"model":26s} {"10 s":>7s} {"10 min":>7s} {"1 h":>7s} {"10 h":>7s} {"10h/10s":>8s} '
          f'{"whole 10 s":>10s} {"whole 10 min":>12s}')
    for r in rows:
        print(f'{r["model"]:26s} {1e3 * r["10 s"]:7.1f} {1e3 * r["10 min"]:7.1f} {1e3 * r["1 h"]:7.1f} '
              f'{1e3 * r["10 h"]:7.1f} {r["10 h / 10 s"]:8.2f} {1e3 * r["whole history 10 s"]:10.1f} '
              f'{1e3 * r["whole history 10 min"]:12.1f}')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
