r"""A foreign CDPR behind ros2_control topics, in numpy and rclpy only (no cdpr_model, no cdpr_msgs).

It stands for hardware driven through ros2_control: three winches and a point mass on elastic cables
(Hooke's law on the unstrained length, tau = E S (l - l0) / l0, a different law from the stack's
Eq. 13), simulated in wall-clock time, one tick per ``control.dt_feedback`` of the robot file. It
publishes ``sensor_msgs/JointState`` on ``joint_states`` with its joints in its own order, stamped
with the system clock, and applies the newest ``std_msgs/Float64MultiArray`` on
``effort_controller/commands`` (in ``--command-order``) from the next tick on, clamped at the
actuators' torque limit. The drums are held until the first command, and while the newest
``brake_controller/commands`` asks for the brakes (any value >= 0.5). ``--unexported velocity effort``
publishes NaN for those, as ``joint_state_broadcaster`` does for interfaces the hardware does not
export. Its loop runs under SCHED_FIFO 50 when the system allows it, as ros2_control's controller
manager does.
On SIGUSR1 it writes what happened to ``--out`` (JSON) and exits.

    python foreign_robot.py ROBOT_YAML --out result.json --namespace /ns \\
        --state-order winch_3 winch_1 winch_2 --command-order winch_2 winch_3 winch_1
"""

from __future__ import annotations

import argparse
import gc
import json
import math
import os
import signal
import threading
import time

import numpy as np
import rclpy
import yaml
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

H = 0.00025         # s, the longest semi-implicit Euler step
FRICTION_EPS = 0.05  # rad/s, the regularisation of dry friction


class ForeignRobot(Node):
    """The simulated hardware."""

    def __init__(self, spec: dict, opts: argparse.Namespace) -> None:
        super().__init__('foreign_robot', namespace=opts.namespace)
        self.exits = np.array([c['exit_point'] for c in spec['cables']], dtype=float)
        defaults = spec.get('cable_defaults', {})
        self.es = np.array([c.get('axial_rigidity', defaults.get('axial_rigidity')) for c in spec['cables']])
        self.mass = float(spec['platform']['mass'])
        self.g = np.array(spec['gravity'], dtype=float)
        w = spec['winch']
        self.chi = math.hypot(w['drum_radius'], w['pitch'] / (2 * math.pi))   # m of cable per rad
        a = spec['actuator']
        self.inertia, self.dry, self.tmax = a['inertia'], a['dry_friction'], a['torque_max']
        self.names = [f'winch_{i + 1}' for i in range(len(self.exits))]
        self.dt = float(spec['control']['dt_feedback'])    # s, one tick
        self.substeps = math.ceil(self.dt / H - 1e-9)
        self.state_order = opts.state_order
        self.command_order = opts.command_order
        # at rest at the motion's start: the three tensions that hold the mass, then the unstrained lengths
        self.p = np.array(spec['trajectory']['start'], dtype=float)
        self.v = np.zeros(3)
        d = self.exits - self.p
        lengths = np.linalg.norm(d, axis=1)
        tensions = np.linalg.solve((d / lengths[:, None]).T, -self.mass * self.g)
        assert np.all(tensions > 0), tensions
        self.q = lengths / (1.0 + tensions / self.es) / self.chi      # unstrained length l0 = chi q
        self.qd = np.zeros(3)
        self.torque = -self.chi * tensions          # N m that hold the drums at rest
        self.commanded = False
        self.braked = False
        self.brake_changes = 0
        self.unexported = set(opts.unexported)
        self.commands = 0
        self.rejected = 0
        self.min_tension = math.inf
        self.log: list[list[float]] = []            # [t since the first command, x, y, z] per tick
        self.first_command = math.nan
        self.pub = self.create_publisher(JointState, 'joint_states', QoSProfile(depth=10))
        self.create_subscription(Float64MultiArray, 'effort_controller/commands', self._on_command,
                                 QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT))
        self.create_subscription(Float64MultiArray, 'brake_controller/commands', self._on_brake,
                                 QoSProfile(depth=10))

    def _on_brake(self, msg: Float64MultiArray) -> None:
        braked = any(v >= 0.5 for v in msg.data)
        if braked != self.braked:
            self.braked, self.brake_changes = braked, self.brake_changes + 1
            if braked:
                self.qd = np.zeros(3)

    def _on_command(self, msg: Float64MultiArray) -> None:
        if len(msg.data) != len(self.names) or not all(map(math.isfinite, msg.data)):
            self.rejected += 1
            return
        by_name = dict(zip(self.command_order, msg.data, strict=True))
        self.torque = np.clip([by_name[n] for n in self.names], -self.tmax, self.tmax)
        self.commands += 1
        if not self.commanded:
            self.commanded = True
            self.first_command = time.monotonic()

    def tensions(self) -> tuple[np.ndarray, np.ndarray]:
        """Cable tensions (N) and unit vectors from the mass to the exit points."""
        d = self.exits - self.p
        lengths = np.linalg.norm(d, axis=1)
        l0 = self.chi * self.q
        return np.where(lengths > l0, self.es * (lengths - l0) / l0, 0.0), d / lengths[:, None]

    def step(self) -> None:
        """One tick under the held torque (drums held until the first command)."""
        h = self.dt / self.substeps
        for _ in range(self.substeps):
            tau, u = self.tensions()
            if self.commanded and not self.braked:
                friction = self.dry * np.tanh(self.qd / FRICTION_EPS)
                qdd = (self.torque + self.chi * tau - friction) / self.inertia
                self.qd = self.qd + h * qdd
                self.q = self.q + h * self.qd
            acc = (u.T @ tau) / self.mass + self.g
            self.v = self.v + h * acc
            self.p = self.p + h * self.v
        if self.commanded:
            self.min_tension = min(self.min_tension, float(np.min(tau)))
            self.log.append([time.monotonic() - self.first_command, *self.p.tolist()])

    def publish(self) -> None:
        order = [self.names.index(n) for n in self.state_order]
        tau, _ = self.tensions()
        nan = [math.nan] * len(order)
        velocity = nan if 'velocity' in self.unexported else [float(self.qd[i]) for i in order]
        effort = nan if 'effort' in self.unexported else [float(self.torque[i]) for i in order]
        msg = JointState(name=list(self.state_order), position=[float(self.q[i]) for i in order],
                         velocity=velocity, effort=effort)
        msg.header.stamp = self.get_clock().now().to_msg()
        self.pub.publish(msg)


