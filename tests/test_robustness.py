"""Bad input, stale data and malformed messages against the real node processes."""

import dataclasses
import math
import os
import signal
import time

import numpy as np
import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from free_run_robot import DT as FREE_RUN_DT, SETTLE, free_run_robot
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from test_throttle import stands_for

from cdpr_bringup_scripts.bag_io import read_messages
from cdpr_bringup_scripts.parameters import NODES
from cdpr_bringup_scripts.processes import NodeGroup, executable, ros_args
from cdpr_bringup_scripts.progress import RecordingProgress
from cdpr_model.mechanics.robot import load_robot
from cdpr_model.reference.scenario import default_trajectory
from cdpr_msgs.msg import (
    ActuatorState,
    FeedforwardReference,
    PlantState,
    ReferenceRequest,
    Status,
    TorqueCommand,
)
from cdpr_msgs.srv import LoadTrajectory
from cdpr_ros.command_chunks import chunk_commands
from cdpr_ros.convert import reference_ticks, trajectory_to_msg
from cdpr_ros.polling import PolledSubscriptions
from cdpr_ros.qos import CONTROL, REQUEST, STATUS_MONITOR
from cdpr_ros.status import NodeEvent, figures
from cdpr_ros.truth import chunk_samples

NEWEST = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)

# DDS entities in the test (a forked child, conftest); the tests of a free-run loop are wall_clock too (the
# others drive one node or two from the probe, and judge what they say, not when)
pytestmark = pytest.mark.ros_process

class Probe(Node):
    """Talks to one namespace: publishes inputs, collects outputs and status."""

    live: list['Probe'] = []     # destroyed by probe_env even when a test fails half-way

    def __init__(self, ns, refs=True, cmds=True):
        super().__init__('cdpr_test_probe')
        Probe.live.append(self)
        self.ns = ns
        self.status, self.refs, self.cmds = [], [], []
        self.create_subscription(Status, f'{ns}/status', self.status.append, STATUS_MONITOR)
        # per-tick topics in batches: one executor wake-up per message falls behind a 1 kHz loop
        self.polled = PolledSubscriptions(self)
        if refs:                 # 1 kHz of it: a test that does not look at it spares the 2 cores the load
            self.polled.add(FeedforwardReference, f'{ns}/feedforward_reference', self.refs.append, CONTROL)
        self.cmd_sub = None
        if cmds:
            self.cmd_sub = self.polled.add(TorqueCommand, f'{ns}/torque_command', self.cmds.append, CONTROL)
        self.reads_refs = refs
        self.state_pub = self.create_publisher(ActuatorState, f'{ns}/actuator_state', CONTROL)
        self.ref_pub = self.create_publisher(FeedforwardReference, f'{ns}/feedforward_reference', CONTROL)
        self.load = self.create_client(LoadTrajectory, f'{ns}/load_trajectory')

    def wired(self):
        """The controller's state and reference readers and the probe's command reader all matched."""
        refs = self.count_subscribers(f'{self.ns}/feedforward_reference')    # the probe's own reader too
        return (self.state_pub.get_subscription_count() > 0
                and refs >= (2 if self.reads_refs else 1) and self.ref_pub.get_subscription_count() >= refs
                and (self.cmd_sub is None or self.cmd_sub.get_publisher_count() > 0))

    def spin_for(self, seconds, until=None):
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            rclpy.spin_once(self, timeout_sec=0.02)
            self.polled.poll()
            if until is not None and until():
                return True
        return until is None

    def destroy_node(self):
        if self in Probe.live:
            Probe.live.remove(self)
            self.polled.destroy()
            super().destroy_node()

    def call_load(self, msg):
        fut = self.load.call_async(LoadTrajectory.Request(trajectory=msg))
        rclpy.spin_until_future_complete(self, fut, timeout_sec=60.0)
        return fut.result()


@pytest.fixture
def probe_env(ros_context):
    yield
    # A failed test skips its destroy_node; once, in CI, the test process then deadlocked inside Fast
    # DDS destroying a writer, so every probe is destroyed here, before the context goes.
    for probe in list(Probe.live):
        probe.destroy_node()


def _start(group, name, ns, params):
    """One node of the stack (``parameters.NODES`` names its package) in namespace ``ns``."""
    return group.start(NODES[name].package, name, ros_args(ns, params))


def _good_trajectory():
    return trajectory_to_msg(default_trajectory(load_robot('creator')), 'test', 'cdpr_base')


def _mutations():
    def nan_pose(m):
        m.poses[3000] = math.nan
    def inf_twist(m):
        m.twists[10] = math.inf
    def wrong_size(m):
        m.accelerations = list(m.accelerations)[:-1]
    def unreachable(m):
        m.poses = [v + (3.0 if i % 3 == 0 else 0.0) for i, v in enumerate(m.poses)]
    def too_fast(m):
        m.accelerations = [
            v - 30.0 if i % 3 == 2 and 4000 <= i // 3 < 4100 else v for i, v in enumerate(m.accelerations)
        ]

    def over_torque(m):  # a 1 m/s twist spike: the winch inertia term I q''_rg alone exceeds the limit
        m.twists[4000 * 3 + 2] += 1.0
    def bad_dof(m):
        m.dof = 4
    return [('nan_pose', nan_pose, 'pose is not finite'), ('inf_twist', inf_twist, 'twist is not finite'),
            ('wrong_size', wrong_size, 'accelerations has'), ('unreachable', unreachable, 'tension_min'),
            ('too_fast', too_fast, 'tension_min'), ('over_torque', over_torque, 'exceeds torque_max'),
            ('bad_dof', bad_dof, 'dof must be 3 or 6')]


