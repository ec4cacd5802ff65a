"""Every cdpr_msgs message and service crosses a real process boundary over real topics."""

import time
from pathlib import Path

import pytest

rclpy = pytest.importorskip('rclpy')
from ament_index_python.packages import get_package_share_directory  # noqa: E402
from conftest import HELPERS  # noqa: E402
from rclpy.qos import QoSProfile, ReliabilityPolicy  # noqa: E402

from cdpr_bringup_scripts.processes import NodeGroup  # noqa: E402
from cdpr_msgs import msg, srv  # noqa: E402

pytestmark = pytest.mark.ros_process      # DDS entities in the test: a forked child (conftest)


def _samples():
    stamp = {'sec': 12, 'nanosec': 345}
    out = {
        'EndEffectorSample': msg.EndEffectorSample(
            tick=7, pose=[0.1, 0.2, 0.3], twist=[0.0, 0.0, 0.5], acceleration=[0.0, 0.0, 1.0]
        ),
        'Trajectory': msg.Trajectory(
            name='line',
            dof=3,
            sample_period=0.001,
            poses=[0.0] * 3 + [0.1] * 3,
            twists=[0.0] * 6,
            accelerations=[0.0] * 6,
        ),
        'FeedforwardReference': msg.FeedforwardReference(
            tick=3,
            reference_model='elasto_static',
            q_ref=[1.0, 2.0, 3.0],
            q_rg=[1.1, 2.1, 3.1],
            qd_rg=[0.0] * 3,
            qdd_rg=[0.5] * 3,
            zeta_rg=[-0.1] * 3,
            zeta_f=[0.01] * 3,
            tensions=[2.0, 3.0, 4.0],
            feasible=True,
        ),
        'TorqueCommand': msg.TorqueCommand(
            tick=9, torque=[-0.2, -0.3, -0.1], saturated=[False, True, False], saturation_count=4
        ),
        'ActuatorState': msg.ActuatorState(
            tick=9, position=[40.0, 41.0, 42.0], velocity=[0.1, 0.2, 0.3], applied_torque=[-0.2] * 3
        ),
        'PlantState': msg.PlantState(
            tick=9,
            pose=[0.3, 0.0, 0.6],
            twist=[0.0] * 3,
            tensions=[3.0, 2.5, 4.3],
            elongations=[0.004, 0.003, 0.005],
            unstrained_lengths=[2.3, 2.4, 2.1],
            slack=[False] * 3,
        ),
        'PlantStateChunk': msg.PlantStateChunk(
            tick=9,
            joint_position=[40.0, 41.0, 42.0, 40.1, 41.1, 42.1],
            pose=[0.3, 0.0, 0.6, 0.31, 0.0, 0.6],
            slack=[False, True, False, False, False, False],
            braked=[False, True],
        ),
        'TorqueCommandChunk': msg.TorqueCommandChunk(
            tick=[11, 12],
            torque=[-0.2, 0.1, 0.3, -0.21, 0.11, 0.31],
            saturated=[False, True, False, False, False, False],
            saturation_count=[0, 1],
            safe_stop=[False, True],
            source='/cdpr/pid_controller',
        ),
        'ReferenceRequest': msg.ReferenceRequest(present=40, needed=57),
        'ControllerState': msg.ControllerState(tick=13, phase='rejoining', q_ref=[40.0, 41.0, 42.0],
                                               q=[39.9, 41.0, 42.1], error=[0.1, 0.0, -0.1],
                                               max_abs_error=0.12),
        'Status': msg.Status(
            node='/cdpr/feedforward',
            level=msg.Status.ERROR,
            code='trajectory_rejected',
            message='sample 12: cable 1 below tension_min',
            tick=12,
        ),
    }
    for m in out.values():
        if hasattr(m, 'header'):
            m.header.stamp.sec, m.header.stamp.nanosec = stamp['sec'], stamp['nanosec']
            m.header.frame_id = 'cdpr_base'
    return out


def _fields(m):
    return {name: (list(v) if hasattr(v, '__len__') and not isinstance(v, str) else v)
            for name, v in ((n, getattr(m, n)) for n in m.get_fields_and_field_types() if n != 'header')}