def main() -> None:
    """Run the robot until SIGUSR1."""
    parser = argparse.ArgumentParser()
    parser.add_argument('robot_yaml')
    parser.add_argument('--out', required=True)
    parser.add_argument('--namespace', default='')
    parser.add_argument('--state-order', nargs='+', required=True)
    parser.add_argument('--command-order', nargs='+', required=True)
    parser.add_argument('--unexported', nargs='*', default=[], choices=['velocity', 'effort'])
    opts = parser.parse_args()
    with open(opts.robot_yaml) as f:
        spec = yaml.safe_load(f)
    try:
        # as ros2_control's controller_manager does when the system allows it: hardware loops run real-time
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(50))
    except (PermissionError, OSError) as exc:
        print(f'foreign robot: no SCHED_FIFO ({exc}); running at normal priority', flush=True)
    stop = threading.Event()
    signal.signal(signal.SIGUSR1, lambda *_: stop.set())
    rclpy.init()
    robot = ForeignRobot(spec, opts)
    # Hardware loops do not stop for a garbage collector: none of the start-up objects is scanned again.
    gc.collect()
    gc.freeze()
    ticks = 0
    start = time.monotonic()
    try:
        while not stop.is_set():
            due = start + (ticks + 1) * robot.dt
            while True:                               # take commands until the tick is due
                left = due - time.monotonic()
                if left <= 0:
                    break
                rclpy.spin_once(robot, timeout_sec=left)
            behind = int((time.monotonic() - start) / robot.dt) - ticks   # wall-clock: catch up when late
            for _ in range(max(1, behind)):
                robot.step()
                ticks += 1
            robot.publish()
    except KeyboardInterrupt:
        pass
    tau, _ = robot.tensions()
    with open(opts.out, 'w') as f:
        json.dump({'pose': robot.p.tolist(), 'tensions': tau.tolist(), 'min_tension': robot.min_tension,
                   'commands': robot.commands, 'rejected': robot.rejected, 'ticks': ticks,
                   'brake_changes': robot.brake_changes,
                   'wall_s': time.monotonic() - start, 'log': robot.log}, f)
    robot.destroy_node()
    rclpy.try_shutdown()


if __name__ == '__main__':
    main()