def test_feedforward_rejects_bad_trajectories_and_streams_nothing(probe_env):
    probe = Probe('/robust_ff')
    with NodeGroup() as group:
        # no simulator here: wall time, and the stream starts without a /clock
        _start(group, 'feedforward', '/robust_ff',
               {'use_sim_time': False, 'reference_model': 'elasto_static', 'wait_for': ['cdpr_test_probe']})
        assert probe.load.wait_for_service(timeout_sec=30.0)
        for name, mutate, expected in _mutations():
            msg = _good_trajectory()
            msg.poses, msg.twists, msg.accelerations = (
                list(msg.poses),
                list(msg.twists),
                list(msg.accelerations),
            )
            mutate(msg)
            res = probe.call_load(msg)
            assert res is not None and not res.accepted, name
            assert expected in res.message, (name, res.message)
            assert math.isnan(res.min_tension)
        probe.spin_for(1.0)
        assert probe.refs == []                                  # nothing moved
        rejected = [s for s in probe.status if s.code == 'trajectory_rejected']
        assert len(rejected) == len(_mutations()) and all(s.level == Status.ERROR for s in rejected)
        res = probe.call_load(_good_trajectory())                # and a good one is still accepted
        assert res.accepted and res.min_tension > 0
        # the probe plays the controller: at tick 100, holding the references up to 150, it asks (best
        # effort, so again until answered) and gets what it lacks up to the lookahead (200)
        ask = probe.create_publisher(ReferenceRequest, '/robust_ff/reference_request', REQUEST)

        def ticks():
            return [t for r in probe.refs for t in reference_ticks(r, 3)]

        def asked(present, needed, expected):
            ask.publish(ReferenceRequest(present=present, needed=needed))
            return set(ticks()) >= expected
        assert probe.spin_for(10.0, until=lambda: asked(100, 150, set(range(150, 300))))
        probe.spin_for(0.3)
        assert sorted(ticks()) == list(range(150, 300))         # each once, in messages of <= 100 samples
        assert all(len(reference_ticks(r, 3)) <= 100 for r in probe.refs) and len(probe.refs) < 150
        assert probe.call_load(_good_trajectory()).accepted      # a new trajectory: all it holds is old
        probe.refs.clear()
        assert probe.spin_for(10.0, until=lambda: asked(100, 150, set(range(100, 300))))
        assert group.dead() is None
    probe.destroy_node()


def _ref(tick, n=3, zeta=-0.2):
    return FeedforwardReference(
        tick=tick,
        reference_model='rigid',
        q_ref=[40.0] * n,
        qd_ref=[0.0] * n,
        q_rg=[40.0] * n,
        qd_rg=[0.0] * n,
        qdd_rg=[0.0] * n,
        zeta_rg=[zeta] * n,
        zeta_f=[0.0] * n,
        tensions=[4.0] * n,
        feasible=True,
    )


def _state(tick, n=3, q=40.0):
    return ActuatorState(tick=tick, position=[q] * n, velocity=[0.0] * n, applied_torque=[-0.2] * n)


def test_controller_drops_non_finite_input_and_watchdog_holds_then_resumes(probe_env):
    probe = Probe('/robust_ctl')
    with NodeGroup() as group:
        # the watchdog is a free-run rule (in lockstep time belongs to the plant)
        controller = {'use_sim_time': True, 'state_timeout': 0.2, 'mode': 'free_run'}
        _start(group, 'pid_controller', '/robust_ctl', controller)
        assert probe.spin_for(30.0, until=probe.wired)
        probe.spin_for(0.5)
        probe.ref_pub.publish(_ref(0))
        bad = _state(0)
        bad.position = [40.0, math.nan, 40.0]
        probe.state_pub.publish(bad)
        short = _state(0)
        short.velocity = [0.0, 0.0]
        probe.state_pub.publish(short)
        assert probe.spin_for(
            5.0, until=lambda: len([s for s in probe.status if s.code == 'input_rejected']) == 2
        )
        assert probe.cmds == []                                  # nothing commanded from bad data
        probe.state_pub.publish(_state(0))
        assert probe.spin_for(5.0, until=lambda: len(probe.cmds) >= 1)
        assert not probe.cmds[0].safe_stop and np.allclose(probe.cmds[0].torque, [-0.2] * 3)
        # the sensor goes silent: the watchdog holds the static torque and says so
        assert probe.spin_for(5.0, until=lambda: any(s.code == 'state_stale' for s in probe.status))
        probe.spin_for(0.3)
        safe = [c for c in probe.cmds if c.safe_stop]
        assert safe and all(np.allclose(c.torque, [-0.2] * 3) for c in safe)
        # fresh data: the PID law resumes
        probe.ref_pub.publish(_ref(1))
        probe.state_pub.publish(_state(1))
        assert probe.spin_for(5.0, until=lambda: any(c.tick == 1 and not c.safe_stop for c in probe.cmds))
        # (its status follows the command: the node publishes commands first)
        assert probe.spin_for(5.0, until=lambda: any(s.code == 'resumed' for s in probe.status))
        assert group.dead() is None
    probe.destroy_node()


