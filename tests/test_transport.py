"""The transport switch: the fast path runs where it was built for, else stock rclpy, said on status."""

import pytest

from cdpr_ros.transport import BUILT_FOR, Transport, fast_path_problem, select

JAZZY = {'rclpy': '7.1.5', 'rosidl-parser': '4.6.6'}


def test_the_fast_path_runs_on_the_versions_and_layouts_it_was_built_for():
    assert fast_path_problem() is None                                  # this machine: Jazzy wheels
    assert select(Transport.FAST, JAZZY) == (Transport.FAST, '')
    unknown = {'rclpy': None, 'rosidl-parser': None}                   # an apt install: the probes decide
    assert select(Transport.FAST, unknown) == (Transport.FAST, '')
    assert select(Transport.RCLPY) == (Transport.RCLPY, '')             # asked for: no check


@pytest.mark.parametrize('name, version', [('rclpy', '9.0.2'), ('rosidl-parser', '4.9.0')])
def test_another_version_falls_back_to_rclpy_naming_it(name, version):
    transport, why = select(Transport.FAST, {**JAZZY, name: version})
    assert transport is Transport.RCLPY
    assert why == f'{name} {version} is not a version the fast path was built for ({BUILT_FOR[name][0]})'


@pytest.mark.ros_process            # DDS entities in the test: a forked child (conftest)
def test_a_node_on_a_version_it_was_not_built_for_runs_on_rclpy_and_says_so(ros_context, monkeypatch):
    # the version faked, the rest real: the controller's hot path is not built and it says why on status
    import rclpy

    from cdpr_controller.pid_controller_node import PidControllerNode
    from cdpr_msgs.msg import Status
    from cdpr_ros import transport
    from cdpr_ros.qos import STATUS_MONITOR
    monkeypatch.setattr(transport, 'installed_versions', lambda: {**JAZZY, 'rclpy': '9.0.2'})
    seen = []
    watch = rclpy.create_node('cdpr_test_transport_watch')
    watch.create_subscription(Status, '/status', seen.append, STATUS_MONITOR)
    node = PidControllerNode()
    try:
        assert not node.fast and node.hot_path is None
        for _ in range(100):
            rclpy.spin_once(watch, timeout_sec=0.05)
            if any(s.code == 'transport_fallback' for s in seen):
                break
        fallback = [s for s in seen if s.code == 'transport_fallback']
        assert fallback and fallback[0].level == Status.WARN
        assert fallback[0].message == ('transport fast refused: rclpy 9.0.2 is not a version the fast path '
                                       'was built for (7.1); running on rclpy')
    finally:
        node.destroy_node()
        watch.destroy_node()
