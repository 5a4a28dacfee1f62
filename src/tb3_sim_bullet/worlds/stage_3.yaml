# Stage 3: stage 2's cylinders as one body rotating about the origin at 0.5 rad/s (the
# reference's moving_obstacle node; here on sim time). Set scripted_motion false to let that node drive it instead.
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
    motion: {type: rotate, center: [0.0, 0.0], rate: 0.5}
tracked:                 # step-file order: the four cylinders of body `obstacle`
  - {label: obstacle_1, model: obstacle, shape: obstacle_1}
  - {label: obstacle_2, model: obstacle, shape: obstacle_2}
  - {label: obstacle_3, model: obstacle, shape: obstacle_3}
  - {label: obstacle_4, model: obstacle, shape: obstacle_4}