def test_fuzz_feedforward_and_controller_never_crash_nor_command_non_finite_torque(probe_env):
    rng = np.random.default_rng(1234)
    probe = Probe('/fuzz')
    with NodeGroup() as group:
        # free-run: each valid state is answered as it comes (lockstep would wait for the ticks in order)
        ctl = {'use_sim_time': True, 'mode': 'free_run'}
        _start(group, 'pid_controller', '/fuzz', ctl)
        feedforward = {'use_sim_time': True, 'reference_model': 'rigid', 'wait_for': ['cdpr_test_probe']}
        _start(group, 'feedforward', '/fuzz', feedforward)
        assert probe.load.wait_for_service(timeout_sec=30.0)
        # every path matched before the burst (a CI run's went out before the controller's readers and
        # writer had all matched, and the probe heard no command)
        assert probe.spin_for(30.0, until=probe.wired)
        specials = [math.nan, math.inf, -math.inf, 1e308, -1e308, 0.0]

        def values(n, valid=False):
            # valid: the right size, at any scale up to about 1e9 (beyond MAX_MAGNITUDE it is rejected too)
            if valid:
                return (rng.normal(0, 1, 3) * rng.choice([1.0, 100.0, 1e6, 1e9])).tolist()
            size = int(rng.choice([0, 1, 2, 3, 3, 3, 4, 8]))
            v = rng.normal(0, 100, size)
            if size and rng.random() < 0.5:
                v[rng.integers(size)] = rng.choice(specials)
            return v.tolist()

        for k in range(300):
            tick = k
            valid = bool(rng.random() < 0.5)          # a whole message of valid arrays, half the time
            probe.ref_pub.publish(
                FeedforwardReference(
                    tick=tick,
                    q_ref=values(3, valid),
                    qd_ref=values(3, valid),
                    q_rg=values(3, valid),
                    qd_rg=values(3, valid),
                    qdd_rg=values(3, valid),
                    zeta_rg=values(3, valid),
                    zeta_f=values(3, valid),
                    tensions=values(3, valid),
                )
            )
            probe.state_pub.publish(
                ActuatorState(tick=tick, position=values(3, valid), velocity=values(3, valid),
                              applied_torque=values(3, valid))
            )
            if k % 30 == 0:
                m = _good_trajectory()
                n = int(rng.integers(1, 50)) * 3
                m.poses, m.twists, m.accelerations = values(n), values(n), values(n)
                m.sample_period = float(rng.choice([0.001, 0.0, -1.0, math.nan]))
                res = probe.call_load(m)
                assert res is not None and not res.accepted
            rclpy.spin_once(probe, timeout_sec=0.0)
        probe.spin_for(2.0)
        assert group.dead() is None, group.dead().last_lines()
        # much of the valid half is answered, always with finite torques within the limit
        assert len(probe.cmds) >= 20, len(probe.cmds)
        tmax = load_robot('creator').actuator.torque_max
        assert all(len(c.torque) == 3 and np.all(np.isfinite(c.torque)) for c in probe.cmds)
        assert all(np.all(np.abs(c.torque) <= tmax) for c in probe.cmds)
        assert any(s.code == 'input_rejected' for s in probe.status)
    probe.destroy_node()


# ------------------------------------------------------------------------ a free-run node set under test
# The probe reads only status and the plant's newest tick; a recorder process keeps the run's ground truth
# and commands, in chunks, and the assertions read its bag once the run is over. A test process that read
# the 1 kHz topics itself fell seconds behind on a loaded machine and acted late (docs/known-issues.md).
# The node set runs the robot of tests/free_run_robot.py, CREATOR at a 4 ms loop: at 1 ms it overloads 2
# cores.

RECORDED = ('plant_state_chunk', 'torque_command_chunk')
TRUTH_CHUNK = 50           # ticks of ground truth a plant_state_chunk holds in these tests (0.2 s)


@dataclasses.dataclass
class Recorded:
    """The ticks of a run, from its bag's chunks: ground truth by tick, commands in the order sent."""

    truth: list = dataclasses.field(default_factory=list)      # cdpr_ros.truth.TruthSample
    cmds: list = dataclasses.field(default_factory=list)       # cdpr_ros.command_chunks.CommandSample


def _watch(ns):
    """A probe on ``ns`` that reads status and the plant's newest tick (best effort, depth 1)."""
    probe = Probe(ns, refs=False, cmds=False)
    probe.dt = FREE_RUN_DT           # s, the plant's tick
    probe.newest_tick = 0
    probe.heard = False              # any plant state received: the plant and this process have matched
    probe.tick_zero_at = None        # monotonic time of plant tick 0, from the first advancing tick heard

    def newest(m):
        probe.newest_tick, probe.heard = m.tick, True
        if probe.tick_zero_at is None and m.tick > 0:
            probe.tick_zero_at = time.monotonic() - m.tick * probe.dt
    probe.polled.add(PlantState, f'{ns}/plant_state', newest, NEWEST)
    return probe


def _wait_plant_time(probe, seconds, timeout=60.0):
    """Spin until the plant is ``seconds`` into its run, by its newest tick or by the wall clock.

    A free-run plant keeps wall time, so this holds even when this process hears its ticks late.
    """
    def reached():
        by_wall = probe.tick_zero_at is not None and time.monotonic() - probe.tick_zero_at >= seconds
        return by_wall or probe.newest_tick * probe.dt >= seconds

    return probe.spin_for(timeout, until=reached)


def _recording(probe, since=0):
    """The recorder's progress reports after ``probe.status[since]``: messages and ticks through by topic."""
    return [RecordingProgress.from_figures(figures(s))
            for s in probe.status[since:] if s.code == NodeEvent.RECORDING]


def _chunks_recorded(probe, ns, since=0):
    """torque_command_chunk messages in the bag by the newest recorder report after ``since`` (0: none)."""
    reports = _recording(probe, since)
    return reports[-1].messages.get(f'{ns}/torque_command_chunk', 0) if reports else 0


def _start_recorder(group, ns, bag, topics=RECORDED):
    params = {'output': str(bag), 'topics': [f'{ns}/{t}' for t in topics]}
    return _start(group, 'recorder', ns, params)


def _finish(probe, group, recorder, bag, robot):
    """End the run and return what the recorder kept of it, up to the newest tick heard.

    The plant sends ground truth ``TRUTH_CHUNK`` ticks a message: the one holding the cut goes by plant
    tick cut + ``TRUTH_CHUNK``, and the controller has sent its commands of that time too (at its
    watchdog period). Then the other nodes stop together, then the plant (stopped first, it would leave
    the controller without states: its safe-stop commands answer ticks before the cut); the recorder takes
    what is on its way, then stops. What the plant does after the cut (its command timeout) is not in the
    record.
    """
    cut = probe.newest_tick
    assert probe.spin_for(60.0, until=lambda: probe.newest_tick > cut + TRUTH_CHUNK), recorder.last_lines()
    plant = [n for n in group.nodes if n.label.endswith('/elastic_plant')]
    group.stop(10.0, [n for n in group.nodes if n is not recorder and n not in plant])
    for node in plant:
        group.stop_one(node)
    mark = len(probe.status)

    def settled():
        counts = _recording(probe, mark)
        return len(counts) >= 2 and counts[-1] == counts[-2]
    assert probe.spin_for(60.0, until=settled), recorder.last_lines()
    group.stop_one(recorder)
    assert recorder.proc.returncode in (0, -signal.SIGINT), recorder.last_lines()
    rec = Recorded()
    n, dof = robot.n_cables, robot.dof
    for topic, _, _, msg in read_messages(bag, {f'{probe.ns}/{t}' for t in RECORDED}):
        if topic.endswith('/plant_state_chunk'):
            rec.truth += [m for m in chunk_samples(msg, n, dof) if m.tick <= cut]
        else:
            rec.cmds += [c for c in chunk_commands(msg, n) if c.tick <= cut]
    rec.truth.sort(key=lambda m: m.tick)
    return rec


