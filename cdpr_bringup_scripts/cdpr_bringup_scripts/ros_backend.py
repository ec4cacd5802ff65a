"""``cdpr-experiment --backend ros``: each model through the four node processes.

Metrics come from the messages they exchanged (the same functions as the offline backend compute them).
"""

from __future__ import annotations

import json
import tempfile
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import rclpy
from rclpy.node import Node
from std_srvs.srv import Trigger

from cdpr_bringup_scripts.launcher import read_launch, shipped_launch_file, start_launch
from cdpr_bringup_scripts.parameters import STACK
from cdpr_bringup_scripts.processes import NodeGroup, NodeProcess, NodeSpec, params_file
from cdpr_bringup_scripts.progress import RecordingProgress, bag_complete
from cdpr_model.control.events import Code, Mode
from cdpr_model.control.run_summary import RunEvent, RunSummary
from cdpr_model.reference.models import reference_trajectory
from cdpr_model.reference.scenario import Scenario
from cdpr_model.simulation.closed_loop import ClosedLoopLog
from cdpr_model.study.experiment import ModelRun, evaluate_run
from cdpr_msgs.msg import PlantState, PlantStateChunk, Status, TorqueCommand, TorqueCommandChunk
from cdpr_ros.command_chunks import CommandSample, chunk_commands
from cdpr_ros.polling import PolledSubscriptions
from cdpr_ros.qos import CONTROL, STATUS_MONITOR
from cdpr_ros.status import NodeEvent, figures
from cdpr_ros.truth import TruthSample, chunk_samples

# s without an answer from the plant's start service before the request is sent again
START_RESEND = 2.0


class RunFailed(RuntimeError):
    """A node died or the run timed out; the message names the node and quotes its last lines."""


@dataclass
class Collected:
    """What the monitor received during one run."""

    truth: dict[int, PlantState | TruthSample]
    commands: dict[int, TorqueCommand | CommandSample]
    status: list[Status]
    cpu_seconds: dict[str, float] | None = None


class Monitor(Node):
    """Reads a namespace's ground truth and commands, in chunks, and status (``n`` winches, ``dof``)."""

    def __init__(self, namespace: str, n: int, dof: int) -> None:
        super().__init__('cdpr_experiment_monitor', namespace=namespace or None)
        self.data = Collected({}, {}, [])
        self.n, self.dof = n, dof
        # Per-tick data is read in batches: a wake-up per message cost this process about 0.5 ms of CPU
        # per tick, taken from the nodes it watches on a 2-core machine. Ground truth and commands come in
        # chunks: the plant builds no message a tick for this monitor, nor does a composition serialise its
        # commands for it.
        self.polled = PolledSubscriptions(self)
        self.polled.add(PlantStateChunk, 'plant_state_chunk', self._on_truth, CONTROL)
        self.polled.add(TorqueCommandChunk, 'torque_command_chunk', self._on_commands, CONTROL)
        self.create_subscription(Status, 'status', self.data.status.append, STATUS_MONITOR)

    def spin_once(self, period: float = 0.02) -> None:
        """Handle status and services for up to ``period`` s, then take the queued per-tick messages."""
        rclpy.spin_once(self, timeout_sec=period)
        self.polled.poll()

    def destroy_node(self) -> None:
        """Destroy the polled subscriptions, then the node."""
        self.polled.destroy()
        super().destroy_node()

    def _on_truth(self, m: PlantStateChunk) -> None:
        for sample in chunk_samples(m, self.n, self.dof):
            self.data.truth[sample.tick] = sample

    def _on_commands(self, m: TorqueCommandChunk) -> None:
        for command in chunk_commands(m, self.n):
            self.data.commands[command.tick] = command

    def recorder_caught_up(self, namespace: str, ticks: int, every_command: bool = True) -> bool:
        """True once the recorder's progress reports say its bag is complete (:func:`bag_complete`)."""
        return bag_complete(self.progress(), namespace, ticks, every_command)

    def progress(self) -> list[RecordingProgress]:
        """The recorders' progress reports so far, read from their figures."""
        return [RecordingProgress.from_figures(figures(s))
                for s in self.data.status if s.code == NodeEvent.RECORDING]

    def has(self, code: Code) -> Status | None:
        """The first status received with this code, if any."""
        return next((s for s in self.data.status if s.code == code), None)


