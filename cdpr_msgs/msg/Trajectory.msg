# A whole desired end-effector trajectory, uniformly sampled.
# Samples are stored as flat row-major arrays (N samples x m DOF) because one float64[] per field
# serialises orders of magnitude faster in rclpy than an array of nested messages.
# Sample k is at time header.stamp + k * sample_period.

std_msgs/Header header   # stamp: start time of sample 0; frame_id: base frame name
string name              # free-form label, e.g. "quintic_p1_p2"
uint32 dof               # m, the number of pose coordinates per sample (3 or 6)
float64 sample_period    # s, spacing of the samples (normally dt_feedforward)
float64 motion_start     # s after sample 0 when the motion starts; before it the robot rests and the
                         # feed-forward fades its static-deflection compensation in (Sec. 4.2)
float64 motion_end       # s after sample 0 when the motion reaches its goal (t_f for one segment)
float64[] poses          # N*m, m and rad (as EndEffectorSample.pose)
float64[] twists         # N*m, m/s and rad/s (as EndEffectorSample.twist)
float64[] accelerations  # N*m, m/s^2 and rad/s^2
