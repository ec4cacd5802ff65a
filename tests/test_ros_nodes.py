"""The node set over real topics: discovery, lockstep equals offline, free-run, two robots, a killed node."""

import json
import os
import subprocess
import threading
import time
from pathlib import Path

import numpy as np
import pytest
import rclpy
import yaml
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy

from cdpr_bringup_scripts.bag_io import read_messages
from cdpr_bringup_scripts.parameters import STACK
from cdpr_bringup_scripts.processes import NodeGroup, executable, ros_args
from cdpr_bringup_scripts.ros_backend import RunFailed, run_model_ros
from cdpr_model.mechanics.robot import load_robot
from cdpr_model.mechanics.trajectory_file import load_trajectory_file
from cdpr_model.reference.scenario import SimSettings, build_scenario
from cdpr_model.simulation.plant import actuate
from cdpr_model.study.experiment import run_model
from cdpr_model.study.identify import nominal_values
from cdpr_msgs.msg import Status
from cdpr_ros.qos import STATUS_MONITOR
from cdpr_ros.status import figures
from cdpr_ros.ticks import message_ticks
from cdpr_sim.elastic_plant_node import PARAMS as PLANT_PARAMS

pytestmark = pytest.mark.ros_process  # DDS entities in the test: a forked child (conftest)

NODE_EXECUTABLES = [
    ('cdpr_feedforward', 'trajectory_publisher'),
    ('cdpr_feedforward', 'feedforward'),
    ('cdpr_controller', 'pid_controller'),
    ('cdpr_sim', 'elastic_plant'),
]


@pytest.fixture(scope='module')
def short_motion(tmp_path_factory):
    path = tmp_path_factory.mktemp('motion') / 'short.yaml'
    path.write_text(
        'start: [0.299, -0.047, 0.623]\nsettle: 0.5\n'
        'segments:\n  - {goal: [0.299, -0.047, 0.923], duration: 1.0, pause: 0.5}\n'
    )
    return path


def plant_param(name):
    return next(p.default for p in PLANT_PARAMS if p.name == name)


class StatusWatch(Node):
    def __init__(self, namespaces):
        super().__init__('cdpr_test_status_watch')
        self.seen = []
        for ns in namespaces:
            self.create_subscription(Status, f'{ns}/status', self.seen.append, STATUS_MONITOR)

    def wait_for(self, predicate, timeout, group=None):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            rclpy.spin_once(self, timeout_sec=0.05)
            if predicate(self.seen):
                return True
            if group is not None and group.dead() is not None:
                dead = group.dead()
                raise AssertionError(f'{dead.label} died: {dead.last_lines()}')
        return False


def test_every_node_executable_is_found_like_ros2_run_and_starts(ros_context):
    watch = StatusWatch(['/discovery'])
    with NodeGroup() as group:
        for package, name in NODE_EXECUTABLES:
            path = executable(package, name)
            assert path.parent.name == package and path.parent.parent.name == 'lib'
            group.start(package, name, ros_args('/discovery', {'use_sim_time': True}))

        def ready(seen):
            return {s.node for s in seen if s.code == 'ready'} >= {
                f'/discovery/{n}' for _, n in NODE_EXECUTABLES
            }

        assert watch.wait_for(ready, 60.0, group)
    assert all(n.proc.poll() is not None for n in group.nodes)
    watch.destroy_node()


# one node per process, and the four composed in one process (cdpr_bringup_scripts composed) with the
# recorder joining them (as make demo runs)
# (and the stock rclpy data path, cdpr_ros.transport)
@pytest.mark.parametrize('robot, model, composed, transport', [
    ('creator', 'elasto_dynamic', False, 'fast'), ('suspended4', 'elasto_static_consistent', True, 'fast'),
    ('creator', 'elasto_static', False, 'rclpy')])
