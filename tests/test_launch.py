"""The shipped launch file, read by the project's launcher (cdpr_bringup_scripts.launcher)."""

import os
import re
import signal
import subprocess
import time

import pytest
import rclpy
import yaml
from ament_index_python.packages import get_package_share_directory

from cdpr_bringup_scripts.launcher import (
    LaunchFileError,
    declared_args,
    node_arguments,
    read_launch,
    shipped_launch_file,
)
from cdpr_bringup_scripts.parameters import STACK

SHARE = get_package_share_directory('cdpr_bringup_scripts')


def test_the_shipped_file_starts_the_four_nodes_with_the_arguments_after_the_params_file(tmp_path):
    assert [a.name for a in declared_args(shipped_launch_file())] == [
        'namespace', 'robot', 'plant_robot', 'params_file', 'mode', 'reference_model', 'interface',
        'use_sim_time']
    given = {'namespace': '/r1', 'mode': 'free_run', 'use_sim_time': 'false'}
    nodes = read_launch(shipped_launch_file(), given)
    assert [(n.package, n.executable) for n in nodes] == list(STACK)
    assert all(n.namespace == '/r1' and n.params[0] == f'{SHARE}/config/creator.yaml' for n in nodes)
    plant, controller, feedforward, _ = nodes
    assert plant.params[1:] == [{'robot': 'creator'}, {'mode': 'free_run'}, {'interface': 'cdpr'}]
    mismatch = read_launch(shipped_launch_file(), {**given, 'plant_robot': 'spatial8'})   # plant_robot: robot
    assert mismatch[0].params[1] == {'robot': 'spatial8'} and mismatch[1].params[1] == {'robot': 'creator'}
    assert controller.params[-1] == {'use_sim_time': False}              # typed as YAML, as launch_ros does
    assert feedforward.params[1:] == [{'robot': 'creator'}, {'reference_model': 'elasto_static_consistent'},
                                      {'use_sim_time': False}]
    args = node_arguments(plant, tmp_path)
    files = [args[i + 1] for i, a in enumerate(args) if a == '--params-file']
    assert args[:3] == ['--ros-args', '-r', '__ns:=/r1'] and files[0] == plant.params[0]
    # one file per entry, in order, so a later one wins as in launch_ros
    assert [yaml.safe_load(open(f))['/**']['ros__parameters'] for f in files[1:]] == plant.params[1:]


@pytest.mark.parametrize('text, given, named', [
    ('launch:\n- include: {file: x}\n', {}, "unknown tag 'include'"),
    ('launch:\n- node: {pkg: a, exec: b, respawn: true}\n', {}, 'unknown key respawn'),
    ('launch:\n- node: {pkg: a, exec: $(env HOME)}\n', {}, 'unknown substitution $(env'),
    ('launch:\n- node: {pkg: a, exec: $(var x)}\n', {}, '$(var x) names no argument'),
    ('launch:\n- arg: {name: x}\n', {}, "argument 'x' has no default"),
    ('launch:\n- arg: {name: x, default: 1}\n', {'y': '2'}, 'unknown argument y (declared: x)'),
    ('launch:\n- node: {pkg: a, exec: b, param: [{value: 1}]}\n', {}, 'a param entry is'),
    ('nodes: []\n', {}, "one 'launch:' list"),
])
def test_what_the_reader_does_not_understand_is_an_error_naming_it(tmp_path, text, given, named):
    path = tmp_path / 'bad.launch.yaml'
    path.write_text(text)
    with pytest.raises(LaunchFileError) as err:
        read_launch(path, given)
    assert named in str(err.value)


def test_cdpr_launch_refuses_an_unknown_argument_without_starting_anything():
    proc = subprocess.run(['cdpr-launch', 'robot:=creator', 'speed:=2'], capture_output=True, text=True,
                          timeout=60)
    assert proc.returncode == 2 and 'unknown argument speed' in proc.stderr