def _motion_ticks(robot):
    """Plant ticks from the start to the end of the motion (t_f; the pause after it is not waited for)."""
    motion = default_trajectory(robot)
    return round((motion.motion_end - motion.time[0]) / robot.control.dt_feedback)


def _ticks(robot, seconds):
    """``seconds`` of ``robot``'s plant ticks."""
    return round(seconds / robot.control.dt_feedback)


def _failure_log(probe, plant, controller):
    """What to print when a scenario fails: every status, the newest tick heard, both nodes' last lines."""

    def log():
        return '\n'.join(
            [f'{s.node} {s.tick} {s.code} {s.message}' for s in probe.status if s.code != NodeEvent.RECORDING]
            + [f'probe: newest plant tick {probe.newest_tick}', '--- plant:', plant.last_lines(),
               '--- controller:', controller.last_lines()]
        )

    return log


def _start_free_run(group, ns, bag, robot, **plant_params):
    """A recorder and the four nodes in free-run with the robot file's motion, the plant forever.

    ``robot`` is the path of the robot file (tests/free_run_robot.py).

    The recorder keeps the chunks of ground truth and commands (not the 1 kHz topics: a lighter load on 2
    cores) and may miss the first ticks, which no test judges. Returns (plant, controller, recorder).
    """
    recorder = _start_recorder(group, ns, bag)
    common = {'use_sim_time': True, 'robot': str(robot)}
    plant_args = {'mode': 'free_run', 'end_time': 0.0, 'robot': str(robot), 'truth_chunk': TRUTH_CHUNK,
                  **plant_params}
    plant = _start(group, 'elastic_plant', ns, plant_args)
    ctl = _start(group, 'pid_controller', ns, {**common, 'mode': 'free_run'})
    feedforward = {**common, 'reference_model': 'elasto_static'}
    _start(group, 'feedforward', ns, feedforward)
    _start(group, 'trajectory_publisher', ns, common)
    return plant, ctl, recorder


def _lose_the_controller_mid_motion(probe, group, ns, bag, robot, how, into=0.5):
    """Start the free-run node set, stop or crash the controller ``into`` s into the motion.

    Returns (plant, controller, recorder, the newest plant tick heard when it went).
    """
    plant, ctl, recorder = _start_free_run(group, ns, bag, robot)
    assert _wait_plant_time(probe, SETTLE + into), _failure_log(probe, plant, ctl)()
    # Stopped (SIGINT) or crashed (SIGKILL: its DDS participant stays matched until its lease runs out).
    # (A stalled controller is tested in simulated time: tests/test_supervision.py.)
    if how == 'stop':
        group.stop_one(ctl)
    else:
        os.killpg(ctl.proc.pid, signal.SIGKILL)
        ctl.proc.wait(timeout=10.0)
    return plant, ctl, recorder, probe.newest_tick


def _braked_for_good(truth):
    """The first tick of the run's last braked stretch, which lasts to its end."""
    assert truth and truth[-1].braked
    released = [m.tick for m in truth if not m.braked]
    return next(m.tick for m in truth if not released or m.tick > released[-1])


def _assert_nothing_ran_away(robot, truth, context):
    """Finite, and between the motion's ends: the brakes and the safe torques held the platform.

    Whether a cable slackens on the way depends on where this machine's scheduler puts a stall besides
    the test's own fault; tests/test_supervision.py judges the tensions through stalls, restarts, losses,
    e-stops and braking anywhere in the motion, in simulated time.
    """
    poses = np.array([m.pose for m in truth])
    assert np.all(np.isfinite(poses))
    # the platform stays between the motion's ends (holding the last torque once sent it to 3.4 m)
    low, high = robot.trajectory.start[2] - 0.05, robot.trajectory.goal[2] + 0.05
    zmin, zmax = int(np.argmin(poses[:, 2])), int(np.argmax(poses[:, 2]))
    assert low < poses[zmin, 2] and poses[zmax, 2] < high, (
        truth[zmin].tick, poses[zmin], truth[zmax].tick, poses[zmax], context(),
    )


@pytest.mark.wall_clock
def test_controller_crash_mid_motion_the_brakes_hold_the_platform(probe_env, tmp_path):
    path = free_run_robot(tmp_path)
    robot = load_robot(str(path))
    ns = '/crash_hold'
    probe = _watch(ns)
    diagnostics = []         # (wall time, DiagnosticStatus) of this namespace's nodes
    probe.create_subscription(DiagnosticArray, '/diagnostics', lambda m: diagnostics.extend(
        (time.monotonic(), st) for st in m.status if st.name.startswith(f'{ns}/')), 100)
    with NodeGroup() as group:
        bag = tmp_path / 'bag'
        # 2 s into the motion (2.5 s of plant time, as before the shorter settle): the probe hears the
        # plant's OK diagnostics before the command timeout (busy fresh clone: the first heard was WARN)
        plant, ctl, recorder, killed_at = _lose_the_controller_mid_motion(
            probe, group, ns, bag, path, 'crash', into=2.0)
        log = _failure_log(probe, plant, ctl)
        # command_timeout (0.5 s) and 3 s under the brakes: the drums stop within v / brake_deceleration
        # (< 0.5 s here), then are held
        assert probe.spin_for(120.0, until=lambda: probe.newest_tick > killed_at + _ticks(robot, 3.5)), log()
        assert all(n.proc.poll() is None for n in group.nodes if n is not ctl), log()     # the others go on
        rec = _finish(probe, group, recorder, bag, robot)
    assert any(s.code == 'command_timeout' for s in probe.status), log()
    braked = _braked_for_good(rec.truth)            # and nobody released them
    motion_end = _ticks(robot, robot.trajectory.settle + robot.trajectory.duration)
    timeout = _ticks(robot, 0.5)                    # command_timeout
    went = braked - timeout
    assert went < motion_end, (f'the controller went at tick {went}, after the motion', log())
    _assert_nothing_ran_away(robot, rec.truth, log)
    held = [m for m in rec.truth if m.tick > braked + _ticks(robot, 2.0)]
    assert held and all(np.max(np.abs(m.joint_velocity)) < 1e-9 for m in held), log()
    # /diagnostics: one status per node, each about once a second, the plant's WARN while braked. The
    # killed controller's may not have been heard yet when it went (tests/test_launch.py checks it).
    names = {st.name for _, st in diagnostics}
    alive = {f'{ns}/{n}' for n in ('elastic_plant', 'feedforward', 'trajectory_publisher', 'recorder')}
    assert alive <= names <= alive | {f'{ns}/pid_controller'}, names
    plant_diag = [(t, st) for t, st in diagnostics if st.name == f'{ns}/elastic_plant']
    assert all(st.hardware_id == 'creator' for _, st in plant_diag)
    assert 0.5 < float(np.median(np.diff([t for t, _ in plant_diag]))) < 2.0, [t for t, _ in plant_diag]
    assert plant_diag[0][1].level == DiagnosticStatus.OK
    warned = [st for _, st in plant_diag if st.level == DiagnosticStatus.WARN]
    assert warned and warned[-1].message.startswith('command_timeout'), [st.message for _, st in plant_diag]
    assert {kv.key: kv.value for kv in warned[-1].values}['braked'] == 'True'
    probe.destroy_node()


