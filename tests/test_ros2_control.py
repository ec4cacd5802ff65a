"""The ros2_control joint interface: the stack drives a robot it knows only through joint_states and efforts.

The name matching, stamp checks and orders are tested offline in tests/test_joint_interface.py.
"""

import json
import math
import re
import signal
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from free_run_robot import free_run_robot
from test_throttle import stands_for

from cdpr_bringup_scripts.processes import NodeGroup, ros_args
from cdpr_model.mechanics.robot import load_robot

# DDS entities in the test (a forked child, conftest); a node set on the wall clock
pytestmark = [pytest.mark.ros_process, pytest.mark.wall_clock]

HELPERS = Path(__file__).parent / 'helpers'
NS = '/foreign'
OUTAGES = ('state_stale', 'reference_stale', 'state_gap', 'tracking_error')   # the controller not tracking


def _tracking_error(log, start, goal, settle, duration):
    """Largest distance (m) from the robot file's quintic over the motion and pause, at the best time shift.

    The robot's clock starts at the first command it receives, not at the controller's time origin (the
    first commands can be lost while discovery completes): the shift puts the desired and the measured
    half-way crossings together, then the best within +-50 ms of that.
    """
    t, p = log[:, 0], log[:, 1:]
    half = int(np.argmax(p[:, 2] >= 0.5 * (start[2] + goal[2])))
    best = (math.inf, 0.0)
    for shift in settle + 0.5 * duration - t[half] + np.arange(-0.05, 0.0501, 0.001):
        tau = np.clip((t + shift - settle) / duration, 0.0, 1.0)
        s = 10 * tau**3 - 15 * tau**4 + 6 * tau**5
        err = float(np.max(np.linalg.norm(start + np.outer(s, goal - start) - p, axis=1)[t + shift > settle]))
        best = min(best, (err, float(shift)))
    return best


class _Reports:
    """The status codes the nodes log, read from their output as it comes.

    Not a status subscription: with a ROS node in this process the wall-clock loop paused (a controller
    outage) in 7 of 11 runs here, without it in 1 of 4 (2026-12-15).
    """

    def __init__(self, *nodes):
        self.nodes, self.lines, self.codes = nodes, set(), []

    def update(self):
        for node in self.nodes:
            for line in list(node.tail):
                if line not in self.lines:
                    self.lines.add(line)
                    m = re.search(r'\]: (\w+): (.*)', line)
                    if m:
                        self.codes.append((m.group(1), m.group(2)))

    def outages(self):
        return [f'{code}: {text}' for code, text in self.codes if code in OUTAGES]

    def finished_and_tracking(self):
        """The feed-forward has sent its last sample; every controller outage has ended in 'rejoined'."""
        out = [i for i, (code, _) in enumerate(self.codes) if code in OUTAGES]
        tracking = not out or any(code == 'rejoined' for code, _ in self.codes[out[-1] + 1:])
        return tracking and any(code == 'trajectory_finished' for code, _ in self.codes)