@pytest.mark.ros_process            # DDS entities in the test: a forked child (conftest)
def test_cdpr_launch_runs_the_stack_from_the_file_and_stops_it_on_ctrl_c(ros_context, tmp_path):
    """Over the ros2_control interface: the plant stands in for hardware (joint_states, efforts)."""
    from diagnostic_msgs.msg import DiagnosticArray
    from std_msgs.msg import Float64MultiArray

    from cdpr_msgs.msg import Status
    from cdpr_ros.qos import STATUS_MONITOR
    params = tmp_path / 'params.yaml'            # the shipped parameters, the plant stopping at 1 s
    doc = yaml.safe_load(open(f'{SHARE}/config/creator.yaml'))
    doc['/**/elastic_plant']['ros__parameters']['end_time'] = 1.0
    params.write_text(yaml.safe_dump(doc))
    watch = rclpy.create_node('cdpr_test_launch_watch')
    seen = []
    watch.create_subscription(Status, '/launched/status', seen.append, STATUS_MONITOR)
    diagnosed = set()                          # the nodes heard on /diagnostics
    watch.create_subscription(DiagnosticArray, '/diagnostics', lambda m: diagnosed.update(
        st.name for st in m.status if st.hardware_id == 'creator' and st.name.startswith('/launched/')), 10)
    topic = '/launched/effort_controller/commands'
    argv = ['cdpr-launch', 'cdpr.launch.yaml', 'namespace:=/launched', f'params_file:={params}',
            'reference_model:=rigid', 'interface:=ros2_control', 'mode:=free_run', 'use_sim_time:=false']
    log = tmp_path / 'launch.log'              # a file, not a pipe nobody reads while it runs
    with open(log, 'w') as out_file:
        proc = subprocess.Popen(argv, stdout=out_file, stderr=subprocess.STDOUT, start_new_session=True)
    try:
        every_node = {f'/launched/{n}' for _, n in STACK}

        def done():        # each node's latched reports arrive once this process has discovered it
            codes = {s.code for s in seen}
            return ({s.node for s in seen if s.code == 'ready'} == every_node == diagnosed
                    and {'run_complete', 'trajectory_accepted'} <= codes)
        end = time.monotonic() + 120.0
        while time.monotonic() < end and not done():
            rclpy.spin_once(watch, timeout_sec=0.1)
            assert proc.poll() is None, log.read_text()
        assert done(), [(s.node, s.code) for s in seen]
        accepted = [s.message for s in seen if s.code == 'trajectory_accepted']
        # this second publisher is named an error; a wrong-length effort command is refused by name
        rogue = watch.create_publisher(Float64MultiArray, topic, 10)
        end = time.monotonic() + 60.0
        # The command goes once the plant has named this publisher. That it matched the plant's reader
        # only says the plant's reader is known here: the plant, reading best effort in free-run, drops
        # a sample from a writer it has not discovered yet (CI lost the command so once, on 2 busy cores).
        while time.monotonic() < end and 'multiple_command_publishers' not in {s.code for s in seen}:
            rclpy.spin_once(watch, timeout_sec=0.1)
        rogue.publish(Float64MultiArray(data=[1.0, 2.0]))
        while time.monotonic() < end and 'command_rejected' not in {s.code for s in seen}:
            rclpy.spin_once(watch, timeout_sec=0.1)
        named = [s.message for s in seen if s.code == 'multiple_command_publishers']
        refused = [s.message for s in seen if s.code == 'command_rejected']
        complete = [s.message for s in seen if s.code == 'run_complete']
        os.killpg(proc.pid, signal.SIGINT)
        proc.wait(timeout=60)
        out = log.read_text()
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
        watch.destroy_node()
    assert accepted and 'model rigid' in accepted[0]                # the argument over the params file
    assert named and named[0].startswith('/cdpr_test_launch_watch also publish'), named
    assert refused and "2 values for the 3 joints ['winch_1', 'winch_2', 'winch_3']" in refused[0]
    ticks, late = map(int, re.search(r'(\d+) ticks in .* (\d+) late commands', complete[0]).groups())
    # the controller read joint_states and its efforts drove the plant: it starts on the first one and
    # applies it on its next tick. How many later ticks get a fresh one in time depends on what the
    # machine has to spare (960 of 1000 were late beside a busy process once): the benchmark's matter.
    assert ticks == 1000 and late < ticks, complete
    assert proc.returncode == 0, out
    assert '[/launched/elastic_plant]' in out                       # each node's output, labelled
    left = subprocess.run(['pgrep', '-f', '__ns:=/launched'], capture_output=True, text=True).stdout.split()
    assert left == []


def test_every_bring_up_makes_its_command_line_from_one_node_spec():
    from cdpr_bringup_scripts.processes import NodeSpec, params_document, ros_args

    spec = NodeSpec('cdpr_bringup_scripts', 'composed', '/r1', params_files=('a.yaml', 'b.yaml'),
                    params={'mode': 'free_run', 'end_time': 2, 'initial_pose': [0, 1.5], 'autostart': False,
                            'wait_for': ['pid_controller']},
                    arguments=('elastic_plant', 'pid_controller'), extra=('--log-level', 'warn'))
    assert spec.label == '/r1/composed'
    assert spec.argv() == [
        'elastic_plant', 'pid_controller', '--ros-args', '-r', '__ns:=/r1', '--params-file', 'a.yaml',
        '--params-file', 'b.yaml', '-p', "mode:='free_run'", '-p', 'end_time:=2', '-p',
        'initial_pose:=[0.0, 1.5]', '-p', 'autostart:=false', '-p', "wait_for:=['pid_controller']",
        '--log-level', 'warn']
    assert ros_args('/r1', {'mode': 'lockstep'}, 'plant') == [
        '--ros-args', '-r', '__ns:=/r1', '-r', '__node:=plant', '-p', "mode:='lockstep'"]
    # the same values in a parameter file: numbers in a list as doubles, as a ROS parameter's type is fixed
    doc = yaml.safe_load(params_document({'/r1/elastic_plant': spec.params}))
    assert doc == {'/r1/elastic_plant': {'ros__parameters': {
        'mode': 'free_run', 'end_time': 2, 'initial_pose': [0.0, 1.5], 'autostart': False,
        'wait_for': ['pid_controller']}}}
