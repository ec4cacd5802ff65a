# A redundant suspended CDPR: 4 cables, point-mass EE (3 DOF). Not in the paper: it exercises the
# tension distribution (n > m) on the paper's control scheme. Units SI, base frame z up.
name: suspended4
dof: 3                       # pose = [x, y, z], m
gravity: [0.0, 0.0, -9.81]   # m/s^2
platform:
  mass: 2.0                  # kg
cables:                      # exit points at the corners of a 3 m x 3 m square, 3 m high
  - exit_point: [1.5, 1.5, 3.0]
  - exit_point: [-1.5, 1.5, 3.0]
  - exit_point: [-1.5, -1.5, 3.0]
  - exit_point: [1.5, -1.5, 3.0]
cable_defaults:
  axial_rigidity: 5000.0     # N, E*S
  tension_min: 2.0           # N
  tension_max: 40.0          # N
winch:
  drum_radius: 0.05          # m
  pitch: 0.002               # m per turn
actuator:
  inertia: 0.0031            # kg m^2 at the drum
  dry_friction: 0.14         # N m
  viscous_friction: 0.0      # N m s/rad
  torque_max: 5.0            # N m
control:
  dt_feedback: 0.001         # s
  dt_feedforward: 0.001      # s
  delay_ticks: 1             # ticks
  substeps: 2                # RK4 sub-steps per tick of the plant: as 40 to 0.02 nm (docs/experiment.md)
  gains: {kp: 1125.8, kd: 58.12, ki: 7269.6}   # 1/s^2, 1/s, 1/s^3
trajectory:
  start: [0.2, -0.1, 1.0]    # m
  goal: [-0.3, 0.2, 1.8]     # m
  duration: 2.0              # s
  pause: 2.0                 # s
  settle: 2.0                # s
