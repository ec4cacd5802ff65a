# The controller's tracking, one message every state_period of ticks (50 Hz by default): what a monitor or
# the follow_path action watches (as joint_trajectory_controller's ~/controller_state).
std_msgs/Header header      # stamp: the state's time (sim time in simulation)
uint64 tick                 # the actuator-state tick the PID law ran on last
string phase                # idle | tracking | rejoining | safe | braked (cdpr_model.control.controller_phase)
float64[] q_ref             # rad, the reference it tracked (a rejoin's blend while rejoining)
float64[] q                 # rad, the measured winch angles
float64[] error             # rad, q_ref - q
float64 max_abs_error       # rad, the largest |q_ref - q| of any joint since the previous message