def test_lockstep_run_equals_the_offline_loop(robot, model, composed, transport, short_motion, tmp_path):
    r = load_robot(robot)
    if robot == 'creator':
        sc = build_scenario(r, SimSettings(), load_trajectory_file(short_motion, r.control.dt_feedforward))
        motion = str(short_motion)
    else:
        sc = build_scenario(r, SimSettings())
        motion = ''
    bag = tmp_path / 'bag' if composed else None
    chosen = {'transport': transport}
    run, data = run_model_ros(sc, model, namespace=f'/eq_{robot}', trajectory_file=motion, timeout=240,
                              composed=composed, record=bag,
                              overrides={'elastic_plant': chosen, 'pid_controller': chosen})
    processes = [label.rsplit('/', 1)[1] for label in data.cpu_seconds]
    assert processes == (['composed'] if composed else [name for _, name in STACK])
    if bag is not None:                          # the bag, finished when the process stopped, has every tick
        ticks = [t for _, msgtype, _, m in read_messages(bag, {f'/eq_{robot}/plant_state_chunk'})
                 for t in message_ticks(msgtype, m)]
        assert set(ticks) == set(range(max(ticks) + 1)) and max(ticks) + 1 >= len(run.log.time)
    offline = run_model(sc, model)
    assert run.log.states.shape == offline.log.states.shape
    assert np.array_equal(run.log.states, offline.log.states)                       # bit for bit
    differ = {k: (run.metrics[k], v) for k, v in offline.metrics.items() if isinstance(v, float)
              and run.metrics[k] != v and not (np.isnan(v) and np.isnan(run.metrics[k]))}
    assert not differ, differ                                                       # to the last digit
    assert np.max(np.abs(run.log.poses(sc.plant) - offline.log.poses(sc.plant))) <= 1e-6  # m
    for key in ('error_at_tf_mm', 'max_error_mm', 'p2p_first_mm', 'min_tension_n', 'tracking_part_max_mm'):
        assert run.metrics[key] == pytest.approx(offline.metrics[key], abs=1e-3), key  # 1e-6 m