@pytest.mark.wall_clock
def test_estop_service_brakes_the_running_loop_and_the_reset_rejoins(probe_env, tmp_path):
    # The wiring of the plant's estop services; the rule itself is tested in simulated time
    # (tests/test_supervision.py). Free-run: a lockstep loop at full speed beside this process's
    # readers delayed the controller's status by 30 s here (docs/known-issues.md).
    from std_srvs.srv import Trigger
    path = free_run_robot(tmp_path)
    robot = load_robot(str(path))
    ns = '/estop'
    probe = _watch(ns)
    end_tick = _motion_ticks(robot)
    estop = probe.create_client(Trigger, f'{ns}/estop')
    reset = probe.create_client(Trigger, f'{ns}/estop_reset')

    def call(client):
        assert client.wait_for_service(timeout_sec=30.0)
        fut = client.call_async(Trigger.Request())
        rclpy.spin_until_future_complete(probe, fut, timeout_sec=30.0)
        assert fut.result() is not None and fut.result().success

    def after_press(code):
        return [s.tick for s in probe.status if s.code == code and s.tick > pressed]

    with NodeGroup() as group:
        plant, ctl, recorder = _start_free_run(group, ns, tmp_path / 'bag', path)
        log = _failure_log(probe, plant, ctl)
        # 2 s into the 3 s motion: the drums still turn, and the reference is close to its end by the reset
        assert _wait_plant_time(probe, SETTLE + 2.0), log()
        call(estop)
        assert probe.spin_for(60.0, until=lambda: any(s.code == 'estop' for s in probe.status)), log()
        pressed = next(s.tick for s in probe.status if s.code == 'estop')
        # held for 0.8 s: the drums are at rest within v / brake_deceleration (< 0.5 s here)
        assert probe.spin_for(120.0, until=lambda: probe.newest_tick > pressed + _ticks(robot, 0.8)), log()
        call(reset)
        # Tracking is back once the controller says 'rejoined' (after its ramp if the reference moved on
        # while braked, at once if not). Waiting for the plant's estop_reset and 'no rejoining heard yet'
        # instead judged the platform mid-ramp when the controller's status came after the plant's.
        back = probe.spin_for(120.0, until=lambda: after_press('estop_reset') and after_press('rejoined'))
        assert back, log()
        joined = max(after_press('rejoined'))
        until = max(end_tick, joined) + _ticks(robot, 1.5)
        assert probe.spin_for(120.0, until=lambda: probe.newest_tick > until), log()
        assert group.dead() is None, group.dead().last_lines()
        rec = _finish(probe, group, recorder, tmp_path / 'bag', robot)
    released = after_press('estop_reset')[0]
    truth = rec.truth
    assert truth[-1].tick > until, (truth[-1].tick, until)
    assert all(m.braked for m in truth if pressed < m.tick <= released), log()
    held = [m for m in truth if pressed + _ticks(robot, 0.5) < m.tick <= released]
    assert held and all(np.max(np.abs(m.joint_velocity)) < 1e-9 for m in held), log()
    _assert_nothing_ran_away(robot, truth, log)
    final = np.array(truth[-1].pose)
    assert np.max(np.abs(final - robot.trajectory.goal)) < 2e-3, (final - robot.trajectory.goal, log())
    probe.destroy_node()


def _rogue(probe, ns, robot, bag, plant_params, robot_file):
    """The free-run node set with a second node publishing 1e9 N m mid-motion; (failure log, recorded).

    It publishes at about 1 kHz for 1 s, for the plant's next ticks.
    """
    rogue = probe.create_publisher(TorqueCommand, f'{ns}/torque_command', CONTROL)
    with NodeGroup() as group:
        plant, ctl, recorder = _start_free_run(group, ns, bag, robot_file, **plant_params)
        log = _failure_log(probe, plant, ctl)
        assert _wait_plant_time(probe, SETTLE + 0.5), log()
        end = time.monotonic() + 1.0
        while time.monotonic() < end:        # for the plant's next ticks, by its newest one
            rogue.publish(TorqueCommand(tick=probe.newest_tick + 1, torque=[1e9] * 3, saturated=[False] * 3))
            probe.spin_for(0.001)
        until = _motion_ticks(robot) + _ticks(robot, 1.5)
        assert probe.spin_for(90.0, until=lambda: probe.newest_tick > until), log()
        assert group.dead() is None, group.dead().last_lines()
        rec = _finish(probe, group, recorder, bag, robot)
    assert rec.truth[-1].tick > until, (rec.truth[-1].tick, until)
    return log, rec


