"""Test helper process: echoes every cdpr_msgs message and service across a process boundary.

It republishes every message from in/<Type> to out/<Type> and answers the cdpr_msgs services by
echoing what it was sent, so a test can check that each interface crosses a process boundary intact.
"""

import sys

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy

from cdpr_msgs import msg, srv

TYPES = [
    'EndEffectorSample',
    'Trajectory',
    'FeedforwardReference',
    'TorqueCommand',
    'ActuatorState',
    'PlantState',
    'PlantStateChunk',
    'TorqueCommandChunk',
    'ReferenceRequest',
    'ControllerState',
    'Status',
]


class Echo(Node):
    def __init__(self) -> None:
        super().__init__('cdpr_test_echo')
        qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        self._keep = []
        for name in TYPES:
            cls = getattr(msg, name)
            pub = self.create_publisher(cls, f'out/{name}', qos)
            self._keep.append(self.create_subscription(cls, f'in/{name}', pub.publish, qos))
        self.create_service(srv.LoadTrajectory, 'load_trajectory', self._load)
        self.create_service(srv.SetReferenceModel, 'set_reference_model', self._set_model)
        self.get_logger().info('echo ready')

    def _load(self, request, response):
        t = request.trajectory
        response.accepted = len(t.poses) == len(t.twists) == len(t.accelerations)
        response.message = f'{t.name}:{len(t.poses)}'
        response.min_tension = float(sum(t.poses))
        return response

    def _set_model(self, request, response):
        response.success = True
        response.message = request.model
        return response


def main() -> None:
    rclpy.init(args=sys.argv)
    node = Echo()
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
