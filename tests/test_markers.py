"""The plant's visualisation markers: cables from exit point to anchor, coloured by tension; the platform."""

import numpy as np
import pytest

from cdpr_model.mechanics.kinematics import cable_geometry


@pytest.mark.ros_process            # DDS entities in the test: a forked child (conftest)
def test_markers_follow_the_platform_and_colour_each_cable_by_its_tension(ros_context):
    from rclpy.serialization import deserialize_message, serialize_message
    from visualization_msgs.msg import MarkerArray

    from cdpr_model.simulation.plant import plant_advance, plant_outputs
    from cdpr_ros.convert import stamp
    from cdpr_sim.elastic_plant_node import ElasticPlantNode
    from cdpr_sim.markers import CableMarkers
    node = ElasticPlantNode()
    markers = CableMarkers(node.robot, node.p['frame_id'])
    try:
        robot, n = node.robot, node.robot.n_cables
        tmax = float(np.max(robot.tension_max))
        y = node.plant.y.copy()
        sent = []
        for k in range(3):              # at rest, fallen for 0.2 s, then with cable 1 slack
            out = plant_outputs(node.model, y)
            if k == 2:
                tensions = out.tensions.copy()
                tensions[1] = 0.0
                out = out._replace(tensions=tensions, slack=tensions <= 0.0)
            # what went on the wire, read back: the markers are updated in place between publications
            wire = serialize_message(markers.update(out.pose, out.tensions, out.slack, stamp(0.1 * k)))
            sent.append((out, stamp(0.1 * k), deserialize_message(wire, MarkerArray)))
            for _ in range(200):
                y = plant_advance(node.model, y, 0.5 * node.zeta0, node.dt)
    finally:
        node.destroy_node()
    assert not np.allclose(sent[0][0].pose, sent[1][0].pose, atol=1e-3)     # the platform moved
    for out, t, arr in sent:
        cables, exits, body = arr.markers
        assert [m.ns for m in arr.markers] == ['cables', 'exit_points', 'platform']
        assert all(m.header.stamp == t and m.header.frame_id == node.p['frame_id'] for m in arr.markers)
        anchors = out.pose[:3] + cable_geometry(robot, out.pose).anchors_base
        ends = np.array([[q.x, q.y, q.z] for q in cables.points]).reshape(n, 2, 3)
        assert np.array_equal(ends[:, 0], robot.exit_points) and np.allclose(ends[:, 1], anchors, atol=1e-12)
        assert np.array_equal([[q.x, q.y, q.z] for q in exits.points], robot.exit_points)
        assert np.allclose([body.pose.position.x, body.pose.position.y, body.pose.position.z], out.pose[:3])
        for i in range(n):
            level = min(1.0, out.tensions[i] / tmax)
            want = (0.5, 0.5, 0.5, 1.0) if out.slack[i] else (level, 1.0 - level, 0.0, 1.0)
            for c in cables.colors[2 * i: 2 * i + 2]:
                assert (c.r, c.g, c.b, c.a) == pytest.approx(want, abs=1e-6)
    assert sent[2][0].slack[1] and not sent[1][0].slack[1]


def test_sagging_cables_are_drawn_along_their_catenary():
    from cdpr_model.mechanics.catenary import sag, solve_cable
    from cdpr_model.mechanics.robot import load_robot
    from cdpr_model.mechanics.sagging import sagging_rest
    from cdpr_ros.convert import stamp
    from cdpr_sim.markers import SEGMENTS, CableMarkers
    robot = load_robot('large_suspended')
    x = robot.trajectory.start
    rest = sagging_rest(robot, x, law='eq13')
    markers = CableMarkers(robot, 'world', 'eq13')
    array = markers.update(x, rest.tensions, rest.tensions <= 0.0, stamp(0.0), rest.unstrained_lengths)
    cables = array.markers[0]
    pts = np.array([[q.x, q.y, q.z] for q in cables.points]).reshape(robot.n_cables, SEGMENTS, 2, 3)
    weight = robot.linear_mass * 9.81
    for i in range(robot.n_cables):
        line = np.concatenate([pts[i, :, 0], pts[i, -1:, 1]])           # the pieces join end to end
        assert np.array_equal(pts[i, 1:, 0], pts[i, :-1, 1])
        assert np.array_equal(line[0], robot.exit_points[i]) and np.allclose(line[-1], x, atol=1e-9)
        chord = (x - robot.exit_points[i]) / np.linalg.norm(x - robot.exit_points[i])
        off = line - robot.exit_points[i]
        dist = np.linalg.norm(off - np.outer(off @ chord, chord), axis=1)
        ea, l0 = robot.cables[i].axial_rigidity, rest.unstrained_lengths[i]
        sol = solve_cable(x, robot.exit_points[i], l0, ea, weight[i], 'eq13')[0]
        # 17 points of the sagged line: the largest distance from the chord is the sag, to the sampling
        assert dist.max() == pytest.approx(sag(sol, l0, ea, weight[i], law='eq13'), rel=2e-3)
        assert np.all(line[1:-1, 2] < robot.exit_points[i, 2] + off[1:-1] @ chord * chord[2])   # below it
    # without lengths, the same robot's cables are drawn as chords
    chords = markers.update(x, rest.tensions, rest.tensions <= 0.0, stamp(0.0)).markers[0]
    straight = np.array([[q.x, q.y, q.z] for q in chords.points]).reshape(robot.n_cables, SEGMENTS, 2, 3)
    assert np.allclose(straight[:, -1, 1], x, atol=1e-12)
