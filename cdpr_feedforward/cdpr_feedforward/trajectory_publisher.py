"""``ros2 run cdpr_feedforward trajectory_publisher``: publishes a desired end-effector trajectory.

The motion is the robot file's experiment motion (quintic point-to-point with pause, Sec. 4.2) or a
via-point YAML file (``trajectory_file``). It is published whole on ``desired_trajectory`` (latched,
so a feed-forward started later still receives it) and, with ``sampled: true``, also sample by sample
on ``desired_sample`` at Delta t_b of the ROS clock (sim time under ``use_sim_time``).
"""

from __future__ import annotations

from rclpy.node import Node

from cdpr_model.mechanics.trajectory_file import load_trajectory_file
from cdpr_model.reference.scenario import default_trajectory
from cdpr_msgs.msg import EndEffectorSample, Status, Trajectory
from cdpr_ros.convert import stamp, trajectory_to_msg
from cdpr_ros.node_main import run_node
from cdpr_ros.params import FRAME_ID, ROBOT, Param, ParameterError, declare, load_robot_param
from cdpr_ros.qos import CONTROL, LATCHED
from cdpr_ros.status import NodeEvent, StatusReporter

PARAMS = [
    ROBOT,
    Param('trajectory_file', '', "via-point YAML file (empty: the robot file's motion)"),
    Param('sampled', False, 'also stream each sample on desired_sample at dt_feedforward'),
    FRAME_ID,
]


class TrajectoryPublisher(Node):
    """Publishes one desired motion."""

    def __init__(self) -> None:
        super().__init__('trajectory_publisher')
        self.p = declare(self, PARAMS)
        robot = load_robot_param(self.p['robot'])
        try:
            path = self.p['trajectory_file']
            traj = (
                load_trajectory_file(path, robot.control.dt_feedforward)
                if path
                else default_trajectory(robot)
            )
        except ValueError as exc:
            raise ParameterError(f"parameter 'trajectory_file': {exc}") from exc
        self.traj = traj
        self.k = 0
        self.status = StatusReporter(self, robot.name, lambda: {
            'samples': len(traj), 'sampled': self.p['sampled'], 'next sample': self.k})
        msg = trajectory_to_msg(traj, path or f'{robot.name}_default', self.p['frame_id'])
        self.create_publisher(Trajectory, 'desired_trajectory', LATCHED).publish(msg)
        self.status.report(
            Status.OK,
            NodeEvent.READY,
            f'published {len(traj)} samples ({traj.time[-1] - traj.time[0]:.3f} s)',
        )
        if self.p['sampled']:
            self.sample_pub = self.create_publisher(EndEffectorSample, 'desired_sample', CONTROL)
            self.create_timer(traj.dt, self._tick)

    def _tick(self) -> None:
        if self.k >= len(self.traj):
            return
        k, self.k = self.k, self.k + 1          # one sample per tick of the wall-clock timer
        m = EndEffectorSample(tick=k, pose=self.traj.pose[k].tolist(), twist=self.traj.twist[k].tolist(),
                              acceleration=self.traj.acceleration[k].tolist())
        m.header.stamp = stamp(k * self.traj.dt)
        m.header.frame_id = self.p['frame_id']
        self.sample_pub.publish(m)


def main(args: list[str] | None = None) -> int:
    """Entry point."""
    return run_node(TrajectoryPublisher, args)


if __name__ == '__main__':
    raise SystemExit(main())