def node_params(sc: Scenario, model: str, mode: str, package: str, name: str) -> dict[str, object]:
    """Parameters of one node for a scenario (the same settings the offline backend used)."""
    s = sc.settings
    robot = sc.robot.source or sc.robot.name
    common = {'robot': robot, 'use_sim_time': True}
    if name == 'elastic_plant':
        duration = sc.trajectory.time[-1] - sc.trajectory.time[0]
        return {
            **common,
            'robot': sc.plant_robot.source or sc.plant_robot.name,
            'use_sim_time': False,
            'autostart': False,
            'mode': mode,
            'friction': s.friction,
            'law': s.law,
            'substeps': s.substeps,
            'encoder_counts': s.encoder_counts,
            'torque_noise': s.torque_noise,
            'noise_seed': s.noise_seed,
            'initial_pose': sc.trajectory.pose[0].tolist(),
            'end_time': float(duration),
        }
    if name == 'feedforward':
        return {**common, 'reference_model': model, 'law': s.law, 'substeps': s.substeps,
                'tension_method': s.tension_method, 'model_friction': s.model_friction}
    if name == 'pid_controller':
        return {**common, 'mode': mode}
    return common


def run_info(sc: Scenario, model: str, namespace: str, mode: str) -> dict[str, str]:
    """The run settings stored in a bag's custom data (what cdpr-analyze needs to rebuild the run)."""
    return {'robot': sc.robot.source or sc.robot.name,
            'plant_robot': sc.plant_robot.source or sc.plant_robot.name, 'model': model,
            'namespace': namespace, 'mode': mode,
            **{k: str(v) for k, v in asdict(sc.settings).items()}}


def run_model_ros(sc: Scenario, model: str, namespace: str = '/cdpr', mode: str = Mode.LOCKSTEP,
                  trajectory_file: str = '', timeout: float = 300.0,
                  record: Path | None = None,
                  overrides: dict[str, dict[str, object]] | None = None,
                  composed: bool = False) -> tuple[ModelRun, Collected]:
    """Run one reference model through the node processes and evaluate it.

    Args:
        sc: the scenario (the plant friction of its settings is the simulated one).
        model: reference model name.
        namespace: ROS namespace of the robot.
        mode: plant and controller mode (:class:`cdpr_model.control.events.Mode`).
        trajectory_file: via-point file for the trajectory publisher ('' = robot file motion).
        timeout: wall-clock limit, s.
        record: bag directory to record the run to (None: no bag).
        overrides: extra parameters per node name, e.g. ``{'pid_controller': {'transport': 'rclpy'}}``.
        composed: the four nodes in one process (``composed`` executable) instead of one each.

    Returns:
        (run, collected messages).

    Raises:
        RunFailed: a node died, a node rejected its input, or the run timed out.
    """
    own_context = not rclpy.ok()
    if own_context:
        rclpy.init()
    run = _Run(sc, model, namespace, Mode(mode), trajectory_file, timeout, record, overrides or {}, composed)
    try:
        with NodeGroup() as group, tempfile.TemporaryDirectory(prefix='cdpr_run_') as tmp:
            run.bring_up(group, Path(tmp))        # 1. the nodes (the launch file, or one composition)
            run.start(group)                      # 2. every listener matched, then the plant's start
            total = run.until_complete(group)     # 3. the loop, until the plant's run_complete
            run.drain(total)                      # 4. the last ticks' messages
            run.close_recording(group, total)     # 5. the bag complete, the recorder stopped
    finally:
        data = run.monitor.data
        run.monitor.destroy_node()
        if own_context:
            rclpy.try_shutdown()
    return evaluate_messages(sc, model, data), data