# What joint_state_broadcaster publishes for hardware that exports neither effort nor velocity: NaN in both.
# One process run for the wiring; each interface (full, no effort, no velocity, neither) is driven through
# the motion and compared with the full one in simulated time (tests/test_joint_interface.py).
def test_a_foreign_robot_on_ros2_control_topics_is_driven_through_the_motion(ros_context, tmp_path):
    unexported = ('effort', 'velocity')
    # CREATOR at a 4 ms loop: at 1 ms the four processes overload 2 cores (tests/free_run_robot.py)
    robot = load_robot(str(free_run_robot(tmp_path)))
    traj = robot.trajectory
    out = tmp_path / 'foreign.json'
    common = {'robot': robot.source, 'use_sim_time': False}
    with NodeGroup() as group:
        hardware = group.start_command(
            [sys.executable, str(HELPERS / 'foreign_robot.py'), robot.source, '--out', str(out),
             '--namespace', NS,
             '--state-order', 'winch_3', 'winch_1', 'winch_2',
             '--command-order', 'winch_2', 'winch_3', 'winch_1', '--unexported', *unexported],
            'foreign_robot')
        controller = group.start('cdpr_controller', 'pid_controller', ros_args(NS, {
            **common, 'mode': 'free_run', 'interface': 'ros2_control',
            'joint_names': ['winch_2', 'winch_3', 'winch_1']}))
        feedforward = group.start('cdpr_feedforward', 'feedforward', ros_args(NS, {
            **common, 'reference_model': 'elasto_static', 'model_friction': 'literal'}))
        group.start('cdpr_feedforward', 'trajectory_publisher', ros_args(NS, common))
        # Stop the robot 1.5 s after the reference has finished with the controller tracking (an outage
        # ends in 'rejoined'): the motion's end is reached then, whatever the outages took.
        reports = _Reports(controller, feedforward)
        end, ready = time.monotonic() + 120.0, None
        while time.monotonic() < end and (ready is None or time.monotonic() < ready + 1.5):
            time.sleep(0.05)
            reports.update()
            assert hardware.proc.poll() is None, hardware.last_lines()
            if ready is None and reports.finished_and_tracking():
                ready = time.monotonic()
        assert ready is not None, reports.codes
        hardware.proc.send_signal(signal.SIGUSR1)
        hardware.proc.wait(timeout=30)
        assert hardware.proc.returncode == 0, hardware.last_lines()
        assert group.dead() in (None, hardware), group.dead().last_lines()
        print(f'the controller reported:\n{controller.last_lines()}')
    outages = reports.outages()
    said = {'effort': 'effort_unavailable', 'velocity': 'velocity_estimated'}
    notes = [code for code, _ in reports.codes if code in said.values()]
    assert sorted(notes) == sorted(said[u] for u in unexported), reports.codes   # each said once
    result = json.loads(out.read_text())
    end_error = float(np.linalg.norm(np.array(result['pose']) - traj.goal))
    worst, shift = _tracking_error(np.array(result['log']), traj.start, traj.goal, traj.settle, traj.duration)
    print(f'foreign robot: {result["commands"]} commands over {result["ticks"]} ticks, end error '
          f'{end_error * 1e3:.3f} mm, largest tracking error {worst * 1e3:.2f} mm '
          f'(time shift {shift * 1e3:.0f} ms), '
          f'lowest tension {result["min_tension"]:.2f} N; controller outages: {outages or "none"}')
    # The wiring: states read by name in one order, efforts sent in another, every command taken, the
    # platform driven 1 m to the goal (the drums are held until the first command) and held there with
    # every cable taut; a joint mapped to the wrong winch flings it. What this machine's scheduler does
    # on the way is not judged here: a controller held up mid-motion (0.27 s once in CI, 2026-12-20) is
    # answered by the rejoin ramp, and the tracking, the stalls and restarts anywhere in the motion and
    # the cables' tension through them are judged in simulated time (tests/test_joint_interface.py,
    # tests/test_supervision.py).
    assert result['rejected'] == 0 and result['commands'] > 0
    assert end_error < 3e-3                                             # measured: 0.06-0.7 mm
    assert min(result['tensions']) > 0.0                                # taut at the goal


def test_the_controllers_estop_and_watchdog_put_the_brake_line_on_and_the_plant_brakes_on_it(
        ros_context, tmp_path):
    # The wiring: the rules are tested in simulated time (tests/test_brake_line.py). Our plant in
    # ros2_control mode stands in for the hardware; the controller serves estop there.
    import rclpy
    from std_msgs.msg import Float64MultiArray, String
    from std_srvs.srv import Trigger
    from urdf_parser_py.urdf import URDF

    from cdpr_msgs.msg import Status
    from cdpr_ros.qos import BRAKE, DESCRIPTION, STATUS_MONITOR

    ns = '/brakes'
    robot = free_run_robot(tmp_path)
    probe = rclpy.create_node('cdpr_test_brake_line')
    line, seen, description = [], [], []
    probe.create_subscription(String, f'{ns}/robot_description', description.append, DESCRIPTION)
    probe.create_subscription(Float64MultiArray, f'{ns}/brake_controller/commands',
                              lambda m: line.append(list(m.data)), BRAKE)
    probe.create_subscription(Status, f'{ns}/status', seen.append, STATUS_MONITOR)
    estop, reset = (probe.create_client(Trigger, f'{ns}/{name}') for name in ('estop', 'estop_reset'))

    def spin_until(predicate, timeout=60.0):
        end = time.monotonic() + timeout
        while time.monotonic() < end and not predicate():
            rclpy.spin_once(probe, timeout_sec=0.05)
        return predicate()

    def said(node, code, after=0):
        return [s for s in seen[after:] if s.node == f'{ns}/{node}' and s.code == code]

    def call(client):
        assert client.wait_for_service(timeout_sec=30.0)
        fut = client.call_async(Trigger.Request())
        rclpy.spin_until_future_complete(probe, fut, timeout_sec=30.0)
        assert fut.result() is not None and fut.result().success

    def log():
        return '\n'.join(f'{s.node} tick {s.tick} {s.code}: {s.message}' for s in seen)

    common = {'robot': str(robot), 'use_sim_time': False, 'mode': 'free_run', 'interface': 'ros2_control'}
    with NodeGroup() as group:
        group.start('cdpr_sim', 'elastic_plant', ros_args(ns, {**common, 'end_time': 0.0}))
        group.start('cdpr_controller', 'pid_controller', ros_args(ns, common))
        feedforward = group.start('cdpr_feedforward', 'feedforward', ros_args(ns, {
            'robot': str(robot), 'reference_model': 'elasto_static'}))
        group.start('cdpr_feedforward', 'trajectory_publisher', ros_args(ns, {'robot': str(robot)}))
        assert spin_until(lambda: said('feedforward', 'trajectory_finished') and line), log()
        assert spin_until(lambda: line[-1] == [0.0, 0.0, 0.0]), log()   # released, once a second
        assert spin_until(lambda: description), log()                 # latched: heard after the fact
        assert [j.name for j in URDF.from_xml_string(description[0].data).joints] == ['winch_1', 'winch_2',
                                                                                    'winch_3']
        # the operator's e-stop, on the controller: 1.0 on the line, and the plant brakes on it (a stall
        # of this loaded machine may have put it on already: the controller then says the new reason)
        mark = len(seen)
        call(estop)
        engaged = [1.0] * 3
        assert spin_until(lambda: line[-1] == engaged and said('elastic_plant', 'brake_line_engaged')
                          and any(s.message.startswith('e-stop')
                                  for s in said('pid_controller', 'brake_line_engaged', mark))), log()
        mark = len(seen)
        call(reset)
        assert spin_until(lambda: line[-1] == [0.0] * 3 and said('elastic_plant', 'brake_line_released', mark)
                          and said('pid_controller', 'rejoined', mark)), log()
        # the controller's watchdog: no reference for reference_timeout
        mark = len(seen)
        feedforward.proc.send_signal(signal.SIGSTOP)
        try:
            assert spin_until(lambda: said('pid_controller', 'reference_stale', mark) and line[-1] == engaged
                              and said('elastic_plant', 'brake_line_engaged', mark)), log()
        finally:
            feedforward.proc.send_signal(signal.SIGCONT)
        assert spin_until(lambda: line[-1] == [0.0] * 3 and said('pid_controller', 'resumed', mark)), log()
        assert group.dead() is None, group.dead().last_lines()
    probe.destroy_node()
    assert not said('elastic_plant', 'cable_slack'), log()


