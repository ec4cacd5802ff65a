# The CDPR node set for one robot: plant, PID controller, feed-forward, trajectory publisher.
#   ros2 launch cdpr_bringup_scripts cdpr.launch.yaml [name:=value ...]   (a native Jazzy install)
#   cdpr-launch [cdpr.launch.yaml] [name:=value ...]                      (this project's reader)
# cdpr-experiment --backend ros and make demo start the nodes from this file too. Units: SI.
launch:
- arg:
    name: namespace
    default: ''
    description: ROS namespace of this robot's nodes and topics ('' the root)
- arg:
    name: robot
    default: creator
    description: shipped robot name or robot YAML path
- arg:
    name: plant_robot
    default: $(var robot)
    description: robot the plant simulates (default the robot; another file is a model mismatch on purpose, as cdpr-experiment --plant-robot)
- arg:
    name: params_file
    default: $(find-pkg-share cdpr_bringup_scripts)/config/creator.yaml
    description: parameters of the four nodes (docs/parameters.md); the arguments below override it
- arg:
    name: mode
    default: lockstep
    description: lockstep (the plant waits for each command) | free_run (the wall clock)
- arg:
    name: reference_model
    default: elasto_static_consistent
    description: the feed-forward's model of Sec. 3.2 (elasto_static_consistent, the best here; elasto_static, the paper's; rigid, ...)
- arg:
    name: interface
    default: cdpr
    description: "plant and controller messages: cdpr | ros2_control (joint_states, effort_controller/commands; mode:=free_run use_sim_time:=false)"
- arg:
    name: use_sim_time
    default: 'true'
    description: the controller, feed-forward and trajectory publisher follow the plant's /clock (false for ros2_control)
- node:
    pkg: cdpr_sim
    exec: elastic_plant
    namespace: $(var namespace)
    param:
    - from: $(var params_file)
    - {name: robot, value: $(var plant_robot)}
    - {name: mode, value: $(var mode)}
    - {name: interface, value: $(var interface)}
- node:
    pkg: cdpr_controller
    exec: pid_controller
    namespace: $(var namespace)
    param:
    - from: $(var params_file)
    - {name: robot, value: $(var robot)}
    - {name: mode, value: $(var mode)}
    - {name: interface, value: $(var interface)}
    - {name: use_sim_time, value: $(var use_sim_time)}
- node:
    pkg: cdpr_feedforward
    exec: feedforward
    namespace: $(var namespace)
    param:
    - from: $(var params_file)
    - {name: robot, value: $(var robot)}
    - {name: reference_model, value: $(var reference_model)}
    - {name: use_sim_time, value: $(var use_sim_time)}
- node:
    pkg: cdpr_feedforward
    exec: trajectory_publisher
    namespace: $(var namespace)
    param:
    - from: $(var params_file)
    - {name: robot, value: $(var robot)}
    - {name: use_sim_time, value: $(var use_sim_time)}
