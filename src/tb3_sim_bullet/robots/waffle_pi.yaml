# TurtleBot3 Waffle Pi as ROS 1 Noetic and Gazebo 11 simulate it (format: README.md in this folder).
# Sources: ROBOTIS turtlebot3 (noetic), turtlebot3_description/urdf/turtlebot3_waffle_pi.urdf.xacro (frames, collision
# shapes) and turtlebot3_waffle_pi.gazebo.xacro (LDS-01 sensor, diff-drive plugin, Pi camera); the speed limits are
# the ROBOTIS e-Manual's TurtleBot3 specifications (also the teleop clamp). All numbers: the package README.
# Units m, rad, s. Positions are in base_footprint: on the ground midway between the wheels, x forward, z up;
# base_link is 0.010 above it.
name: waffle_pi
gazebo_name: turtlebot3_waffle_pi  # the model name in /gazebo/model_states (turtlebot3_$(model) in Gazebo's launch files)
urdf: turtlebot3_waffle_pi.urdf    # urdf/ file loaded as robot_description (robot_state_publisher, rviz)
# Collision shapes (the URDF's, moved into base_footprint). Left out: the two casters (0.030 x 0.009 x 0.020 boxes at
# x -0.192..-0.162, y +-0.054..0.074: under the body box in plan view and 0.5 mm above the ground). The camera box is
# kept: it sticks out 0.0165 m in front of the body box (the robot's frontmost point, x 0.0855). The camera is not
# simulated as a sensor.
shapes:
  # base_link collision box 0.266 x 0.266 x 0.094 at (-0.064, 0, 0.047) in base_link
  - {name: base_link, type: box, size: [0.266, 0.266, 0.094], pos: [-0.064, 0.0, 0.057], color: [0.3, 0.3, 0.3, 1]}
  # the LDS housing: r 0.055, length 0.0315 at (0.015, 0, -0.0065) from base_scan
  - {name: base_scan, type: cylinder, radius: 0.055, length: 0.0315, pos: [-0.049, 0.0, 0.1255], color: [0.1, 0.1, 0.1, 1]}
  - {name: wheel_left_link, type: cylinder, axis: y, radius: 0.033, length: 0.018, pos: [0.0, 0.144, 0.033], color: [0.1, 0.1, 0.1, 1]}
  - {name: wheel_right_link, type: cylinder, axis: y, radius: 0.033, length: 0.018, pos: [0.0, -0.144, 0.033], color: [0.1, 0.1, 0.1, 1]}
  # camera_link at (0.073, -0.011, 0.084) in base_link; its box 0.015 x 0.030 x 0.027 at (0.005, 0.011, 0.013) in it
  - {name: camera_link, type: box, size: [0.015, 0.030, 0.027], pos: [0.078, 0.0, 0.107], color: [0.1, 0.1, 0.1, 1]}
lds:                               # LDS-01 (hls_lfcd_lds) as the Gazebo ray sensor `lds_lfcd_sensor`, as on the Burger
  frame: base_scan
  pos: [-0.064, 0.0, 0.132]        # base_scan origin: the scan centre and plane
  samples: 360                     # native; the simulator casts `lidar_beams` of them (24 by default, the DQN's)
  angle_min: 0.0
  angle_max: 6.28319
  range_min: 0.12
  range_max: 3.5
  noise_stddev: 0.01               # gaussian, mean 0
  update_rate: 5.0                 # Hz
wheels:
  separation: 0.287                # the diff-drive plugin's wheelSeparation; the URDF's wheel joints are 0.288 apart
  radius: 0.033                    # wheelDiameter 0.066
limits:                            # e-Manual specifications; the simulator does not clamp (neither does Gazebo's plugin)
  max_linear_speed: 0.26           # m/s
  max_angular_speed: 1.82          # rad/s
