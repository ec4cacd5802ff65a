# A status report: accepted/rejected input, faults, watchdogs, saturation counters.

uint8 OK=0
uint8 WARN=1
uint8 ERROR=2
uint8 FATAL=3

std_msgs/Header header   # stamp: when the event was detected
string node              # fully qualified name of the reporting node
uint8 level              # one of OK, WARN, ERROR, FATAL
string code              # machine-readable event, e.g. "trajectory_rejected", "state_stale"
string message           # human-readable reason (which sample, which cable, which bound): not for parsing
uint64 tick              # tick the event refers to (0 if none)
string[] keys            # the event's figures for programs, e.g. "wall_s", "reports"; the unit ends the key
float64[] values         # one per key, in the unit the key names (NaN: not measured)
