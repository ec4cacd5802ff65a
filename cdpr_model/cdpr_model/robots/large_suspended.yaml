# A large suspended CDPR with sagging steel ropes: 4 cables over a 15 m x 15 m square, 12 m high, a
# point-mass platform (3 DOF). Not in the paper: its future work, where the ropes' own weight bends
# them ("cable sagging becomes more influential than cable elasticity"). Units SI, base frame z up.
# Sources and figures: docs/reference-models.md, "Sagging cables".
name: large_suspended
dof: 3                       # pose = [x, y, z], m
gravity: [0.0, 0.0, -9.81]   # m/s^2
platform:
  mass: 30.0                 # kg: a camera head or a small end-effector of a site robot
cables:                      # exit points (pulleys) at the corners of a 15 m x 15 m square, 12 m high
  - exit_point: [7.5, 7.5, 12.0]
  - exit_point: [-7.5, 7.5, 12.0]
  - exit_point: [-7.5, -7.5, 12.0]
  - exit_point: [7.5, -7.5, 12.0]
cable_defaults:
  cable_model: elastic_catenary   # straight | elastic_catenary
  linear_mass: 0.3           # kg/m: a 9 mm stranded steel rope (ASTM A1023 Table C.1: 0.279 kg/m)
  axial_rigidity: 3000000.0  # N, E*S: a 16 mm 6x19 rope's 9.8 MN scaled by d^2
  tension_min: 20.0          # N
  tension_max: 2000.0        # N: a 25th of the rope's breaking force (about 50 kN)
  length_max: 30.0           # m
winch:
  drum_radius: 0.1           # m
  pitch: 0.0                 # m per turn
actuator:
  inertia: 0.08              # kg m^2 at the drum
  dry_friction: 1.0          # N m
  viscous_friction: 0.0      # N m s/rad
  torque_max: 150.0          # N m
control:
  dt_feedback: 0.001         # s
  dt_feedforward: 0.001      # s
  delay_ticks: 1             # ticks
  substeps: 2                # RK4 sub-steps per tick of the plant
  gains: {kp: 1125.8, kd: 58.12, ki: 7269.6}   # 1/s^2, 1/s, 1/s^3
trajectory:
  start: [-1.5, -1.0, 4.0]   # m
  goal: [1.5, 1.0, 5.5]      # m: 3.9 m
  duration: 4.0              # s
  pause: 2.0                 # s
  settle: 4.0                # s: the sag correction fades in over half of it, slower than the 1.4 Hz sag mode