@pytest.mark.wall_clock
def test_a_rogue_command_publisher_is_named_and_moves_nothing(probe_env, tmp_path):
    # Before arbitration the plant applied the rogue's torque: the platform fell to z = -69 m.
    path = free_run_robot(tmp_path)
    robot = load_robot(str(path))
    ns = '/rogue'
    probe = _watch(ns)
    log, rec = _rogue(probe, ns, robot, tmp_path / 'bag', {}, path)
    named = [s.message for s in probe.status if s.code == 'multiple_command_publishers']
    assert named and any('cdpr_test_probe' in m or 'an unnamed source' in m for m in named), log()
    assert rec.truth
    assert max(abs(t) for m in rec.truth for t in m.applied_torque) <= robot.actuator.torque_max
    _assert_nothing_ran_away(robot, rec.truth, log)
    final = rec.truth[-1]
    assert (
        np.max(np.abs(np.array(final.pose) - robot.trajectory.goal)) < 2e-3
        and np.max(np.abs(final.joint_velocity)) < 1e-3
    ), log()
    probe.destroy_node()


@pytest.mark.wall_clock
def test_a_rogue_command_brakes_a_composed_plant_whose_commands_come_in_process(probe_env, tmp_path):
    # cdpr_ros.intra: in one process the controller's commands skip DDS; a rogue's still reach the plant
    import yaml
    ns = '/rogue_composed'
    nodes = {'elastic_plant': {'mode': 'free_run', 'end_time': 0.0, 'foreign_commands': 'brake'},
             'pid_controller': {'use_sim_time': True, 'mode': 'free_run'},
             'feedforward': {'use_sim_time': True, 'reference_model': 'elasto_static'},
             'trajectory_publisher': {'use_sim_time': True}}
    params = tmp_path / 'params.yaml'
    params.write_text(yaml.safe_dump(
        {f'{ns}/{name}': {'ros__parameters': {'robot': str(free_run_robot(tmp_path)), **p}}
         for name, p in nodes.items()}))
    probe = _watch(ns)
    braked = []
    probe.polled.add(PlantState, f'{ns}/plant_state', lambda m: m.braked and braked.append(m.tick), NEWEST)
    rogue = probe.create_publisher(TorqueCommand, f'{ns}/torque_command', CONTROL)
    with NodeGroup() as group:
        composed = group.start_command(
            [str(executable('cdpr_bringup_scripts', 'composed')), *nodes, '--ros-args', '-r', f'__ns:={ns}',
             '--params-file', str(params)], 'composed')

        def log():
            return '\n'.join([f'{s.node} {s.tick} {s.code} {s.message}' for s in probe.status]
                             + [f'newest tick {probe.newest_tick}', composed.last_lines()])
        assert _wait_plant_time(probe, SETTLE + 0.5), log()
        assert not braked, log()                  # tracking, commanded in-process
        end = time.monotonic() + 0.3
        while time.monotonic() < end:
            rogue.publish(TorqueCommand(tick=probe.newest_tick + 1, torque=[1e9] * 3, saturated=[False] * 3))
            probe.spin_for(0.001)

        def stopped():
            codes = {s.code for s in probe.status if s.node.endswith('elastic_plant')}
            return {'multiple_command_publishers', 'estop'} <= codes and bool(braked)
        assert probe.spin_for(30.0, until=stopped), log()
        assert group.dead() is None, group.dead().last_lines()
    probe.destroy_node()


@pytest.mark.wall_clock
def test_with_arbitration_off_a_rogue_torque_is_clamped_and_the_platform_lands_on_the_floor(
    probe_env, tmp_path
):
    # The plant alone, accepting any source, driven only by the rogue: 1e9 N m of pay-out for 1 s.
    path = free_run_robot(tmp_path, workspace={'floor_z': 0.3})       # m, 0.32 m under the start pose
    robot = load_robot(str(path))
    ns = '/rogue_off'
    probe = _watch(ns)
    rogue = probe.create_publisher(TorqueCommand, f'{ns}/torque_command', CONTROL)
    bag = tmp_path / 'bag'

    def braked_at():
        return next((s.tick for s in probe.status if s.code == 'command_timeout'), None)

    with NodeGroup() as group:
        recorder = _start_recorder(group, ns, bag)
        plant = _start(group, 'elastic_plant', ns, {'mode': 'free_run', 'robot': str(path), 'controller': '',
                                                    'truth_chunk': TRUTH_CHUNK})
        # the rogue goes once the plant has matched this process and the recorder has the plant's tick 0
        def recorded():
            return any(c.through.get(f'{ns}/plant_state_chunk', -1) >= 0 for c in _recording(probe))
        assert probe.spin_for(60.0, until=lambda: probe.heard and recorded()), recorder.last_lines()
        end = time.monotonic() + 1.0
        while time.monotonic() < end:
            rogue.publish(TorqueCommand(tick=probe.newest_tick + 1, torque=[1e9] * 3, saturated=[False] * 3))
            probe.spin_for(0.001)
        # no command any more: the brakes hold the drums after command_timeout; the platform lies on the floor
        second = _ticks(robot, 1.0)
        assert probe.spin_for(
            60.0, until=lambda: braked_at() is not None and probe.newest_tick > braked_at() + second
        ), plant.last_lines()
        assert group.dead() is None, group.dead().last_lines()
        tail = plant.last_lines()
        rec = _finish(probe, group, recorder, bag, robot)
    codes = [s.code for s in probe.status]
    assert 'command_saturated' in codes and 'floor_contact' in codes, (codes, tail)
    assert any(all(m.saturated) for m in rec.truth)
    driven = [t for m in rec.truth if not m.braked for t in m.applied_torque]
    assert max(abs(t) for t in driven) <= robot.actuator.torque_max
    z = np.array([m.pose[2] for m in rec.truth])
    last = rec.truth[-1]
    assert last.tick > braked_at() + second and last.braked, (last.tick, braked_at())
    assert z.min() >= 0.3 and z[-1] == 0.3 and np.max(np.abs(last.twist[:3])) == 0.0, (z.min(), z[-1], tail)
    probe.destroy_node()


