"""QoS profiles of the stack, chosen once so every node agrees (a mismatch silently drops data)."""

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from cdpr_model.control.events import Mode

# Per-tick control data (states, references, commands): reliable, with 10 s of history at 1 kHz so
# a reader has to fall 10 s behind before a tick is overwritten. (Keep-all was measured slower: its
# writers block on acknowledgements, about 0.6 ms per publish here.)
CONTROL = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10000, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.VOLATILE)

# Per-tick inputs of a free-running loop (the controller's actuator states, the plant's commands):
# best effort. A reliable reader that misses one sample holds every later one until the writer
# repairs the gap, which Fast DDS does on its next heartbeat: measured here, 0.25 s without states
# in about one free-run start in fifteen. A repaired sample is too old to act on anyway, and a lost
# one is a late tick, which free-run counts. Writers stay reliable, so recorders still get every tick.
STREAM = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100, reliability=ReliabilityPolicy.BEST_EFFORT,
                    durability=DurabilityPolicy.VOLATILE)


def per_tick_input(mode: Mode) -> QoSProfile:
    """QoS of a loop's per-tick input: lockstep needs every tick in order, free-run only the newest.

    Args:
        mode: the loop's mode.

    Returns:
        CONTROL for lockstep, STREAM for free-run.
    """
    return CONTROL if Mode(mode) is Mode.LOCKSTEP else STREAM


# The controller's reference requests (cdpr_model.control.streaming): best effort, newest only. A lost
# one is asked again within REQUEST_EVERY ticks or REQUEST_PERIOD s, and a reliable reader that missed one
# would hold the newer ones until a heartbeat repaired the gap.
REQUEST = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.BEST_EFFORT,
                     durability=DurabilityPolicy.VOLATILE)


# A whole desired trajectory: latched (transient local), so a feed-forward started later still gets it.
LATCHED = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)

# Status reports: reliable and latched for the last 50, so a late monitor still sees why a node stopped.
STATUS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=50, reliability=ReliabilityPolicy.RELIABLE,
                    durability=DurabilityPolicy.TRANSIENT_LOCAL)

# A monitor that must see every status (the experiment's, the tests'): the same, with a deep reader
# queue. With 50, a reader busy for a second behind a burst of reports loses the oldest (the likely
# cause of one test that never saw a 'rejoined' the controller had reason to send).
STATUS_MONITOR = QoSProfile(
    history=HistoryPolicy.KEEP_LAST, depth=10000, reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)

# /diagnostics: reliable, a short volatile queue, as diagnostic_updater publishes it (1 Hz, newest matters).
DIAGNOSTICS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.VOLATILE)

# platform_pose / platform_twist: reliable, newest few, volatile (RViz, Foxglove, best-effort readers match).
POSE = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10, reliability=ReliabilityPolicy.RELIABLE,
                  durability=DurabilityPolicy.VOLATILE)

# goal_pose from a planner or RViz: reliable, a few, volatile (RViz's goal tool publishes it reliable).
GOAL = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10, reliability=ReliabilityPolicy.RELIABLE,
                  durability=DurabilityPolicy.VOLATILE)

# Visualisation markers: best effort, only the latest matters to RViz and Foxglove.
MARKERS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.BEST_EFFORT,
                     durability=DurabilityPolicy.VOLATILE)

# /clock: reliable and latched (transient local, newest only), so a reader that matches late still
# learns where the plant is; rclpy's time source subscribes to /clock with a compatible profile.
CLOCK = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                   durability=DurabilityPolicy.TRANSIENT_LOCAL)

# The ros2_control brake line: reliable, a few, volatile, as a forward_command_controller subscribes
# (system defaults); a change must arrive, and the controller repeats the line once a second.
BRAKE = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10, reliability=ReliabilityPolicy.RELIABLE,
                   durability=DurabilityPolicy.VOLATILE)

# robot_description: latched (transient local, newest only), as robot_state_publisher publishes it.
DESCRIPTION = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)

# /tf: reliable, 100 deep, volatile: tf2_ros's DynamicBroadcasterQoS, so that tf2 listeners and RViz match.
TF = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100, reliability=ReliabilityPolicy.RELIABLE,
                durability=DurabilityPolicy.VOLATILE)

# /tf_static: reliable and latched (transient local, newest only): tf2_ros's StaticBroadcasterQoS.
TF_STATIC = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.TRANSIENT_LOCAL)
