# Simulator ground truth (the paper's laser tracker) at feedback tick beta.

std_msgs/Header header   # stamp: sim time; frame_id: base frame name
uint64 tick              # feedback tick index beta
float64[] joint_position # rad, winch angles q (as ActuatorState.position), for a complete ground truth
float64[] joint_velocity # rad/s, winch velocities
float64[] pose           # m and rad, end-effector pose in the base frame (as EndEffectorSample.pose)
float64[] twist          # m/s and rad/s, end-effector twist
float64[] tensions       # N, cable tensions from Eq. (13) (0 for a slack cable)
float64[] elongations    # m, l - l_0 per cable (negative: the cable is slack)
float64[] unstrained_lengths  # m, l_0 = chi * q per cable
float64[] applied_torque # N m, per winch: the motor torque applied over the interval that ended here (the
                         # brakes' when braked), as ActuatorState.applied_torque; with the states, replays the plant
bool[] slack             # per cable: true if it carries no tension
bool[] saturated         # per winch: the command was clamped at torque_max over the interval that ended here
bool braked              # true: the winch brakes held the drums over that interval
