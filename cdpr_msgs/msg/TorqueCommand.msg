# Motor torque set-point zeta_m of Eq. (6), computed by the feedback loop at tick beta.
# Applied by the actuators at tick beta + j_beta and held for one dt_feedback (zero-order hold).

std_msgs/Header header   # stamp: time of the actuator state this command answers
uint64 tick              # feedback tick index beta of the actuator state this command answers
float64[] torque         # N m, zeta_m per winch (after saturation), positive in the pay-out direction
bool[] saturated         # per winch: true if the PID output was clamped to the torque limit
uint64 saturation_count  # total number of clamped winch-ticks since the controller started
bool safe_stop           # true: a watchdog command (stale data); the actuators hold it from the next tick
                         # on, whatever its tick, until a regular command arrives
bool brake               # true: the controller goes inactive (lifecycle deactivate); the actuators' brakes hold
                         # the drums from the next tick on, whatever its tick, until a regular command arrives
string source            # fully qualified name of the sending node; the plant applies commands only from its
                         # configured controller (a forged name cannot be told apart without DDS security)
