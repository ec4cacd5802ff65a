"""Managed nodes driven by ``lifecycle_msgs`` service calls, as ``ros2 lifecycle set`` and Nav2 make them.

The wiring only: the rules (brakes while inactive, the rejoin at activation) are tested in simulated time
in tests/test_lifecycle.py.
"""

import pytest
import rclpy
from free_run_robot import free_run_robot
from lifecycle_msgs.msg import State, Transition
from lifecycle_msgs.srv import ChangeState, GetState
from rclpy.qos import QoSProfile, ReliabilityPolicy
from test_robustness import Probe, _start, probe_env  # noqa: F401 - its fixture

from cdpr_bringup_scripts.processes import NodeGroup
from cdpr_model.mechanics.robot import load_robot
from cdpr_model.reference.scenario import default_trajectory
from cdpr_msgs.msg import ActuatorState, Status
from cdpr_ros.convert import trajectory_to_msg
from cdpr_ros.qos import STATUS_MONITOR

# DDS entities in the test (a forked child, conftest); lockstep: nothing here runs on the wall clock
pytestmark = pytest.mark.ros_process

NODES = ('elastic_plant', 'feedforward', 'pid_controller')


def _call(probe, srv, name, request):
    client = probe.create_client(srv, name)
    assert client.wait_for_service(timeout_sec=30.0), name
    fut = client.call_async(request)
    rclpy.spin_until_future_complete(probe, fut, timeout_sec=60.0)
    probe.destroy_client(client)
    return fut.result()


def _transition(probe, node, transition):
    return _call(probe, ChangeState, f'{node}/change_state',
                 ChangeState.Request(transition=Transition(id=transition))).success


def _state(probe, node):
    return _call(probe, GetState, f'{node}/get_state', GetState.Request()).current_state.id


def _codes(probe, code, source=''):
    return [s for s in probe.status if s.code == code and source in s.node]


@pytest.mark.usefixtures('probe_env')          # test_robustness's: rclpy, and every probe destroyed after
def test_transitions_from_a_client_configure_activate_brake_on_deactivate_and_rejoin(tmp_path):
    ns, bad_ns = '/managed', '/managed_bad'
    robot = free_run_robot(tmp_path)
    probe = Probe(ns, refs=False, cmds=False)
    bad_status = []
    probe.create_subscription(Status, f'{bad_ns}/status', bad_status.append, STATUS_MONITOR)
    # Samples of the lockstep states, not every one: the loop runs as fast as the machine lets it, and a
    # reader of every state would fall behind it for good (best effort, depth 1: the newest each time).
    states = []
    probe.create_subscription(ActuatorState, f'{ns}/actuator_state', states.append,
                              QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT))
    common = {'managed': True, 'robot': str(robot), 'use_sim_time': True}
    with NodeGroup() as group:
        # end_time bounds the flat-out loop's CPU (10,000 ticks); the test is done long before
        _start(group, 'elastic_plant', ns, {**common, 'use_sim_time': False, 'end_time': 40.0})
        _start(group, 'pid_controller', ns, common)
        _start(group, 'feedforward', ns, {**common, 'reference_model': 'rigid'})
        _start(group, 'elastic_plant', bad_ns, {'managed': True, 'robot': str(tmp_path / 'missing.yaml')})
        # a bad robot file: configure is FAILURE with the reason, the node stays unconfigured
        bad = f'{bad_ns}/elastic_plant'
        assert not _transition(probe, bad, Transition.TRANSITION_CONFIGURE)
        assert _state(probe, bad) == State.PRIMARY_STATE_UNCONFIGURED
        assert probe.spin_for(10.0, until=lambda: any(s.code == 'configure_failed' for s in bad_status))
        assert 'missing.yaml' in next(s for s in bad_status if s.code == 'configure_failed').message
        names = {n: f'{ns}/{n}' for n in NODES}
        for node in names.values():                 # managed: nothing runs before a manager says so
            assert _state(probe, node) == State.PRIMARY_STATE_UNCONFIGURED
            assert _transition(probe, node, Transition.TRANSITION_CONFIGURE)
            assert _state(probe, node) == State.PRIMARY_STATE_INACTIVE
        assert _codes(probe, 'transport_fallback')   # managed: the executor serves, and says so
        assert probe.call_load(trajectory_to_msg(default_trajectory(load_robot(str(robot))), 'test',
                                                 'cdpr_base')).accepted
        probe.spin_for(1.0)
        assert not states or max(s.tick for s in states) == 0       # an inactive plant: time has not started
        for node in NODES:
            assert _transition(probe, names[node], Transition.TRANSITION_ACTIVATE)
        assert probe.spin_for(60.0, until=lambda: states and max(s.tick for s in states) >= 300)
        # deactivating the controller brakes the plant: its last command asks, the lockstep plant waits
        assert _transition(probe, names['pid_controller'], Transition.TRANSITION_DEACTIVATE)
        assert probe.spin_for(10.0, until=lambda: _codes(probe, 'brakes_asked', 'elastic_plant'))
        assert _codes(probe, 'controller_inactive', 'pid_controller')
        assert probe.spin_for(10.0, until=lambda: _codes(probe, 'waiting_for_command', 'elastic_plant'))
        waited = _codes(probe, 'waiting_for_command', 'elastic_plant')[-1].message
        assert 'asked for the brakes' in waited, waited
        held = max(s.tick for s in states)
        probe.spin_for(1.0)
        assert max(s.tick for s in states) == held           # braked, the lockstep time waits
        # (at most the tick after the brake command was stepped braked: in free-run the drums stop on the
        # brakes until the controller commands again, tests/test_lifecycle.py)
        assert {s.tick for s in states if s.braked} <= {held}
        # activating it rejoins, and time goes on
        assert _transition(probe, names['pid_controller'], Transition.TRANSITION_ACTIVATE)
        assert probe.spin_for(30.0, until=lambda: _codes(probe, 'rejoined', 'pid_controller'))
        assert probe.spin_for(30.0, until=lambda: max(s.tick for s in states) >= held + 200)
        assert probe.spin_for(10.0, until=lambda: _codes(probe, 'brakes_released', 'elastic_plant'))
        # cleanup destroys what configure made; configure builds it again
        ctl = names['pid_controller']
        assert _transition(probe, ctl, Transition.TRANSITION_DEACTIVATE)
        assert _transition(probe, ctl, Transition.TRANSITION_CLEANUP)
        assert _state(probe, ctl) == State.PRIMARY_STATE_UNCONFIGURED
        assert _transition(probe, ctl, Transition.TRANSITION_CONFIGURE)
        assert _state(probe, ctl) == State.PRIMARY_STATE_INACTIVE
        assert _transition(probe, ctl, Transition.TRANSITION_INACTIVE_SHUTDOWN)
        assert _state(probe, ctl) == State.PRIMARY_STATE_FINALIZED
        assert group.dead() is None, group.dead().last_lines()
    probe.destroy_node()
