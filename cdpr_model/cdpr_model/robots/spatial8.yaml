# A redundant fully-constrained spatial CDPR: 8 cables, rigid-body EE (6 DOF), exit points at the
# corners of a 2 m cube, anchors at the corners of a 0.2 x 0.2 x 0.1 m platform.
# Starting from unstrained lengths equal to the rigid lengths (the paper's procedure for a suspended
# robot) leaves this fully-constrained robot without pretension: under the rigid model its cables go
# slack; the elastic models build the pretension up during the settle time. Not in the paper. Units SI, base frame z up.
name: spatial8
dof: 6                       # pose = [x, y, z, phi, theta, psi]: m and rad, R = Rx Ry Rz
gravity: [0.0, 0.0, -9.81]   # m/s^2
platform:
  mass: 5.0                  # kg
  inertia: [[0.02, 0.0, 0.0], [0.0, 0.02, 0.0], [0.0, 0.0, 0.03]]   # kg m^2 about P, platform frame
cables:
  # Chosen by searching all 8! cable-to-anchor assignments for full rank, feasible tensions at the
  # centre and the most feasible random poses (30 of 30 sampled in |x|,|y| <= 0.4, z in [0.6, 1.4],
  # angles <= 0.15 rad); the symmetric "same corner" assignment is singular about z.
  - {exit_point: [1.0, 1.0, 0.0], anchor_point: [-0.1, -0.1, -0.05]}
  - {exit_point: [-1.0, 1.0, 0.0], anchor_point: [0.1, 0.1, -0.05]}
  - {exit_point: [-1.0, -1.0, 0.0], anchor_point: [0.1, -0.1, -0.05]}
  - {exit_point: [1.0, -1.0, 0.0], anchor_point: [-0.1, 0.1, -0.05]}
  - {exit_point: [1.0, 1.0, 2.0], anchor_point: [-0.1, -0.1, 0.05]}
  - {exit_point: [-1.0, 1.0, 2.0], anchor_point: [0.1, -0.1, 0.05]}
  - {exit_point: [-1.0, -1.0, 2.0], anchor_point: [-0.1, 0.1, 0.05]}
  - {exit_point: [1.0, -1.0, 2.0], anchor_point: [0.1, 0.1, 0.05]}
cable_defaults:
  axial_rigidity: 20000.0    # N, E*S
  tension_min: 5.0           # N
  tension_max: 300.0         # N
winch:
  drum_radius: 0.05          # m
  pitch: 0.002               # m per turn
actuator:
  inertia: 0.0031            # kg m^2 at the drum
  dry_friction: 0.14         # N m
  viscous_friction: 0.0      # N m s/rad
  torque_max: 20.0           # N m
control:
  dt_feedback: 0.001         # s
  dt_feedforward: 0.001      # s
  delay_ticks: 1             # ticks
  substeps: 5                # RK4 sub-steps per tick of the plant: 3.3 um from 40 (stiffer, 6 DOF)
  # Eq. (17) with Upsilon_n = 60 rad/s: CREATOR's 19.4 rad/s leaves the winches far softer than the
  # 13 kN/m cables of this antagonistic robot, and its pretension is then lost in oscillation.
  gains: {kp: 10800.0, kd: 180.0, ki: 216000.0}   # 1/s^2, 1/s, 1/s^3
trajectory:
  start: [0.0, 0.0, 0.9, 0.0, 0.0, 0.0]     # m, rad
  goal: [0.2, 0.1, 1.1, 0.0, 0.0, 0.1]      # m, rad
  duration: 2.0              # s
  pause: 2.0                 # s
  settle: 2.0                # s