def test_every_message_and_service_round_trips_through_another_process(ros_context, python):
    group = NodeGroup()
    echo = group.start_command([python, str(HELPERS / 'echo_node.py')], 'echo_node')
    node = rclpy.create_node('cdpr_test_client')
    try:
        qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        samples = _samples()
        share = Path(get_package_share_directory('cdpr_msgs')) / 'msg'
        assert set(samples) == {p.stem for p in share.glob('*.msg')}      # every message, none left out
        received = {}
        pubs = {}
        for name, m in samples.items():
            cls = type(m)
            pubs[name] = node.create_publisher(cls, f'in/{name}', qos)
            node.create_subscription(
                cls, f'out/{name}', lambda x, name=name: received.setdefault(name, x), qos
            )
        deadline = time.monotonic() + 30.0
        while len(received) < len(samples) and time.monotonic() < deadline:
            assert echo.proc.poll() is None, echo.last_lines()
            for name, m in samples.items():
                if name not in received:
                    pubs[name].publish(m)
            rclpy.spin_once(node, timeout_sec=0.1)
        assert set(received) == set(samples)
        for name, m in samples.items():
            assert _fields(received[name]) == _fields(m), name
            if hasattr(m, 'header'):
                assert (
                    received[name].header.frame_id == 'cdpr_base'
                    and received[name].header.stamp.nanosec == 345
                )

        load = node.create_client(srv.LoadTrajectory, 'load_trajectory')
        setm = node.create_client(srv.SetReferenceModel, 'set_reference_model')
        assert load.wait_for_service(timeout_sec=20.0) and setm.wait_for_service(timeout_sec=20.0)
        fut = load.call_async(srv.LoadTrajectory.Request(trajectory=samples['Trajectory']))
        rclpy.spin_until_future_complete(node, fut, timeout_sec=10.0)
        assert fut.result().accepted and fut.result().message == 'line:6'
        assert fut.result().min_tension == pytest.approx(0.3)
        fut = setm.call_async(srv.SetReferenceModel.Request(model='elasto_dynamic'))
        rclpy.spin_until_future_complete(node, fut, timeout_sec=10.0)
        assert fut.result().success and fut.result().message == 'elasto_dynamic'
    finally:
        node.destroy_node()
        group.stop()


def test_per_tick_inputs_are_reliable_in_lockstep_and_best_effort_in_free_run():
    from cdpr_ros.qos import CONTROL, per_tick_input
    assert per_tick_input('lockstep') == CONTROL
    free = per_tick_input('free_run')
    assert free.reliability == ReliabilityPolicy.BEST_EFFORT and free.depth >= 1
    with pytest.raises(ValueError, match='not a valid Mode'):
        per_tick_input('freerun')


@pytest.mark.wall_clock
def test_a_free_run_reader_matches_the_reliable_per_tick_writers(ros_context):
    # the writers stay reliable (recorders get every tick); a best-effort reader must still match them
    from cdpr_ros.qos import CONTROL, per_tick_input
    node = rclpy.create_node('cdpr_test_qos_match')
    try:
        got = []
        node.create_subscription(msg.ActuatorState, 'qos_match', got.append, per_tick_input('free_run'))
        pub = node.create_publisher(msg.ActuatorState, 'qos_match', CONTROL)
        deadline = time.monotonic() + 20.0
        while not got and time.monotonic() < deadline:
            pub.publish(msg.ActuatorState(tick=1))
            rclpy.spin_once(node, timeout_sec=0.05)
        assert got and pub.get_subscription_count() == 1
    finally:
        node.destroy_node()