@dataclass
class _Run:
    """One model's run through the nodes, phase by phase (:func:`run_model_ros`)."""

    sc: Scenario
    model: str
    namespace: str
    mode: Mode
    trajectory_file: str
    timeout: float
    record: Path | None
    overrides: dict[str, dict[str, object]]
    composed: bool
    monitor: Monitor = field(init=False)
    recorder: NodeProcess | None = field(init=False, default=None)
    deadline: float = field(init=False, default=0.0)

    def __post_init__(self) -> None:
        self.monitor = Monitor(self.namespace, self.sc.robot.n_cables, self.sc.robot.dof)

    def _stack(self) -> dict[str, dict[str, object]]:
        """Each node's parameters: the scenario's, the overrides, the motion file, who must listen."""
        stack: dict[str, dict[str, object]] = {}
        for package, name in STACK:
            params = {**node_params(self.sc, self.model, self.mode, package, name),
                      **self.overrides.get(name, {})}
            if name == 'trajectory_publisher' and self.trajectory_file:
                params['trajectory_file'] = self.trajectory_file
            if name == 'feedforward' and self.record is not None:
                params['wait_for'] = ['pid_controller', 'recorder']
            stack[name] = params
        return stack

    def bring_up(self, group: NodeGroup, scratch: Path) -> None:
        """Start the recorder (if any) and the four nodes: the shipped launch file, or one composition."""
        ns = self.namespace
        recording: dict[str, object] = {} if self.record is None else {
            'output': str(self.record), 'run_info': json.dumps(run_info(self.sc, self.model, ns, self.mode))}
        stack = self._stack()
        params_path = scratch / 'params.yaml'
        if not self.composed:
            if self.record is not None:
                self.recorder = group.start_node(NodeSpec('cdpr_bringup_scripts', 'recorder', ns,
                                                          params=recording))
            params_path.write_text(params_file(ns, stack))
            # the shipped launch file with this run's parameters: what `ros2 launch` would start
            launch_args = {'namespace': ns, 'params_file': str(params_path), 'mode': str(self.mode),
                           'robot': str(stack['feedforward']['robot']),
                           'plant_robot': str(stack['elastic_plant']['robot']), 'reference_model': self.model}
            start_launch(group, read_launch(shipped_launch_file(), launch_args), scratch)
            return
        # composed, the recorder joins the process: no discovery between it and the nodes it records
        # (a new process is heard about 2 s late here, docs/known-issues.md)
        if self.record is not None:
            stack['recorder'] = recording
        params_path.write_text(params_file(ns, stack))
        self.recorder = group.start_node(NodeSpec('cdpr_bringup_scripts', 'composed', ns,
                                                  params_files=(str(params_path),), arguments=tuple(stack)))

    def start(self, group: NodeGroup) -> None:
        """Once the monitor (and the recorder) hear tick 0, the plant's start service."""
        self.deadline = time.monotonic() + self.timeout
        listeners = 1 if self.record is None else 2
        _start_when_matched(self.monitor, self.namespace, group, self.deadline, listeners)

    def until_complete(self, group: NodeGroup) -> int:
        """Spin until the plant's run_complete; a dead node, an error status or the deadline fail the run.

        Returns:
            The run's tick count.
        """
        monitor = self.monitor
        while monitor.has(RunEvent.RUN_COMPLETE) is None:
            monitor.spin_once()
            _fail_if_dead(group)
            bad = next((s for s in monitor.data.status if s.level >= Status.ERROR), None)
            if bad is not None:
                raise RunFailed(f'{bad.node} reported {bad.code}: {bad.message}')
            if time.monotonic() > self.deadline:
                tails = '\n'.join(f'--- {n.label}:\n{n.last_lines()}' for n in group.nodes)
                raise RunFailed(f'run did not complete within {self.timeout} s; newest plant tick seen '
                                f'{max(monitor.data.truth, default=None)}, newest command '
                                f'{max(monitor.data.commands, default=None)}; last lines:\n{tails}')
        monitor.data.cpu_seconds = {n.label: n.cpu_seconds() for n in group.nodes}
        complete = monitor.has(RunEvent.RUN_COMPLETE)
        assert complete is not None                 # the loop above ends only on it
        return int(complete.tick) + 1

    def drain(self, total: int) -> None:
        """The last ticks' states and (lockstep) commands, on their way at run_complete.

        A free-run controller may have skipped states, so there the commands are complete once their
        count stops growing.
        """
        monitor = self.monitor
        end = time.monotonic() + 10.0
        every_command = self.mode is Mode.LOCKSTEP
        count, still = -1, time.monotonic()
        while time.monotonic() < end:
            if len(monitor.data.truth) >= total and (
                len(monitor.data.commands) >= total or not every_command and time.monotonic() - still > 0.3
            ):
                break
            monitor.spin_once()
            if len(monitor.data.commands) != count:
                count, still = len(monitor.data.commands), time.monotonic()

    def close_recording(self, group: NodeGroup, total: int) -> None:
        """With a recorder: wait until its bag holds the run, then stop it (the composition with it)."""
        if self.record is None:
            return
        recorder = self.recorder
        assert recorder is not None
        end = time.monotonic() + 60.0
        while not self.monitor.recorder_caught_up(self.namespace, total, self.mode is Mode.LOCKSTEP):
            self.monitor.spin_once()
            if time.monotonic() > end:
                reports = self.monitor.progress()
                raise RunFailed(
                    f'the recorder did not catch up within 60 s with the {total} ticks: its last '
                    f'report {reports[-1] if reports else None}; last lines:\n{recorder.last_lines()}'
                )
        group.stop_one(recorder)
        if recorder.proc.returncode not in (0, -2):
            raise RunFailed(f'recorder exited with {recorder.proc.returncode}:\n{recorder.last_lines()}')


def _fail_if_dead(group: NodeGroup) -> None:
    """Raise RunFailed naming a node of ``group`` that exited, with its last lines."""
    dead = group.dead()
    if dead is not None:
        raise RunFailed(f'node {dead.label} exited with code {dead.proc.returncode}; last lines:\n'
                        f'{dead.last_lines()}')


