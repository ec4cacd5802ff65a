"""No node keeps more for a longer run: the plant, controller and feed-forward over 100,000 ticks.

The three nodes run in this process as a composition would, in namespaces of their own, their callbacks
called tick by tick with the messages they would get (the middleware is not what is measured here): the
plant steps, the controller answers each state, the feed-forward answers the controller's requests,
trims its window and takes a goal every 6,000 ticks in its worker thread. What the Python heap holds
(tracemalloc) and what each node keeps per tick are compared at tick 20,000 and at tick 100,000.
"""

import gc
import time
import tracemalloc

import pytest
import rclpy
from std_srvs.srv import Trigger

from cdpr_controller.pid_controller_node import PidControllerNode
from cdpr_feedforward.feedforward_node import FeedforwardNode
from cdpr_model.control.controller import applied_command_tick
from cdpr_model.reference.scenario import default_trajectory
from cdpr_msgs.msg import ActuatorState, FeedforwardReference, ReferenceRequest, TorqueCommand
from cdpr_ros import intra
from cdpr_sim.elastic_plant_node import ElasticPlantNode

pytestmark = pytest.mark.ros_process  # DDS entities in the test: a forked child (conftest)

ARGS = ['--ros-args', '-p', 'mode:=lockstep', '-p', 'robot:=creator',
        '-p', 'reference_model:=elasto_dynamic',
        '-r', 'elastic_plant:__ns:=/kept_plant', '-r', 'pid_controller:__ns:=/kept_controller',
        '-r', 'feedforward:__ns:=/kept_feedforward']
TICKS, CHECK = 100_000, 20_000
GOALS = [(0.299, -0.047, 1.0), (0.299, -0.047, 0.7)]


def _sizes(plant, controller, ff):
    return {'plant sent_at': len(plant.sent_at), 'plant recent': len(plant.recent),
            'plant latency bins': len(plant.latencies.bins), 'controller refs': len(controller.sup.refs),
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
        n, delay = plant.robot.n_cables, plant.robot.control.delay_ticks
        zeta0 = plant.zeta0.tolist()
        source = f'{plant.get_namespace()}/pid_controller'
        # the feed-forward's references reach the controller through the process's in-process bus
        refs = bus.subscribe(ff.pub.topic_name, controller.get_fully_qualified_name(),
                             FeedforwardReference)
        plant._on_start(Trigger.Request(), Trigger.Response())
        commands = {}
        measured = {}
        for k in range(TICKS + 1):
            if k % 20 == 0:
                ff._on_request(ReferenceRequest(present=k, needed=k))
                ff._poll()
            if k and k % 6000 == 0:
                g = PoseStamped()
                g.header.frame_id = 'cdpr_base'
                g.pose.position.x, g.pose.position.y, g.pose.position.z = GOALS[(k // 6000) % 2]
                g.pose.orientation.w = 1.0
                ff._on_goal(g)
                while ff.pending is not None:      # as a slow process would: the loop waits for it
                    time.sleep(0.002)
                    ff._poll()
            while refs.queue:
                controller._store_reference(refs.queue.popleft())
            out = plant.plant.outputs
            state = ActuatorState(tick=plant.k, position=out.q.tolist(), velocity=out.qd.tolist(),
                                  applied_torque=plant.applied.tolist(), saturated=[False] * n)
            controller._on_states([state])
            last = controller.sup.last
            if last is not None:
                commands[int(last.tick)] = TorqueCommand(tick=int(last.tick), torque=last.torque.tolist(),
                                                         saturated=[False] * n, source=source)
            wanted = commands.pop(applied_command_tick(plant.k, delay), None) if plant.k >= delay else None
            plant._on_command(wanted or TorqueCommand(tick=plant.k, torque=zeta0, saturated=[False] * n,
                                                      source=source))
            for t in [t for t in commands if t < plant.k - 10]:
                del commands[t]
            if k == CHECK:
                gc.collect()
                tracemalloc.start()
                measured['start'] = _sizes(plant, controller, ff)
        gc.collect()
        grown = tracemalloc.get_traced_memory()[0]
        tracemalloc.stop()
        measured['end'] = _sizes(plant, controller, ff)
        accepted = ff.status.health.counts.get('goal_accepted', 0)
    finally:
        for node in (plant, controller, ff):
            node.destroy_node()
        rclpy.try_shutdown()
    assert plant.k >= TICKS - 10, plant.k                  # the loop ran (no reference ran out)
    assert accepted >= 10, accepted
    assert grown < 2_000_000, grown                        # bytes allocated since tick 20,000 still held
    for key, start in measured['start'].items():
        assert measured['end'][key] <= max(2 * start, start + 300), (key, measured)
