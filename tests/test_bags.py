"""Bags: a ROS run recorded to MCAP, read back, replayed, killed and repaired, analysed from the bag alone."""

import json
import os
import signal
import subprocess
import time

import numpy as np
import pytest
import rclpy
from conftest import experiment_json
from free_run_robot import free_run_robot
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.rosbag2 import Reader

from cdpr_bringup_scripts.bag_io import custom_data, mcap_file, read_messages, repair_bag, typestore
from cdpr_bringup_scripts.processes import NodeGroup, executable, ros_args
from cdpr_bringup_scripts.progress import RecordingProgress, bag_complete
from cdpr_bringup_scripts.recorder import message_class, records
from cdpr_msgs.action import FollowPath
from cdpr_msgs.msg import PlantStateChunk, Status
from cdpr_ros.qos import CONTROL
from cdpr_ros.status import figures
from cdpr_ros.ticks import message_ticks


def _ticks(bag, topic):
    """The ticks of a chunk topic's samples in a bag, in the order recorded."""
    return [t for _, msgtype, _, m in read_messages(bag, {topic}) for t in message_ticks(msgtype, m)]


@pytest.fixture(scope='module')
def recorded(tmp_path_factory):
    root = tmp_path_factory.mktemp('bags')
    motion = root / 'short.yaml'
    motion.write_text('start: [0.299, -0.047, 0.623]\nsettle: 0.5\n'
                      'segments:\n  - {goal: [0.299, -0.047, 0.923], duration: 1.0, pause: 0.5}\n')
    results = experiment_json('--backend', 'ros', '--models', 'elasto_static', '--trajectory', str(motion),
                              '--namespace', '/bagtest', '--record', str(root / 'rec'),
                              '--out', str(root / 'out'))
    return root / 'rec' / 'elasto_static', results, motion


def test_bag_layout_is_rosbag2_mcap(recorded):
    bag, _, _ = recorded
    meta = (bag / 'metadata.yaml').read_text()
    assert 'version: 9' in meta and 'storage_identifier: mcap' in meta
    with open(mcap_file(bag), 'rb') as f:
        reader = make_reader(f)
        header = reader.get_header()
        summary = reader.get_summary()
        assert header.profile == 'ros2'
        assert {s.encoding for s in summary.schemas.values()} == {'ros2msg'}
        assert {c.message_encoding for c in summary.channels.values()} == {'cdr'}
        for c in summary.channels.values():
            assert 'offered_qos_profiles' in c.metadata and c.metadata['topic_type_hash'].startswith(
                'RIHS01_'
            )
        plant = next(s for s in summary.schemas.values() if s.name == 'cdpr_msgs/msg/PlantStateChunk')
        assert b'MSG: std_msgs/Header' in plant.data          # nested definitions included
        names = [m.name for m in reader.iter_metadata()]
        assert 'rosbag2' in names and 'cdpr_run' in names
    assert custom_data(bag)['model'] == 'elasto_static'


def test_rosbags_and_mcap_readers_agree(recorded):
    bag, _, _ = recorded
    counts_rb, first_rb = {}, {}
    store = typestore()
    with Reader(bag) as reader:
        for conn, _, raw in reader.messages():
            counts_rb[conn.topic] = counts_rb.get(conn.topic, 0) + 1
            if conn.topic.endswith('plant_state_chunk') and conn.topic not in first_rb:
                first_rb[conn.topic] = store.deserialize_cdr(raw, conn.msgtype)
    counts_mc, first_mc = {}, {}
    with open(mcap_file(bag), 'rb') as f:
        for _, channel, _, decoded in make_reader(
            f, decoder_factories=[DecoderFactory()]
        ).iter_decoded_messages():
            counts_mc[channel.topic] = counts_mc.get(channel.topic, 0) + 1
            if channel.topic.endswith('plant_state_chunk') and channel.topic not in first_mc:
                first_mc[channel.topic] = decoded
    assert counts_rb == counts_mc
    # every tick, none dropped (tick 0 is repeated while the plant waits for its start), in chunks:
    # the 1 kHz topics themselves are not recorded by default
    assert not {'/bagtest/plant_state', '/bagtest/actuator_state', '/bagtest/torque_command'} & set(counts_rb)
    ticks = _ticks(bag, '/bagtest/plant_state_chunk')
    assert set(ticks) == set(range(2001)) and ticks[-2001:] == list(range(2001))
    assert set(_ticks(bag, '/bagtest/torque_command_chunk')) == set(range(2001))
    a, b = first_rb['/bagtest/plant_state_chunk'], first_mc['/bagtest/plant_state_chunk']
    assert a.tick == b.tick == 0
    assert np.allclose(a.pose, b.pose, rtol=0, atol=0) and np.allclose(a.tensions, b.tensions, rtol=0, atol=0)


