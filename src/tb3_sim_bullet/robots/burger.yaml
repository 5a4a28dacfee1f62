# TurtleBot3 Burger as ROS 1 Noetic and Gazebo 11 simulate it (format: README.md in this folder).
# Sources: ROBOTIS turtlebot3 (noetic), turtlebot3_description/urdf/turtlebot3_burger.urdf.xacro (frames, collision
# shapes) and turtlebot3_burger.gazebo.xacro (LDS-01 sensor, diff-drive plugin); the speed limits are the ROBOTIS
# e-Manual's TurtleBot3 specifications (also the teleop clamp). All numbers: docs/reference.md and the package README.
# Units m, rad, s. Positions are in base_footprint: on the ground midway between the wheels, x forward, z up;
# base_link is 0.010 above it.
name: burger
gazebo_name: turtlebot3_burger     # the model name in /gazebo/model_states (turtlebot3_$(model) in Gazebo's launch files)
urdf: turtlebot3_burger.urdf       # urdf/ file loaded as robot_description (robot_state_publisher, rviz)
# Collision shapes (the URDF's, moved into base_footprint). Left out: the caster (a 0.030 x 0.009 x 0.020 box at
# x -0.096..-0.066, under the body box in plan view and 0.5 mm above the ground, below every obstacle's reach).
shapes:
  - {name: base_link, type: box, size: [0.140, 0.140, 0.143], pos: [-0.032, 0.0, 0.080], color: [0.3, 0.3, 0.3, 1]}
  # the LDS housing: r 0.055, length 0.0315 at (0.015, 0, -0.0065) from base_scan
  - {name: base_scan, type: cylinder, radius: 0.055, length: 0.0315, pos: [-0.017, 0.0, 0.1755], color: [0.1, 0.1, 0.1, 1]}
  - {name: wheel_left_link, type: cylinder, axis: y, radius: 0.033, length: 0.018, pos: [0.0, 0.080, 0.033], color: [0.1, 0.1, 0.1, 1]}
  - {name: wheel_right_link, type: cylinder, axis: y, radius: 0.033, length: 0.018, pos: [0.0, -0.080, 0.033], color: [0.1, 0.1, 0.1, 1]}
lds:                               # LDS-01 (hls_lfcd_lds) as the Gazebo ray sensor `lds_lfcd_sensor`
  frame: base_scan
  pos: [-0.032, 0.0, 0.182]        # base_scan origin: the scan centre and plane
  samples: 360                     # native; the simulator casts `lidar_beams` of them (24 by default, the DQN's)
  angle_min: 0.0
  angle_max: 6.28319
  range_min: 0.12
  range_max: 3.5
  noise_stddev: 0.01               # gaussian, mean 0
  update_rate: 5.0                 # Hz
wheels:
  separation: 0.160                # the diff-drive plugin's wheelSeparation (= the URDF's joint spacing)
  radius: 0.033                    # wheelDiameter 0.066
limits:                            # e-Manual specifications; the simulator does not clamp (neither does Gazebo's plugin)
  max_linear_speed: 0.22           # m/s
  max_angular_speed: 2.84          # rad/s
