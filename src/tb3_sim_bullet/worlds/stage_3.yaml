# Stage 3: stage 2's cylinders as one dynamic 1 kg body (SDF default inertia, centre of mass at the origin) resting
# on the ground with mu = 1. As in Gazebo under the reference's moving_obstacle node, its spin is set to 0.5 rad/s
# every 0.115 s and ground friction stops it within ~50 ms in between: ~0.10 rad/s on average (derivation in the
# simulator README). Here the kicks run on sim time, so lockstep runs repeat exactly. A node that drives the group
# through /gazebo/set_model_state takes it over from this script (scripted_motion false: never scripted).
# Variant `kinematic` (world:=stage_3:kinematic): the rigid 0.5 rad/s rotation that the DQN-eval paper's text states.
name: stage_3
robot:
  name: turtlebot3_burger
  model: burger
  pose: {x: 0.0, y: 0.0, yaw: 0.0}
models:
  - name: ground_plane   # listed so that model_states holds the same names as Gazebo's; the robot moves in the plane
    static: true
  - name: turtlebot3_square
    static: true
    shapes:
      - {name: Wall_0, type: box, size: [4.0, 0.15, 0.5], pos: [0.0, 1.925, 0.25], color: [0.6, 0.45, 0.3, 1]}
      - {name: Wall_2, type: box, size: [4.0, 0.15, 0.5], pos: [-1.925, 0.0, 0.25], yaw_deg: -90, color: [0.6, 0.45, 0.3, 1]}
      - {name: Wall_3, type: box, size: [4.0, 0.15, 0.5], pos: [0.0, -1.925, 0.25], color: [0.6, 0.45, 0.3, 1]}
      - {name: Wall_4, type: box, size: [4.0, 0.15, 0.5], pos: [1.925, 0.0, 0.25], yaw_deg: 90, color: [0.6, 0.45, 0.3, 1]}
  - name: obstacle       # one body (one link) holding four cylinders
    static: false
    shapes:
      - {name: obstacle_1, type: cylinder, radius: 0.15, length: 0.5, pos: [-0.6, -0.6, 0.25]}
      - {name: obstacle_2, type: cylinder, radius: 0.15, length: 0.5, pos: [-0.6, 0.6, 0.25]}
      - {name: obstacle_3, type: cylinder, radius: 0.15, length: 0.5, pos: [0.6, -0.6, 0.25]}
      - {name: obstacle_4, type: cylinder, radius: 0.15, length: 0.5, pos: [0.6, 0.6, 0.25]}
    mass: 1.0            # SDF defaults, stated
    izz: 1.0
    friction: 1.0
    motion: {type: kicks, rate: 0.5, period: 0.115}
variants:
  kinematic:
    obstacle: {motion: {type: rotate, center: [0.0, 0.0], rate: 0.5}}
tracked:                 # step-file order: the four cylinders of body `obstacle`
  - {label: obstacle_1, model: obstacle, shape: obstacle_1}
  - {label: obstacle_2, model: obstacle, shape: obstacle_2}
  - {label: obstacle_3, model: obstacle, shape: obstacle_3}
  - {label: obstacle_4, model: obstacle, shape: obstacle_4}