def _start_when_matched(
    monitor: Monitor, namespace: str, group: NodeGroup, deadline: float, listeners: int
) -> None:
    """Call the plant's 'start' once every listener (monitor, recorder) subscribes: no tick is missed."""
    ns = namespace.rstrip('/')
    client = monitor.create_client(Trigger, f'{ns}/start')

    def heard_tick_0() -> bool:
        # The plant publishes tick 0 again every wait_period until it starts, and the controller answers it
        # each time: a listener that has both is matched to the writers (a subscription the graph shows may
        # not be yet: one run lost tick 0).
        if 0 not in monitor.data.truth or 0 not in monitor.data.commands:
            return False
        if listeners < 2:
            return True
        reports = monitor.progress()
        return bool(reports) and reports[-1].recorded_through(ns, 'plant_state') >= 0 and \
            reports[-1].recorded_through(ns, 'torque_command') >= 0

    while not (monitor.count_subscribers(f'{ns}/plant_state_chunk') >= listeners
               and monitor.count_subscribers(f'{ns}/torque_command') >= 1
               and monitor.count_subscribers(f'{ns}/torque_command_chunk') >= listeners
               and monitor.count_subscribers(f'{ns}/feedforward_reference') >= listeners
               and monitor.count_publishers(f'{ns}/torque_command') and client.service_is_ready()
               and heard_tick_0()):
        monitor.spin_once()
        _fail_if_dead(group)
        if time.monotonic() > deadline:
            raise RunFailed('the plant never offered its start service')
    # The plant's answer can be lost: when the request arrives, its response writer may not have matched
    # this client's reader yet (discovery runs each way on its own, and a new process is heard up to ~2 s
    # late here; once the demo waited 10 s for an answer that never came). Starting is idempotent, so the
    # request goes again every START_RESEND s until an answer comes or the plant is seen running.
    future = None
    resend = 0.0
    while not (max(monitor.data.commands, default=0) >= 1 or max(monitor.data.truth, default=0) >= 1):
        if future is not None and future.done():
            result = future.result()
            if result is None or not result.success:
                why = result.message if result is not None else future.exception()
                raise RunFailed(f'the plant refused to start: {why}')
            return
        now = time.monotonic()
        if now > deadline:
            raise RunFailed('the plant neither answered its start service nor started')
        if now >= resend:
            if future is not None:
                client.remove_pending_request(future)
            future = client.call_async(Trigger.Request())
            resend = now + START_RESEND
        monitor.spin_once()
        _fail_if_dead(group)


def run_timing(data: Collected) -> dict[str, Any]:
    """A run's speed: the plant's run_complete figures and the CPU seconds of each process.

    Raises:
        RunFailed: no run_complete report, or one without this version's figures.
    """
    done = next((s for s in data.status if s.code == RunEvent.RUN_COMPLETE), None)
    if done is None:
        raise RunFailed('no run_complete report')
    try:
        summary = RunSummary.from_figures(figures(done))
    except (KeyError, ValueError) as exc:
        raise RunFailed(f'a run_complete report without its figures ({exc}): {done.message!r}') from exc
    return {'ticks': summary.ticks, 'wall_s': summary.wall_s, 'real_time_factor': summary.real_time_factor,
            'late_ticks': summary.late_commands, 'latency_p50_us': summary.latency_p50_s * 1e6,
            'latency_p99_us': summary.latency_p99_s * 1e6,
            'cpu_s': {label.rsplit('/', 1)[-1]: sec for label, sec in (data.cpu_seconds or {}).items()}}


def evaluate_messages(sc: Scenario, model: str, data: Collected) -> ModelRun:
    """Metrics of a run from its plant_state and torque_command messages (live or from a bag)."""
    ticks = sorted(data.truth)
    n = sc.plant.n
    if ticks != list(range(len(ticks))):
        raise RunFailed(
            f'plant states missing: received {len(ticks)} ticks, last {ticks[-1] if ticks else None}'
        )
    states = np.array([np.concatenate([data.truth[k].joint_position, data.truth[k].joint_velocity,
                                       data.truth[k].pose, data.truth[k].twist]) for k in ticks])
    torques = np.array([data.commands[k].torque if k in data.commands else np.full(n, np.nan) for k in ticks])
    # The torque held from tick k to k + 1, as the plant recorded it at k + 1 (free-run may hold an older
    # one).
    applied = np.array(
        [data.truth[k + 1].applied_torque if k + 1 in data.truth else np.full(n, np.nan) for k in ticks]
    )
    sat = int(max((c.saturation_count for c in data.commands.values()), default=0))
    time_axis = sc.tick_time[: len(ticks)]
    log = ClosedLoopLog(time_axis, states, torques, applied, sat)
    plant = sc.true_plant()
    # the feed-forward node computed the same reference (one code path): the error's split uses it
    ref = reference_trajectory(sc, model)
    metrics, series = evaluate_run(sc, plant, log, sc.loop_inputs(ref.q_ref, ref.setpoints).q_ref)
    return ModelRun(model, ref, log, metrics, series)
