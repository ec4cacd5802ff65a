"""QoS profiles of the stack, chosen once so every node agrees (a mismatch silently drops data)."""

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

# Per-tick control data (states, references, commands): reliable and keep-all, so no tick is ever
# overwritten; a slow reader (a recorder, a monitor) slows the writer down instead of losing data.
CONTROL = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.VOLATILE)

# A whole desired trajectory: latched (transient local), so a feed-forward started later still gets it.
LATCHED = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)

# Status reports: reliable and latched for the last 50, so a late monitor still sees why a node stopped.
STATUS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=50, reliability=ReliabilityPolicy.RELIABLE,
                    durability=DurabilityPolicy.TRANSIENT_LOCAL)

# Visualisation markers: best effort, only the latest matters to RViz and Foxglove.
MARKERS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.BEST_EFFORT,
                     durability=DurabilityPolicy.VOLATILE)

# /clock: the ROS convention for simulators (best effort would let a node miss ticks in lockstep,
# so reliable here; rclpy's time source subscribes to /clock with a compatible profile).
CLOCK = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10, reliability=ReliabilityPolicy.RELIABLE,
                   durability=DurabilityPolicy.VOLATILE)
