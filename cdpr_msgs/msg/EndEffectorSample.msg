# One sample of the desired end-effector motion (x_rg, t_rg, dt_rg of the paper, Sec. 3.1.3).
# Arrays have m entries (m = robot DOF: 3 for a point mass, 6 for a rigid body).
# Frame: base frame F_b (REP-103: x forward, y left, z up), expressed at the platform point P.

std_msgs/Header header   # stamp: the time this sample is for; frame_id: base frame name
uint64 tick              # feed-forward tick index alpha (sample time = alpha * dt_feedforward)
float64[] pose           # x_rg: [x, y, z] in m (+ [phi, theta, psi] in rad, XYZ Euler angles, for 6 DOF)
float64[] twist          # t_rg: [vx, vy, vz] in m/s (+ angular velocity [wx, wy, wz] in rad/s, base frame)
float64[] acceleration   # dt_rg: [ax, ay, az] in m/s^2 (+ angular acceleration in rad/s^2, base frame)
