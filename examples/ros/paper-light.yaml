# sourceseek ros seek --params examples/ros/paper-light.yaml
#   (or: sourceseek ros seek --ros-args --params-file examples/ros/paper-light.yaml)
# The paper's light experiment as the paper gives its parameters (Section 5: w = 100 rad/s,
# Omega = 1, h = 6, a0 = 0.55, lambda = 0.02, eps = 0.01 at 10 Hz). Read README 'Experiments'
# first: in simulation these saturate a Burger (a0 sqrt(w) = 5.5 m/s against 0.22 m/s) and the
# dither aliases at 10 Hz (w dt = 10 rad), so the node clamps every command and the robot does
# not seek. Kept so the paper's setting can be tried as written; tb3-light.yaml is the one to run.
# A standard ROS 2 parameter file: every key is a parameter of the node (ros2 param list).
sourceseek_seek:
  ros__parameters:
    use_sim_time: true
    design:
      name: gekf
      substeps: 20
      process_noise: 0.005
      measurement_noise: 0.2
      initial_covariance: 4.0
      dither_frequency: 100.0
      objective_gain: 1.0
      turn_rate: 1.0
      hpf_gain: 6.0
      initial_amplitude: 0.55
      adaptation_rate: 0.02
      stop_threshold: 0.01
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
