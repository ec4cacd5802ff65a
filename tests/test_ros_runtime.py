"""The running nodes' run-time interfaces: parameters (``ros2 param set``'s services), ``controller_state``.

The rules are tested in simulated time: tests/test_tuning.py, tests/test_tracking_monitor.py.
"""

from itertools import pairwise

import pytest
import rclpy
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import GetParameters, SetParameters
from test_robustness import Probe, _ref, _start, _state, probe_env  # noqa: F401 - its fixture

from cdpr_ros.status import figures

# DDS entities in the test (a forked child, conftest); the probe drives one controller, no free-run loop
pytestmark = pytest.mark.ros_process


def _double(name, value):
    return Parameter(name=name, value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=value))


def _set(probe, node, *params):
    client = probe.create_client(SetParameters, f'{node}/set_parameters')
    assert client.wait_for_service(timeout_sec=30.0)
    fut = client.call_async(SetParameters.Request(parameters=list(params)))
    rclpy.spin_until_future_complete(probe, fut, timeout_sec=30.0)
    return fut.result().results


def _get(probe, node, name):
    client = probe.create_client(GetParameters, f'{node}/get_parameters')
    assert client.wait_for_service(timeout_sec=30.0)
    fut = client.call_async(GetParameters.Request(names=[name]))
    rclpy.spin_until_future_complete(probe, fut, timeout_sec=30.0)
    return fut.result().values[0].double_value


@pytest.mark.usefixtures('probe_env')         # test_robustness's: rclpy, and every probe destroyed after
def test_gains_and_goal_limits_are_set_at_run_time_and_a_bad_value_is_refused_with_its_reason():
    ns = '/params'
    ctl, ff = f'{ns}/pid_controller', f'{ns}/feedforward'
    probe = Probe(ns)
    from cdpr_bringup_scripts.processes import NodeGroup
    with NodeGroup() as group:
        _start(group, 'pid_controller', ns, {'use_sim_time': True, 'mode': 'free_run', 'watchdog': False})
        _start(group, 'feedforward', ns, {'use_sim_time': True, 'reference_model': 'rigid'})
        assert probe.spin_for(30.0, until=probe.wired)        # a reference lost now would leave no tick
        refused = _set(probe, ctl, _double('gains.kd', -5.0))                   # below its range
        assert not refused[0].successful and 'out of range' in refused[0].reason, refused      # rclpy's
        unstable = _set(probe, ctl, _double('gains.ki', 1e6))                   # Kd Kp < Ki
        assert not unstable[0].successful and 'Routh-Hurwitz' in unstable[0].reason, unstable
        fixed = _set(probe, ctl, Parameter(name='mode', value=ParameterValue(
            type=ParameterType.PARAMETER_STRING, string_value='lockstep')))
        assert not fixed[0].successful and 'read-only' in fixed[0].reason, fixed
        assert [r.successful for r in _set(probe, ctl, _double('gains.kp', 1500.0))] == [True]
        assert _get(probe, ctl, 'gains.kp') == 1500.0
        # taken at the next tick the PID law runs, and said then with its values
        probe.ref_pub.publish(_ref(0))
        probe.state_pub.publish(_state(0))
        assert probe.spin_for(10.0, until=lambda: any(s.code == 'gains_changed' for s in probe.status))
        said = next(s for s in probe.status if s.code == 'gains_changed')
        assert figures(said) == {'kp_per_s2': 1500.0, 'kd_per_s': 58.12, 'ki_per_s3': 7269.6}
        assert [r.successful for r in _set(probe, ff, _double('max_speed', 0.8))] == [True]
        bad = _set(probe, ff, _double('max_acceleration', float('nan')))
        assert not bad[0].successful and 'value: nan' in bad[0].reason, bad          # rclpy's range check
        assert probe.spin_for(10.0, until=lambda: any(s.code == 'parameter_set' for s in probe.status))
        said = next(s for s in probe.status if s.code == 'parameter_set')
        assert figures(said) == {'max_speed_m_per_s': 0.8}
        assert group.dead() is None, group.dead().last_lines()
    probe.destroy_node()


@pytest.mark.usefixtures('probe_env')
def test_controller_state_carries_the_tick_phase_and_error_of_the_pid_law():
    from cdpr_msgs.msg import ControllerState
    from cdpr_ros.qos import POSE
    ns = '/monitored'
    probe = Probe(ns)
    seen = []
    seen_sub = probe.create_subscription(ControllerState, f'{ns}/controller_state', seen.append, POSE)
    from cdpr_bringup_scripts.processes import NodeGroup
    with NodeGroup() as group:
        _start(group, 'pid_controller', ns, {'use_sim_time': True, 'mode': 'free_run', 'watchdog': False,
                                             'state_period': 0.002})             # every 2 ticks
        assert probe.spin_for(30.0, until=lambda: probe.wired() and seen_sub.get_publisher_count() > 0)
        probe.spin_for(0.5)
        qs = [40.0 - 0.01 * k for k in range(8)]           # the error grows by 0.01 rad a tick
        # the references first, so that each state finds its reference held (two topics keep no order
        # between them)
        for k in range(len(qs)):
            probe.ref_pub.publish(_ref(k))
        probe.spin_for(0.3)
        for k, q in enumerate(qs):
            probe.state_pub.publish(_state(k, q=q))
            probe.spin_for(0.05)
        assert probe.spin_for(10.0, until=lambda: seen and seen[-1].tick >= 6), [m.tick for m in seen]
        assert group.dead() is None, group.dead().last_lines()
    probe.destroy_node()
    # One message a window of 2 ticks the PID law ran on: ticks 1, 3, 5, 7 when every state and reference
    # is taken in order. A state or reference the controller did not take in time skips a tick and shifts
    # the windows (seen in CI: tick 2 alone at the start; 1, 3, 6 in the middle). When each window ends is
    # TrackingMonitor's, tested in simulated time (test_tracking_monitor.py); here: throttled to windows of
    # at least 2 ticks, each message right for its tick.
    ticks = [m.tick for m in seen]
    assert len(ticks) >= 3 and ticks[0] in (1, 2) and all(b - a >= 2 for a, b in pairwise(ticks)), ticks
    for m in seen:
        q = qs[m.tick]
        assert m.phase == 'tracking' and list(m.q_ref) == [40.0] * 3 and list(m.q) == [q] * 3
        assert list(m.error) == [40.0 - q] * 3
        assert m.max_abs_error == pytest.approx(40.0 - q)     # the worst of its window: its newest tick
