# Encoder measurement of the winches at feedback tick beta (Sec. 3.1.1).

std_msgs/Header header   # stamp: measurement time = tick * dt_feedback (sim time)
uint64 tick              # feedback tick index beta
float64[] position       # rad, q: drum angle per winch (q = l / chi, positive when paying out)
float64[] velocity       # rad/s, dq/dt per winch
float64[] applied_torque # N m, zeta_m applied during the interval that ended at this tick
bool braked              # true: the winch brakes held the drums over that interval (e-stop, or no command
                         # for command_timeout); applied_torque is then the brakes' torque
bool[] saturated         # per winch: the command asked for more than the actuator's torque_max over that
                         # interval, and applied_torque is the clamped one
