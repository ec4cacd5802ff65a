"""The reference generator: a goal's window equals the whole history, and is the same work at any uptime."""


import numpy as np
import pytest

from cdpr_model.control.feedforward import ReferenceModel
from cdpr_model.control.goal_timing import SwitchPlanner, SwitchSettings
from cdpr_model.control.latency import LatencyHistogram
from cdpr_model.mechanics.goals import GoalLimits, end_sample, retarget
from cdpr_model.mechanics.robot import load_robot
from cdpr_model.reference.generator import ReferenceGenerator, slice_trajectory
from cdpr_model.reference.models import IterationSettings, reference_trajectory
from cdpr_model.reference.scenario import SimSettings, build_scenario, default_trajectory
from cdpr_model.simulation.closed_loop import reference_arrays

CREATOR = load_robot('creator')
A, B = np.array([0.299, -0.047, 0.623]), np.array([0.299, -0.047, 1.623])
LIMITS = GoalLimits()
# Tolerances, by array: 1e-9 rad of q is 0.05 nm of cable on CREATOR's 50 mm drum, four orders below the
# best model's 0.4 um error at t_f; 1e-6 rad/s^2 of q'' is 3e-9 N m through its 0.0031 kg m^2 drum.
TOLERANCE = {'q_ref': 1e-9, 'q_rg': 1e-9, 'qd_ref': 1e-7, 'qd_rg': 1e-7, 'qdd_rg': 1e-6, 'zeta_rg': 1e-9,
             'zeta_f': 1e-9, 'tensions': 1e-9}
# Goals: mid-motion at full speed (preempting it), just after a goal's end, after a long rest.
SWITCHES = [(3500, B), (6000, A), (25000, B)]
# The iterated model stops by the worst predicted error over what it computes: over the whole history
# that is the first motion's, over a window the new motion's, so with adaptive rounds the two differ by
# what the extra rounds change (2.3e-4 rad measured). With the same rounds they agree to what starting
# every round from the q_es loop's state leaves 2 s before the switch (1e-8 rad measured, 0.5 nm of cable).
ITERATION = IterationSettings(max_rounds=2)
ITERATED_SCALE = 100.0


def _goals(model):
    """The generator's motions after each goal, and the whole-history references over the same motion."""
    gen = ReferenceGenerator(CREATOR, SimSettings(), model, ITERATION)
    motion = gen.start(default_trajectory(CREATOR))
    whole = default_trajectory(CREATOR)
    present = 0
    for switch, goal in SWITCHES:
        for p in range(present, switch - 300, 100):        # the controller's progress, as the node trims
            motion = gen.advance(motion, p)
        present = switch - 300

        def make(traj, k, goal=goal):
            return retarget(traj, k, goal, LIMITS)

        motion = gen.plan(motion, switch, make)
        new = retarget(whole, switch, goal, LIMITS)
        whole = slice_trajectory(new, 0, end_sample(new) + gen.tail + 1)
        sc = build_scenario(CREATOR, SimSettings(), whole)
        ref = reference_trajectory(sc, model, ITERATION)
        full = reference_arrays(sc.reference_samples(ref.q_ref, ref.setpoints), sc.rigid.q_rg,
                                sc.rigid.qd_rg, sc.rigid.tensions)
        yield switch, motion, full


@pytest.mark.parametrize('model', list(ReferenceModel))
def test_a_goal_computed_from_a_window_equals_the_whole_history_computation(model):
    for switch, motion, full in _goals(model.value):
        assert motion.base <= motion.anchor <= switch and motion.stop == len(full['q_ref'])
        assert motion.end == switch + end_sample(slice_trajectory(motion.trajectory, switch - motion.first))
        for name, values in motion.arrays.items():
            got = values[switch - motion.base:]
            want = full[name][switch:]
            assert got.shape == want.shape
            err = float(np.max(np.abs(got - want)))
            scale = ITERATED_SCALE if model is ReferenceModel.ELASTO_DYNAMIC_ITERATED else 1.0
            assert err <= scale * TOLERANCE[name], (model, switch, name, err)


