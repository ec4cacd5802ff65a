# CREATOR, LS2N Nantes: the paper's prototype (Sec. 4.1, Tables 1-2). 3 cables, point-mass EE.
# Units: SI throughout (m, kg, s, N, rad). Frames: base frame at the centre of the circle through
# B1..B3 projected on the floor, z up (REP-103); the paper's Sec. 4.1 defines it so.
name: creator
dof: 3                       # point mass: pose = [x, y, z], m
gravity: [0.0, 0.0, -9.81]   # m/s^2, base frame
platform:
  mass: 0.780                # kg: EE + laser tracker target + magnetic support (Sec. 4.1)
cables:
  # The paper gives no exit points. Chosen: B_i on a circle of radius 1.5 m at height 2.35 m, at
  # 90, 210 and 330 deg. Along the 1 m vertical path from p1 = [0.299, -0.047, 0.623] the cable
  # lengths are 2.12-2.46 m at p1 and 1.42-1.89 m at p2, and the static tensions 2.5-6.9 N (> 0).
  - exit_point: [0.0, 1.5, 2.35]                   # B1, m
  - exit_point: [-1.2990381056766578, -0.75, 2.35] # B2, m
  - exit_point: [1.2990381056766578, -0.75, 2.35]  # B3, m
cable_defaults:
  # E*S, N. Calibrated so that the first natural frequency at p1 is 3.67 Hz, the value the paper
  # computes with its identified modulus (Sec. 4.1; it measures ~3.5 Hz). E = 70 GPa with the stated
  # eight 0.5 mm threads (S = 1.57 mm^2) gives E*S = 110 kN and f1 = 29.4 Hz, and a single thread
  # 13.7 kN and 10.4 Hz: neither agrees with 3.67 Hz, so the frequency is the figure trusted here.
  # tests/test_robot_files.py checks this calibration.
  axial_rigidity: 1700.48
  tension_min: 0.5           # N, keeps cables taut without sag
  tension_max: 100.0         # N
winch:
  drum_radius: 0.05          # m (Sec. 4.1)
  pitch: 0.002               # m per turn (Sec. 4.1); chi = sqrt(r^2 + (p / 2 pi)^2) = 0.0500 m/rad
actuator:
  inertia: 0.0031            # kg m^2 at the drum, Eq. (7): 8^2 (42.5e-6 + 6.5e-6) = 0.003136 (Table 1)
  dry_friction: 0.14         # N m, zeta_d, Eq. (9) (Sec. 4.1)
  viscous_friction: 0.0      # N m s/rad, zeta_v: supposed zero in the paper
  torque_max: 5.0            # N m at the drum: SMEA60 continuous torque x gear ratio 8, rounded down
motor:
  # Table 1 gives k_e and the armature resistance but not k_t. Table 2's gains are Eq. (17) with
  # Upsilon_n = 19.37 rad/s (Kd / 3); Upsilon_n = 2 k_t k_e / (varpi I) then gives k_t = 0.80 N m/A.
  torque_constant: 0.80      # N m/A, k_t (inferred, see above)
  back_emf_constant: 0.48    # V s/rad, k_e (Table 1)
  resistance: 12.8           # Ohm, varpi (Table 1)
control:
  dt_feedback: 0.001         # s, Delta t_a (Sec. 4.1)
  dt_feedforward: 0.001      # s, Delta t_b (Sec. 4.1)
  delay_ticks: 1             # j_beta, feedback delay in ticks (Sec. 3.1.2)
  substeps: 2                # RK4 sub-steps per tick of the plant: as 40 to 0.01 nm (docs/experiment.md)
  gains: {kp: 1125.8, kd: 58.12, ki: 7269.6}   # Table 2; 1/s^2, 1/s, 1/s^3
trajectory:                  # Sec. 4.2: quintic vertical 1 m line in t_f = 3 s, pause t_f
  start: [0.299, -0.047, 0.623]  # p1, m
  goal: [0.299, -0.047, 1.623]   # p2, m
  duration: 3.0              # t_f, s
  pause: 3.0                 # s
  settle: 2.0                # s of smooth static-deflection compensation before t = 0 (Sec. 4.2)