# After a crash Fast DDS gives the restarted process the dead one's participant id and shared-memory
# ports; in 4 of 23 runs here the test's reader then got the new controller's commands and status late
# or never (docs/known-issues.md), so this variant runs only with --known-defects.
@pytest.mark.wall_clock
@pytest.mark.parametrize('how', ['stop', pytest.param('crash', marks=pytest.mark.known_defect)])
def test_controller_restarted_mid_run_resumes_safely_in_free_run(probe_env, tmp_path, how):
    path = free_run_robot(tmp_path)
    robot = load_robot(str(path))
    ns = f'/restart_{how}'
    probe = _watch(ns)
    end_tick = _motion_ticks(robot)
    bag = tmp_path / 'bag'

    def controller_gone():
        readers = probe.get_subscriptions_info_by_topic(f'{ns}/actuator_state')
        return all(i.node_name.removesuffix('_polled') != 'pid_controller' for i in readers)

    with NodeGroup() as group:
        # 2.5 s into the 3 s motion: the reference is near its end when the new controller joins it
        plant, ctl, recorder, killed_at = _lose_the_controller_mid_motion(probe, group, ns, bag, path, how,
                                                                          into=2.5)
        assert probe.spin_for(10.0, until=lambda: any(s.code == 'command_timeout' for s in probe.status)), (
            _failure_log(probe, plant, ctl)()
        )
        # Restart once the old controller has left the graph: at once after a stop, after Fast DDS's
        # participant lease (20 s) after a crash. Within the lease every writer that served the dead
        # reader over shared memory is ~10x slower per publish, and a controller restarted then made
        # the loop oscillate and slacken cables (docs/known-issues.md).
        assert probe.spin_for(40.0, until=controller_gone), 'the stopped controller never left the graph'
        seen_before = len(probe.status)
        restarted = _start(group, 'pid_controller', ns,
                           {'use_sim_time': True, 'mode': 'free_run', 'robot': str(path)})
        # the new controller finds the platform braked away from the reference and joins it gently
        log = _failure_log(probe, plant, restarted)

        # (only the new controller's rejoin counts: the first one may have rejoined after a watchdog stop
        # of its own, and counting that judged the final pose in the middle of the new ramp - the likely
        # cause of one CI failure, 0.17 m short of the goal)
        def new_rejoin():
            return next((s.tick for s in probe.status[seen_before:] if s.code == 'rejoined'), None)
        assert probe.spin_for(60.0, until=lambda: new_rejoin() is not None), log()
        at_rejoin = len(probe.status)
        chunks_then = _chunks_recorded(probe, ns)
        # ... and then tracks to the goal of the motion and holds it (for 1.5 s after both the motion's
        # end and the rejoin)
        until = max(end_tick, new_rejoin()) + _ticks(robot, 1.5)
        assert probe.spin_for(90.0, until=lambda: probe.newest_tick > until), log()
        # The recorder hears the restarted controller once discovery has matched them: 1.7 s in one
        # in-tree run, not within the 1.5 s above in one CI run (2026-12-22). What is judged below needs
        # two of its chunks after the rejoin in the bag: wait for the recorder to say it has them.
        def heard_new():
            return _chunks_recorded(probe, ns, at_rejoin) >= chunks_then + 2
        assert probe.spin_for(60.0, until=heard_new), ('the recorder never recorded the new commands', log())
        assert all(n.proc.poll() is None for n in group.nodes if n is not ctl), log()
        rec = _finish(probe, group, recorder, bag, robot)
    rejoins = [s for s in probe.status[seen_before:] if s.code == 'rejoining']
    ramp = figures(rejoins[0]) if rejoins else {}
    assert ramp and ramp['offset_rad'] > 1e-3 and ramp['ramp_s'] > 0.0          # a real ramp, not a step
    after = [c for c in rec.cmds if c.tick > killed_at]
    assert after and all(np.all(np.isfinite(c.torque)) for c in after)
    assert all(np.all(np.abs(c.torque) <= robot.actuator.torque_max) for c in after)
    # the PID law, not a hold, from the new rejoin on: every command the recorder kept says so (how many it
    # kept is not judged: it hears a restarted controller only once discovery has matched them, which
    # took 1.7 s in one in-tree run, 2026-12-22)
    tracking = [c for c in after if c.tick >= new_rejoin()]
    assert tracking and not any(c.safe_stop for c in tracking), log()
    _assert_nothing_ran_away(robot, rec.truth, log)
    final = rec.truth[-1]
    assert final.tick > until, (final.tick, until)
    assert np.max(np.abs(np.array(final.pose) - robot.trajectory.goal)) < 2e-3, (
        np.array(final.pose) - robot.trajectory.goal, final.tick, log(),
    )  # elasto-static: at the goal
    probe.destroy_node()


def test_streamed_samples_are_checked_and_a_bad_one_holds_the_last_good(probe_env):
    from cdpr_msgs.msg import EndEffectorSample
    probe = Probe('/stream')
    pub = probe.create_publisher(EndEffectorSample, '/stream/desired_sample', CONTROL)
    with NodeGroup() as group:
        _start(group, 'feedforward', '/stream', {'use_sim_time': True, 'reference_model': 'elasto_static'})
        assert probe.spin_for(30.0, until=lambda: pub.get_subscription_count() > 0)
        probe.spin_for(0.5)
        good = [0.299, -0.047, 0.623]
        samples = [
            EndEffectorSample(tick=0, pose=good, twist=[0.0] * 3, acceleration=[0.0] * 3),
            EndEffectorSample(tick=1, pose=[0.299, math.nan, 0.623], twist=[0.0] * 3, acceleration=[0.0] * 3),
            EndEffectorSample(tick=2, pose=[3.0, 0.0, 1.0], twist=[0.0] * 3, acceleration=[0.0] * 3),
            EndEffectorSample(tick=3, pose=good, twist=[0.0] * 3, acceleration=[0.0, 0.0, 1.0]),
        ]
        for s in samples:
            pub.publish(s)
        assert probe.spin_for(10.0, until=lambda: len(probe.refs) >= 4
                              and len([s for s in probe.status if s.code == 'sample_rejected']) >= 2)
        refs = {r.tick: r for r in probe.refs}
        assert refs[1].q_ref == refs[0].q_ref and refs[2].q_ref == refs[0].q_ref  # held, not moved
        assert list(refs[3].tensions) != list(refs[0].tensions)  # accelerating: more tension
        rejected = [s.message for s in probe.status if s.code == 'sample_rejected']
        assert any('pose is not finite' in m for m in rejected) and any(
            'tension_min' in m for m in rejected
        ), rejected
        # elasto-static: q_ref is shorter than q_rg by the cable elongation
        assert all(a < b for a, b in zip(refs[0].q_ref, refs[0].q_rg, strict=True))
        assert all(np.isfinite(v) for r in probe.refs for v in r.q_ref)
    probe.destroy_node()


