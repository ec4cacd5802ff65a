# Simulator ground truth of k >= 1 consecutive feedback ticks: what k PlantState messages would carry,
# in one message, and what the k ActuatorState messages reported (measured_*: the encoders' angles and the
# torque sensors', which a calibration reads; the other fields are the truth a real robot does not know). Each array holds k samples, sample by sample: entry [j * n + i] is cable / winch i at
# tick `tick + j` (pose and twist: [j * dof + i]). The plant sends one every `truth_chunk` ticks, and the
# ticks left when the run ends, while someone subscribes: a full-rate log without a message a tick.

std_msgs/Header header   # stamp: sim time of the first sample; frame_id: base frame name
uint64 tick              # feedback tick index beta of the first sample
float64[] joint_position # rad, winch angles q (as PlantState.joint_position), k * n
float64[] joint_velocity # rad/s, winch velocities, k * n
float64[] pose           # m and rad, end-effector pose in the base frame, k * dof
float64[] twist          # m/s and rad/s, end-effector twist, k * dof
float64[] tensions       # N, cable tensions from Eq. (13) (0 for a slack cable), k * n
float64[] elongations    # m, l - l_0 per cable (negative: the cable is slack), k * n
float64[] unstrained_lengths  # m, l_0 = chi * q per cable, k * n
float64[] applied_torque # N m, per winch: the torque applied over the interval that ended at each tick, k * n
bool[] slack             # per cable: true if it carries no tension, k * n
bool[] saturated         # per winch: the command was clamped at torque_max over that interval, k * n
bool[] braked            # per sample: the winch brakes held the drums over that interval, k
float64[] measured_position # rad, ActuatorState.position: the drum angles the encoders report, k * n
float64[] measured_torque   # N m, ActuatorState.applied_torque: the torque the drives report, k * n
