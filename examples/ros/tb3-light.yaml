# sourceseek ros seek --params examples/ros/tb3-light.yaml
#   (or: sourceseek ros seek --ros-args --params-file examples/ros/tb3-light.yaml)
# The paper's design on a TurtleBot3 Burger with a light sensor, with parameters that respect the
# Burger's limits (the `tb3-light` scenario: 100 % of 100 simulated runs within 0.1 m in 120 s).
# Against the simulated robot:  sourceseek ros sim tb3-light   (and use_sim_time: true below).
# On the robot: use_sim_time: false, and set measurement.scale so that the reading is the
# normalised intensity the parameters were tuned for (1 / the lux reading at the source).
# A standard ROS 2 parameter file: every key is a parameter of the node (ros2 param list).
sourceseek_seek:
  ros__parameters:
    use_sim_time: true
    design:
      name: gekf
      substeps: 20
      process_noise: 0.005
      measurement_noise: 0.001
      initial_covariance: 4.0
      dither_frequency: 4.0
      objective_gain: 4.0
      turn_rate: 0.6
      hpf_gain: 1.0
      initial_amplitude: 0.1
      adaptation_rate: 0.03
      stop_threshold: 0.005
      sample_time: 0.1
      j_mode: norm
      pairing: fixed
      parametrisation: gradient
      innovation: standard
      hpf_drift: modelled
      adaptation_units: per_second
      hpf_init: rest
      output_state: reset
      dither_integral: auto
      stop_mode: rearm
      rearm_threshold: 0.05
      rearm_time_constant: 1.0
      stop_turning: halt
      objective_gain_exponent: 0.5
      singularity_guard: 0.2
      amplitude_floor: 0.001
    robot:
      preset: burger
      sensor_offset: 0.05
    measurement:
      topic: /light
      type: sensor_msgs/msg/Illuminance
      reliability: best_effort   # matches best-effort (sensor-data QoS) and reliable publishers
      scale: 1.0
      offset: 0.0
    pose:
      topic: /odom
      type: nav_msgs/msg/Odometry
      reliability: best_effort
    command:
      topic: /cmd_vel
      type: geometry_msgs/msg/Twist
      frame_id: base_link
    state_topic: ~/state
    measurement_timeout: 0.5
    wait_fraction: 0.5
    start_enabled: true
    qos_depth: 10