FLOAT_SPECIALS = (('nan', math.nan), ('inf', math.inf), ('-inf', -math.inf))


def test_nan_and_inf_in_every_float_field_are_rejected_by_name_and_move_nothing(probe_env):
    """Each float field of each message a node takes, poisoned in turn with NaN, +Inf and -Inf."""
    from cdpr_msgs.msg import EndEffectorSample
    ns = '/every_field'
    probe = Probe(ns)
    sample_pub = probe.create_publisher(EndEffectorSample, f'{ns}/desired_sample', CONTROL)
    cmd_pub = probe.create_publisher(TorqueCommand, f'{ns}/torque_command', CONTROL)
    states = []
    probe.polled.add(ActuatorState, f'{ns}/actuator_state', states.append, CONTROL)

    def codes(code):
        return [s for s in probe.status if s.code == code]

    def said(code):
        return sum(stands_for(s) for s in codes(code))     # a fault repeated is said with its count

    with NodeGroup() as group:
        feedforward = {'use_sim_time': True, 'reference_model': 'rigid', 'wait_for': ['cdpr_test_probe']}
        _start(group, 'feedforward', ns, feedforward)
        _start(group, 'pid_controller', ns, {'use_sim_time': True, 'watchdog': False})
        _start(group, 'elastic_plant', ns, {'autostart': False, 'controller': ''})  # the probe commands too
        assert probe.load.wait_for_service(timeout_sec=30.0)
        assert probe.spin_for(
            30.0,
            until=lambda: (
                probe.state_pub.get_subscription_count()
                and sample_pub.get_subscription_count()
                and cmd_pub.get_subscription_count()
                and probe.ref_pub.get_subscription_count() >= 2
                and states
            ),
        )     # the controller and the probe itself read the references
        probe.spin_for(0.5)

        # Trajectory (service): every scalar and array float field
        for field in ('sample_period', 'motion_start', 'motion_end', 'poses', 'twists', 'accelerations'):
            for label, value in FLOAT_SPECIALS:
                msg = _good_trajectory()
                if field in ('poses', 'twists', 'accelerations'):
                    values = list(getattr(msg, field))
                    values[3 * 2500 + 1] = value
                    setattr(msg, field, values)
                else:
                    setattr(msg, field, value)
                res = probe.call_load(msg)
                assert res is not None and not res.accepted, (field, label)
                name = {'poses': 'pose', 'twists': 'twist', 'accelerations': 'acceleration'}.get(field, field)
                assert name in res.message, (field, label, res.message)

        # EndEffectorSample (stream): every array; nothing is published for a bad first sample
        for field in ('pose', 'twist', 'acceleration'):
            for _, value in FLOAT_SPECIALS:
                s = EndEffectorSample(
                    tick=1, pose=[0.299, -0.047, 0.623], twist=[0.0] * 3, acceleration=[0.0] * 3
                )
                values = list(getattr(s, field))
                values[1] = value
                setattr(s, field, values)
                sample_pub.publish(s)
        # the same fault three times within a second: said once at once, then once with its count
        assert probe.spin_for(10.0, until=lambda: said('sample_rejected') >= 9)
        for field in ('pose', 'twist', 'acceleration'):
            assert sum(stands_for(s) for s in codes('sample_rejected')
                       if f'{field} is not finite' in s.message) == 3, field

        # FeedforwardReference and ActuatorState (controller): every array, one field at a time so that
        # the status history (depth 50) never overflows before the probe reads it
        bad_inputs = 0
        for field in ('q_ref', 'qd_ref', 'q_rg', 'qd_rg', 'qdd_rg', 'zeta_rg', 'zeta_f', 'tensions',
                      'position', 'velocity', 'applied_torque'):
            for _, value in FLOAT_SPECIALS:
                if field in ('position', 'velocity', 'applied_torque'):
                    st = _state(7)
                    setattr(st, field, [40.0, value, 40.0])
                    probe.state_pub.publish(st)
                else:
                    r = _ref(7)
                    setattr(r, field, [0.0, value, 0.0])
                    probe.ref_pub.publish(r)
                bad_inputs += 1
            assert probe.spin_for(10.0, until=lambda n=bad_inputs: len(codes('input_rejected')) >= n), field
        rejected = [s.message for s in codes('input_rejected')]
        for field in (
            'q_ref',
            'qd_ref',
            'q_rg',
            'qd_rg',
            'qdd_rg',
            'zeta_rg',
            'zeta_f',
            'tensions',
            'position',
            'velocity',
            'applied_torque',
        ):
            assert sum(f': {field} must be 3 finite numbers' in m for m in rejected) == 3, field

        # TorqueCommand (plant): the torque array; the plant does not start on a rejected command
        for _, value in FLOAT_SPECIALS:
            cmd_pub.publish(TorqueCommand(tick=0, torque=[-0.2, value, -0.2], saturated=[False] * 3))
        assert probe.spin_for(10.0, until=lambda: said('command_rejected') >= 3)
        assert all('torque must be 3 finite numbers' in s.message for s in codes('command_rejected'))

        probe.spin_for(0.5)
        # nothing was streamed or commanded from bad data: all the probe hears is its own poisoned messages
        assert len(probe.refs) == 24 and all(r.tick == 7 for r in probe.refs)
        assert len(probe.cmds) == 3 and not any(all(map(math.isfinite, c.torque)) for c in probe.cmds)
        plant_states = [
            m for m in states if all(map(math.isfinite, [*m.position, *m.velocity, *m.applied_torque]))
        ]
        assert plant_states and {m.tick for m in plant_states} == {0}     # and the plant never left tick 0
        assert not codes('trajectory_accepted')
        assert group.dead() is None
    probe.destroy_node()
