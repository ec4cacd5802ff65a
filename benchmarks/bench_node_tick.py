"""The per-tick Python of the plant and the controller nodes, without the middleware.

Both nodes run in this process in lockstep, as in a composition (:mod:`cdpr_ros.intra`) and in namespaces
of their own, so nothing they publish is read or written to DDS: what is timed is a node's own work for
one tick, from the callback its hot path calls to the messages it hands on.

- plant: ``port.on_command`` with the command of the previous tick (the supervisor, one step of the plant,
  the state, the checks of ``observe``): it advances one tick;
- controller: ``_on_states`` with the state of a tick (checks, the PID law, the command, the request),
  and ``_store_reference`` with a message of 100 samples every 100 ticks.

Prebuilt messages, CREATOR at rest, rounds of 2,000 ticks alternating between the nodes; medians.

Run: ``python benchmarks/bench_node_tick.py [rounds] [--json]``
"""

from __future__ import annotations

import json
import os
import statistics
import sys
import time

os.environ.setdefault('ROS_DOMAIN_ID', str(1 + os.getpid() % 100))
os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')

import rclpy  # noqa: E402
from std_srvs.srv import Trigger  # noqa: E402

from cdpr_controller.pid_controller_node import PidControllerNode  # noqa: E402
from cdpr_model.control.controller import applied_command_tick  # noqa: E402
from cdpr_msgs.msg import ActuatorState, FeedforwardReference, TorqueCommand  # noqa: E402
from cdpr_ros import intra  # noqa: E402
from cdpr_sim.elastic_plant_node import ElasticPlantNode  # noqa: E402

TICKS = 2000
SAMPLES = 100           # references a message, as the feed-forward sends them
ARGS = ['--ros-args', '-p', 'mode:=lockstep', '-p', 'robot:=creator',
        '-r', 'elastic_plant:__ns:=/bench_plant', '-r', 'pid_controller:__ns:=/bench_controller']


def _plant_round(plant: ElasticPlantNode, commands: list[TorqueCommand]) -> float:
    """Microseconds a tick of ``port.on_command`` for the next ``TICKS`` commands."""
    first, delay = plant.k, plant.robot.control.delay_ticks
    t0 = time.perf_counter()
    for tick in range(first, first + TICKS):
        plant.port.on_command(commands[applied_command_tick(tick, delay)])   # the one tick k waits for
    wall = time.perf_counter() - t0
    if plant.k != first + TICKS:
        raise RuntimeError(f'the plant went from tick {first} to {plant.k}, not by {TICKS}')
    return wall / TICKS * 1e6


def _controller_round(controller: PidControllerNode, states: list[ActuatorState],
                      references: dict[int, FeedforwardReference], first: int) -> float:
    """Microseconds a tick of ``_on_states`` (and ``_store_reference`` every ``SAMPLES`` ticks)."""
    t0 = time.perf_counter()
    for tick in range(first, first + TICKS):
        ref = references.get(tick)
        if ref is not None:
            controller._store_reference(ref)
        controller._on_states([states[tick]])
    wall = time.perf_counter() - t0
    last = controller.sup.last
    if last is None or last.tick != first + TICKS - 1:
        raise RuntimeError(f'the controller answered up to {last}, not tick {first + TICKS - 1}')
    return wall / TICKS * 1e6


def main() -> None:
    """Print the medians (us a tick) of each node, or one JSON object with --json."""
    args = [a for a in sys.argv[1:] if a != '--json']
    rounds = int(args[0]) if args else 5
    rclpy.init(args=ARGS)
    intra.activate()
    plant = ElasticPlantNode()
    controller = PidControllerNode()
    try:
        bus = intra.active()
        assert bus is not None
        bus.refresh(time.monotonic())           # no reader outside the process: nothing goes to DDS
        n, total = plant.robot.n_cables, (rounds + 1) * TICKS + 1
        zeta0 = plant.zeta0.tolist()
        source = f'{plant.get_namespace()}/pid_controller'
        commands = [TorqueCommand(tick=t, torque=zeta0, saturated=[False] * n, source=source)
                    for t in range(total)]
        q0 = plant.plant.y[:n].tolist()
        ratio = controller.sup.ratio
        states = [ActuatorState(tick=t, position=q0, velocity=[0.0] * n, applied_torque=zeta0,
                                saturated=[False] * n) for t in range(total)]
        size = SAMPLES * n
        references = {
            t: FeedforwardReference(tick=t * ratio, q_ref=q0 * SAMPLES, qd_ref=[0.0] * size,
                                    q_rg=q0 * SAMPLES, qd_rg=[0.0] * size, qdd_rg=[0.0] * size,
                                    zeta_rg=zeta0 * SAMPLES, zeta_f=[0.0] * size, tensions=[1.0] * size,
                                    feasible=True)
            for t in range(0, total, SAMPLES // ratio)
        }
        plant._on_start(Trigger.Request(), Trigger.Response())
        plant.port.on_command(commands[0])          # time starts (the first j_beta ticks hold zeta0)
        # one round each to warm up, then alternating
        figures: dict[str, list[float]] = {'plant': [], 'controller': []}
        _plant_round(plant, commands)
        _controller_round(controller, states, references, 0)
        for k in range(1, rounds + 1):
            figures['plant'].append(_plant_round(plant, commands))
            figures['controller'].append(_controller_round(controller, states, references, k * TICKS))
    finally:
        plant.destroy_node()
        controller.destroy_node()
        rclpy.try_shutdown()
    result = {name: {'us_per_tick': round(statistics.median(v), 2), 'rounds': [round(x, 2) for x in v]}
              for name, v in figures.items()}
    if '--json' in sys.argv:
        print(json.dumps(result))
        return
    print(f'per-tick Python of a node, lockstep, no middleware (CREATOR, {TICKS} ticks a round, medians of '
          f'{rounds} alternating rounds)')
    for name, r in result.items():
        print(f'  {name:10s}: {r["us_per_tick"]:.1f} us a tick (rounds {r["rounds"]})')


if __name__ == '__main__':
    main()
