# Default parameters of the node set for CREATOR (ros2 run ... --ros-args --params-file this-file).
# Units: SI. Each key is documented in docs/parameters.md; tests/test_parameters.py checks this file.
/**/elastic_plant:
  ros__parameters:
    robot: creator          # shipped robot name or robot YAML path
    mode: lockstep          # lockstep | free_run
    friction: literal       # literal (Eq. 9 as printed) | near_dry
    law: eq13               # eq13 | linear
    substeps: 0             # RK4 sub-steps per 1 ms tick; 0: the robot file's control.substeps (docs/experiment.md)
    end_time: 8.0           # s of sim time, 0 = run forever
    clock_every: 10         # ticks between /clock messages
    marker_period: 0.05     # s between MarkerArray messages
    autostart: true         # false: also wait for the start service
/**/feedforward:
  ros__parameters:
    robot: creator
    use_sim_time: true
    reference_model: elasto_static_consistent   # the best here, 1 ms a motion (docs/reference-models.md); elasto_static: the paper's
    lookahead: 200          # samples sent ahead of the controller's present tick
    law: eq13
    substeps: 0
    tension_method: auto    # auto | direct | closed_form | qp
    model_friction: literal
/**/pid_controller:
  ros__parameters:
    robot: creator
    use_sim_time: true
    mode: lockstep          # lockstep | free_run: as the plant's (QoS of actuator_state)
/**/trajectory_publisher:
  ros__parameters:
    robot: creator
    use_sim_time: true
    trajectory_file: ''     # '' = the robot file's motion
    sampled: false          # also stream desired_sample
    frame_id: cdpr_base
