"""No node keeps more for a longer run: the plant, controller and feed-forward over 100,000 ticks.

The three nodes run in this process as a composition would, in a namespace of their own, their callbacks
called tick by tick with the messages they would get (the middleware is not what is measured here): the
plant steps, the controller answers each state, the feed-forward answers the controller's requests,
trims its window and takes a goal every 6,000 ticks in its worker thread. What the Python heap holds
(allocated blocks, objects the collector tracks) and what each node keeps per tick are compared at tick
20,000 and at tick 100,000.
"""

import gc
import sys
import time

import pytest
import rclpy
from std_srvs.srv import Trigger

from cdpr_controller.pid_controller_node import PidControllerNode
from cdpr_feedforward.feedforward_node import FeedforwardNode
from cdpr_model.reference.scenario import default_trajectory
from cdpr_ros import intra
from cdpr_ros.hot_path import _deliver
from cdpr_sim.elastic_plant_node import ElasticPlantNode

pytestmark = pytest.mark.ros_process  # DDS entities in the test: a forked child (conftest)

ARGS = ['--ros-args', '-p', 'mode:=lockstep', '-p', 'robot:=creator',
        '-p', 'reference_model:=elasto_dynamic',
        '-r', '__ns:=/kept']
TICKS, CHECK = 100_000, 20_000
GOALS = [(0.299, -0.047, 1.0), (0.299, -0.047, 0.7)]     # m, one every 6,000 ticks


def _sizes(plant, controller, ff):
    return {'plant sent_at': len(plant.port.latency), 'plant recent': len(plant.recent),
            'plant latency bins': len(plant.port.latency.histogram.bins),
            'controller refs': len(controller.sup.refs),
            'controller pending': len(controller.sup.pending),
            'feedforward samples': ff.motion.retained_samples}


def test_no_node_keeps_more_after_100000_ticks_than_after_20000():
    from geometry_msgs.msg import PoseStamped

    rclpy.init(args=ARGS)
    intra.activate()
    plant, controller, ff = ElasticPlantNode(), PidControllerNode(), FeedforwardNode()
    try:
        bus = intra.active()
        assert bus is not None
        bus.refresh(time.monotonic())
        ff.ready = True                        # its listener is this controller, called directly
        ok, text, _ = ff._use(default_trajectory(ff.robot))
        assert ok, text
        # every message between the nodes goes through the process's in-process bus to the nodes' own
        # hot-path subscriptions, delivered as spin_together delivers them (cdpr_ros.hot_path)
        local = [(side, callback) for node in (plant, controller, ff)
                 for _, callback, side in node.hot_path.entries if side is not None]
        plant._on_start(Trigger.Request(), Trigger.Response())
        measured = {}
        goals = 0
        while plant.k < TICKS:
            k = plant.k
            if not _deliver(local):            # what the nodes' timers do while the loop waits
                controller._request()
                plant._check_wait()
            if k // 500 != plant.k // 500:
                ff._trim()                     # its timer's period: 0.5 s
            if k // 6000 != plant.k // 6000:
                g = PoseStamped()
                g.header.frame_id = 'cdpr_base'
                g.pose.position.x, g.pose.position.y, g.pose.position.z = GOALS[goals % 2]
                g.pose.orientation.w = 1.0
                goals += 1
                ff._on_goal(g)
                while ff.desk.pending is not None:     # as a slow process would: the loop waits for it
                    time.sleep(0.002)
                    ff._poll()
            if k < CHECK <= plant.k:
                gc.collect()
                blocks, objects = sys.getallocatedblocks(), len(gc.get_objects())
                measured['start'] = _sizes(plant, controller, ff)
        gc.collect()
        grown = sys.getallocatedblocks() - blocks, len(gc.get_objects()) - objects
        measured['end'] = _sizes(plant, controller, ff)
        accepted = ff.status.health.counts.get('goal_accepted', 0)
    finally:
        for node in (plant, controller, ff):
            node.destroy_node()
        rclpy.try_shutdown()
    assert accepted >= 15, accepted
    assert grown[0] < 5_000 and grown[1] < 1_000, grown    # Python blocks and objects held since tick 20,000
    for key, start in measured['start'].items():
        assert measured['end'][key] <= max(2 * start, start + 300), (key, measured)
