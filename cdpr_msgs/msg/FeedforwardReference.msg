# Output of the feed-forward unit for k >= 1 consecutive ticks (Sec. 3.1.3, Fig. 2): everything the PID
# loop needs. Each array holds k samples of n entries (n = number of cables / winches, in the robot
# file's cable order), sample by sample: entry [j * n + i] is winch i at tick `tick + j`. The
# feed-forward node sends up to 100 samples a message; a single sample (k = 1) is a valid message.
# Sign convention (one frame per winch): q_i = l_i / chi_i (Eq. 2), drum angle in rad, positive when
# paying cable out; every torque is positive in that same pay-out direction, so a motor holding a
# taut cable has a negative torque: zeta_rg = -chi * tau_rg.

std_msgs/Header header   # stamp: the time of the first sample (tick * Delta t_b)
uint64 tick              # feed-forward tick index alpha of the first sample
string reference_model   # "rigid", "elasto_static", "elasto_dynamic", ... (Sec. 3.2)
float64[] q_ref          # rad, pre-compensated joint reference, Eq. (10)-(14)
float64[] qd_ref         # rad/s, time derivative of q_ref (for e' in Eq. 8)
float64[] q_rg           # rad, rigid joint angles from the desired pose, Eq. (2)
float64[] qd_rg          # rad/s, time derivative of q_rg
float64[] qdd_rg         # rad/s^2, the acceleration fed forward in h(t), Eq. 8: q''_rg (model
                         # elasto_static_consistent: q''_ref, advanced by j_beta + 1/2 ticks)
float64[] zeta_rg        # N m, torque set-point -chi * tau_rg balancing the tensions (Sec. 3; advanced
                         # by j_beta + 1/2 ticks with elasto_static_consistent)
float64[] zeta_f         # N m, friction compensation torque, Eq. (9) at q'_rg (elasto_static_consistent:
                         # at q'_ref, advanced by j_beta + 1/2 ticks)
float64[] tensions       # N, tension distribution tau_rg, Eq. (5)
bool feasible            # false if some sample's tau_rg violates [tension_min, tension_max] or
                         # W tau + w != 0
