# sourceseek ros seek --params examples/ros/robust.yaml
# Our design, robust, on a TurtleBot3: the first choice for a real robot. It needs nothing but
# its sample time and the robot: its speed and turn-rate limits come from robot.preset, and it
# is scale-free (it fits the reading's own level and noise), so the sensor needs no
# measurement.scale. It seeks from wherever the robot is put down and stops only on evidence.
# Against the simulated robot:  sourceseek ros sim tb3-light   (and use_sim_time: true below).
# On the robot: use_sim_time: false.
sourceseek_seek:
  ros__parameters:
    use_sim_time: true
    design:
      name: robust
      sample_time: 0.1        # the sensor's period (the light-sensor add-on reads at 10 Hz)
    robot:
      preset: burger          # or waffle_pi: the limits robust drives within, and the clamp's
    measurement:
      topic: /light
      type: sensor_msgs/msg/Illuminance
      reliability: best_effort
    pose:
      topic: /odom
      type: nav_msgs/msg/Odometry
      reliability: best_effort