def test_lockstep_with_another_plant_robot_an_encoder_and_torque_noise_equals_the_offline_loop(short_motion,
                                                                                               tmp_path):
    """cdpr-experiment --plant-robot with the drives' measurement: the nodes still equal the offline loop.

    And cdpr-identify fits the recorded bag back to the plant's robot from the drives alone (the fit's
    rules are test_identify's; here the bag's wiring and the written robot file).
    """
    r = load_robot('creator')
    data = yaml.safe_load(Path(r.source).read_text())
    data['cable_defaults'].update(axial_rigidity=0.8 * data['cable_defaults']['axial_rigidity'], damping=5.0)
    data['actuator'].update(inertia=1.15 * data['actuator']['inertia'], viscous_friction=0.003)
    data['platform']['mass'] *= 1.05
    truth_file = tmp_path / 'true.yaml'
    truth_file.write_text(yaml.safe_dump(data))
    settings = SimSettings(encoder_counts=4096, torque_noise=0.01, noise_seed=4)
    sc = build_scenario(r, settings, load_trajectory_file(short_motion, r.control.dt_feedforward),
                        plant_robot=load_robot(str(truth_file)))
    bag = tmp_path / 'bag'
    run, _ = run_model_ros(sc, 'elasto_static_consistent', namespace='/eq_truth',
                           trajectory_file=str(short_motion), timeout=240, record=bag)
    offline = run_model(sc, 'elasto_static_consistent')
    assert np.array_equal(run.log.states, offline.log.states)                       # bit for bit
    assert run.metrics['max_error_mm'] == offline.metrics['max_error_mm']
    nominal = run_model(build_scenario(r, SimSettings(), sc.trajectory), 'elasto_static_consistent')
    assert offline.metrics['max_error_mm'] > 10 * nominal.metrics['max_error_mm']   # the mismatch is felt
    out = tmp_path / 'identified.yaml'
    done = subprocess.run(['cdpr-identify', 'fit', str(bag), '--robot', 'creator', '--out', str(out),
                           '--json'], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    report = json.loads(done.stdout)
    assert report['ticks'] == len(offline.log.states)
    assert report['sources']['measurement'].endswith('/plant_state_chunk')       # the drives' reports
    truth, fitted = nominal_values(sc.plant_robot), nominal_values(load_robot(str(out)))
    for name, p in report['parameters'].items():
        assert p['determined'] and abs(p['value'] - truth[name]) <= 3.0 * p['stderr'], (name, p, truth[name])
        if name != 'damping':                                  # the bounds: 2 %, the frictions 5 %
            assert abs(p['value'] / truth[name] - 1.0) <= (0.05 if 'friction' in name else 0.02), name
        assert fitted[name] == p['value']                      # the written file loads back to the fit
    assert report['delay_ticks']['value'] == 1
    wrong = subprocess.run(['cdpr-identify', 'fit', str(bag), '--robot', 'creator', '--out', str(out),
                            '--namespace', '/nowhere', '--force'], capture_output=True, text=True,
                           timeout=120)
    assert wrong.returncode == 2 and 'actuator_state or plant_state_chunk' in wrong.stderr
    assert nominal_values(load_robot(str(out))) == fitted            # a failed fit leaves the file alone


@pytest.mark.wall_clock
def test_free_run_completes_and_its_plant_replays_the_offline_physics_exactly(short_motion):
    r = load_robot('creator')
    sc = build_scenario(r, SimSettings(), load_trajectory_file(short_motion, r.control.dt_feedforward))
    t0 = time.monotonic()
    run, data = run_model_ros(
        sc, 'rigid', namespace='/freerun', mode='free_run', trajectory_file=str(short_motion), timeout=120
    )
    done = next(s for s in data.status if s.code == 'run_complete')
    late = int(figures(done)['late_commands'])
    assert 0 <= late < done.tick
    assert done.tick == round(2.0 / r.control.dt_feedback)
    assert time.monotonic() - t0 >= 2.0  # free-run follows the wall clock
    # Which command a free-run tick applies depends on the scheduler (a late one holds the previous
    # torque; the supervisors' rules for that are tested in simulated time). What no scheduler may
    # change: every recorded tick is the offline plant step from the tick before under the torque the
    # plant says it applied (or its brakes), to the last bit.
    plant, decel = sc.true_plant(), plant_param('brake_deceleration')
    truth = [data.truth[k] for k in range(done.tick + 1)]
    y = [np.concatenate([m.joint_position, m.joint_velocity, m.pose, m.twist]) for m in truth]
    for k in range(done.tick):
        torque = None if truth[k + 1].braked else np.array(truth[k + 1].applied_torque)
        step, applied = actuate(plant, y[k], torque, decel, r.control.dt_feedback)
        assert np.array_equal(step, y[k + 1]), (k, np.max(np.abs(step - y[k + 1])))
        assert np.array_equal(applied, truth[k + 1].applied_torque), k
    assert np.isfinite(run.metrics['error_at_tf_mm'])


def test_two_namespaced_robots_run_side_by_side(ros_context, short_motion):
    from geometry_msgs.msg import PoseStamped, TwistStamped
    from std_srvs.srv import Trigger
    watch = StatusWatch(['/left', '/right'])
    poses, twists = [], []                      # the platform's, in standard messages (pose_rate 100 Hz)
    deep = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
    watch.create_subscription(PoseStamped, '/left/platform_pose', poses.append, deep)
    watch.create_subscription(TwistStamped, '/left/platform_twist', twists.append, deep)
    with NodeGroup() as group:
        for ns, robot, motion in (('/left', 'creator', str(short_motion)), ('/right', 'suspended4', '')):
            for package, name in NODE_EXECUTABLES:
                params = {'robot': robot, 'use_sim_time': name != 'elastic_plant'}
                if name == 'elastic_plant':
                    params['end_time'] = 2.0
                    if motion:
                        params['initial_pose'] = [0.299, -0.047, 0.623]
                        params['autostart'] = False          # started once this process hears it
                if name == 'trajectory_publisher' and motion:
                    params['trajectory_file'] = motion
                group.start(package, name, ros_args(ns, params))

        def both(seen):
            return {s.node for s in seen if s.code == 'run_complete'} == {
                '/left/elastic_plant',
                '/right/elastic_plant',
            }

        # The plant repeats tick 0 (its pose and twist too) until it starts: once this process has both,
        # it is matched and hears the whole motion (a late match once missed all of it).
        assert watch.wait_for(lambda _: poses and twists, 120.0, group)
        start = watch.create_client(Trigger, '/left/start')
        assert start.wait_for_service(timeout_sec=60.0)
        future = start.call_async(Trigger.Request())
        rclpy.spin_until_future_complete(watch, future, timeout_sec=30.0)
        assert future.result() is not None and future.result().success
        assert watch.wait_for(both, 180.0, group)
        robots = {
            s.node: s.message for s in watch.seen if s.code == 'ready' and s.node.endswith('elastic_plant')
        }
        assert 'creator' in robots['/left/elastic_plant'] and 'suspended4' in robots['/right/elastic_plant']
        assert not [s for s in watch.seen if s.level >= Status.ERROR]
        watch.wait_for(lambda _: any(p.header.stamp.sec == 2 for p in poses), 10.0)   # the last one, t = 2 s
    # every 10 ticks of sim time, in the base frame; a point mass has the identity orientation
    ms = sorted({p.header.stamp.sec * 1000 + p.header.stamp.nanosec // 1_000_000 for p in poses})
    assert ms and all(m % 10 == 0 for m in ms) and min(np.diff(ms)) == 10 and ms[-1] == 2000, ms
    assert all(p.header.frame_id == 'cdpr_base' and p.pose.orientation.w == 1.0 for p in poses)
    last = max(poses, key=lambda p: p.header.stamp.sec * 10**9 + p.header.stamp.nanosec)
    assert abs(last.pose.position.z - 0.923) < 5e-3 and abs(last.pose.position.x - 0.299) < 5e-3
    assert twists and max(abs(t.twist.linear.z) for t in twists) > 0.2       # m/s: it moved up
    watch.destroy_node()


def test_killing_a_node_stops_the_bring_up_and_names_it(short_motion):
    r = load_robot('creator')
    sc = build_scenario(r, SimSettings())

    def kill_controller():     # as soon as it runs (a fixed delay could come after a fast run's end)
        pattern = 'pid_controller --ros-args -r __ns:=/killtest'
        end = time.monotonic() + 60.0
        while time.monotonic() < end:
            if subprocess.run(['pkill', '-KILL', '-f', pattern], check=False).returncode == 0:
                return
            time.sleep(0.05)

    threading.Thread(target=kill_controller, daemon=True).start()
    with pytest.raises(RunFailed, match='/killtest/pid_controller'):
        run_model_ros(sc, 'rigid', namespace='/killtest', timeout=120)
    leftovers = subprocess.run(
        ['pgrep', '-f', '__ns:=/killtest'], capture_output=True, text=True
    ).stdout.split()
    assert leftovers == []


def test_shipped_params_file_starts_the_nodes(ros_context):
    from ament_index_python.packages import get_package_share_directory

    params = os.path.join(get_package_share_directory('cdpr_bringup_scripts'), 'config', 'creator.yaml')
    watch = StatusWatch(['/paramsfile'])
    with NodeGroup() as group:
        for package, name in NODE_EXECUTABLES:
            group.start(package, name, ['--ros-args', '-r', '__ns:=/paramsfile', '--params-file', params])

        def ready(seen):
            return len({s.node for s in seen if s.code == 'ready'}) == 4

        assert watch.wait_for(ready, 60.0, group)
        assert watch.wait_for(lambda seen: any(s.code == 'trajectory_accepted' for s in seen), 60.0, group)
        assert 'model elasto_static_consistent' in next(
            s.message for s in watch.seen if s.code == 'trajectory_accepted'
        )
    watch.destroy_node()


@pytest.mark.parametrize(
    'package, name, params, expected',
    [
        (
            'cdpr_feedforward',
            'feedforward',
            {'reference_model': 'magic'},
            "parameter 'reference_model' = 'magic' is unknown",
        ),
        ('cdpr_sim', 'elastic_plant', {'substeps': -1}, "parameter 'substeps'"),
        ('cdpr_controller', 'pid_controller', {'robot': 'no_such_robot'}, "parameter 'robot': unknown robot"),
        (
            'cdpr_sim',
            'elastic_plant',
            {'initial_pose': [0.0, 0.0]},
            "parameter 'initial_pose' must be 3 finite numbers",
        ),
        ('cdpr_controller', 'pid_controller', {'interface': 'ros2_control', 'mode': 'lockstep'},
         "has no tick to wait on: it runs on the wall clock, set mode to free_run"),
        ('cdpr_sim', 'elastic_plant', {'interface': 'ros2_control', 'mode': 'free_run',
                                       'joint_names': ['winch_1', 'winch_2', 'winch_9']},
         "parameter 'joint_names': joint names ['winch_1', 'winch_2', 'winch_9'] against the robot file's "
         "['winch_1', 'winch_2', 'winch_3']: missing ['winch_3'], unknown ['winch_9']"),
    ],
)
def test_bad_parameters_stop_the_node_with_a_clear_error(package, name, params, expected):
    proc = subprocess.run(
        [str(executable(package, name)), *ros_args('/badparams', params)],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 2
    assert expected in proc.stderr + proc.stdout
    assert 'Traceback' not in proc.stderr


def test_nodes_stop_when_the_bring_up_is_killed():
    """A bring-up killed by SIGKILL (no cleanup runs) must not leave its nodes behind."""
    script = (
        "from cdpr_bringup_scripts.processes import NodeGroup, ros_args\n"
        "import time\n"
        "g = NodeGroup()\n"
        "n = g.start('cdpr_feedforward', 'trajectory_publisher', ros_args('/orphan', {}))\n"
        "print(n.proc.pid, flush=True)\n"
        "time.sleep(60)\n"
    )
    parent = subprocess.Popen([os.sys.executable, '-c', script], stdout=subprocess.PIPE, text=True)
    child = int(parent.stdout.readline())
    time.sleep(3.0)
    assert os.path.exists(f'/proc/{child}')  # the node runs
    parent.kill()
    parent.wait(timeout=10)
    end = time.monotonic() + 15.0
    while time.monotonic() < end and os.path.exists(f'/proc/{child}') and 'Z' not in _state(child):
        time.sleep(0.1)
    assert not os.path.exists(f'/proc/{child}') or 'Z' in _state(child), 'the node outlived its bring-up'


def _state(pid):
    try:
        return open(f'/proc/{pid}/stat').read().rsplit(')', 1)[1].split()[0]
    except OSError:
        return 'gone'


@pytest.mark.wall_clock
def test_lockstep_plant_names_a_best_effort_state_reader(ros_context):
    """A controller left in free_run mode reads states best effort; lockstep would stall on a lost one."""
    from cdpr_msgs.msg import ActuatorState, TorqueCommand
    from cdpr_ros.qos import CONTROL, STREAM

    watch = StatusWatch(['/lossy'])
    seen = []
    watch.create_subscription(ActuatorState, '/lossy/actuator_state', seen.append, STREAM)
    cmd = watch.create_publisher(TorqueCommand, '/lossy/torque_command', CONTROL)
    with NodeGroup() as group:
        group.start('cdpr_sim', 'elastic_plant', ros_args('/lossy', {'mode': 'lockstep', 'controller': ''}))

        # the node names travel separately from the endpoints: wait until the plant's is known here
        def known(s):
            return seen and any(
                i.node_name == 'elastic_plant'
                for i in watch.get_publishers_info_by_topic('/lossy/actuator_state')
            )

        assert watch.wait_for(known, 60.0, group)
        watch.wait_for(lambda s: False, 1.0)
        cmd.publish(TorqueCommand(tick=0, torque=list(seen[-1].applied_torque)))  # starts the run

        def warned(s):
            return any(m.code == 'lockstep_best_effort_reader' for m in s)

        assert watch.wait_for(warned, 30.0, group)
        message = next(m.message for m in watch.seen if m.code == 'lockstep_best_effort_reader')
        assert (
            '/cdpr_test_status_watch read actuator_state best effort' in message
            and 'mode:=lockstep' in message
        )
    watch.destroy_node()


def test_the_readme_by_hand_recipe_reaches_the_end_of_the_motion():
    """The four executables with the shipped params (tools/run_by_hand.py), as ``ros2 run`` starts them.

    (This once stalled at tick 201, lookahead + 1, while the feed-forward followed /clock; it now
    sends what the controller asks for: tests/test_streaming.py.)
    """
    script = Path(__file__).resolve().parent.parent / 'tools' / 'run_by_hand.py'
    proc = subprocess.run(
        [os.sys.executable, str(script), '--runs', '1', '--timeout', '150'],
        capture_output=True,
        text=True,
        timeout=240,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert 'tick 8000' in proc.stdout and '1 of 1 runs reached the end' in proc.stdout
