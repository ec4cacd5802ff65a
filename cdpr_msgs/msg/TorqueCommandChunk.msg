# Torque commands of a controller, k >= 1 of them in the order it sent them: what k TorqueCommand
# messages carry, in one message. Entry [j * n + i] of torque and saturated is winch i of command j. The
# controller sends one when `command_chunk` commands are held and at its periodic call (lockstep: every
# 50 ms; free-run: every watchdog_period), while someone subscribes: a full-rate log of the commands
# without a second reader of torque_command.

std_msgs/Header header     # stamp: that of the first command (the time of the state it answers)
uint64[] tick              # per command: feedback tick index beta of the actuator state it answers, k
float64[] torque           # N m, zeta_m per winch (after saturation), positive in the pay-out direction, k * n
bool[] saturated           # per winch: the PID output was clamped to the torque limit, k * n
uint64[] saturation_count  # per command: clamped winch-ticks since the controller started, k
bool[] safe_stop           # per command: a watchdog command (as TorqueCommand.safe_stop), k
string source              # fully qualified name of the sending node