def test_the_executor_never_serves_a_hot_path_subscription_and_the_hot_path_takes_it(ros_context):
    # per-tick messages are the hot path's: the executor neither wakes up for them nor takes them
    from rclpy.executors import SingleThreadedExecutor

    from cdpr_ros.hot_path import HotPathGroup, hot_group
    from cdpr_ros.polling import take_waiting
    from cdpr_ros.qos import CONTROL
    assert hot_group(False) is None and isinstance(hot_group(True), HotPathGroup)
    node = rclpy.create_node('cdpr_test_hot_group')
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    try:
        by_executor, plain = [], []
        hot = node.create_subscription(msg.ActuatorState, 'hot_group', by_executor.append, CONTROL,
                                       callback_group=hot_group(True))
        node.create_subscription(msg.ActuatorState, 'hot_group', plain.append, CONTROL)
        pub = node.create_publisher(msg.ActuatorState, 'hot_group', CONTROL)
        deadline = time.monotonic() + 20.0
        while pub.get_subscription_count() < 2 and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        for tick in range(3):
            pub.publish(msg.ActuatorState(tick=tick))
        while len(plain) < 3 and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        assert [m.tick for m in plain] == [0, 1, 2]          # the same messages reached the other one
        assert by_executor == []
        assert [m.tick for m, _ in take_waiting(hot)] == [0, 1, 2]
    finally:
        executor.shutdown()
        node.destroy_node()


def test_in_a_composition_a_message_reaches_in_process_readers_once_and_others_over_dds(ros_context):
    # cdpr_ros.intra: the bus hands the object over; DDS carries it only while someone else listens
    from rclpy.serialization import deserialize_message

    from cdpr_ros import intra
    from cdpr_ros.hot_path import HotPath, hot_group
    from cdpr_ros.polling import take_waiting
    from cdpr_ros.qos import CONTROL
    intra.activate()                      # this test runs in its own forked process (conftest)
    a, b, c = (rclpy.create_node(f'cdpr_test_bus_{n}') for n in ('pub', 'sub', 'outside'))
    try:
        pub = intra.offer(a, a.create_publisher(msg.ActuatorState, '/bus_test', CONTROL))
        sub = b.create_subscription(msg.ActuatorState, '/bus_test', lambda m: None, CONTROL,
                                    callback_group=hot_group(True))
        path = HotPath(b, [(sub, lambda batch: None)])
        outside = []
        c.create_subscription(msg.ActuatorState, '/bus_test', outside.append, CONTROL)
        deadline = time.monotonic() + 20.0
        while pub.get_subscription_count() < 2 and time.monotonic() < deadline:
            time.sleep(0.01)
        bus = intra.active()
        bus.refresh(time.monotonic())
        side = path.entries[0][2]
        sent = msg.ActuatorState(tick=1)
        intra.publish(pub, sent)
        # the object in-process, its bytes to DDS; those are compared as messages: a serialisation's
        # alignment padding is whatever the buffer held, so two serialisations of one message may differ
        assert list(side.queue) == [sent] and [c.number for c in side.copies] == [1]
        written = side.copies[0].data
        assert deserialize_message(written, msg.ActuatorState) == sent
        while not outside and time.monotonic() < deadline:
            rclpy.spin_once(c, timeout_sec=0.05)
        assert [m.tick for m in outside] == [1]
        copies = []
        while not copies and time.monotonic() < deadline:
            copies = take_waiting(sub, raw=True)                          # serialized: not deserialised
        assert [m for m, _ in copies] == [written]
        assert bus.from_outside(side, copies) == [] and not side.copies
        foreign = c.create_publisher(msg.ActuatorState, '/bus_test', CONTROL)     # not on the bus
        while foreign.get_subscription_count() < 1 and time.monotonic() < deadline:
            time.sleep(0.01)
        foreign.publish(msg.ActuatorState(tick=7))
        taken = []
        while not taken and time.monotonic() < deadline:
            taken = take_waiting(sub, raw=True)
        assert [m.tick for m in bus.from_outside(side, taken)] == [7]     # deserialised, not a copy
        # An outside message byte for byte the same as a copy the bus still awaits (its copy lost, as to a
        # best-effort reader), the second of its writer as the copy is the bus writer's second, is heard:
        # it was not written in the bus's call. By its bytes alone it was taken for the copy and dropped.
        same = msg.ActuatorState(tick=3)
        intra.publish(pub, same)
        assert [c.number for c in side.copies] == [2]
        assert deserialize_message(side.copies[0].data, msg.ActuatorState) == same
        lost = []
        while not lost and time.monotonic() < deadline:
            lost = take_waiting(sub, raw=True)                       # the copy, not handed to the bus
        foreign.publish(lost[0][0])                          # the copy's bytes, padding and all
        taken = []
        while not taken and time.monotonic() < deadline:
            taken = take_waiting(sub, raw=True)
        assert taken[0][0] == lost[0][0] and taken[0][1]['publication_sequence_number'] == 2
        assert [m.tick for m in bus.from_outside(side, taken)] == [3] and len(side.copies) == 1
        intra.publish(pub, msg.ActuatorState(tick=4))                # its copy arrives: the lost one goes
        taken = []
        while not taken and time.monotonic() < deadline:
            taken = take_waiting(sub, raw=True)
        assert bus.from_outside(side, taken) == [] and not side.copies
        assert [m.tick for m in path.pending(sub)] == [1, 3, 4]           # the bus's own, once each
        assert path.pending(sub) == []
        c.destroy_node()
        while (a.count_subscribers('/bus_test') > 1 or pub.get_subscription_count() > 1) and \
                time.monotonic() < deadline:
            time.sleep(0.01)
        bus.refresh(time.monotonic())
        intra.publish(pub, msg.ActuatorState(tick=2))
        assert not side.copies and [m.tick for m in path.pending(sub)] == [2]
        time.sleep(0.5)
        assert take_waiting(sub) == []       # nobody outside the bus: the middleware carried nothing
    finally:
        a.destroy_node()
        b.destroy_node()