def test_the_kept_window_does_not_grow_with_uptime_and_a_long_rest_is_carried():
    gen = ReferenceGenerator(CREATOR, SimSettings(), 'elasto_dynamic')
    motion = gen.start(default_trajectory(CREATOR))
    sizes = []
    for present in range(0, 60_000, 500):
        motion = gen.advance(motion, present)
        sizes.append(motion.retained_samples)
    hour = gen.advance(motion, 600_000)                     # 10 min
    assert hour.base == hour.anchor == 600_000 - gen.keep and hour.memory.loop is not None
    assert max(sizes[-50:]) == min(sizes[-50:]) <= 2 * gen.keep + 4 * gen.pad
    assert hour.retained_samples == sizes[-1]
    # ten minutes at rest leave the reference loop where a minute left it (it settles within seconds)
    assert np.max(np.abs(hour.memory.loop.y - motion.memory.loop.y)) < 1e-9
    with pytest.raises(ValueError, match='before the motion kept'):
        gen.plan(hour, 10, lambda traj, k: retarget(traj, k, B, LIMITS))


# Carrying the elasto-dynamic memory through a rest costs about 13 s of CPU per simulated hour here, so that
# model rests 10 min. What a goal costs in CPU time after 10 s, 1 h and 10 h: benchmarks/bench_goal_cost.py.
@pytest.mark.parametrize(('model', 'uptime'), [('rigid', 3_600_000), ('elasto_dynamic', 600_000)])
def test_a_goal_after_a_long_uptime_is_the_same_computation_as_after_10_s(model, uptime):
    gen = ReferenceGenerator(CREATOR, SimSettings(), model)
    early = gen.advance(gen.start(default_trajectory(CREATOR)), 10_000)    # 8 s of motion, then at rest at B
    late = gen.advance(early, uptime)
    soon = gen.plan(early, 10_300, lambda traj, k: retarget(traj, k, A, LIMITS))
    after = gen.plan(late, uptime + 300, lambda traj, k: retarget(traj, k, A, LIMITS))
    # the same window (the work a plan does), the same references sample for sample, shifted
    assert after.base - soon.base == uptime - 10_000 and after.retained_samples == soon.retained_samples
    assert soon.arrays.keys() == after.arrays.keys()
    for key, values in soon.arrays.items():
        np.testing.assert_allclose(after.arrays[key], values, rtol=0.0, atol=1e-6, err_msg=key)


def test_the_switch_planner_leads_by_the_progress_over_twice_the_slowest_goal():
    s = SwitchSettings(first_cost=0.3, safety=2.0, min_lead=0.1, guard=100)
    planner = SwitchPlanner(s)
    assert planner.switch(200, 0.0) == 200 + 0 + 100            # no progress seen yet: the guard alone
    for i in range(11):                                         # 1000 samples/s of wall time
        planner.observe(10 * i, 0.01 * i)
    assert planner.rate() == pytest.approx(1000.0)
    assert planner.switch(300, 0.1) == 300 + 600 + 100          # 2 x 0.3 s first estimate
    planner.measured(0.05)
    planner.measured(0.02)
    assert planner.cost() == 0.05                               # the slowest recent one
    assert planner.switch(300, 0.1) == 300 + 100 + 100          # 2 x 0.05 s = min_lead
    assert not planner.late(300 + 100 + 100)
    planner.observe(400, 0.2)
    assert planner.late(500) and not planner.late(501)
    planner.measured(float('nan'))
    assert planner.cost() == 0.05
    # late: deferred with a lead that covers the time it has taken so far, at most max_deferrals times
    assert planner.rate() == pytest.approx(2000.0)
    assert planner.defer(0, 0.4, 600, 0.2) == 600 + 1600 + 100    # 2 x 0.4 s at 2000 samples/s
    assert planner.defer(s.max_deferrals, 0.4, 600, 0.2) is None
    with pytest.raises(ValueError):
        SwitchSettings(safety=0.5)


def test_latency_quantiles_in_fixed_memory_are_within_their_bin():
    rng = np.random.default_rng(3)
    values = rng.lognormal(np.log(300e-6), 0.5, 200_000)
    hist = LatencyHistogram()
    bins = len(hist.bins)
    for v in values:
        hist.add(float(v))
    hist.add(float('nan'))
    assert len(hist.bins) == bins and hist.count == values.size
    for q in (0.5, 0.99):
        assert hist.quantile(q) == pytest.approx(np.quantile(values, q), rel=0.065)
    assert np.isnan(LatencyHistogram().quantile(0.5))