def test_five_thousand_bad_joint_states_leave_a_readable_log(ros_context, tmp_path):
    # The throttle's rule is tested in simulated time (tests/test_throttle.py); here, that every status
    # and log line of the controller goes through it. Position NaN: each state is rejected.
    import rclpy
    from sensor_msgs.msg import JointState

    from cdpr_msgs.msg import Status
    from cdpr_ros.qos import CONTROL, STATUS_MONITOR

    ns = '/bad_states'
    robot = free_run_robot(tmp_path)
    probe = rclpy.create_node('cdpr_test_bad_states')
    seen = []
    probe.create_subscription(Status, f'{ns}/status', seen.append, STATUS_MONITOR)
    states = probe.create_publisher(JointState, f'{ns}/joint_states', CONTROL)

    def spin_until(predicate, timeout=60.0):
        end = time.monotonic() + timeout
        while time.monotonic() < end and not predicate():
            rclpy.spin_once(probe, timeout_sec=0.05)
        return predicate()

    def rejected():
        return [s for s in seen if s.code == 'input_rejected']

    with NodeGroup() as group:
        controller = group.start('cdpr_controller', 'pid_controller', ros_args(ns, {
            'robot': str(robot), 'mode': 'free_run', 'interface': 'ros2_control'}))
        assert spin_until(lambda: any(s.code == 'ready' for s in seen) and states.get_subscription_count())
        before, start = controller.lines, time.monotonic()
        for k in range(5_000):                                     # 1 kHz: a driver's rate, for 5 s
            while time.monotonic() < start + 0.001 * k:
                pass
            msg = JointState(name=['winch_1', 'winch_2', 'winch_3'], position=[math.nan] * 3)
            msg.header.stamp = probe.get_clock().now().to_msg()
            states.publish(msg)
            if k % 100 == 0:
                rclpy.spin_once(probe, timeout_sec=0.0)
        sent = time.monotonic() - start
        assert spin_until(lambda: rejected() and time.monotonic() > start + sent + 1.5), seen
        assert group.dead() is None, group.dead().last_lines()
        lines = controller.lines - before
    probe.destroy_node()
    counts = [stands_for(s) for s in rejected()]
    print(f'{sent:.1f} s of bad states: {len(rejected())} statuses for {sum(counts)}, {lines} log lines')
    assert "position of ['winch_1', 'winch_2', 'winch_3'] is not finite" in rejected()[0].message
    # the throttle (tests/test_throttle.py): the first at once, one for each second of faults begun, one for
    # the tail after the last fault; in the log, the same and the once-notes
    assert len(rejected()) <= math.ceil(sent) + 2 and lines <= math.ceil(sent) + 4
    assert 4_500 <= sum(counts) <= 5_000                                  # best effort: a few may be lost
