"""RViz markers of the plant: cables coloured by tension, exit points, the platform."""

from __future__ import annotations

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from cdpr_model.mechanics.kinematics import cable_geometry
from cdpr_model.mechanics.robot import Robot

__all__ = ['CableMarkers']


class CableMarkers:
    """One ``MarkerArray``, built once and updated in place for each publication.

    Building it took 158 us a publication here, updating it 49 us (publish serialises it, so reuse is safe).
    """

    def __init__(self, robot: Robot, frame_id: str) -> None:
        """The markers of ``robot`` in ``frame_id``."""
        self.robot = robot
        self.tension_max = float(np.max(robot.tension_max))
        exit_points = [Point(x=float(b[0]), y=float(b[1]), z=float(b[2])) for b in robot.exit_points]
        cables = Marker(ns='cables', id=0, type=Marker.LINE_LIST, action=Marker.ADD)
        cables.scale.x = 0.005
        cables.points = [q for b in exit_points for q in (Point(x=b.x, y=b.y, z=b.z), Point())]
        cables.colors = [ColorRGBA(a=1.0) for _ in cables.points]
        exits = Marker(ns='exit_points', id=1, type=Marker.SPHERE_LIST, action=Marker.ADD)
        exits.scale.x = exits.scale.y = exits.scale.z = 0.04
        exits.color = ColorRGBA(r=0.2, g=0.2, b=1.0, a=1.0)
        exits.points = exit_points
        body = Marker(ns='platform', id=2, type=Marker.SPHERE if robot.dof == 3 else Marker.CUBE,
                      action=Marker.ADD)
        body.scale.x = body.scale.y = body.scale.z = 0.06
        body.color = ColorRGBA(r=0.9, g=0.6, b=0.1, a=1.0)
        for marker in (cables, exits, body):
            marker.header.frame_id = frame_id
            marker.pose.orientation.w = 1.0
        self.array = MarkerArray(markers=[cables, exits, body])

    def update(self, pose: np.ndarray, tensions: np.ndarray, slack: np.ndarray, t: Time) -> MarkerArray:
        """The markers at a pose (m, rad) with the cables' tensions (N; grey where slack), stamped ``t``."""
        cables, _, body = self.array.markers
        for marker in self.array.markers:
            marker.header.stamp = t
        geom = cable_geometry(self.robot, pose)
        p = pose[:3]
        for i in range(self.robot.n_cables):
            a = p + geom.anchors_base[i]
            end = cables.points[2 * i + 1]
            end.x, end.y, end.z = float(a[0]), float(a[1]), float(a[2])
            level = min(1.0, float(tensions[i]) / self.tension_max)
            rgb = (0.5, 0.5, 0.5) if slack[i] else (level, 1.0 - level, 0.0)
            for color in cables.colors[2 * i: 2 * i + 2]:
                color.r, color.g, color.b = rgb
        position = body.pose.position
        position.x, position.y, position.z = float(p[0]), float(p[1]), float(p[2])
        return self.array
