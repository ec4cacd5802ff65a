"""RViz markers of the plant: cables coloured by tension (sagging ones sagged), exit points, the platform."""

from __future__ import annotations

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from cdpr_model.mechanics.kinematics import cable_geometry
from cdpr_model.mechanics.robot import Robot
from cdpr_model.mechanics.sagging import cable_shapes, sagging_cables

__all__ = ['CableMarkers']
SEGMENTS = 16       # pieces of a sagging cable's line (a straight robot's cables are one piece each)


class CableMarkers:
    """One ``MarkerArray``, built once and updated in place for each publication.

    Building it took 158 us a publication here, updating it 49 us (publish serialises it, so reuse is safe).
    """

    def __init__(self, robot: Robot, frame_id: str, law: str = 'eq13') -> None:
        """The markers of ``robot`` in ``frame_id``; sagging cables by ``law``, in SEGMENTS pieces each."""
        self.robot, self.law = robot, law
        self.tension_max = float(np.max(robot.tension_max))
        self.segments = SEGMENTS if sagging_cables(robot).any() else 1
        exit_points = [Point(x=float(b[0]), y=float(b[1]), z=float(b[2])) for b in robot.exit_points]
        cables = Marker(ns='cables', id=0, type=Marker.LINE_LIST, action=Marker.ADD)
        cables.scale.x = 0.005
        cables.points = [Point(x=b.x, y=b.y, z=b.z) if j == 0 else Point()
                         for b in exit_points for j in range(2 * self.segments)]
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

    def update(self, pose: np.ndarray, tensions: np.ndarray, slack: np.ndarray, t: Time,
               unstrained: np.ndarray | None = None) -> MarkerArray:
        """The markers at a pose (m, rad) with the cables' tensions (N; grey where slack), stamped ``t``.

        ``unstrained`` (m, the plant's chi q) shapes the sagging cables; without it they are chords.
        """
        cables, _, body = self.array.markers
        for marker in self.array.markers:
            marker.header.stamp = t
        p, seg = pose[:3], self.segments
        if seg > 1 and unstrained is not None:
            shapes = cable_shapes(self.robot, pose, unstrained, self.law, seg)
        else:                               # chords: a straight robot's, or no lengths given
            ends = p + cable_geometry(self.robot, pose).anchors_base
            steps = np.linspace(0.0, 1.0, seg + 1)[None, 1:-1, None]
            inner = self.robot.exit_points[:, None] + steps * (ends - self.robot.exit_points)[:, None]
            shapes = np.concatenate([self.robot.exit_points[:, None], inner, ends[:, None]], axis=1)
        for i in range(self.robot.n_cables):
            # the LINE_LIST's pairs: (s_0, s_1), (s_1, s_2), ...; the first point is the fixed exit point
            for j in range(1, 2 * seg):
                q, v = cables.points[2 * seg * i + j], shapes[i, (j + 1) // 2]
                q.x, q.y, q.z = float(v[0]), float(v[1]), float(v[2])
            level = min(1.0, float(tensions[i]) / self.tension_max)
            rgb = (0.5, 0.5, 0.5) if slack[i] else (level, 1.0 - level, 0.0)
            for color in cables.colors[2 * seg * i: 2 * seg * (i + 1)]:
                color.r, color.g, color.b = rgb
        position = body.pose.position
        position.x, position.y, position.z = float(p[0]), float(p[1]), float(p[2])
        return self.array