def test_readers_answer_from_the_last_look_until_its_period_has_passed(ros_context):
    # the 1 kHz nodes ask "has it a reader?" of the middleware once a period, not once a tick
    from cdpr_ros.qos import CONTROL
    from cdpr_ros.readers import Readers
    with pytest.raises(ValueError, match='period must be >= 0'):
        Readers(None, float('nan'))  # type: ignore[arg-type]
    node = rclpy.create_node('cdpr_test_readers')
    try:
        pub = node.create_publisher(msg.ActuatorState, 'readers', CONTROL)
        readers = Readers(pub, period=10.0)
        assert readers.any(100.0) is False                   # looked: nobody
        node.create_subscription(msg.ActuatorState, 'readers', lambda _: None, CONTROL)
        deadline = time.monotonic() + 20.0
        while pub.get_subscription_count() < 1 and time.monotonic() < deadline:
            time.sleep(0.01)
        assert pub.get_subscription_count() == 1
        assert readers.any(109.9) is False                   # the last look's answer, within its period
        assert readers.any(110.0) is True                    # a new look
    finally:
        node.destroy_node()


def test_a_hot_path_tick_takes_what_arrived_before_it_when_the_previous_tick_overran(ros_context):
    # A free-run plant's tick applies the newest command that arrived before it: one that came while the
    # previous tick was still publishing (its markers, every 50 ticks) was applied a tick late.
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor

    from cdpr_ros.hot_path import HotPath, hot_group, spin_together
    from cdpr_ros.qos import CONTROL
    period = 0.02                                  # s
    node = rclpy.create_node('cdpr_test_hot_tick')
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    try:
        got, seen = [], []
        sub = node.create_subscription(msg.ActuatorState, 'hot_tick', lambda _: None, CONTROL,
                                       callback_group=hot_group(True))
        pub = node.create_publisher(msg.ActuatorState, 'hot_tick', CONTROL)
        deadline = time.monotonic() + 20.0
        while pub.get_subscription_count() < 1 and time.monotonic() < deadline:
            time.sleep(0.01)

        def tick():
            seen.append(len(got))                  # messages handed over before this tick
            if len(seen) == 1:
                pub.publish(msg.ActuatorState(tick=1))
                time.sleep(1.5 * period)           # overran: the next tick is due as this one ends
            elif len(seen) == 3:
                rclpy.shutdown()
        path = HotPath(node, [(sub, got.extend)], period=period, periodic=tick)
        path.start_periodic()
        with pytest.raises(ExternalShutdownException):
            spin_together([path], executor)
        assert seen == [0, 1, 1] and [m.tick for m in got] == [1]
    finally:
        executor.shutdown()
        node.destroy_node()
