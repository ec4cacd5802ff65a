"""QoS profiles of the stack, chosen once so every node agrees (a mismatch silently drops data)."""

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

# Per-tick control data (states, references, commands): reliable, with 10 s of history at 1 kHz so
# a reader has to fall 10 s behind before a tick is overwritten. (Keep-all was measured slower: its
# writers block on acknowledgements, about 0.6 ms per publish here.)
CONTROL = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10000, reliability=ReliabilityPolicy.RELIABLE,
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
