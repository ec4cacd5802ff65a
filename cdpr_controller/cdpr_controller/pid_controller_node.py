"""``ros2 run cdpr_controller pid_controller``: the PID torque loop of Eq. (6)-(8) at Delta t_a.

On each ``actuator_state`` (tick beta) it takes the feed-forward reference of that tick from
``feedforward_reference`` (held per tick, Sec. 3.1.3), computes zeta_m with
:func:`cdpr_model.controller.pid_torque` and publishes a ``TorqueCommand`` for tick beta; the plant
applies it j_beta ticks later. A state whose reference has not arrived yet waits for it (lockstep
and free-run alike: the controller never invents a reference). The integrator starts bumpless from
the torque the actuators report holding.
"""

from __future__ import annotations

import numpy as np
from rclpy.node import Node

from cdpr_model.closed_loop import initial_controller_state
from cdpr_model.controller import PidGains, PidState, pid_torque
from cdpr_msgs.msg import ActuatorState, FeedforwardReference, Status, TorqueCommand
from cdpr_ros.node_main import run_node
from cdpr_ros.params import ROBOT, declare, load_robot_param
from cdpr_ros.qos import CONTROL
from cdpr_ros.status import StatusReporter

PARAMS = [ROBOT]


class PidControllerNode(Node):
    """Feedback loop node."""

    def __init__(self) -> None:
        super().__init__('pid_controller')
        self.p = declare(self, PARAMS)
        robot = load_robot_param(self.p['robot'])
        c = robot.control
        self.gains = PidGains(c.kp, c.kd, c.ki, robot.actuator.inertia, robot.actuator.torque_max, c.dt_feedback)
        self.ratio = int(round(c.dt_feedback / c.dt_feedforward))
        self.n = robot.n_cables
        self.state: PidState | None = None
        self.refs: dict[int, FeedforwardReference] = {}
        self.pending: dict[int, ActuatorState] = {}
        self.last: TorqueCommand | None = None
        self.status = StatusReporter(self)
        self.pub = self.create_publisher(TorqueCommand, 'torque_command', CONTROL)
        self.create_subscription(ActuatorState, 'actuator_state', self._on_state, CONTROL)
        self.create_subscription(FeedforwardReference, 'feedforward_reference', self._on_reference, CONTROL)
        self.status.report(Status.OK, 'ready', f'robot {robot.name}: Kp {c.kp}, Kd {c.kd}, Ki {c.ki}')

    def _on_reference(self, msg: FeedforwardReference) -> None:
        tick = int(msg.tick)
        self.refs[tick] = msg
        if tick % self.ratio == 0 and tick // self.ratio in self.pending:
            self._compute(self.pending.pop(tick // self.ratio), msg)

    def _on_state(self, msg: ActuatorState) -> None:
        if self.last is not None and msg.tick <= self.last.tick:
            # The plant repeats a state until it hears a command: answer again, never integrate twice.
            if msg.tick == self.last.tick:
                self.pub.publish(self.last)
            return
        ref = self.refs.get(int(msg.tick) * self.ratio)
        if ref is None:
            self.pending[int(msg.tick)] = msg
            return
        self._compute(msg, ref)

    def _compute(self, state: ActuatorState, ref: FeedforwardReference) -> None:
        q = np.array(state.position)
        qd = np.array(state.velocity)
        zeta_rg = np.array(ref.zeta_rg)
        zeta_f = np.array(ref.zeta_f)
        if self.state is None:
            self.state = PidState(initial_controller_state(np.array(state.applied_torque), zeta_rg, zeta_f, self.gains))
        zeta, sat = pid_torque(self.gains, self.state, q, qd, np.array(ref.q_ref), np.array(ref.qd_ref),
                               np.array(ref.qdd_rg), zeta_rg, zeta_f)
        cmd = TorqueCommand(tick=state.tick, torque=zeta.tolist(), saturated=sat.tolist(),
                            saturation_count=self.state.saturations)
        cmd.header.stamp = state.header.stamp
        self.pub.publish(cmd)
        self.last = cmd
        # keep the buffer bounded: the samples of this tick are never needed again
        base = int(state.tick) * self.ratio
        for k in range(base, base + self.ratio):
            self.refs.pop(k, None)


def main(args: list[str] | None = None) -> int:
    """Entry point."""
    return run_node(PidControllerNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