def test_metrics_from_the_bag_equal_the_live_run(recorded, tmp_path):
    bag, live, _ = recorded
    proc = subprocess.run(['cdpr-analyze', str(bag), '--json', '--csv', str(tmp_path / 'csv')],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    from_bag = json.loads(proc.stdout)['models']['elasto_static']
    assert from_bag == live['models']['elasto_static']
    # the live run's results.json also says how fast it ran: ticks 1 .. its count after tick 0
    timing = live['timing']['elasto_static']
    assert set(_ticks(bag, '/bagtest/plant_state_chunk')) == set(range(timing['ticks'] + 1))
    assert timing['real_time_factor'] > 0 and timing['wall_s'] > 0 and timing['latency_p99_us'] > 0
    assert set(timing['cpu_s']) == {'recorder', 'elastic_plant', 'pid_controller', 'feedforward',
                                    'trajectory_publisher'}
    # chunks are exported a row per tick
    table = (tmp_path / 'csv' / 'bagtest__plant_state_chunk.csv').read_text().splitlines()
    assert len(table) == 1 + len(_ticks(bag, '/bagtest/plant_state_chunk'))
    assert table[0].split(',')[:2] == ['log_time_ns', 'tick'] and 'pose[2]' in table[0].split(',')
    assert [int(row.split(',')[1]) for row in table[1:]] == _ticks(bag, '/bagtest/plant_state_chunk')
    commands = (tmp_path / 'csv' / 'bagtest__torque_command_chunk.csv').read_text().splitlines()
    assert len(commands) == 1 + len(_ticks(bag, '/bagtest/torque_command_chunk'))


@pytest.mark.ros_process
def test_replay_republishes_into_a_subscriber(recorded):
    bag, _, _ = recorded
    rclpy.init()
    node = rclpy.create_node('cdpr_test_replay_sink')
    got = []
    node.create_subscription(PlantStateChunk, '/bagtest/plant_state_chunk', got.append, CONTROL)
    try:
        with NodeGroup() as group:
            group.start(
                'cdpr_bringup_scripts',
                'replay',
                [str(bag), '--rate', '5', '--topics', '/bagtest/plant_state_chunk', '--wait-for-subscribers',
                 *ros_args()],
            )
            deadline = time.monotonic() + 60
            recorded_ticks = [m.tick for _, _, _, m in read_messages(bag, {'/bagtest/plant_state_chunk'})]
            while len(got) < len(recorded_ticks) and time.monotonic() < deadline:
                rclpy.spin_once(node, timeout_sec=0.05)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    assert [m.tick for m in got] == recorded_ticks
    last = [m for _, _, _, m in read_messages(bag, {'/bagtest/plant_state_chunk'})][-1]
    assert 2000 in range(last.tick, last.tick + len(last.braked))       # the run's last tick
    assert list(got[-1].pose) == list(last.pose)


def test_replay_names_a_topic_not_in_the_bag_and_one_nobody_subscribes_to(recorded):
    bag, _, _ = recorded
    replay = [str(executable('cdpr_bringup_scripts', 'replay')), str(bag)]
    proc = subprocess.run([*replay, '--topics', '/bagtest/plant_state_chunk', '/bagtest/nope', *ros_args()],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2 and 'no topic /bagtest/nope in the bag' in proc.stderr, proc.stderr
    proc = subprocess.run([*replay, '--topics', '/bagtest/plant_state_chunk', '--wait-for-subscribers', '1',
                           *ros_args()], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 3, proc.stderr
    assert 'no subscriber within 1.0 s on /bagtest/plant_state_chunk: nothing replayed' in proc.stderr


@pytest.mark.ros_process
@pytest.mark.wall_clock
def test_sigkill_loses_at_most_the_open_chunk_and_repair_restores_the_bag(ros_context, tmp_path):
    from cdpr_msgs.msg import Status
    from cdpr_ros.qos import STATUS_MONITOR
    bag = tmp_path / 'killed'
    # CREATOR at a 4 ms loop: at 1 ms five processes and a per-tick recording load 2 cores by themselves,
    # and beside the tests without ROS at the start of a fresh clone's session this took 76 s (2026-12-22)
    robot = {'robot': str(free_run_robot(tmp_path))}
    watch = rclpy.create_node('cdpr_test_killbag_watch')
    progress = []         # the recorder's 'recording' reports
    watch.create_subscription(Status, '/killbag/status', lambda s: progress.append(
        RecordingProgress.from_figures(figures(s))) if s.code == 'recording' else None, STATUS_MONITOR)
    with NodeGroup() as group:
        group.start('cdpr_sim', 'elastic_plant', ros_args('/killbag', {**robot, 'end_time': 0.0,
                                                                       'mode': 'free_run'}))
        group.start(
            'cdpr_controller',
            'pid_controller',
            ros_args('/killbag', {**robot, 'use_sim_time': True, 'mode': 'free_run'}),
        )
        group.start(
            'cdpr_feedforward',
            'feedforward',
            ros_args('/killbag', {**robot, 'use_sim_time': True, 'reference_model': 'rigid'}),
        )
        group.start('cdpr_feedforward', 'trajectory_publisher',
                    ros_args('/killbag', {**robot, 'use_sim_time': True}))
        rec = group.start(
            'cdpr_bringup_scripts',
            'recorder',
            ros_args(
                '/killbag',
                # the 1 kHz topics too: many small messages
                {'output': str(bag), 'chunk_size': 65536, 'run_info': json.dumps({'purpose': 'kill test'}),
                 'per_tick': True},
            ),
        )
        # killed once 3 s of the loop (750 ticks) are recorded (by its counts, not a fixed time: the start
        # takes longer on a loaded machine; the latched trajectory alone is 4 chunks)
        deadline = time.monotonic() + 120.0
        while not progress or progress[-1].messages.get('/killbag/plant_state', 0) < 750:
            assert time.monotonic() < deadline and group.dead() is None, rec.last_lines()
            rclpy.spin_once(watch, timeout_sec=0.05)
        watch.destroy_node()
        os.killpg(rec.proc.pid, signal.SIGKILL)
        rec.proc.wait(timeout=5)
    assert not (bag / 'metadata.yaml').exists()          # the recorder had no chance to finish
    size = mcap_file(bag).stat().st_size
    assert size > 65536
    report = repair_bag(bag)
    assert not report['complete_before']
    kept = report['messages']['/killbag/plant_state']
    assert kept > 100
    with Reader(bag) as reader:                       # a complete bag again, for every reader
        counts = {c.topic: c.msgcount for c in reader.connections}
    assert counts['/killbag/plant_state'] == kept
    assert custom_data(bag)['purpose'] == 'kill test'
    with open(mcap_file(bag), 'rb') as f:
        ticks = [
            m.sequence for _, c, m in make_reader(f).iter_messages() if c.topic == '/killbag/plant_state'
        ]
    assert ticks == list(range(kept))                  # a gap-free prefix survived


def test_models_run_two_at_a_time_each_in_its_own_domain_with_the_offline_results(recorded, tmp_path):
    _, _, motion = recorded
    common = ('--models', 'rigid,elasto_static', '--trajectory', str(motion), '--no-plots')
    offline = experiment_json(*common, '--out', str(tmp_path / 'offline'))
    rec = tmp_path / 'rec'
    ros = experiment_json(*common, '--backend', 'ros', '--composed', '--ros-jobs', '2',
                          '--namespace', '/jobs', '--record', str(rec), '--out', str(tmp_path / 'ros'))
    for model in ('rigid', 'elasto_static'):
        numbers = {k: v for k, v in offline['models'][model].items() if isinstance(v, float)}
        assert numbers and {k: ros['models'][model][k] for k in numbers} == pytest.approx(numbers, abs=1e-9)
        # each bag holds its own plant's clock alone: a second plant in the domain would interleave its own
        clock = [m.clock.sec + m.clock.nanosec * 1e-9
                 for _, _, _, m in read_messages(rec / model, {'/clock'})]
        assert clock and clock == sorted(clock), model
        ticks = _ticks(rec / model, '/jobs/plant_state_chunk')
        assert ticks == sorted(ticks) and set(ticks) == set(range(ros['timing'][model]['ticks'] + 1)), model


def test_a_bag_is_complete_once_its_states_stop_growing_hold_every_tick_and_the_trajectory_is_in():
    def report(states, commands, trajectory=1, status=7, chunks=True):
        suffix = '_chunk' if chunks else ''
        progress = RecordingProgress(
            # tick 0 alone, then ticks 1.. in chunks of 100
            {f'/r/plant_state{suffix}': 1 + (-(-states // 100) if chunks else states),
             f'/r/torque_command{suffix}': commands, '/r/desired_trajectory': trajectory,
             '/r/status': status},
            {f'/r/plant_state{suffix}': states, f'/r/torque_command{suffix}': commands},
        )
        return RecordingProgress.from_figures(progress.values())        # as a status carries it

    for chunks in (True, False):
        def two(first, second, chunks=chunks):
            return [report(*first, chunks=chunks), report(*second, chunks=chunks)]

        assert bag_complete(two((99, 99), (99, 99, 1, 8)), '/r/', 100)     # the recorder's status grew
        assert not bag_complete(two((99, 99), (99, 99))[:1], '/r', 100)    # one report only
        assert not bag_complete(two((0, 0), (99, 99)), '/r', 100)          # still growing
        assert not bag_complete(two((98, 98), (98, 98)), '/r', 100)        # a tick missing
        assert not bag_complete(two((99, 99, 0), (99, 99, 0)), '/r', 100)  # no trajectory yet
        assert not bag_complete(two((99, 98), (99, 98)), '/r', 100)        # a command missing
        # free-run: the controller skips states, so only the plant's ticks
        assert bag_complete(two((99, 40), (99, 60)), '/r', 100, every_command=False)


def test_the_recorder_records_every_topic_of_its_namespace_and_the_1khz_ones_only_through_chunks():
    ns = '/cdpr'
    assert records('/cdpr/plant_state_chunk', 'cdpr_msgs/msg/PlantStateChunk', ns, [], False)
    assert records('/clock', 'rosgraph_msgs/msg/Clock', ns, [], False)
    assert records('/cdpr/joint_states', 'sensor_msgs/msg/JointState', ns, [], False)     # a foreign robot's
    for name, type_name in (('plant_state', 'PlantState'), ('actuator_state', 'ActuatorState'),
                            ('torque_command', 'TorqueCommand')):
        assert not records(f'/cdpr/{name}', f'cdpr_msgs/msg/{type_name}', ns, [], False)
        assert records(f'/cdpr/{name}', f'cdpr_msgs/msg/{type_name}', ns, [], True)
        assert records(f'/cdpr/{name}', f'cdpr_msgs/msg/{type_name}', ns, [f'/cdpr/{name}'], False)  # listed
    assert not records('/other/status', 'cdpr_msgs/msg/Status', ns, [], True)           # another namespace
    assert not records('/cdpr/rosout', 'rcl_interfaces/msg/Log', ns, [], True)
    assert not records('/parameter_events', 'rcl_interfaces/msg/ParameterEvent', '/', [], True)
    assert not records('/cdpr/status', 'cdpr_msgs/msg/Status', ns, ['/cdpr/markers'], True)   # not listed
    feedback = ('/cdpr/follow_path/_action/feedback', 'cdpr_msgs/action/FollowPath_FeedbackMessage')
    assert not records(*feedback, ns, [], True)                                            # hidden
    assert records(*feedback, ns, [feedback[0]], False)                                    # unless listed
    assert message_class(feedback[1]) is FollowPath.Impl.FeedbackMessage
    assert message_class('cdpr_msgs/msg/Status') is Status


@pytest.mark.ros_process
def test_the_recorder_keeps_a_chunk_whose_ticks_it_cannot_read_says_so_and_counts_only_the_readable(
    ros_context, tmp_path
):
    from rclpy.serialization import serialize_message

    from cdpr_msgs.msg import Status
    from cdpr_ros.cdr import decode
    from cdpr_ros.qos import STATUS_MONITOR
    bag = tmp_path / 'odd'
    node = rclpy.create_node('cdpr_test_odd_chunks')
    seen = []
    node.create_subscription(Status, '/odd/status', seen.append, STATUS_MONITOR)
    pub = node.create_publisher(PlantStateChunk, '/odd/plant_state_chunk', CONTROL)
    good = serialize_message(PlantStateChunk(tick=0, braked=[False] * 5))
    with NodeGroup() as group:
        rec = group.start('cdpr_bringup_scripts', 'recorder', ros_args('/odd', {'output': str(bag)}))

        def report():
            reports = [RecordingProgress.from_figures(figures(s)) for s in seen if s.code == 'recording']
            return reports[-1] if reports else RecordingProgress()

        deadline = time.monotonic() + 60.0
        while report().through.get('/odd/plant_state_chunk', -1) < 4:
            assert time.monotonic() < deadline and group.dead() is None, rec.last_lines()
            pub.publish(good)                             # until the recorder has subscribed
            rclpy.spin_once(node, timeout_sec=0.1)
        pub.publish(good[:30])                            # cut inside its first array: no ticks to read
        while not [s for s in seen if s.code == 'input_rejected']:
            assert time.monotonic() < deadline and group.dead() is None, rec.last_lines()
            rclpy.spin_once(node, timeout_sec=0.1)
        rejected = next(s for s in seen if s.code == 'input_rejected')
        assert '/odd/plant_state_chunk' in rejected.message and 'unreadable' in rejected.message
        assert report().through['/odd/plant_state_chunk'] == 4
        group.stop_one(rec)
    node.destroy_node()
    with open(mcap_file(bag), 'rb') as f:
        kept = [bytes(m.data) for _, c, m in make_reader(f).iter_messages()
                if c.topic == '/odd/plant_state_chunk']
    # kept as received (the middleware pads a payload to 4 bytes)
    assert kept[-1][:30] == good[:30] and len(kept[-1]) < 34
    assert all(decode(k, PlantStateChunk) == decode(good, PlantStateChunk) for k in kept[:-1])
